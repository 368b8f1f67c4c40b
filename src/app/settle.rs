//! The settling stage of a fresh start ([`crate::solver::settling`]): the run's own steps in
//! damped pseudo-time before `startTime`, then the run starts from the settled state as it
//! would from a time folder holding it, so that a restart from the start folder continues
//! bit for bit.

use super::engine::Engine;
use super::progress::Progress;
use super::summary::SettlingStats;
use crate::case::control::Control;
use crate::error::{Error, Result};
use crate::particles::ParticleSet;
use crate::solver::settling::dynamic_relaxation_day1965::DynamicRelaxation;
use crate::solver::Setup;

/// Settles the water of `engine` (just built from the seeding) over `relax.duration` of
/// pseudo-time (whole steps, the last one ending at or past it) at `time` (the solids stay where they are), then sets every velocity to zero and
/// returns the engine `rebuild` makes from this rank's settled particles: the state a restart
/// from the start folder would read. The steps are the run's (`ctl`'s step control, `setup`'s
/// limits); after each, every velocity is multiplied by [`DynamicRelaxation::damping`].
pub(super) fn settle<'c>(
    mut engine: Engine<'c>,
    relax: &DynamicRelaxation,
    (ctl, setup, time): (&Control, &Setup, f64),
    progress: &Progress,
    rebuild: impl FnOnce(ParticleSet) -> Result<Engine<'c>>,
) -> Result<(Engine<'c>, SettlingStats)> {
    if let Engine::Serial(s) = &mut engine {
        s.compute();
    }
    let duration = relax.duration;
    let (mut elapsed, mut steps) = (0.0f64, 0u64);
    // whole steps until the duration is reached: a last step cut short to land on it would
    // leave DFSPH's stiffness of that tiny step (κ ∝ 1/Δt²) as the start's warm start
    while elapsed < duration {
        let (v_max, a_max) = engine.extremes();
        let stable = setup.limits.stable_dt(v_max, a_max);
        let dt = match ctl.adjust_time_step {
            true => stable.min(ctl.max_delta_t),
            false => ctl.delta_t,
        };
        if !(dt.is_finite() && dt > 0.0) || (steps == 0 && duration / dt > 1e9) {
            return Err(Error::Setup(format!(
                "settling: the pseudo-step is {dt:e} s (largest speed {v_max:e} m/s, acceleration {a_max:e} m/s²), which cannot cover the stage's {duration} s"
            )));
        }
        steps += 1;
        engine.advance(dt, steps, time)?;
        engine.damp_velocities(relax.damping(dt));
        elapsed += dt;
        progress.update(
            0,
            format!("settling: {elapsed:.4} of {duration:.4} s pseudo-time, {steps} steps"),
        );
    }
    let speed = engine.extremes().0;
    let wall_crossings = engine.wall_crossings().0;
    let mut settled = engine.owned().into_owned();
    settled
        .v
        .iter_mut()
        .for_each(|v| *v = crate::math::Vec3::zeros());
    drop(engine);
    let engine = rebuild(settled)?;
    Ok((
        engine,
        SettlingStats {
            duration: elapsed,
            steps,
            speed,
            wall_crossings,
        },
    ))
}
