//! `sph-solve`: the time loop: the start state, the steps with their run control, the write
//! times and the run summary. Time folders are [`crate::io::time_folder`], function objects
//! [`crate::function_objects`].

use super::progress::Progress;
use super::solid_frames::SolidFrames;
use crate::case::control::{Control, StartFrom, StopAt, WriteControl};
use crate::case::foam;
use crate::case::time_name::{folder_is, format_g, time_name};
use crate::case::Case;
use crate::error::{Error, Result};
use crate::function_objects::{self as fo, FunctionObjects};
use crate::io::foam_fields as ff;
use crate::io::series::Series;
use crate::io::time_folder::{self as tf, FolderFormat, Snapshot, TimeFolderWriter};
use crate::memory::{set_stage, Stage};
use crate::particles::ParticleSet;
use crate::solver::pressure_solver::SolverStats;
use crate::solver::time_step::land_on;
use crate::solver::{try_new_stepper, Setup, Stepper};
use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Command-line options of a solve.
#[derive(Debug, Clone, Default)]
pub struct SolveOptions {
    /// Worker threads (all cores when `None`).
    pub threads: Option<usize>,
    /// No progress output.
    pub quiet: bool,
    /// Set to a signal number (SIGINT, SIGTERM) to stop: the run finishes its step, writes a
    /// time folder and returns [`Error::Interrupted`].
    pub stop: Option<std::sync::Arc<std::sync::atomic::AtomicUsize>>,
    /// Run without the controlDict's function objects (OpenFOAM's `-noFunctionObjects`).
    pub no_function_objects: bool,
    /// Another sphDict, relative to the case (OpenFOAM's `-dict`).
    pub dict: Option<std::path::PathBuf>,
}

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

/// Runs the case in `dir` to `endTime`.
pub fn run_solve(dir: &Path, opts: &SolveOptions) -> Result<SolveSummary> {
    let mut case = Case::open_with(dir, opts.dict.as_deref())?;
    if opts.no_function_objects {
        case.control.probes.clear();
        case.control.forces.clear();
        case.control.heights.clear();
    }
    super::with_threads(opts.threads, || solve_case(&case, opts))
}

/// Why a run stopped before its end time.
#[derive(Debug, Clone, Copy)]
enum Stopped {
    /// `stopAt` in controlDict.
    StopAt(StopAt),
    /// SIGINT or SIGTERM (the number).
    Signal(i32),
}

/// The modification time of a file (`None` when it cannot be read).
fn modified(path: &Path) -> Option<std::time::SystemTime> {
    fs::metadata(path).and_then(|m| m.modified()).ok()
}

/// How long a changed file must stay unchanged before it is read: an editor or a script that
/// truncates the file and then writes it would otherwise be read half-written, between the two.
const SETTLE: std::time::Duration = std::time::Duration::from_millis(100);

/// Whether a file modified at `mtime` has been left alone for [`SETTLE`]. A modification time
/// in the future (a clock skewed against a network file system) counts as settled, so a skew
/// never holds an edit back for good.
fn settled(mtime: Option<std::time::SystemTime>) -> bool {
    mtime.is_none_or(|m| match m.elapsed() {
        Ok(age) => age >= SETTLE,
        Err(_) => true,
    })
}

/// Refuses a step that cannot make progress: not a positive finite number, too small to change
/// `t` in f64, or (at the first step of a run) so small that the run would need more than a
/// billion steps, which a parameter far out of range (a speed of sound of 1e20 m/s) causes.
/// `cause` says what made the step that small ([`Run::step_cause`]).
fn check_step(
    dt: f64,
    t: f64,
    end: f64,
    first: bool,
    cause: impl FnOnce() -> String,
) -> Result<()> {
    let why = if !(dt.is_finite() && dt > 0.0) {
        Some(format!("the time step is {dt:e} s"))
    } else if t + dt <= t {
        Some(format!(
            "the time step {dt:e} s does not change t = {t:e} s in double precision"
        ))
    } else if first && (end - t) / dt > 1e9 {
        Some(format!(
            "the time step {dt:e} s would need {:.1e} steps to reach endTime {end} s",
            (end - t) / dt
        ))
    } else {
        None
    };
    match why {
        Some(w) => Err(Error::Setup(format!("{w}: {}", cause()))),
        None => Ok(()),
    }
}

