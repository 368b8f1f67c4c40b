//! The run summary `sph-solve` prints at the end, and the benchmark reads.

use crate::solver::pressure_solver::SolverStats;

/// What a run did, for the log and the benchmark.
#[derive(Debug, Clone)]
pub struct SolveSummary {
    /// Fluid particles simulated (boundary particles not counted).
    pub particles: usize,
    /// Steps taken in this run.
    pub steps: u64,
    /// First and last simulated time \[s\].
    pub start_time: f64,
    /// Last simulated time \[s\].
    pub end_time: f64,
    /// Mean step \[s\].
    pub mean_dt: f64,
    /// Wall-clock seconds of the time loop.
    pub wall_seconds: f64,
    /// Particle-steps per wall-clock second.
    pub particle_steps_per_second: f64,
    /// Names of the time folders written.
    pub written: Vec<String>,
    /// Bytes of solver state per particle.
    pub bytes_per_particle: f64,
    /// `true` when the run resumed from a time folder.
    pub restarted: bool,
    /// Times a particle had crossed a solid's surface and was put back (boundary particles).
    pub wall_crossings: u64,
    /// The same by solid: the domain walls, then each obstacle by its geometryDict name.
    pub wall_crossings_by_solid: Vec<(String, u64)>,
    /// Iterations and errors of the implicit pressure solver over this run (`None` for WCSPH).
    pub pressure_solver: Option<SolverStats>,
    /// What the settling stage before the start did (`None`: no stage in this run).
    pub settling: Option<SettlingStats>,
}

/// The settling stage of a fresh start ([`crate::solver::settling`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SettlingStats {
    /// Pseudo-time settled, whole steps to at least the stage's `duration` \[s\].
    pub duration: f64,
    /// Pseudo-steps taken.
    pub steps: u64,
    /// The largest speed at the end, before the velocities were zeroed [m/s].
    pub speed: f64,
    /// Backstop catches during the stage, over all ranks (not in
    /// [`SolveSummary::wall_crossings`], which counts from the start).
    pub wall_crossings: u64,
    /// Wall-clock seconds of the stage (not in [`SolveSummary::wall_seconds`]).
    pub wall_seconds: f64,
}

impl std::fmt::Display for SolveSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "sph-solve summary")?;
        writeln!(f, "  particles            {}", self.particles)?;
        writeln!(
            f,
            "  simulated            {} s -> {} s{}",
            self.start_time,
            self.end_time,
            if self.restarted { " (restart)" } else { "" }
        )?;
        if let Some(st) = &self.settling {
            writeln!(
                f,
                "  settling             {} s of pseudo-time in {} steps ({:.2} s), largest speed at its end {:.3e} m/s, {} wall crossings caught",
                crate::case::time_name::format_g(st.duration, 6),
                st.steps,
                st.wall_seconds,
                st.speed,
                st.wall_crossings
            )?;
        }
        writeln!(f, "  steps                {}", self.steps)?;
        writeln!(f, "  mean dt              {:.4e} s", self.mean_dt)?;
        writeln!(f, "  wall time            {:.2} s", self.wall_seconds)?;
        writeln!(
            f,
            "  particle-steps/s     {:.3e}",
            self.particle_steps_per_second
        )?;
        writeln!(f, "  solver bytes/particle {:.0}", self.bytes_per_particle)?;
        write!(f, "  wall crossings caught {}", self.wall_crossings)?;
        if self.wall_crossings_by_solid.len() > 1 {
            let by: Vec<String> = self
                .wall_crossings_by_solid
                .iter()
                .map(|(name, n)| format!("{name} {n}"))
                .collect();
            write!(f, " ({})", by.join(", "))?;
        }
        writeln!(f)?;
        if let Some(st) = &self.pressure_solver {
            let n = st.steps.max(1) as f64;
            writeln!(
                f,
                "  pressure solver      {:.2} density + {:.2} divergence iterations per step; last errors {:.4} % and {:.4} %; {} steps not converged",
                st.iterations as f64 / n,
                st.iterations_v as f64 / n,
                100.0 * st.density_error,
                100.0 * st.divergence_error,
                st.unconverged
            )?;
            let [w, p999, p99] = st.density_error_percentiles_max.map(|e| 100.0 * e);
            writeln!(
                f,
                "  density error        largest over the steps: worst particle {w:.3} %, 99.9th percentile {p999:.3} %, 99th {p99:.3} %"
            )?;
        }
        write!(f, "  time folders written {}", self.written.len())
    }
}
