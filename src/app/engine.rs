//! What the time loop steps: the serial stepper over every particle, or this rank's part of a
//! decomposed system (`sph-solve -parallel`, [`crate::parallel`]). One loop drives both; the
//! decomposed engine adds the collectives that keep the ranks in step (the stop decision, the
//! probes' values, the write).

use crate::case::Case;
use crate::error::Result;
use crate::function_objects as fo;
use crate::function_objects::FunctionObjects;
use crate::math::{Real, Vec3};
use crate::parallel::distributed::DecomposeError;
use crate::parallel::distributed::Decomposed;
use crate::parallel::Comm;
use crate::particles::ParticleSet;
use crate::solver::{SolidLoad, Stepper};

/// The serial stepper, or a rank's part of a decomposed run.
pub(super) enum Engine<'c> {
    Serial(Box<dyn Stepper>),
    Decomposed(Box<Decomposed<'c>>),
}

impl<'c> Engine<'c> {
    /// The stepper (a decomposed rank's: over its window).
    pub(super) fn stepper(&self) -> &dyn Stepper {
        match self {
            Engine::Serial(s) => s.as_ref(),
            Engine::Decomposed(d) => d.stepper(),
        }
    }

    /// The transport of a decomposed run.
    pub(super) fn comm(&self) -> Option<&'c dyn Comm> {
        match self {
            Engine::Serial(_) => None,
            Engine::Decomposed(d) => Some(d.comm()),
        }
    }

    /// The largest speed and acceleration (over all ranks).
    pub(super) fn extremes(&self) -> (f64, f64) {
        match self {
            Engine::Serial(s) => s.extremes(),
            Engine::Decomposed(d) => d.extremes(),
        }
    }

    /// Integrates by `dt` to `time` and computes the new state.
    pub(super) fn advance(&mut self, dt: f64, step: u64, time: f64) -> Result<()> {
        match self {
            Engine::Serial(s) => {
                s.advance(dt, step, time)?;
                s.compute();
            }
            Engine::Decomposed(d) => d.advance(dt, step, time)?,
        }
        Ok(())
    }

    /// Multiplies every velocity by `factor` (a decomposed rank's window: its owned particles
    /// and the halo's copies of its neighbours', which their owners damp alike).
    pub(super) fn damp_velocities(&mut self, factor: f64) {
        let f = factor as Real;
        match self {
            Engine::Serial(s) => s.particles_mut().v.iter_mut().for_each(|v| *v *= f),
            Engine::Decomposed(d) => d.damp_velocities(f),
        }
    }

    /// The particles this rank owns, the engine given up: all of a serial run's (moved out,
    /// not copied), a decomposed rank's owned ones.
    pub(super) fn into_owned_particles(self) -> ParticleSet {
        match self {
            Engine::Serial(mut s) => std::mem::take(s.particles_mut()),
            Engine::Decomposed(d) => d.owned_particles(),
        }
    }

    /// Samples the function objects (in a decomposed run every rank together, [`Ranks`]).
    pub(super) fn record(&self, objects: &mut FunctionObjects, t: f64, step: u64) -> Result<()> {
        match self {
            Engine::Serial(s) => objects.record(&fo::Whole(s.as_ref()), t, step),
            Engine::Decomposed(d) => {
                let r = objects.record(&Ranks(d), t, step);
                crate::parallel::output::agree(d.comm(), r)
            }
        }
    }

    /// Whether `flag` holds on any rank.
    pub(super) fn any(&self, flag: bool) -> bool {
        match self.comm() {
            None => flag,
            Some(c) => c.max_f64(if flag { 1.0 } else { 0.0 }) > 0.0,
        }
    }

    /// The largest of `v` over the ranks.
    pub(super) fn max_u64(&self, v: u64) -> u64 {
        match self.comm() {
            None => v,
            Some(c) => c.max_f64(v as f64) as u64,
        }
    }

    /// The particles this rank writes from: all (serial) or its owned ones.
    pub(super) fn owned(&self) -> std::borrow::Cow<'_, ParticleSet> {
        match self {
            Engine::Serial(s) => std::borrow::Cow::Borrowed(s.particles()),
            Engine::Decomposed(d) => std::borrow::Cow::Owned(d.owned_particles()),
        }
    }

    /// Particles this rank owns (all of a serial run's).
    pub(super) fn owned_len(&self) -> usize {
        match self {
            Engine::Serial(s) => s.particles().len(),
            Engine::Decomposed(d) => d.owned_len(),
        }
    }

    /// The backstop's catches over all ranks, in all and by solid.
    pub(super) fn wall_crossings(&self) -> (u64, Vec<u64>) {
        match self {
            Engine::Serial(s) => (s.wall_crossings(), s.wall_crossings_by_solid().to_vec()),
            Engine::Decomposed(d) => d.wall_crossings(),
        }
    }
}

/// A decomposed run's [`fo::Sampler`]: every point answered by the rank that owns it, the
/// loads summed over the ranks; the same values as the serial run's, bit for bit.
struct Ranks<'a, 'c>(&'a Decomposed<'c>);

impl fo::Sampler for Ranks<'_, '_> {
    fn stepper(&self) -> &dyn Stepper {
        self.0.stepper()
    }
    fn values(&self, xs: &[Vec3]) -> Vec<Option<(Real, Vec3, Real)>> {
        self.0.sample_points(xs)
    }
    fn fractions(&self, xs: &[Vec3]) -> Vec<Option<Real>> {
        self.0.fractions(xs)
    }
    fn loads(&self) -> Vec<SolidLoad> {
        self.0.loads()
    }
}

/// What a decomposed run refuses before it starts: a clear error rather than a wrong file.
pub(super) fn check_decomposable(case: &Case) -> Result<()> {
    let unsupported = |what: &'static str| Err(DecomposeError::Unsupported(what).into());
    if case.control.write_compression {
        return unsupported("writeCompression on in system/controlDict");
    }
    Ok(())
}

/// A stage's outcome agreed by every rank of a decomposed run ([`crate::parallel::output::agree`]).
pub(super) fn agree<T>(engine: &Engine, r: Result<T>) -> Result<T> {
    agree_on(engine.comm(), r)
}

/// [`agree`] over `comm` (none: a serial run).
pub(super) fn agree_on<T>(comm: Option<&dyn Comm>, r: Result<T>) -> Result<T> {
    match comm {
        None => r,
        Some(c) => crate::parallel::output::agree(c, r),
    }
}

/// Every `size`-th particle from `rank` on: a rank's first share of a decomposed run (the
/// decomposition sends each particle to its owner at once).
pub(super) fn share(ps: ParticleSet, rank: usize, size: usize) -> ParticleSet {
    fn pick<T: Copy>(v: &[T], rank: usize, size: usize) -> Vec<T> {
        v.iter().skip(rank).step_by(size).copied().collect()
    }
    ParticleSet {
        x: pick(&ps.x, rank, size),
        v: pick(&ps.v, rank, size),
        rho: pick(&ps.rho, rank, size),
        p: pick(&ps.p, rank, size),
        id: pick(&ps.id, rank, size),
        kappa: pick(&ps.kappa, rank, size),
        kappa_v: pick(&ps.kappa_v, rank, size),
        kappa_prev: pick(&ps.kappa_prev, rank, size),
    }
}
