//! `sph-solve CASE`: run an SPH case to its endTime. Thin: parse arguments, call the library.

use clap::Parser;
use signal_hook::consts::{SIGINT, SIGTERM};
use signal_hook::flag;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicUsize};
use std::sync::Arc;

/// Run an SPH case: seed the particles of system/geometryDict (or resume from a time folder),
/// integrate to endTime and write time folders and the VTK/particles series.
///
/// OpenFOAM spellings work too: -case DIR, -dict FILE, -listTimes, -noFunctionObjects, -help.
#[derive(Parser, Debug)]
#[command(name = "sph-solve", version)]
struct Args {
    /// Case directory (holds system/ and constant/; default: the current folder)
    case: Option<PathBuf>,
    /// Case directory, as OpenFOAM's -case
    #[arg(long = "case", value_name = "DIR")]
    case_option: Option<PathBuf>,
    /// Another sphDict in place of system/sphDict (relative to the case)
    #[arg(long = "dict", value_name = "FILE")]
    dict: Option<PathBuf>,
    /// Print the complete time folders of the case and exit
    #[arg(long = "listTimes")]
    list_times: bool,
    /// Run without the function objects of controlDict (probes, forces, interface heights)
    #[arg(long = "noFunctionObjects")]
    no_function_objects: bool,
    /// Worker threads (default: all cores)
    #[arg(long)]
    threads: Option<usize>,
    /// No progress output
    #[arg(short, long)]
    quiet: bool,
    /// Print every selectable method with its parameters (Markdown) and exit
    #[arg(long)]
    list_methods: bool,
    /// Run as one rank of a decomposed run: `mpirun -np N sph-solve -parallel CASE` (the
    /// build with `--features mpi`; system/decomposeParDict as OpenFOAM's)
    #[arg(long)]
    parallel: bool,
}

/// A failed allocation that is not fallible is one line naming its bytes and the stage, and
/// exit status 1, not Rust's abort (`sphwater::memory`).
#[global_allocator]
static ALLOC: sphwater::memory::Backstop = sphwater::memory::Backstop::new("sph-solve");

fn main() -> ExitCode {
    sphwater::app::end_on_closed_pipe();
    let argv = sphwater::app::openfoam_args(
        std::env::args_os(),
        &[
            "case",
            "help",
            "listTimes",
            "noFunctionObjects",
            "dict",
            "parallel",
        ],
    );
    match run(Args::parse_from(argv)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => match *e {
            sphwater::Error::Interrupted { signal, .. }
            | sphwater::Error::InterruptedSettling { signal, .. } => {
                eprintln!("sph-solve: {e}");
                // the shell's convention for a process ended by a signal
                ExitCode::from((128 + signal.clamp(0, 127)) as u8)
            }
            _ => {
                eprintln!("sph-solve: error: {e}");
                ExitCode::from(1)
            }
        },
    }
}

/// The work of `main`; the error is boxed, as it passes through here once.
fn run(args: Args) -> Result<(), Box<sphwater::Error>> {
    if args.list_methods {
        println!("## system/sphDict");
        print!(
            "{}",
            sphwater::registry::markdown(sphwater::case::methods::SOLVER_FAMILIES)
        );
        println!("\n## system/surfaceDict");
        print!(
            "{}",
            sphwater::registry::markdown(sphwater::case::methods::SURFACE_FAMILIES)
        );
        println!("\n## system/geometryDict (obstacles)");
        print!(
            "{}",
            sphwater::registry::markdown(&[&sphwater::solver::motion::FAMILY])
        );
        return Ok(());
    }
    let case = sphwater::app::case_dir(args.case, args.case_option)?;
    if args.list_times {
        print!("{}", sphwater::app::list_times(&case)?);
        return Ok(());
    }
    // SIGINT/SIGTERM: the first one asks the run to finish its step and write a time folder;
    // a second one ends the process at once (status 1), as users expect of Ctrl-C twice
    let stop = Arc::new(AtomicUsize::new(0));
    let asked = Arc::new(AtomicBool::new(false));
    // a file-size limit (`ulimit -f`): by default SIGXFSZ ends the process with no message;
    // handled, the write fails with EFBIG and the run stops with the I/O error naming the file
    if let Err(e) = sphwater::app::catch_file_size_limit() {
        eprintln!("sph-solve: warning: cannot handle SIGXFSZ: {e}");
    }
    for sig in [SIGINT, SIGTERM] {
        let armed = flag::register_conditional_shutdown(sig, 1, Arc::clone(&asked))
            .and_then(|_| flag::register(sig, Arc::clone(&asked)))
            .and_then(|_| flag::register_usize(sig, Arc::clone(&stop), sig as usize));
        if let Err(e) = armed {
            eprintln!("sph-solve: warning: cannot handle signal {sig}: {e}");
        }
    }
    let opts = sphwater::app::SolveOptions {
        threads: args.threads,
        quiet: args.quiet,
        stop: Some(stop),
        no_function_objects: args.no_function_objects,
        dict: args.dict,
    };
    let summary = if args.parallel {
        match run_parallel(&case, &opts)? {
            Some(s) => s,
            // the summary is rank 0's to print
            None => return Ok(()),
        }
    } else {
        sphwater::app::run_solve(&case, &opts)?
    };
    if !args.quiet {
        println!("{summary}");
    }
    Ok(())
}

/// `-parallel`: this process as one rank of `MPI_COMM_WORLD`; the summary on rank 0.
#[cfg(feature = "mpi")]
fn run_parallel(
    case: &std::path::Path,
    opts: &sphwater::app::SolveOptions,
) -> Result<Option<sphwater::app::SolveSummary>, Box<sphwater::Error>> {
    use sphwater::parallel::{mpi_comm::MpiComm, Comm};
    let Some(universe) = mpi::initialize() else {
        return Err(Box::new(sphwater::Error::Usage(
            "-parallel: MPI could not be initialised".into(),
        )));
    };
    let comm = MpiComm::new(mpi::traits::Communicator::duplicate(&universe.world()));
    // the worker threads of this rank; the time loop and every MPI call stay on this thread
    if let Some(n) = opts.threads {
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build_global();
    }
    let summary = sphwater::app::run_solve_decomposed(case, opts, &comm)?;
    Ok((comm.rank() == 0).then_some(summary))
}

/// `-parallel` in a build without MPI: a clear error.
#[cfg(not(feature = "mpi"))]
fn run_parallel(
    _: &std::path::Path,
    _: &sphwater::app::SolveOptions,
) -> Result<Option<sphwater::app::SolveSummary>, Box<sphwater::Error>> {
    Err(Box::new(sphwater::Error::Usage(
        "-parallel needs the distributed build: cargo install --path . --features mpi (Open MPI: apt-get install libopenmpi-dev openmpi-bin libclang-dev), then mpirun -np N sph-solve -parallel CASE".into(),
    )))
}