/// Where the particles' velocities of a run's first step came from, for [`Run::step_cause`].
fn speed_origin(case: &Case, restarted: bool, folder: &str) -> String {
    if restarted {
        return format!("the velocities read from time folder {folder} (lagrangian/*/U)");
    }
    let fastest = case
        .geometry
        .fluid
        .iter()
        .max_by(|a, b| a.velocity.norm().total_cmp(&b.velocity.norm()));
    // single precision's shortest digits, in exponent form when long (`1e20`)
    let show = |v: f32| {
        if v != 0.0 && !(1e-5..1e16).contains(&v.abs()) {
            format!("{v:e}")
        } else {
            format!("{v}")
        }
    };
    match fastest {
        Some(b) if b.velocity.norm() > 0.0 => format!(
            "fluid block '{}' starts at velocity ({} {} {}) m/s in system/geometryDict",
            b.name,
            show(b.velocity.x),
            show(b.velocity.y),
            show(b.velocity.z)
        ),
        _ => "the fluid blocks start at rest".into(),
    }
}

/// Where a run starts: a time folder (restart) or a fresh seeding.
struct Start {
    particles: ParticleSet,
    time: f64,
    step: u64,
    restarted: bool,
    /// The start folder's name (the start time's name when seeding).
    name: String,
    /// The complete time folders of the case at the start.
    folders: Vec<(f64, String)>,
}

/// Puts back what a kill left, then reads the start state: the time folder `startFrom` names,
/// or a fresh seeding when there is none.
fn start_state(case: &Case, setup: &Setup, progress: &Progress) -> Result<Start> {
    let c = &case.control;
    let cloud = &case.sph.cloud;
    // what a kill between two renames left is put back first
    for name in tf::recover_interrupted_writes(&case.dir)? {
        progress.line(&format!(
            "Restored time folder {name} (an earlier run stopped while replacing it)"
        ));
    }
    for w in &case.warnings {
        eprintln!("sph-solve: warning: {w}");
    }
    fo::remove_temporaries(case);
    let folders = tf::time_folders(&case.dir, cloud)?;
    let start_folder = match c.start_from {
        StartFrom::LatestTime => folders.last().cloned(),
        StartFrom::FirstTime => folders.first().cloned(),
        StartFrom::StartTime => folders
            .iter()
            .find(|(t, name)| folder_is(name, *t, c.start_time))
            .cloned(),
    };
    if let Some((_, name)) = start_folder {
        let folder = case.dir.join(&name);
        set_stage(Stage::ReadingFields, 0);
        let (particles, time, step) = tf::read_state(&folder, cloud)?;
        tf::check_state_fits(&folder, setup.spacing, setup.mass)?;
        progress.line(&format!(
            "Resuming from time folder {name} (t = {time} s, step {step}, {} particles)",
            particles.len()
        ));
        return Ok(Start {
            particles,
            time,
            step,
            restarted: true,
            name,
            folders,
        });
    }
    set_stage(Stage::Seeding, 0);
    let (particles, dropped) = case.try_initial_particles(setup)?;
    if particles.is_empty() {
        return Err(Error::Setup(format!(
            "{}: seeding at particleSpacing {} m produced no particle: check the fluid blocks of system/geometryDict",
            case.dir.display(),
            setup.spacing
        )));
    }
    progress.line(&format!(
        "Seeded {} particles at spacing {} m (mass {:.4e} kg)",
        particles.len(),
        setup.spacing,
        setup.mass
    ));
    for line in dropped_lines(case, &dropped) {
        progress.line(&line);
    }
    Ok(Start {
        particles,
        time: c.start_time,
        step: 0,
        restarted: false,
        name: time_name(c.start_time, c.time_precision),
        folders,
    })
}

/// One line per fluid block with lattice points that an obstacle holds (not seeded): the
/// water that a block overlapping an obstacle does not get.
fn dropped_lines(case: &Case, dropped: &[usize]) -> Vec<String> {
    let blocks = &case.geometry.fluid;
    blocks
        .iter()
        .zip(dropped)
        .filter(|(_, &n)| n > 0)
        .map(|(b, n)| {
            format!(
                "  fluid block '{}': {n} lattice points lie in an obstacle and were not seeded",
                b.name
            )
        })
        .collect()
}

