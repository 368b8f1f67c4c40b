//! `sph-solve CASE`: run an SPH case to its endTime. Thin: parse arguments, call the library.

use clap::Parser;
use signal_hook::consts::{SIGINT, SIGTERM};
use signal_hook::flag;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicUsize};
use std::sync::Arc;

/// Simulate water with SPH in an OpenFOAM-style case directory.
#[derive(Parser, Debug)]
#[command(name = "sph-solve", version, about, long_about = None)]
struct Args {
    /// Case directory (holds system/ and constant/)
    #[arg(default_value = ".")]
    case: PathBuf,
    /// Worker threads (default: all cores)
    #[arg(long)]
    threads: Option<usize>,
    /// No progress output
    #[arg(short, long)]
    quiet: bool,
    /// Print every selectable method with its parameters (Markdown) and exit
    #[arg(long)]
    list_methods: bool,
}

fn main() -> ExitCode {
    let args = Args::parse();
    if args.list_methods {
        println!("## system/sphDict");
        print!(
            "{}",
            sphwater::registry::markdown(sphwater::registry::SOLVER_FAMILIES)
        );
        println!("\n## system/surfaceDict");
        print!(
            "{}",
            sphwater::registry::markdown(sphwater::registry::SURFACE_FAMILIES)
        );
        return ExitCode::SUCCESS;
    }
    // SIGINT/SIGTERM: the first one asks the run to finish its step and write a time folder;
    // a second one ends the process at once (status 1), as users expect of Ctrl-C twice
    let stop = Arc::new(AtomicUsize::new(0));
    let asked = Arc::new(AtomicBool::new(false));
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
    };
    match sphwater::app::run_solve(&args.case, &opts) {
        Ok(summary) => {
            if !args.quiet {
                println!("{summary}");
            }
            ExitCode::SUCCESS
        }
        Err(e @ sphwater::Error::Interrupted { signal, .. }) => {
            eprintln!("sph-solve: {e}");
            // the shell's convention for a process ended by a signal
            ExitCode::from((128 + signal.clamp(0, 127)) as u8)
        }
        Err(e) => {
            eprintln!("sph-solve: error: {e}");
            ExitCode::from(1)
        }
    }
}
