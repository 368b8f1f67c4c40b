//! `sph-surface`: the surface of every selected time folder (or foreign particle file), as a
//! VTP series, binary PLY and OBJ meshes, frames in parallel. Several processes may share one
//! case on disjoint `-time` ranges: each merges its frames into the series index under a lock.

mod frames;
mod settings;

use super::progress::Progress;
use crate::case::surface_dict::SurfaceSettings;
use crate::error::{Error, Result};
use crate::io::series::Series;
use crate::io::vtk::{write_mesh_vtp, PointArray};
use crate::io::write_atomic_with;
use crate::kernel::KernelSet;
use crate::math::Real;
use crate::surface::{reconstruct, Mesh, Method, ParticleInput, SurfaceStats};
use frames::{read_particles, FrameSource, FrameSpec};
use rayon::prelude::*;
use settings::{check_options, settings};
use std::path::{Path, PathBuf};

/// Which time folders to process (OpenFOAM's `-time` / `-latestTime`).
#[derive(Debug, Clone, Default, PartialEq)]
pub enum TimeSelect {
    /// Every time folder.
    #[default]
    All,
    /// The newest one.
    Latest,
    /// Names or ranges: `0.1`, `0.1:0.5`, `:0.2`, `0.5:`, comma-separated.
    Spec(String),
}

/// Command-line options of `sph-surface`.
#[derive(Debug, Clone, Default)]
pub struct SurfaceOptions {
    /// Worker threads.
    pub threads: Option<usize>,
    /// No progress output.
    pub quiet: bool,
    /// Time selection.
    pub times: TimeSelect,
    /// `isotropic` or `anisotropic`, overriding surfaceDict.
    pub method: Option<String>,
    /// Cell size as a multiple of the particle spacing.
    pub cell_size: Option<f64>,
    /// Iso-value.
    pub iso_value: Option<f64>,
    /// Series name.
    pub name: Option<String>,
    /// Foreign particle files (`{}` = frame index) instead of time folders.
    pub particles: Option<String>,
    /// Particle spacing \[m\] for foreign files.
    pub spacing: Option<f64>,
    /// Rest density [kg/m³] for foreign files.
    pub rho0: Option<f64>,
    /// Output folder for foreign files (default: beside the first file).
    pub output: Option<PathBuf>,
    /// Another surfaceDict, relative to the case (OpenFOAM's `-dict`).
    pub dict: Option<PathBuf>,
    /// `decimation` method name, overriding surfaceDict (its default parameters).
    pub decimation: Option<String>,
    /// `smoothing` method name, overriding surfaceDict.
    pub smoothing: Option<String>,
    /// `spray` method name, overriding surfaceDict.
    pub spray: Option<String>,
    /// `minPieceParticles`, overriding surfaceDict.
    pub min_piece_particles: Option<f64>,
    /// `normalSmoothing` iterations, overriding surfaceDict.
    pub normal_smoothing: Option<f64>,
}

/// The stages whose seconds `--timings` prints, in pipeline order.
pub const STAGES: [&str; 9] = [
    "reading",
    "neighbours",
    "anisotropy",
    "blocks",
    "splat",
    "marching cubes",
    "assemble",
    "post-processing",
    "writing",
];

/// What one frame measured.
#[derive(Debug, Clone, Copy, Default)]
pub struct FrameTimes {
    /// Frame number (`<name>_NNNN`).
    pub index: usize,
    /// Time of the frame \[s\].
    pub time: f64,
    /// Reading the particles \[s\].
    pub read: f64,
    /// The reconstruction's counts and stage times.
    pub stats: SurfaceStats,
    /// Writing the meshes \[s\].
    pub write: f64,
}

impl FrameTimes {
    /// Seconds per stage, in the order of [`STAGES`].
    pub fn stages(&self) -> [f64; 9] {
        let s = &self.stats;
        [
            self.read,
            s.t_neighbors,
            s.t_anisotropy,
            s.t_blocks,
            s.t_splat,
            s.t_mc,
            s.t_assemble,
            s.t_post,
            self.write,
        ]
    }
}