/// The time folder writer of a run from `start`, with the particle series made whole at a
/// restart.
fn folder_writer(case: &Case, start: &Start, progress: &Progress) -> Result<TimeFolderWriter> {
    let c = &case.control;
    let series = if start.restarted {
        let rebuilt = tf::rebuild_series(&case.dir, &case.sph.cloud, &start.folders, start.time)?;
        if let Some(line) = rebuilt.notice() {
            progress.line(&line);
        }
        rebuilt.series
    } else {
        Series::new(&case.dir.join("VTK"), "particles", "vtu")
    };
    let first_folder = start
        .folders
        .first()
        .map(|f| f.1.clone())
        .unwrap_or_else(|| start.name.clone());
    Ok(TimeFolderWriter::new(
        &case.dir,
        &case.sph.cloud,
        series,
        c.time_precision,
        Some(first_folder),
    ))
}

/// A run in progress: the stepper, its outputs and the run control as it stands.
struct Run {
    progress: Progress,
    setup: Setup,
    stepper: Box<dyn Stepper>,
    writer: TimeFolderWriter,
    /// The frames of the solids that move, and the samples at the start.
    solid_frames: SolidFrames,
    objects: FunctionObjects,
    /// The run control in force: controlDict may change under a running case.
    ctl: Control,
    t: f64,
    step: u64,
    t_start: f64,
    step_start: u64,
    restarted: bool,
    /// Fluid particles.
    n: usize,
    /// controlDict's path and modification time (`runTimeModifiable`).
    dict: (PathBuf, Option<std::time::SystemTime>),
    /// Whether the fixed step's excess over the stable step was reported.
    warned: bool,
    loop_start: Instant,
    /// The time and step of the last progress update.
    last_report: (Instant, u64),
    /// The implicit solver's counters at the last write.
    last_stats: (u64, u64, u64),
    /// Names of the solids for the summary: the domain walls, then the obstacles.
    solid_names: Vec<String>,
    /// Where the velocities of the first step came from ([`speed_origin`]).
    speed_origin: String,
}

fn solve_case(case: &Case, opts: &SolveOptions) -> Result<SolveSummary> {
    let mut run = Run::open(case, opts)?;
    let stopped = run.time_loop(opts)?;
    run.finish(stopped)
}

impl Run {
    /// Reads the start state, opens every output and writes the first time folder of a fresh
    /// run.
    fn open(case: &Case, opts: &SolveOptions) -> Result<Self> {
        let c = &case.control;
        let setup = case.solver_setup();
        let progress = Progress::new(1000, opts.quiet);
        let mut start = start_state(case, &setup, &progress)?;
        if let Err((_, why)) = c.check_budget(start.time) {
            return Err(Error::Setup(format!(
                "{}: {why}",
                case.dir.join("system/controlDict").display()
            )));
        }
        // the big buffers first: a case too big for the memory stops before writing anything
        let particles = std::mem::take(&mut start.particles);
        let n = particles.len();
        set_stage(Stage::SolverBuffers, n);
        let mut stepper = try_new_stepper(setup.clone(), particles)?;
        set_stage(Stage::Writing, n);
        let (lo, hi) = (case.geometry.domain.min, case.geometry.domain.max);
        ff::write_box_mesh(&case.dir, lo, hi)?;
        let writer = folder_writer(case, &start, &progress)?;
        let objects = FunctionObjects::open(case, &start.name)?;
        for w in fo::probes::location_warnings(case) {
            // a warning, not an error: the probe reads nan while dry
            eprintln!("sph-solve: warning: {w}");
        }
        let Start {
            time,
            step,
            restarted,
            name: start_name,
            ..
        } = start;
        if let (true, Some(m)) = (restarted, stepper.moving_solids_mut()) {
            // the floating bodies where the start folder has them
            let names: Vec<String> = m.rigid_states().iter().map(|r| r.0.to_string()).collect();
            for name in names {
                let st = tf::rigid_bodies::read_state(&case.dir.join(&start_name), &name)?;
                m.set_rigid_state(&name, st);
            }
        }
        // the solids in prescribed motion where their laws have them at the start time
        stepper.place_solids(time);
        let solid_frames = SolidFrames::open(case, stepper.as_ref(), restarted, time)?;
        set_stage(Stage::Stepping, n);
        stepper.compute();
        let now = Instant::now();
        let mut run = Self {
            progress,
            setup,
            stepper,
            writer,
            solid_frames,
            objects,
            ctl: c.clone(),
            solid_names: std::iter::once("domain walls".to_string())
                .chain(case.geometry.obstacles.iter().map(|(n, _)| n.clone()))
                .collect(),
            t: time,
            step,
            t_start: time,
            step_start: step,
            restarted,
            n,
            dict: (PathBuf::new(), None),
            warned: false,
            loop_start: now,
            last_report: (now, step),
            last_stats: (0, 0, 0),
            speed_origin: speed_origin(case, restarted, &start_name),
        };
        if !restarted {
            run.write(c.delta_t)?;
        }
        let dict_path = case.dir.join("system/controlDict");
        let stamp = modified(&dict_path);
        run.dict = (dict_path, stamp);
        run.loop_start = Instant::now();
        run.last_report = (run.loop_start, run.step);
        Ok(run)
    }

