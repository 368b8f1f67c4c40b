//! Where a run starts: the case tidied after a kill, the state of a time folder or a fresh
//! seeding, the engine built from it (settled first where the case asks), and the time folder
//! writer that continues the case's series.

use super::engine::{share, Engine};
use super::progress::Progress;
use super::settle::settle;
use super::summary::SettlingStats;
use crate::case::control::StartFrom;
use crate::case::time_name::{folder_is, format_g, time_name};
use crate::case::Case;
use crate::error::{Error, Result};
use crate::function_objects as fo;
use crate::io::series::Series;
use crate::io::time_folder::{self as tf, TimeFolderWriter};
use crate::memory::{set_stage, Stage};
use crate::parallel::distributed::Decomposed;
use crate::parallel::Comm;
use crate::particles::ParticleSet;
use crate::solver::motion::rigid_body::RigidState;
use crate::solver::settling::Settling;
use crate::solver::{try_new_stepper, Setup, Stepper};

/// Where the particles' velocities of a run's first step came from, for [`Run::step_cause`].
pub(super) fn speed_origin(case: &Case, restarted: bool, folder: &str) -> String {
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
pub(super) struct Start {
    pub(super) particles: ParticleSet,
    pub(super) time: f64,
    pub(super) step: u64,
    pub(super) restarted: bool,
    /// The start folder's name (the start time's name when seeding).
    pub(super) name: String,
    /// The complete time folders of the case at the start.
    pub(super) folders: Vec<(f64, String)>,
}

/// Puts back what a kill between two renames left, reports the case's warnings and removes
/// the function objects' unpublished files: once per case (rank 0 of a decomposed run).
pub(super) fn tidy(case: &Case, progress: &Progress) -> Result<()> {
    for name in tf::recover_interrupted_writes(&case.dir)? {
        progress.line(&format!(
            "Restored time folder {name} (an earlier run stopped while replacing it)"
        ));
    }
    for w in &case.warnings {
        eprintln!("sph-solve: warning: {w}");
    }
    fo::remove_temporaries(case);
    Ok(())
}

/// The time folder `startFrom` names among `folders` (none: seed afresh).
pub(super) fn start_folder(case: &Case, folders: &[(f64, String)]) -> Option<String> {
    let c = &case.control;
    let found = match c.start_from {
        StartFrom::LatestTime => folders.last(),
        StartFrom::FirstTime => folders.first(),
        StartFrom::StartTime => folders
            .iter()
            .find(|(t, name)| folder_is(name, *t, c.start_time)),
    };
    found.map(|(_, name)| name.clone())
}

/// Reads the start state: the time folder `startFrom` names, or a fresh seeding when there is
/// none.
/// `chosen` overrides the choice of the folder (a decomposed run's: rank 0's, so that every
/// rank starts from the same folder whatever its view of the file system).
pub(super) fn start_state(
    case: &Case,
    setup: &Setup,
    progress: &Progress,
    chosen: Option<Option<String>>,
) -> Result<Start> {
    let (c, cloud) = (&case.control, &case.sph.cloud);
    let folders = tf::time_folders(&case.dir, cloud)?;
    let start_folder = match chosen {
        Some(name) => name,
        None => start_folder(case, &folders),
    };
    if let Some(name) = start_folder {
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
pub(super) fn folder_writer(
    case: &Case,
    start: &Start,
    progress: &Progress,
) -> Result<TimeFolderWriter> {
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

/// The engine of a run from `start` (`particles` the whole seeding or a time folder's state,
/// every rank taking its share): the floating bodies set to `rigid`, the solids in prescribed
/// motion placed where their laws have them at the start time; a fresh start with `settling`
/// runs the stage first and starts from the settled state ([`settle`]).
pub(super) fn start_engine<'c>(
    case: &Case,
    (setup, rigid): (&Setup, &[(String, RigidState)]),
    (particles, start): (ParticleSet, &Start),
    comm: Option<&'c dyn Comm>,
    (progress, opts): (&Progress, &super::solve::SolveOptions),
) -> Result<(Engine<'c>, Option<SettlingStats>)> {
    let time = start.time;
    let prepare = |s: &mut dyn Stepper| {
        if let Some(m) = s.moving_solids_mut() {
            for (name, st) in rigid {
                m.set_rigid_state(name, *st);
            }
        }
        s.place_solids(time);
    };
    // from the whole seeding (every rank takes its share) or from this rank's particles
    let build = |particles: ParticleSet, whole: bool| -> Result<Engine<'c>> {
        Ok(match comm {
            None => {
                let mut s = try_new_stepper(setup.clone(), particles)?;
                prepare(s.as_mut());
                Engine::Serial(s)
            }
            Some(c) => {
                let mine = match whole {
                    true => share(particles, c.rank(), c.size()),
                    false => particles,
                };
                let d = Decomposed::new_with(c, setup.clone(), mine, prepare)?;
                Engine::Decomposed(Box::new(d))
            }
        })
    };
    let engine = build(particles, true)?;
    // a restart starts from its folder's state, settled already where the case settles
    let relax = match (case.sph.methods.settling, start.restarted) {
        (Settling::DynamicRelaxation(relax), false) => relax,
        _ => return Ok((engine, None)),
    };
    let rebuild = |p| build(p, false);
    let (engine, done) = settle(
        engine,
        &relax,
        (&case.control, setup, time, opts.stop.as_deref()),
        progress,
        rebuild,
    )?;
    progress.line(&format!(
        "Settled for {} s of pseudo-time in {} steps ({:.1} s; dynamicRelaxation, damping time {} s): largest speed {:.3e} m/s at the end, {} wall crossings caught; the settled state at rest is the start",
        format_g(done.duration, 4),
        done.steps,
        done.wall_seconds,
        format_g(relax.damping_time, 4),
        done.speed,
        done.wall_crossings
    ));
    Ok((engine, Some(done)))
}
