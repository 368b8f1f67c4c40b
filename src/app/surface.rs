//! `sph-surface`: the surface of every selected time folder (or foreign particle file), as a
//! VTP series and binary PLY meshes, frames in parallel.

use super::progress::Progress;
use crate::case::foam;
use crate::case::surface_dict::SurfaceSettings;
use crate::case::time_name::same_time;
use crate::case::Case;
use crate::error::{Error, Result};
use crate::io::foam_fields as ff;
use crate::io::series::Series;
use crate::io::vtk::{flatten, write_mesh_vtp, PointArray};
use crate::io::write_atomic_with;
use crate::math::{Real, Vec3};
use crate::surface::{reconstruct, Method, ParticleInput, SurfaceStats};
use rayon::prelude::*;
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
    /// Particle spacing [m] for foreign files.
    pub spacing: Option<f64>,
    /// Rest density [kg/m³] for foreign files.
    pub rho0: Option<f64>,
    /// Output folder for foreign files (default: beside the first file).
    pub output: Option<PathBuf>,
    /// Another surfaceDict, relative to the case (OpenFOAM's `-dict`).
    pub dict: Option<PathBuf>,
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
    /// Summed per-stage seconds.
    pub stats: SurfaceStats,
    /// Wall-clock seconds.
    pub wall_seconds: f64,
    /// Method used.
    pub method: String,
}

impl std::fmt::Display for SurfaceSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = &self.stats;
        writeln!(f, "sph-surface summary ({})", self.method)?;
        writeln!(f, "  frames               {}", self.frames)?;
        writeln!(f, "  triangles            {}", self.triangles)?;
        writeln!(f, "  grid vertices touched {}", self.grid_vertices)?;
        writeln!(f, "  time per stage [s]   neighbours {:.2}, anisotropy {:.2}, blocks {:.2}, splat {:.2}, marching cubes {:.2}, assemble {:.2}", s.t_neighbors, s.t_anisotropy, s.t_blocks, s.t_splat, s.t_mc, s.t_assemble)?;
        write!(f, "  wall time            {:.2} s", self.wall_seconds)
    }
}

struct Frame {
    index: usize,
    time: f64,
    source: PathBuf,
    x: Vec<Vec3>,
    rho: Option<Vec<Real>>,
    v: Option<Vec<Vec3>>,
}

/// One part of a `-time` selection: a time, or a closed range with open ends allowed.
#[derive(Debug, Clone, Copy, PartialEq)]
enum TimePart {
    At(f64),
    Range(f64, f64),
}

/// Parses OpenFOAM's `-time` syntax: `T`, `T1:T2`, `:T`, `T:`, comma-separated.
fn parse_time_spec(spec: &str) -> Result<Vec<TimePart>> {
    let bad = |what: String| {
        Error::Usage(format!(
            "-time '{spec}': {what}; expected a time T, a range T1:T2, :T or T:, or a comma-separated list of these"
        ))
    };
    let time = |x: &str| -> Result<f64> {
        crate::app::solve::parse_time_name(x.trim())
            .ok_or_else(|| bad(format!("'{}' is not a time", x.trim())))
    };
    spec.split(',')
        .map(|part| {
            let part = part.trim();
            if part.is_empty() {
                return Err(bad("an empty part".into()));
            }
            Ok(match part.split_once(':') {
                Some((a, b)) => TimePart::Range(
                    if a.trim().is_empty() {
                        f64::MIN
                    } else {
                        time(a)?
                    },
                    if b.trim().is_empty() {
                        f64::MAX
                    } else {
                        time(b)?
                    },
                ),
                None => TimePart::At(time(part)?),
            })
        })
        .collect()
}

fn in_spec(t: f64, parts: &[TimePart]) -> bool {
    parts.iter().any(|p| match *p {
        TimePart::Range(lo, hi) => (t >= lo && t <= hi) || same_time(t, lo) || same_time(t, hi),
        TimePart::At(v) => same_time(t, v),
    })
}