/// What a run did.
#[derive(Debug, Clone, Default)]
pub struct SurfaceSummary {
    /// Frames reconstructed.
    pub frames: usize,
    /// Triangles over all frames.
    pub triangles: usize,
    /// Grid vertices touched over all frames.
    pub grid_vertices: u64,
    /// Spray particles (dropped or meshed as spheres) over all frames.
    pub spray_particles: usize,
    /// Sliver edges and barnacle vertices contracted over all frames.
    pub collapsed: usize,
    /// Per frame, in frame order.
    pub frame_times: Vec<FrameTimes>,
    /// Wall-clock seconds.
    pub wall_seconds: f64,
    /// Method used.
    pub method: String,
}

impl SurfaceSummary {
    /// Seconds per stage summed over the frames, in the order of [`STAGES`].
    pub fn stage_sums(&self) -> [f64; 9] {
        let mut sum = [0.0; 9];
        for f in &self.frame_times {
            for (acc, t) in sum.iter_mut().zip(f.stages()) {
                *acc += t;
            }
        }
        sum
    }

    /// The `--timings` table: seconds per stage, one row per frame and a `sum` row. Frames run
    /// in parallel, so the sum is thread time and can exceed the wall time.
    pub fn timings_table(&self) -> String {
        use std::fmt::Write as _;
        let mut out = String::from("sph-surface timings [s]\n");
        let _ = write!(out, "{:>6} {:>12}", "frame", "time");
        for name in STAGES {
            let _ = write!(out, " {name:>w$}", w = name.len().max(8));
        }
        let _ = writeln!(out, " {:>8}", "total");
        let mut row = |frame: &str, time: &str, stages: [f64; 9]| {
            let _ = write!(out, "{frame:>6} {time:>12}");
            for (name, t) in STAGES.iter().zip(stages) {
                let _ = write!(out, " {t:>w$.4}", w = name.len().max(8));
            }
            let _ = writeln!(out, " {:>8.4}", stages.iter().sum::<f64>());
        };
        for f in &self.frame_times {
            row(&f.index.to_string(), &f.time.to_string(), f.stages());
        }
        row("sum", "", self.stage_sums());
        out
    }
}

impl std::fmt::Display for SurfaceSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "sph-surface summary ({})", self.method)?;
        writeln!(f, "  frames               {}", self.frames)?;
        writeln!(f, "  triangles            {}", self.triangles)?;
        writeln!(f, "  grid vertices touched {}", self.grid_vertices)?;
        writeln!(f, "  slivers collapsed    {}", self.collapsed)?;
        if self.spray_particles > 0 {
            writeln!(f, "  spray particles      {}", self.spray_particles)?;
        }
        let stages: Vec<String> = STAGES
            .iter()
            .zip(self.stage_sums())
            .map(|(name, t)| format!("{name} {t:.2}"))
            .collect();
        writeln!(f, "  time per stage [s]   {}", stages.join(", "))?;
        write!(f, "  wall time            {:.2} s", self.wall_seconds)
    }
}

/// Runs the reconstruction for the case (or particle files) in `dir`.
pub fn run_surface(dir: &Path, opts: &SurfaceOptions) -> Result<SurfaceSummary> {
    super::with_threads(opts.threads, || surface_impl(dir, opts))
}

