//! `sph-solve`: the time loop: the start state, the steps with their run control, the write
//! times and the run summary. Time folders are [`crate::io::time_folder`], function objects
//! [`crate::function_objects`].

use super::engine::{agree, agree_on, check_decomposable, Engine};
use super::progress::Progress;
use super::solid_frames::SolidFrames;
use super::start::{folder_writer, speed_origin, start_engine, start_state, tidy, Start};
pub use super::summary::SolveSummary;
use crate::case::control::{Control, StopAt, WriteControl};
use crate::case::foam;
use crate::case::time_name::format_g;
use crate::case::Case;
use crate::error::{Error, Result};
use crate::function_objects::{self as fo, FunctionObjects};
use crate::io::foam_fields as ff;
use crate::io::series::Series;
use crate::io::time_folder::{self as tf, FolderFormat, Snapshot, TimeFolderWriter};
use crate::memory::{set_stage, Stage};
use crate::parallel::Comm;
use crate::solver::time_step::land_on;
use crate::solver::Setup;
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

/// Runs the case in `dir` to `endTime`.
pub fn run_solve(dir: &Path, opts: &SolveOptions) -> Result<SolveSummary> {
    let mut case = Case::open_with(dir, opts.dict.as_deref())?;
    if opts.no_function_objects {
        case.control.probes.clear();
        case.control.forces.clear();
        case.control.heights.clear();
    }
    super::with_threads(opts.threads, || solve_case(&case, opts, None))
}

/// Runs the case in `dir` as one rank of a decomposed run over `comm` (`sph-solve -parallel`,
/// every rank calling this): the same time folders, frames and probe files as [`run_solve`],
/// byte for byte, written by all ranks together (rank 0 prints the progress). It runs on the
/// calling thread, in the caller's rayon pool (`opts.threads` is the caller's to apply): MPI
/// is called from the thread that initialised it.
pub fn run_solve_decomposed(
    dir: &Path,
    opts: &SolveOptions,
    comm: &dyn Comm,
) -> Result<SolveSummary> {
    // one rank's failure to read the case (a file being edited) stops every rank here
    let opened = crate::case::decompose::check(dir, comm.size())
        .map_err(Error::from)
        .and_then(|_| Case::open_with(dir, opts.dict.as_deref()).map_err(Error::from));
    let mut case = crate::parallel::output::agree(comm, opened)?;
    if opts.no_function_objects {
        case.control.probes.clear();
        case.control.forces.clear();
        case.control.heights.clear();
    }
    let mut opts = opts.clone();
    opts.quiet |= comm.rank() != 0;
    solve_case(&case, &opts, Some(comm))
}

/// The start state, the same on every rank of a decomposed run: rank 0 tidies the case before
/// any rank lists its time folders, chooses the start folder and sends it to all; the ranks then
/// check that they read states of one size (a folder that changed under the start is refused).
fn agreed_start(
    case: &Case,
    setup: &crate::solver::Setup,
    progress: &Progress,
    comm: Option<&dyn Comm>,
) -> Result<super::start::Start> {
    let rank = comm.map_or(0, |c| c.rank());
    let tidied = if rank == 0 {
        tidy(case, progress)
    } else {
        Ok(())
    };
    agree_on(comm, tidied)?;
    let chosen = match comm {
        None => Ok(None),
        Some(c) => agree_on(comm, share_start_folder(c, case)).map(Some),
    }?;
    let start = agree_on(comm, start_state(case, setup, progress, chosen))?;
    if let Some(c) = comm {
        let n = start.particles.len() as f64;
        let same = c.max_f64(n) == n && c.max_f64(-n) == -n;
        let checked = match same {
            true => Ok(()),
            false => Err(Error::Setup(format!(
                "{}: the ranks read start states of different sizes: the time folder changed while the run started",
                case.dir.display()
            ))),
        };
        agree_on(comm, checked)?;
    }
    Ok(start)
}