    /// Writes the time folder of the current state, `dt` the last step; returns its name.
    fn write(&mut self, dt: f64) -> Result<String> {
        set_stage(Stage::Writing, self.n);
        let st = self.stepper.setup();
        // the floating bodies' state, so that a restart continues bit for bit
        let bodies = self.stepper.moving_solids().map(|m| m.rigid_states());
        let uniform: Vec<(&str, String)> = match &bodies {
            Some(b) if !b.is_empty() => {
                vec![(tf::rigid_bodies::OBJECT, tf::rigid_bodies::state_text(b))]
            }
            _ => Vec::new(),
        };
        let snap = Snapshot {
            uniform: &uniform,
            particles: self.stepper.particles(),
            time: self.t,
            step: self.step,
            dt,
            spacing: st.spacing,
            mass: st.mass,
        };
        let fmt = FolderFormat {
            format: self.ctl.write_format,
            compressed: self.ctl.write_compression,
            purge_write: self.ctl.purge_write,
        };
        let written = self.writer.write(&snap, fmt)?;
        if let Some(line) = &written.notice {
            self.progress.line(line);
        }
        // the moving solids' frames (boundary samples and surfaces), then their indices
        self.solid_frames.write(self.stepper.as_ref(), self.t)?;
        set_stage(Stage::Stepping, self.n);
        Ok(written.name)
    }

    /// Steps to the end time, or until `stopAt` or a signal stops the run.
    fn time_loop(&mut self, opts: &SolveOptions) -> Result<Option<Stopped>> {
        loop {
            let ctl = &self.ctl;
            if self.t >= ctl.end_time - ctl.time_tolerance() {
                return Ok(None);
            }
            let dt = self.advance()?;
            self.reread_control();
            let signal = opts
                .stop
                .as_ref()
                .map(|s| s.load(std::sync::atomic::Ordering::SeqCst))
                .filter(|&s| s != 0);
            let ctl = &self.ctl;
            let (end, interval, eps_t) = (ctl.end_time, ctl.write_interval, ctl.time_tolerance());
            let (t, step) = (self.t, self.step);
            let regular = match ctl.write_control {
                WriteControl::TimeStep => step.is_multiple_of(interval as u64),
                WriteControl::RunTime | WriteControl::AdjustableRunTime => {
                    let k_prev = ((t - dt + eps_t) / interval).floor();
                    let k_now = ((t + eps_t) / interval).floor();
                    k_now > k_prev
                }
            };
            let at_end = t >= end - eps_t;
            let stopped = match (signal, ctl.stop_at) {
                (Some(sig), _) => Some(Stopped::Signal(sig as i32)),
                (None, StopAt::WriteNow | StopAt::NoWriteNow) => Some(Stopped::StopAt(ctl.stop_at)),
                (None, StopAt::NextWrite) if regular => Some(Stopped::StopAt(ctl.stop_at)),
                _ => None,
            };
            let due = regular
                || at_end
                || matches!(
                    stopped,
                    Some(Stopped::Signal(_)) | Some(Stopped::StopAt(StopAt::WriteNow))
                );
            if due {
                let name = self.write(dt)?;
                self.objects.flush()?;
                self.report_write(&name, dt);
            }
            if stopped.is_some() {
                return Ok(stopped);
            }
            self.update_progress(dt);
        }
    }