/// `sph-surface --reindex`: rebuilds the series index from the frame files on disk (after a
/// killed task, or where the file system has no locks) and returns how many it lists. Every
/// frame of the case counts, whatever `-time` says; nothing is reconstructed.
pub fn run_reindex(dir: &Path, opts: &SurfaceOptions) -> Result<usize> {
    check_options(opts)?;
    let source = FrameSource::open(dir, opts)?;
    let settings = settings(dir, opts, source.spacing)?;
    if !settings.formats.vtp {
        return Err(Error::Usage(
            "--reindex: the surfaceDict's formats has no vtp, so there is no series index to rebuild"
                .into(),
        ));
    }
    let vtk_dir = source.out_dir.join("VTK");
    let names = Series::new(&vtk_dir, &settings.name, "vtp");
    let known: std::collections::HashSet<String> = source
        .all
        .iter()
        .map(|f| names.frame_name(f.index))
        .collect();
    // a frame file of no current frame (its time folder deleted) has no time to list it with
    if let Ok(entries) = std::fs::read_dir(&vtk_dir) {
        for e in entries.flatten() {
            let file = e.file_name().to_string_lossy().into_owned();
            if names.frame_index(&file).is_some() && !known.contains(&file) {
                eprintln!(
                    "sph-surface: warning: {} belongs to no frame of {}; left out of the index",
                    vtk_dir.join(&file).display(),
                    dir.display()
                );
            }
        }
    }
    // the old index is not read: it may be what needs repairing
    let _lock = Series::lock_index(&vtk_dir, &settings.name, "vtp")?;
    let mut series = Series::new(&vtk_dir, &settings.name, "vtp");
    for f in &source.all {
        if series.frame_path(f.index).is_file() {
            series.insert(series.frame_name(f.index), f.time);
        }
    }
    series.write()?;
    Ok(series.frames.len())
}

/// What every frame of a run shares.
struct Job<'a> {
    settings: &'a SurfaceSettings,
    foreign: bool,
    /// Particle mass [kg] for the surface kernel.
    mass: Real,
    rho0: f64,
    method: &'static str,
    /// Where the series index and its frames go.
    vtk_dir: PathBuf,
    /// The frame names of each format written: `<dir>/<name>_NNNN.<ext>`.
    vtp: Series,
    ply: Series,
    obj: Series,
}

impl Job<'_> {
    fn frame(&self, frame: &FrameSpec) -> Result<FrameTimes> {
        use crate::memory::{set_stage, Stage};
        let t0 = std::time::Instant::now();
        set_stage(Stage::ReadingFields, 0);
        let p = read_particles(frame, self.foreign)?;
        set_stage(Stage::Surface, p.x.len());
        let read = t0.elapsed().as_secs_f64();
        let input = ParticleInput {
            x: &p.x,
            rho: p.rho.as_deref(),
            v: p.v.as_deref(),
            mass: self.mass,
            rho0: self.rho0 as Real,
        };
        let (mesh, stats) =
            reconstruct(&input, &self.settings.params).map_err(|source| Error::Surface {
                frame: frame.source.clone(),
                source,
            })?;
        let t1 = std::time::Instant::now();
        set_stage(Stage::WritingSurface, p.x.len());
        self.write(frame, &mesh)?;
        Ok(FrameTimes {
            index: frame.index,
            time: frame.time,
            read,
            stats,
            write: t1.elapsed().as_secs_f64(),
        })
    }

    fn write(&self, frame: &FrameSpec, mesh: &Mesh) -> Result<()> {
        let formats = self.settings.formats;
        let comment = format!(
            "sphwater sph-surface t={} method={}",
            frame.time, self.method
        );
        if formats.vtp {
            let mut arrays = vec![PointArray::Normals("Normals", &mesh.normals)];
            if let Some(v) = &mesh.velocity {
                arrays.push(PointArray::Vector("velocity", v));
            }
            let path = self.vtp.frame_path(frame.index);
            write_mesh_vtp(&path, &mesh.vertices, &mesh.triangles, &arrays)?;
        }
        if formats.ply {
            let path = self.ply.frame_path(frame.index);
            write_atomic_with(&path, |w| crate::io::ply::write_mesh_to(w, mesh, &comment))?;
        }
        if formats.obj {
            let path = self.obj.frame_path(frame.index);
            write_atomic_with(&path, |w| crate::io::obj::write_mesh_to(w, mesh, &comment))?;
        }
        Ok(())
    }

    /// Adds frames to the series index on disk, merged with what other processes wrote.
    fn index(&self, done: &[FrameTimes]) -> Result<()> {
        if self.settings.formats.vtp && !done.is_empty() {
            Series::update_locked(&self.vtk_dir, &self.settings.name, "vtp", |s| {
                for f in done {
                    s.insert(s.frame_name(f.index), f.time);
                }
            })?;
        }
        Ok(())
    }
}

