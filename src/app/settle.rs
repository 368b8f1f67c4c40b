//! The settling stage of a fresh start ([`crate::solver::settling`]): the run's own steps in
//! damped pseudo-time before `startTime`, then the run starts from the settled state as it
//! would from a time folder holding it, so that a restart from the start folder continues
//! bit for bit.

use super::engine::Engine;
use super::progress::Progress;
use super::solve::{check_step, chosen_step};
use super::summary::SettlingStats;
use crate::case::control::Control;
use crate::error::{Error, Result};
use crate::math::Vec3;
use crate::memory::{set_stage, Stage};
use crate::particles::ParticleSet;
use crate::solver::settling::dynamic_relaxation_day1965::DynamicRelaxation;
use crate::solver::Setup;
use std::sync::atomic::{AtomicUsize, Ordering};

/// What the stage steps with: the run control, the set-up and the start time (the solids stay
/// where they are at it), and the signal flag of the run (`None`: no handler).
pub(super) type StageControl<'a> = (&'a Control, &'a Setup, f64, Option<&'a AtomicUsize>);

/// Settles the water of `engine` (just built from the seeding) over `relax.duration` of
/// pseudo-time, whole steps, the last one ending at or past it; then sets every velocity and
/// the divergence-free solver's stiffness κ^v to zero (the water at rest has no divergence to
/// correct) and returns the engine `rebuild` makes from this rank's settled particles: the
/// state a restart from the start folder reads. The steps are the run's (`ctl`'s step
/// control, `setup`'s limits); after each, every velocity is multiplied by
/// [`DynamicRelaxation::damping`]. A signal stops the stage on every rank with nothing written
/// ([`Error::InterruptedSettling`]).
pub(super) fn settle<'c>(
    mut engine: Engine<'c>,
    relax: &DynamicRelaxation,
    (ctl, setup, time, stop): StageControl,
    progress: &Progress,
    rebuild: impl FnOnce(ParticleSet) -> Result<Engine<'c>>,
) -> Result<(Engine<'c>, SettlingStats)> {
    let wall = std::time::Instant::now();
    let n = engine.owned_len();
    set_stage(Stage::Stepping, n);
    if let Engine::Serial(s) = &mut engine {
        s.compute();
    }
    let duration = relax.duration;
    let (mut elapsed, mut steps) = (0.0f64, 0u64);
    // whole steps until the duration is reached: a last step cut short to land on it would
    // leave DFSPH's stiffness of that tiny step (κ ∝ 1/Δt²) as the start's warm start
    while elapsed < duration {
        let (v_max, a_max) = engine.extremes();
        let dt = chosen_step(ctl, setup.limits.stable_dt(v_max, a_max));
        let step = steps + 1;
        let context = move |e: String| {
            Error::Setup(format!(
                "settling (system/sphDict), pseudo-step {step} of the stage before t = {time} s: {e}"
            ))
        };
        check_step(dt, elapsed, duration, steps == 0, || {
            format!("the largest speed {v_max:e} m/s and acceleration {a_max:e} m/s² set it")
        })
        .map_err(|e| context(e.to_string()))?;
        steps = step;
        engine
            .advance(dt, steps, time)
            .map_err(|e| context(e.to_string()))?;
        engine.damp_velocities(relax.damping(dt));
        elapsed += dt;
        let signal = stop.map_or(0, |s| s.load(Ordering::SeqCst)) as u64;
        let signal = engine.max_u64(signal);
        if signal != 0 {
            return Err(Error::InterruptedSettling {
                signal: signal as i32,
                steps,
            });
        }
        progress.update(
            0,
            format!("settling: {elapsed:.4} of {duration:.4} s pseudo-time, {steps} steps"),
        );
    }
    let speed = engine.extremes().0;
    let wall_crossings = engine.wall_crossings().0;
    let mut settled = engine.into_owned_particles();
    settled.v.fill(Vec3::zeros());
    settled.kappa_v.fill(0.0);
    set_stage(Stage::SolverBuffers, n);
    let engine = rebuild(settled)?;
    Ok((
        engine,
        SettlingStats {
            duration: elapsed,
            steps,
            speed,
            wall_crossings,
            wall_seconds: wall.elapsed().as_secs_f64(),
        },
    ))
}