/// Rank 0's start folder (`None`: seeding), sent to every rank.
fn share_start_folder(comm: &dyn Comm, case: &Case) -> Result<Option<String>> {
    let mut out = vec![Vec::new(); comm.size()];
    if comm.rank() == 0 {
        let folders = crate::io::time_folder::time_folders(&case.dir, &case.sph.cloud);
        // a listing that fails is reported by every rank's own read below
        let name = folders
            .map(|f| super::start::start_folder(case, &f))
            .unwrap_or(None);
        let msg = match name {
            Some(n) => [b"1".as_slice(), n.as_bytes()].concat(),
            None => b"0".to_vec(),
        };
        out = vec![msg; comm.size()];
    }
    let got = comm.exchange(out);
    let msg = &got[0];
    Ok((msg.first() == Some(&b'1')).then(|| String::from_utf8_lossy(&msg[1..]).into_owned()))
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

/// The step controlDict asks for, given the `stable` one: the stable step capped by
/// `maxDeltaT` with `adjustTimeStep`, else `deltaT`.
pub(super) fn chosen_step(ctl: &Control, stable: f64) -> f64 {
    match ctl.adjust_time_step {
        true => stable.min(ctl.max_delta_t),
        false => ctl.delta_t,
    }
}

/// Refuses a step that cannot make progress: not a positive finite number, too small to change
/// `t` in f64, or (at the first step of a run) so small that the run would need more than a
/// billion steps, which a parameter far out of range (a speed of sound of 1e20 m/s) causes.
/// `cause` says what made the step that small ([`Run::step_cause`]).
pub(super) fn check_step(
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
    } else if first && (end - t) / dt > crate::case::control::MAX_STEPS {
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

/// A run in progress: the stepper, its outputs and the run control as it stands.
struct Run<'c> {
    progress: Progress,
    setup: Setup,
    engine: Engine<'c>,
    cloud: String,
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
    /// What the settling stage before the start did.
    settling: Option<super::summary::SettlingStats>,
}

/// The floating bodies' states in the start folder `start_name`, by name.
fn rigid_start_states(
    case: &Case,
    setup: &crate::solver::Setup,
    start_name: &str,
) -> Result<Vec<(String, crate::solver::motion::rigid_body::RigidState)>> {
    let folder = case.dir.join(start_name);
    let mut out = Vec::new();
    for m in setup
        .motions
        .iter()
        .filter(|m| m.law.rigid_body().is_some())
    {
        out.push((
            m.name.clone(),
            tf::rigid_bodies::read_state(&folder, &m.name)?,
        ));
    }
    Ok(out)
}

fn solve_case(case: &Case, opts: &SolveOptions, comm: Option<&dyn Comm>) -> Result<SolveSummary> {
    let mut run = Run::open(case, opts, comm)?;
    let stopped = run.time_loop(opts)?;
    run.finish(stopped)
}

impl<'c> Run<'c> {
    /// Reads the start state, opens every output and writes the first time folder of a fresh
    /// run.
    fn open(case: &Case, opts: &SolveOptions, comm: Option<&'c dyn Comm>) -> Result<Self> {
        let c = &case.control;
        if comm.is_some() {
            agree_on(comm, check_decomposable(case))?;
        }
        let rank = comm.map_or(0, |c| c.rank());
        let setup = case.solver_setup();
        let progress = Progress::new(1000, opts.quiet);
        let mut start = agreed_start(case, &setup, &progress, comm)?;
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
        // a restart's floating bodies where its folder has them
        // before the settling stage: an edit saved during it is read at the first step
        let dict_path = case.dir.join("system/controlDict");
        let stamp = modified(&dict_path);
        let rigid = match start.restarted && !case.motions.is_empty() {
            true => agree_on(comm, rigid_start_states(case, &setup, &start.name))?,
            false => Vec::new(),
        };
        let (mut engine, settling) = start_engine(
            case,
            (&setup, &rigid),
            (particles, &start),
            comm,
            (&progress, opts),
        )?;
        set_stage(Stage::Writing, n);
        let (lo, hi) = (case.geometry.domain.min, case.geometry.domain.max);
        // rank 0 writes what the case has once; the others take part in the collectives
        let once = match rank {
            0 => ff::write_box_mesh(&case.dir, lo, hi).map_err(Error::from),
            _ => Ok(()),
        };
        let writer = once.and_then(|_| match rank {
            0 => folder_writer(case, &start, &progress),
            _ => Ok(TimeFolderWriter::new(
                &case.dir,
                &case.sph.cloud,
                Series::new(&case.dir.join("VTK"), "particles", "vtu"),
                c.time_precision,
                None,
            )),
        });
        let writer = agree(&engine, writer)?;
        let objects = FunctionObjects::open_on(case, &start.name, rank == 0);
        let objects = agree(&engine, objects)?;
        if rank == 0 {
            for w in fo::probes::location_warnings(case) {
                // a warning, not an error: the probe reads nan while dry
                eprintln!("sph-solve: warning: {w}");
            }
        }
        let Start {
            time,
            step,
            restarted,
            name: start_name,
            ..
        } = start;
        let frames = match &mut engine {
            Engine::Serial(stepper) => {
                let frames = SolidFrames::open(case, stepper.as_ref(), restarted, time)?;
                set_stage(Stage::Stepping, n);
                stepper.compute();
                Ok(frames)
            }
            // rank 0 writes the whole boundary once and the moving solids' frames
            Engine::Decomposed(d) => match rank {
                0 => {
                    let whole = d.take_whole_boundary();
                    SolidFrames::open_with(case, d.stepper(), whole.as_ref(), restarted, time)
                }
                _ => Ok(SolidFrames::none()),
            },
        };
        let solid_frames = agree(&engine, frames)?;
        let n = match &engine {
            Engine::Decomposed(d) => d.total_particles() as usize,
            Engine::Serial(_) => n,
        };
        let now = Instant::now();
        let mut run = Self {
            progress,
            setup,
            engine,
            cloud: case.sph.cloud.clone(),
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
            settling,
        };
        if !restarted {
            run.write(c.delta_t)?;
        }
        run.dict = (dict_path, stamp);
        run.loop_start = Instant::now();
        run.last_report = (run.loop_start, run.step);
        Ok(run)
    }

    /// Writes the time folder of the current state, `dt` the last step; returns its name.
    fn write(&mut self, dt: f64) -> Result<String> {
        set_stage(Stage::Writing, self.n);
        let stepper = self.engine.stepper();
        let st = stepper.setup();
        // the floating bodies' state, so that a restart continues bit for bit
        let bodies = stepper.moving_solids().map(|m| m.rigid_states());
        let uniform: Vec<(&str, String)> = match &bodies {
            Some(b) if !b.is_empty() => {
                vec![(tf::rigid_bodies::OBJECT, tf::rigid_bodies::state_text(b))]
            }
            _ => Vec::new(),
        };
        let owned = self.engine.owned();
        let snap = Snapshot {
            uniform: &uniform,
            particles: &owned,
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
        let written = match self.engine.comm() {
            None => self.writer.write(&snap, fmt)?,
            Some(comm) => crate::parallel::output::write_time_folder(
                comm,
                &mut self.writer,
                &self.cloud,
                &snap,
                fmt,
            )?,
        };
        drop(owned);
        if let Some(line) = &written.notice {
            self.progress.line(line);
        }
        // the moving solids' frames (boundary samples and surfaces), then their indices
        self.solid_frames.write(self.engine.stepper(), self.t)?;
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
            // a signal to any rank stops every rank at the same step
            let signal = match self.engine.comm() {
                None => signal,
                Some(_) => Some(self.engine.max_u64(signal.unwrap_or(0) as u64) as usize)
                    .filter(|&s| s != 0),
            };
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
                let flushed = self.objects.flush();
                agree(&self.engine, flushed)?;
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
        self.engine.record(&mut self.objects, t, step)?;
        let (v_max, a_max) = self.engine.extremes();
        let stable = self.setup.limits.stable_dt(v_max, a_max);
        let dt = chosen_step(ctl, stable);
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
        self.engine.advance(dt, step + 1, t_new)?;
        self.step += 1;
        self.t = t_new;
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
        // every rank of a decomposed run reads it when any rank sees it changed
        if !self.engine.any(now != self.dict.1 && settled(now)) {
            return;
        }
        self.dict.1 = now;
        let read = self.read_dict().and_then(|d| Control::from_dict(&d));
        let decomposed = self.engine.comm().is_some();
        let checked = read.map_err(|e| e.to_string()).and_then(|mut new| {
            if decomposed && new.write_compression && !self.ctl.write_compression {
                self.progress.line("Warning: writeCompression on is not supported by the decomposed solver yet; the run goes on writing uncompressed");
                new.write_compression = false;
            }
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

    /// Reads controlDict for a re-read: in a decomposed run rank 0 reads the file and every
    /// rank parses the same bytes, so all ranks go on with the same settings.
    fn read_dict(
        &self,
    ) -> std::result::Result<crate::case::foam::Dict, crate::case::foam::FoamError> {
        let path = &self.dict.0;
        let Some(comm) = self.engine.comm() else {
            return foam::read_file(path);
        };
        let mut out = vec![Vec::new(); comm.size()];
        if comm.rank() == 0 {
            // an unreadable file is sent as no bytes: every rank then reports it alike
            let bytes = fs::read(path).unwrap_or_default();
            out = vec![bytes; comm.size()];
        }
        let got = comm.exchange(out);
        let text = String::from_utf8_lossy(&got[0]).into_owned();
        foam::parse_str(&text, path)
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
        let solver = match self.engine.stepper().solver_stats() {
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
            self.engine.record(&mut self.objects, t, step)?;
        }
        let flushed = self.objects.flush();
        agree(&self.engine, flushed)?;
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
        let crossings = self.engine.wall_crossings();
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
            bytes_per_particle: self.engine.stepper().memory_bytes() as f64
                / self.engine.owned_len().max(1) as f64,
            wall_crossings: crossings.0,
            wall_crossings_by_solid: self
                .solid_names
                .iter()
                .cloned()
                .zip(crossings.1.iter().copied())
                .collect(),
            pressure_solver: self.engine.stepper().solver_stats(),
            settling: self.settling,
            restarted: self.restarted,
        })
    }
}
