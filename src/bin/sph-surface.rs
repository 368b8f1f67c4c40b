//! `sph-surface CASE`: reconstruct the water surface of every time folder. Thin: parse
//! arguments (OpenFOAM-style `-time` / `-latestTime` accepted), call the library.

// the argument docs below are clap's --help text, printed as written (units in brackets,
// `<name>` placeholders), not rustdoc markdown
#![allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]

use clap::Parser;
use sphwater::app::{SurfaceOptions, TimeSelect};
use std::path::PathBuf;
use std::process::ExitCode;

/// Reconstruct the free surface of a case's time folders (or of other tools' particle files):
/// SPH colour field with isotropic or Yu & Turk anisotropic kernels, marching cubes, written
/// as the VTK/surface series (.vtp) and PLY meshes.
///
/// OpenFOAM spellings work too: -case DIR, -dict FILE, -time TIMES, -latestTime, -listTimes, -help.
#[derive(Parser, Debug)]
#[command(name = "sph-surface", version)]
struct Args {
    /// Case directory (or, with --particles, where system/surfaceDict is looked for; default:
    /// the current folder)
    case: Option<PathBuf>,
    /// Case directory, as OpenFOAM's -case
    #[arg(long = "case", value_name = "DIR")]
    case_option: Option<PathBuf>,
    /// Another surfaceDict in place of system/surfaceDict (relative to the case)
    #[arg(long = "dict", value_name = "FILE")]
    dict: Option<PathBuf>,
    /// Print the complete time folders of the case and exit
    #[arg(long = "listTimes")]
    list_times: bool,
    /// Time folders: a name, a list or a range (`0.1`, `0.1,0.3`, `0.2:0.5`, `:0.1`)
    #[arg(long = "time", value_name = "TIMES")]
    time: Option<String>,
    /// Only the newest time folder
    #[arg(long = "latestTime")]
    latest_time: bool,
    /// `isotropic` or `anisotropic` (overrides system/surfaceDict)
    #[arg(long)]
    method: Option<String>,
    /// Sliver removal: `edgeCollapse` or `none` (overrides system/surfaceDict's `decimation`)
    #[arg(long, value_name = "NAME")]
    decimation: Option<String>,
    /// Vertex smoothing: `taubin` or `none` (overrides `smoothing`)
    #[arg(long, value_name = "NAME")]
    smoothing: Option<String>,
    /// Spray particles: `none`, `drop` or `spheres` (overrides `spray`)
    #[arg(long, value_name = "NAME")]
    spray: Option<String>,
    /// Pieces enclosing fewer particle volumes are removed; 0 keeps all (overrides
    /// `minPieceParticles`)
    #[arg(long, value_name = "N")]
    min_piece_particles: Option<f64>,
    /// Normal smoothing iterations (overrides `normalSmoothing`)
    #[arg(long, value_name = "N")]
    normal_smoothing: Option<f64>,
    /// Marching-cubes cell size as a multiple of particleSpacing
    #[arg(long)]
    cell_size: Option<f64>,
    /// Iso-value of the colour field
    #[arg(long)]
    iso_value: Option<f64>,
    /// Name of the output series (default from surfaceDict, else `surface`)
    #[arg(long)]
    name: Option<String>,
    /// Particle files of another tool (VTU/VTK/PLY/XYZ); `{}` stands for the frame index
    #[arg(long, value_name = "PATTERN")]
    particles: Option<String>,
    /// Particle spacing [m] of --particles input
    #[arg(long)]
    spacing: Option<f64>,
    /// Rest density [kg/m³] of --particles input (default 1000)
    #[arg(long)]
    rho0: Option<f64>,
    /// Output folder for --particles input (VTK/ and PLY/ are made inside)
    #[arg(long)]
    output: Option<PathBuf>,
    /// Print the seconds each stage took, per frame and summed
    #[arg(long)]
    timings: bool,
    /// Rebuild VTK/<name>.pvd and .vtp.series from the frame files on disk, reconstructing
    /// nothing (after a killed task of a split run)
    #[arg(long)]
    reindex: bool,
    /// Worker threads (default: all cores)
    #[arg(long)]
    threads: Option<usize>,
    /// No progress output
    #[arg(short, long)]
    quiet: bool,
}

/// A failed allocation that is not fallible is one line naming its bytes and the stage, and
/// exit status 1, not Rust's abort (`sphwater::memory`).
#[global_allocator]
static ALLOC: sphwater::memory::Backstop = sphwater::memory::Backstop::new("sph-surface");

fn main() -> ExitCode {
    sphwater::app::end_on_closed_pipe();
    let argv = sphwater::app::openfoam_args(
        std::env::args_os(),
        &["case", "help", "listTimes", "time", "latestTime", "dict"],
    );
    match run(Args::parse_from(argv)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sph-surface: error: {e}");
            ExitCode::from(1)
        }
    }
}

/// The work of `main`; the error is boxed, as it passes through here once.
fn run(args: Args) -> Result<(), Box<sphwater::Error>> {
    if let Err(e) = sphwater::app::catch_file_size_limit() {
        eprintln!("sph-surface: warning: cannot handle SIGXFSZ: {e}");
    }
    let case = sphwater::app::case_dir(args.case, args.case_option)?;
    if args.list_times {
        print!("{}", sphwater::app::list_times(&case)?);
        return Ok(());
    }
    let times = match (&args.time, args.latest_time) {
        (Some(t), _) => TimeSelect::Spec(t.clone()),
        (None, true) => TimeSelect::Latest,
        (None, false) => TimeSelect::All,
    };
    let opts = SurfaceOptions {
        threads: args.threads,
        quiet: args.quiet,
        times,
        method: args.method,
        cell_size: args.cell_size,
        iso_value: args.iso_value,
        name: args.name,
        particles: args.particles,
        spacing: args.spacing,
        rho0: args.rho0,
        output: args.output,
        dict: args.dict,
        decimation: args.decimation,
        smoothing: args.smoothing,
        spray: args.spray,
        min_piece_particles: args.min_piece_particles,
        normal_smoothing: args.normal_smoothing,
    };
    if args.reindex {
        let n = sphwater::app::run_reindex(&case, &opts)?;
        if !args.quiet {
            println!("sph-surface: the series index lists {n} frame(s)");
        }
        return Ok(());
    }
    let summary = sphwater::app::run_surface(&case, &opts)?;
    if !args.quiet {
        println!("{summary}");
    }
    // asked for explicitly, so printed also with --quiet (a batch job's log)
    if args.timings {
        print!("{}", summary.timings_table());
    }
    Ok(())
}