    /// One step: samples the function objects, chooses the step (landing on the next write
    /// time), advances and computes the new state; returns the step taken.
    fn advance(&mut self) -> Result<f64> {
        let ctl = &self.ctl;
        let (end, interval, eps_t) = (ctl.end_time, ctl.write_interval, ctl.time_tolerance());
        let (t, step) = (self.t, self.step);
        self.objects.record(self.stepper.as_ref(), t, step)?;
        let (v_max, a_max) = self.stepper.extremes();
        let stable = self.setup.limits.stable_dt(v_max, a_max);
        let dt = if ctl.adjust_time_step {
            stable.min(ctl.max_delta_t)
        } else {
            ctl.delta_t
        };
        if !ctl.adjust_time_step && dt > stable * 1.5 && !self.warned {
            self.warned = true;
            self.progress.line(&format!("Warning: deltaT {dt:.3e} s exceeds the stable step {stable:.3e} s (maxCo {}); consider adjustTimeStep yes", ctl.max_co));
        }
        let first = step == self.step_start;
        check_step(dt, t, end, first, || self.step_cause(v_max, a_max, first))?;
        // the next target time: a write time for adjustableRunTime, else the end time
        let mut target = end;
        if ctl.write_control == WriteControl::AdjustableRunTime {
            let k = ((t + eps_t) / interval).floor() + 1.0;
            target = target.min(k * interval);
        }
        let (dt, lands) = land_on(t, target, dt);
        let t_new = if lands { target } else { t + dt };
        self.stepper.advance(dt, step + 1, t_new)?;
        self.step += 1;
        self.t = t_new;
        self.stepper.compute();
        Ok(dt)
    }

    /// What limits a step refused by [`check_step`]: the particles' speed when its Courant
    /// limit is the binding one (a speed of 1e20 m/s overflows single precision to inf and gives
    /// a step of 0 s), with where the speeds came from at a run's first step; the acceleration
    /// when its limit binds; else the parameters that set the step.
    fn step_cause(&self, v_max: f64, a_max: f64, first: bool) -> String {
        let l = &self.setup.limits;
        let by_speed = l.max_co * l.spacing / (l.sound_speed + v_max);
        let by_acc = 0.25 * (l.support / a_max).sqrt();
        let origin = if first {
            format!("; the speeds come from {}", self.speed_origin)
        } else {
            "; the flow became unstable".into()
        };
        if !v_max.is_finite() || (v_max > l.sound_speed && by_speed <= by_acc) {
            format!(
                "the largest particle speed is {v_max:.3e} m/s (a step moves a particle at most maxCo {} spacings){origin}",
                l.max_co
            )
        } else if !a_max.is_finite() || (a_max > 0.0 && by_acc < by_speed) {
            format!("the largest particle acceleration is {a_max:.3e} m/s²{origin}")
        } else {
            "check soundSpeed (or k) in system/sphDict and deltaT, maxDeltaT in system/controlDict"
                .into()
        }
    }

    /// Re-reads a changed controlDict (`runTimeModifiable`); one that cannot be used is
    /// reported and the run goes on with the settings it had.
    fn reread_control(&mut self) {
        if !self.ctl.run_time_modifiable {
            return;
        }
        let now = modified(&self.dict.0);
        if now == self.dict.1 || !settled(now) {
            return;
        }
        self.dict.1 = now;
        let read = foam::read_file(&self.dict.0).and_then(|d| Control::from_dict(&d));
        let checked = read.map_err(|e| e.to_string()).and_then(|new| {
            let new = new.runtime_update_of(&self.ctl);
            match new.check_budget(self.t) {
                Ok(()) => Ok(new),
                Err((_, why)) => Err(why),
            }
        });
        match checked {
            Ok(new) => {
                self.progress.line(&format!(
                    "Re-read system/controlDict at t = {}: endTime {}, writeInterval {}, stopAt {}",
                    format_g(self.t, 6),
                    new.end_time,
                    new.write_interval,
                    new.stop_at.name()
                ));
                self.ctl = new;
                self.setup.limits.max_co = self.ctl.max_co;
            }
            Err(e) => self.progress.line(&format!(
                "Warning: system/controlDict changed but cannot be used ({e}); the run goes on with the settings it had"
            )),
        }
    }