/// Runs the reconstruction for the case (or particle files) in `dir`.
pub fn run_surface(dir: &Path, opts: &SurfaceOptions) -> Result<SurfaceSummary> {
    super::with_threads(opts.threads, || surface_impl(dir, opts))
}

/// `system/surfaceDict` (optional), or the `-dict` file given instead (required then).
fn surface_dict(dir: &Path, opts: &SurfaceOptions) -> Result<Option<foam::Dict>> {
    let path = dir.join(
        opts.dict
            .as_deref()
            .unwrap_or(Path::new("system/surfaceDict")),
    );
    if path.is_file() {
        Ok(Some(foam::read_file(&path)?))
    } else if opts.dict.is_some() {
        Err(Error::Usage(format!(
            "-dict: {} is not a file (the path is relative to the case)",
            path.display()
        )))
    } else {
        Ok(None)
    }
}

/// The command-line numbers, checked before anything is read or written.
fn check_options(opts: &SurfaceOptions) -> Result<()> {
    use crate::registry::Range;
    let rho = crate::case::physical::declared("rho").range;
    for (flag, value, range, unit) in [
        ("--rho0", opts.rho0, rho, " kg/m^3"),
        ("--spacing", opts.spacing, Range::Positive, " m"),
        (
            "--cell-size",
            opts.cell_size,
            Range::Positive,
            " (a multiple of the particle spacing)",
        ),
    ] {
        if let Some((v, want)) = value.and_then(|v| range.check(v).map(|w| (v, w))) {
            return Err(Error::Usage(format!(
                "{flag} must be {want}{unit}, found {v}"
            )));
        }
    }
    if let Some(n) = &opts.name {
        if let Some(why) = crate::case::names::component_error(n) {
            return Err(Error::Usage(format!(
                "--name becomes a file name, so it must be a single name without folders: {why}"
            )));
        }
    }
    Ok(())
}