fn surface_impl(dir: &Path, opts: &SurfaceOptions) -> Result<SurfaceSummary> {
    check_options(opts)?;
    let started = std::time::Instant::now();
    let source = FrameSource::open(dir, opts)?;
    let settings = settings(dir, opts, source.spacing)?;
    // printed with -q too: a value that does not act must never pass unseen
    for w in &settings.warnings {
        eprintln!("sph-surface: warning: {w}");
    }
    let frames = source.select(dir, &opts.times)?;
    // what an earlier run that died while writing (a kill, the memory) left under temporary
    // names: removed once its process is gone (a job array's live writers keep theirs)
    for sub in ["VTK", "PLY", "OBJ"] {
        let d = source.out_dir.join(sub);
        for name in crate::io::remove_stale_temporaries(&d, &settings.name) {
            if !opts.quiet {
                println!(
                    "Removed {} (left by an interrupted run)",
                    d.join(name).display()
                );
            }
        }
    }
    let params = &settings.params;
    let method = match params.method {
        Method::Isotropic => "isotropic",
        Method::Anisotropic(_) => "anisotropic",
    };
    let mass = crate::with_kernel!(params.kernel, K => crate::kernel::lattice_mass(&K::new(params.kernel_radius), source.spacing as Real, source.rho0 as Real));
    let out =
        |folder: &str, ext: &str| Series::new(&source.out_dir.join(folder), &settings.name, ext);
    let job = Job {
        settings: &settings,
        foreign: source.foreign,
        mass,
        rho0: source.rho0,
        method,
        vtk_dir: source.out_dir.join("VTK"),
        vtp: out("VTK", "vtp"),
        ply: out("PLY", "ply"),
        obj: out("OBJ", "obj"),
    };
    let progress = Progress::new(frames.len() as u64, opts.quiet);
    progress.line(&format!(
        "Reconstructing {} frame(s) with {method} kernels, cell {:.4} m, iso {}",
        frames.len(),
        params.cell_size,
        params.iso_value
    ));
    // frames in parallel, a pool-sized batch at a time so memory stays bounded; the index is
    // brought up to date after each batch, so a killed run leaves at most one batch unlisted
    let batch = rayon::current_num_threads().max(1);
    let mut summary = SurfaceSummary {
        method: method.into(),
        ..Default::default()
    };
    for chunk in frames.chunks(batch) {
        let results: Vec<Result<FrameTimes>> = chunk.par_iter().map(|f| job.frame(f)).collect();
        let mut done = Vec::with_capacity(results.len());
        let mut failed = None;
        for r in results {
            match r {
                Ok(f) => done.push(f),
                Err(e) => {
                    failed.get_or_insert(e);
                }
            }
        }
        // the frames a batch wrote before one of them failed are whole: list them all the same
        job.index(&done)?;
        summary.frame_times.extend(done);
        if let Some(e) = failed {
            return Err(e);
        }
        progress.update(
            summary.frame_times.len() as u64,
            format!("{} frames", summary.frame_times.len()),
        );
    }
    progress.finish();
    summary.frame_times.sort_by_key(|f| f.index);
    for f in &summary.frame_times {
        summary.triangles += f.stats.triangles;
        summary.grid_vertices += f.stats.grid_vertices_touched;
        summary.spray_particles += f.stats.spray_particles;
        summary.collapsed += f.stats.collapsed;
    }
    summary.frames = summary.frame_times.len();
    summary.wall_seconds = started.elapsed().as_secs_f64();
    Ok(summary)
}