    /// The log line of a write time: speed, the implicit solver's iterations, time left.
    fn report_write(&mut self, name: &str, dt: f64) {
        let (t, step) = (self.t, self.step);
        let el = self.loop_start.elapsed().as_secs_f64();
        let sps = (step - self.step_start) as f64 / el.max(1e-9);
        let left = if t > self.t_start {
            el * (self.ctl.end_time - t).max(0.0) / (t - self.t_start)
        } else {
            0.0
        };
        let solver = match self.stepper.solver_stats() {
            Some(st) => {
                // iterations per step since the last write, and this step's errors
                let (s0, i0, v0) = self.last_stats;
                let k = (st.steps - s0).max(1) as f64;
                self.last_stats = (st.steps, st.iterations, st.iterations_v);
                format!(
                    "  iter {:.1}+{:.1}  err {:.3}%/{:.3}% worst {:.2}%",
                    (st.iterations - i0) as f64 / k,
                    (st.iterations_v - v0) as f64 / k,
                    100.0 * st.density_error,
                    100.0 * st.divergence_error,
                    100.0 * st.density_error_percentiles[0]
                )
            }
            None => String::new(),
        };
        let n = self.n;
        self.progress.line(&format!(
            "Time = {name:<10} step {step:>7}  dt {dt:.3e} s{solver}  {sps:8.1} steps/s  {:.3e} particle-steps/s  elapsed {el:.1} s  left ~{left:.0} s",
            sps * n as f64
        ));
    }

    /// The progress bar, at most every 200 ms.
    fn update_progress(&mut self, dt: f64) {
        let now = Instant::now();
        let since = now.duration_since(self.last_report.0);
        if since.as_millis() <= 200 {
            return;
        }
        let (t, step) = (self.t, self.step);
        let sps = (step - self.last_report.1) as f64 / since.as_secs_f64();
        self.last_report = (now, step);
        let end = self.ctl.end_time;
        let frac = if end > self.t_start {
            (t - self.t_start) / (end - self.t_start)
        } else {
            1.0
        };
        self.progress.update(
            (frac * 1000.0) as u64,
            format!("t = {} s  dt {dt:.2e} s  {sps:.0} steps/s", format_g(t, 6)),
        );
    }

    /// The last samples, the stop message and the summary.
    fn finish(mut self, stopped: Option<Stopped>) -> Result<SolveSummary> {
        let (t, step) = (self.t, self.step);
        // the state at the end time is sampled too (the loop samples at the start of each step)
        if step > self.step_start {
            self.objects.record(self.stepper.as_ref(), t, step)?;
        }
        self.objects.flush()?;
        self.progress.finish();
        let last = self.writer.written.last().cloned();
        match stopped {
            Some(Stopped::Signal(signal)) => {
                return Err(Error::Interrupted {
                    signal,
                    time: t,
                    step,
                    folder: last.unwrap_or_default(),
                })
            }
            Some(Stopped::StopAt(how)) => self.progress.line(&format!(
                "Stopped at t = {} s, step {step} (stopAt {} in system/controlDict){}",
                format_g(t, 6),
                how.name(),
                match &last {
                    Some(f) => format!("; last time folder {f}"),
                    None => String::new(),
                }
            )),
            None => {}
        }
        let wall = self.loop_start.elapsed().as_secs_f64();
        let steps = step - self.step_start;
        let n = self.n;
        Ok(SolveSummary {
            particles: n,
            steps,
            start_time: self.t_start,
            end_time: t,
            mean_dt: if steps > 0 {
                (t - self.t_start) / steps as f64
            } else {
                0.0
            },
            wall_seconds: wall,
            particle_steps_per_second: if wall > 0.0 {
                (steps as f64 * n as f64) / wall
            } else {
                0.0
            },
            written: std::mem::take(&mut self.writer.written),
            bytes_per_particle: self.stepper.memory_bytes() as f64 / n.max(1) as f64,
            wall_crossings: self.stepper.wall_crossings(),
            wall_crossings_by_solid: self
                .solid_names
                .iter()
                .cloned()
                .zip(self.stepper.wall_crossings_by_solid().iter().copied())
                .collect(),
            pressure_solver: self.stepper.solver_stats(),
            restarted: self.restarted,
        })
    }
}