fn surface_impl(dir: &Path, opts: &SurfaceOptions) -> Result<SurfaceSummary> {
    check_options(opts)?;
    let started = std::time::Instant::now();
    // inputs, spacing, density and output folder
    let (frames_meta, spacing, rho0, out_dir, dict): (
        Vec<(usize, f64, PathBuf)>,
        f64,
        f64,
        PathBuf,
        Option<foam::Dict>,
    ) = if let Some(pattern) = &opts.particles {
        let spacing = opts.spacing.ok_or_else(|| {
            Error::Usage("--particles needs --spacing (the particle spacing in m)".into())
        })?;
        let files = crate::io::particle_files::expand_pattern(pattern)
            .map_err(|e| Error::Surface(format!("--particles '{pattern}': {e}")))?;
        if files.is_empty() {
            return Err(Error::Usage(format!(
                "no particle file matches '{pattern}'"
            )));
        }
        let out = opts.output.clone().unwrap_or_else(|| {
            files[0]
                .1
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_default()
        });
        let meta = files
            .into_iter()
            .enumerate()
            .map(|(k, (idx, p))| (k, idx as f64, p))
            .collect();
        let dict = surface_dict(dir, opts)?;
        (meta, spacing, opts.rho0.unwrap_or(1000.0), out, dict)
    } else {
        let case = Case::open(dir)?;
        let folders = super::solve::time_folders(dir, &case.sph.cloud)?;
        if folders.is_empty() {
            return Err(Error::Setup(format!(
                "{}: no time folder with particles; run sph-solve first",
                dir.display()
            )));
        }
        // number each surface frame like the particle frame of the same time, so that
        // surface_N and particles_N always match (also after purgeWrite)
        let particle_series = Series::resume(&dir.join("VTK"), "particles", "vtu", f64::MAX)?;
        let frame_index = |t: f64| -> Option<usize> {
            particle_series
                .frames
                .iter()
                .find(|f| same_time(f.time, t))
                .and_then(|f| particle_series.frame_index(&f.file))
        };
        // a time folder without a particle frame (a run killed before indexing it, not yet
        // restarted) is numbered after every indexed frame, in time order over all folders,
        // so that no two times share a number whatever -time selects
        let mut next = particle_series
            .frames
            .iter()
            .filter_map(|f| particle_series.frame_index(&f.file))
            .max()
            .map_or(0, |m| m + 1);
        let indices: Vec<usize> = folders
            .iter()
            .map(|(t, name)| {
                frame_index(*t).unwrap_or_else(|| {
                    next += 1;
                    eprintln!(
                        "sph-surface: warning: time folder {name} has no frame in VTK/particles.vtu.series (an interrupted sph-solve; its next start rebuilds it); its surface is numbered {}",
                        next - 1
                    );
                    next - 1
                })
            })
            .collect();
        let spec = match &opts.times {
            TimeSelect::Spec(s) => parse_time_spec(s)?,
            _ => Vec::new(),
        };
        let selected: Vec<(usize, f64, PathBuf)> = folders
            .iter()
            .enumerate()
            .filter(|(k, (t, _))| match &opts.times {
                TimeSelect::All => true,
                TimeSelect::Latest => *k + 1 == folders.len(),
                TimeSelect::Spec(_) => in_spec(*t, &spec),
            })
            .map(|(k, (t, name))| {
                (
                    indices[k],
                    *t,
                    dir.join(name).join("lagrangian").join(&case.sph.cloud),
                )
            })
            .collect();
        if selected.is_empty() {
            return Err(Error::Usage(format!(
                "no time folder of {} matches the time selection; the times are: {}",
                dir.display(),
                folders
                    .iter()
                    .map(|(_, n)| n.as_str())
                    .collect::<Vec<_>>()
                    .join(" ")
            )));
        }
        let dict = surface_dict(dir, opts)?;
        (
            selected,
            case.sph.spacing,
            case.physical.rho0,
            dir.to_path_buf(),
            dict,
        )
    };
    let mut settings = SurfaceSettings::from_dict(dict.as_ref(), spacing)?;
    if let Some(m) = &opts.method {
        settings.params.method = match m.as_str() {
            "isotropic" => Method::Isotropic,
            "anisotropic" => match settings.params.method {
                Method::Anisotropic(p) => Method::Anisotropic(p),
                Method::Isotropic => Method::Anisotropic(Default::default()),
            },
            other => {
                return Err(Error::Usage(format!(
                    "unknown --method '{other}'; valid: isotropic, anisotropic"
                )))
            }
        };
    }
    if let Some(c) = opts.cell_size {
        settings.params.cell_size = (c * spacing) as Real;
    }
    if let Some(i) = opts.iso_value {
        if !(i > 0.0 && i < 1.0) {
            return Err(Error::Usage(format!(
                "--iso-value must lie in (0, 1), found {i}"
            )));
        }
        settings.params.iso_value = i as Real;
    }
    if let Some(n) = &opts.name {
        settings.name = n.clone();
    }
    let params = settings.params;
    let method = match params.method {
        Method::Isotropic => "isotropic",
        Method::Anisotropic(_) => "anisotropic",
    };
    // particle volume m/ρ calibrated on the seeding lattice for the surface kernel, so that the
    // colour field is 1 inside resting fluid
    let mass = crate::with_kernel!(params.kernel, K => crate::solver::lattice_mass(&<K as crate::kernel::KernelSet>::new(params.kernel_radius), spacing as Real, rho0 as Real));
    let vtk_dir = out_dir.join("VTK");
    let ply_dir = out_dir.join("PLY");
    let progress = Progress::new(frames_meta.len() as u64, opts.quiet);
    progress.line(&format!(
        "Reconstructing {} frame(s) with {method} kernels, cell {:.4} m, iso {}",
        frames_meta.len(),
        params.cell_size,
        params.iso_value
    ));
    let foreign = opts.particles.is_some();
    let name = settings.name.clone();
    let formats = settings.formats;

    let read_frame = |(index, time, source): &(usize, f64, PathBuf)| -> Result<Frame> {
        if foreign {
            let d = crate::io::particle_files::read_particles(source)
                .map_err(|e| Error::Surface(e.to_string()))?;
            Ok(Frame {
                index: *index,
                time: *time,
                source: source.clone(),
                x: d.x,
                rho: d.rho,
                v: d.v,
            })
        } else {
            let x = ff::read_positions(&source.join("positions"))?;
            let rho = if source.join("rho").is_file() {
                Some(ff::read_scalar_field(&source.join("rho"))?)
            } else {
                None
            };
            let v = if source.join("U").is_file() {
                Some(ff::read_vector_field(&source.join("U"))?)
            } else {
                None
            };
            Ok(Frame {
                index: *index,
                time: *time,
                source: source.clone(),
                x,
                rho,
                v,
            })
        }
    };
    let process = |f: Frame| -> Result<(usize, f64, SurfaceStats)> {
        let n = f.x.len();
        let bad = |what: &str, len: usize| {
            Error::Surface(format!(
                "{}: {what} has {len} values for {n} particles",
                f.source.display()
            ))
        };
        if let Some(r) = &f.rho {
            if r.len() != n {
                return Err(bad("rho", r.len()));
            }
        }
        if let Some(v) = &f.v {
            if v.len() != n {
                return Err(bad("U", v.len()));
            }
        }
        let input = ParticleInput {
            x: &f.x,
            rho: f.rho.as_deref(),
            v: f.v.as_deref(),
            mass,
            rho0: rho0 as Real,
        };
        let (mesh, stats) = reconstruct(&input, &params)
            .map_err(|e| Error::Surface(format!("{}: {e}", f.source.display())))?;
        let file = format!("{name}_{:04}", f.index);
        if formats.vtp {
            let mut arrays = vec![PointArray::Normals("Normals", flatten(&mesh.normals))];
            if let Some(v) = &mesh.velocity {
                arrays.push(PointArray::Vector("velocity", flatten(v)));
            }
            write_mesh_vtp(
                &vtk_dir.join(format!("{file}.vtp")),
                &mesh.vertices,
                &mesh.triangles,
                arrays,
            )?;
        }
        if formats.ply {
            let path = ply_dir.join(format!("{file}.ply"));
            let comment = format!("sphwater sph-surface t={} method={method}", f.time);
            write_atomic_with(&path, |w| crate::io::ply::write_mesh_to(w, &mesh, &comment))?;
        }
        Ok((f.index, f.time, stats))
    };

    // frames in parallel, a pool-sized batch at a time so memory stays bounded
    let batch = rayon::current_num_threads().max(1);
    let mut results = Vec::new();
    for (b, chunk) in frames_meta.chunks(batch).enumerate() {
        let done: Vec<Result<(usize, f64, SurfaceStats)>> = chunk
            .par_iter()
            .map(|m| read_frame(m).and_then(&process))
            .collect();
        for r in done {
            results.push(r?);
        }
        progress.update(
            ((b + 1) * batch).min(frames_meta.len()) as u64,
            format!("{} frames", results.len()),
        );
    }
    progress.finish();
    if formats.vtp {
        let mut series = Series::resume(&vtk_dir, &name, "vtp", f64::MAX)?;
        for (index, time, _) in &results {
            series.insert(format!("{name}_{index:04}.vtp"), *time)?;
        }
    }
    let mut summary = SurfaceSummary {
        frames: results.len(),
        method: method.into(),
        ..Default::default()
    };
    for (_, _, s) in &results {
        summary.triangles += s.triangles;
        summary.grid_vertices += s.grid_vertices_touched;
        let t = &mut summary.stats;
        t.t_neighbors += s.t_neighbors;
        t.t_anisotropy += s.t_anisotropy;
        t.t_blocks += s.t_blocks;
        t.t_splat += s.t_splat;
        t.t_mc += s.t_mc;
        t.t_assemble += s.t_assemble;
    }
    summary.wall_seconds = started.elapsed().as_secs_f64();
    Ok(summary)
}
