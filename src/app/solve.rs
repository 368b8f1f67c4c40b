//! `sph-solve`: the time loop, time folders, the VTU series, probes and the run summary.

use super::progress::Progress;
use crate::case::control::{StartFrom, WriteControl};
use crate::case::foam;
use crate::case::time_name::{format_g, time_name};
use crate::case::Case;
use crate::error::{Error, Result};
use crate::io::foam_fields as ff;
use crate::io::series::Series;
use crate::io::vtk::{flatten, write_particles_vtu, PointArray};
use crate::io::IoError;
use crate::math::{Real, Vec3};
use crate::particles::ParticleSet;
use crate::solver::boundary::walls::Solid;
use crate::solver::pressure_solver::SolverStats;
use crate::solver::time_step::land_on;
use crate::solver::{new_stepper, Stepper};
use std::fs;
use std::io::Write;
use std::path::Path;

/// Command-line options of a solve.
#[derive(Debug, Clone, Default)]
pub struct SolveOptions {
    /// Worker threads (all cores when `None`).
    pub threads: Option<usize>,
    /// No progress output.
    pub quiet: bool,
}

/// What a run did, for the log and the benchmark.
#[derive(Debug, Clone)]
pub struct SolveSummary {
    /// Particles.
    pub particles: usize,
    /// Steps taken in this run.
    pub steps: u64,
    /// First and last simulated time [s].
    pub start_time: f64,
    /// Last simulated time [s].
    pub end_time: f64,
    /// Mean step [s].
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
        writeln!(f, "  wall crossings caught {}", self.wall_crossings)?;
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
        }
        write!(f, "  time folders written {}", self.written.len())
    }
}

/// Runs the case in `dir` to `endTime`.
pub fn run_solve(dir: &Path, opts: &SolveOptions) -> Result<SolveSummary> {
    let case = Case::open(dir)?;
    super::with_threads(opts.threads, || solve_case(&case, opts))
}

/// A complete time folder: a numeric name, `uniform/time` and the cloud's positions.
pub fn time_folders(dir: &Path, cloud: &str) -> Result<Vec<(f64, String)>> {
    let mut out = Vec::new();
    let rd = fs::read_dir(dir).map_err(|e| IoError::os(dir, e))?;
    for e in rd.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Ok(t) = name.parse::<f64>() else { continue };
        let p = e.path();
        if p.join("uniform/time").is_file()
            && p.join("lagrangian").join(cloud).join("positions").is_file()
        {
            out.push((t, name));
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(out)
}

/// Reads the particle state and `(time, step index)` of a time folder.
pub fn read_state(folder: &Path, cloud: &str) -> Result<(ParticleSet, f64, u64)> {
    let ut = foam::read_file(&folder.join("uniform/time"))?;
    let t = ut.scalar("value")?;
    let step = ut.integer_or("index", 0)?.max(0) as u64;
    let lag = folder.join("lagrangian").join(cloud);
    let x = ff::read_positions(&lag.join("positions"))?;
    let v = ff::read_vector_field(&lag.join("U"))?;
    let id = if lag.join("origId").is_file() {
        ff::read_label_field(&lag.join("origId"))?
    } else {
        (0..x.len() as u32).collect()
    };
    let restart_err = |msg: String| Error::Restart {
        path: lag.clone(),
        msg,
    };
    if v.len() != x.len() || id.len() != x.len() {
        return Err(restart_err(format!(
            "positions has {} particles, U {}, origId {}: expected equal sizes",
            x.len(),
            v.len(),
            id.len()
        )));
    }
    let mut seen = vec![false; x.len()];
    for &i in &id {
        if (i as usize) >= x.len() || std::mem::replace(&mut seen[i as usize], true) {
            return Err(restart_err(format!(
                "origId is not a permutation of 0..{}: found {i}",
                x.len()
            )));
        }
    }
    let n = x.len();
    // the density is state with continuity density; summation density recomputes it
    let rho = if lag.join("rho").is_file() {
        ff::read_scalar_field(&lag.join("rho"))?
    } else {
        vec![0.0; n]
    };
    if rho.len() != n {
        return Err(restart_err(format!(
            "positions has {n} particles, rho {}: expected equal sizes",
            rho.len()
        )));
    }
    // the implicit solvers' warm start (absent for WCSPH): without it a restart would not be
    // bit for bit
    let optional = |name: &str| -> Result<Vec<Real>> {
        let f = lag.join(name);
        if !f.is_file() {
            return Ok(Vec::new());
        }
        let a = ff::read_scalar_field(&f)?;
        if a.len() != n {
            return Err(restart_err(format!(
                "positions has {n} particles, {name} {}: expected equal sizes",
                a.len()
            )));
        }
        Ok(a)
    };
    let (kappa, kappa_v) = (optional("kappa")?, optional("kappaV")?);
    Ok((
        ParticleSet {
            x,
            v,
            rho,
            p: vec![0.0; n],
            id,
            kappa,
            kappa_v,
        },
        t,
        step,
    ))
}

struct Writer<'a> {
    case: &'a Case,
    series: Series,
    written: Vec<String>,
    last_name: Option<String>,
    first_folder: Option<String>,
}

impl Writer<'_> {
    /// Writes the time folder (under a temporary name, then renamed) and the VTU frame.
    fn write(&mut self, stepper: &dyn Stepper, t: f64, step: u64, dt: f64) -> Result<String> {
        let c = &self.case.control;
        let mut prec = c.time_precision;
        let mut name = time_name(t, prec);
        // like OpenFOAM, raise the precision when two write times would share a name
        while Some(&name) == self.last_name.as_ref() && prec < 17 {
            prec += 1;
            name = time_name(t, prec);
        }
        let dir = &self.case.dir;
        let cloud = &self.case.sph.cloud;
        let ps = stepper.particles();
        let tmp = dir.join(format!(".{name}.tmp"));
        let _ = fs::remove_dir_all(&tmp);
        let lag = tmp.join("lagrangian").join(cloud);
        let loc = format!("{name}/lagrangian/{cloud}");
        let fmt = c.write_format;
        ff::write_positions(&lag.join("positions"), &loc, &ps.x)?;
        ff::write_field(&lag.join("U"), &loc, "U", fmt, &ps.v)?;
        ff::write_field(&lag.join("rho"), &loc, "rho", fmt, &ps.rho)?;
        ff::write_field(&lag.join("p"), &loc, "p", fmt, &ps.p)?;
        ff::write_field(&lag.join("origId"), &loc, "origId", fmt, &ps.id)?;
        if !ps.kappa.is_empty() {
            ff::write_field(&lag.join("kappa"), &loc, "kappa", fmt, &ps.kappa)?;
            ff::write_field(&lag.join("kappaV"), &loc, "kappaV", fmt, &ps.kappa_v)?;
        }
        ff::write_uniform_time(
            &tmp.join("uniform/time"),
            &format!("{name}/uniform"),
            t,
            &name,
            step,
            dt,
        )?;
        let fin = dir.join(&name);
        if fin.exists() {
            let old = dir.join(format!(".{name}.old"));
            let _ = fs::remove_dir_all(&old);
            fs::rename(&fin, &old).map_err(|e| IoError::os(&fin, e))?;
            fs::rename(&tmp, &fin).map_err(|e| IoError::os(&fin, e))?;
            let _ = fs::remove_dir_all(&old);
        } else {
            fs::rename(&tmp, &fin).map_err(|e| IoError::os(&fin, e))?;
        }
        // VTU frame and the two series indices
        let index = self.series.frames.iter().filter(|f| f.time < t).count();
        let file = self.series.frame_name(index);
        write_particles_vtu(
            &self.series.frame_path(index),
            &ps.x,
            vec![
                PointArray::Vector("velocity", flatten(&ps.v)),
                PointArray::Scalar("density", ps.rho.clone()),
                PointArray::Scalar("pressure", ps.p.clone()),
                PointArray::Int("id", ps.id.iter().map(|&i| i as i32).collect()),
            ],
        )?;
        self.series.push(file, t)?;
        self.purge()?;
        self.last_name = Some(name.clone());
        self.written.push(name.clone());
        Ok(name)
    }

    /// `purgeWrite N`: keep the N newest time folders (never the first one of the case).
    fn purge(&self) -> Result<()> {
        let keep = self.case.control.purge_write;
        if keep == 0 {
            return Ok(());
        }
        let folders = time_folders(&self.case.dir, &self.case.sph.cloud)?;
        let removable: Vec<_> = folders
            .iter()
            .filter(|(_, n)| Some(n) != self.first_folder.as_ref())
            .collect();
        if removable.len() > keep {
            for (_, n) in &removable[..removable.len() - keep] {
                let p = self.case.dir.join(n);
                fs::remove_dir_all(&p).map_err(|e| IoError::os(&p, e))?;
            }
        }
        Ok(())
    }
}

/// The `probes` function objects (one file per field, a row per step) and the `forces` ones
/// (`force.dat`, `moment.dat`).
struct ProbeFiles {
    probes: Vec<(Vec<Vec3>, u64, Vec<(String, std::io::BufWriter<fs::File>)>)>,
    forces: Vec<ForceFiles>,
    heights: Vec<HeightFile>,
    precision: usize,
}

/// One `interfaceHeight` function object: for each location, the fluid fraction is integrated
/// along the vertical (−g) line through it, from the domain's floor to its top, in steps of
/// Δx/4 (as OpenFOAM integrates alpha; solids on the line count as filled): `hB` is the height
/// of the free surface above the floor, `hL` above the location.
struct HeightFile {
    locations: Vec<Vec3>,
    every: u64,
    up: Vec3,
    floor: Real,
    top: Real,
    ds: Real,
    w: std::io::BufWriter<fs::File>,
}

/// One `forces` function object's files: the summed solids (index into `Stepper::loads`),
/// the centre of rotation and the two writers.
struct ForceFiles {
    solids: Vec<usize>,
    cofr: Vec3,
    every: u64,
    force: std::io::BufWriter<fs::File>,
    moment: std::io::BufWriter<fs::File>,
}

/// `postProcessing/<name>/<startTime>/`, created.
fn function_dir(case: &Case, name: &str, start_name: &str) -> Result<std::path::PathBuf> {
    let dir = case.dir.join("postProcessing").join(name).join(start_name);
    fs::create_dir_all(&dir).map_err(|e| IoError::os(&dir, e))?;
    Ok(dir)
}

impl ProbeFiles {
    fn open(case: &Case, start_name: &str) -> Result<Self> {
        let mut probes = Vec::new();
        for pr in &case.control.probes {
            let dir = function_dir(case, &pr.name, start_name)?;
            let mut files = Vec::new();
            for f in &pr.fields {
                let path = dir.join(f);
                let file = fs::File::create(&path).map_err(|e| IoError::os(&path, e))?;
                let mut w = std::io::BufWriter::new(file);
                let io = |e| IoError::os(&path, e);
                for (k, x) in pr.locations.iter().enumerate() {
                    writeln!(w, "# Probe {k} ({} {} {})", x.x, x.y, x.z).map_err(io)?;
                }
                write!(w, "# {:>14}", "Probe").map_err(io)?;
                for k in 0..pr.locations.len() {
                    write!(w, " {k:>14}").map_err(io)?;
                }
                writeln!(w, "\n# {:>14}", "Time").map_err(io)?;
                files.push((f.clone(), w));
            }
            probes.push((pr.locations.clone(), pr.every, files));
        }
        let mut forces = Vec::new();
        for fo in &case.control.forces {
            let dir = function_dir(case, &fo.name, start_name)?;
            let solids = fo
                .patches
                .iter()
                .map(|p| {
                    case.geometry
                        .obstacles
                        .iter()
                        .position(|(n, _)| n == p)
                        .map_or(0, |k| k + 1)
                })
                .collect();
            let open = |file: &str, what: &str| -> Result<std::io::BufWriter<fs::File>> {
                let path = dir.join(file);
                let f = fs::File::create(&path).map_err(|e| IoError::os(&path, e))?;
                let mut w = std::io::BufWriter::new(f);
                let c = fo.cofr;
                writeln!(
                    w,
                    "# {what}\n# patches   : ({})\n# CofR      : ({} {} {})\n#\n# {:>14} {:>14} {:>14} {:>14} {:>14} {:>14} {:>14} {:>14} {:>14} {:>14}",
                    fo.patches.join(" "),
                    c.x, c.y, c.z,
                    "Time", "total_x", "total_y", "total_z", "pressure_x", "pressure_y",
                    "pressure_z", "viscous_x", "viscous_y", "viscous_z"
                )
                .map_err(|e| IoError::os(&path, e))?;
                Ok(w)
            };
            forces.push(ForceFiles {
                solids,
                cofr: fo.cofr,
                every: fo.every,
                force: open("force.dat", "Force [N]")?,
                moment: open("moment.dat", "Moment [N m]")?,
            });
        }
        let mut heights = Vec::new();
        let g = crate::math::vec3(case.physical.g);
        let up = if g.norm() > 0.0 {
            -g / g.norm()
        } else {
            Vec3::y()
        };
        let d = &case.geometry.domain;
        let corners: Vec<Real> = (0..8)
            .map(|i| {
                Vec3::new(
                    if i & 1 == 0 { d.min.x } else { d.max.x },
                    if i & 2 == 0 { d.min.y } else { d.max.y },
                    if i & 4 == 0 { d.min.z } else { d.max.z },
                )
                .dot(&up)
            })
            .collect();
        let floor = corners.iter().copied().fold(Real::MAX, Real::min);
        let top = corners.iter().copied().fold(Real::MIN, Real::max);
        for fo in &case.control.heights {
            let dir = function_dir(case, &fo.name, start_name)?;
            let path = dir.join("height.dat");
            let f = fs::File::create(&path).map_err(|e| IoError::os(&path, e))?;
            let mut w = std::io::BufWriter::new(f);
            let io = |e| IoError::os(&path, e);
            writeln!(
                w,
                "# Interface height [m]: hB above the floor, hL above the location"
            )
            .map_err(io)?;
            for (k, x) in fo.locations.iter().enumerate() {
                writeln!(w, "# Location {k} ({} {} {})", x.x, x.y, x.z).map_err(io)?;
            }
            write!(w, "# {:>14}", "Time").map_err(io)?;
            for k in 0..fo.locations.len() {
                write!(w, " {:>14} {:>14}", format!("hB{k}"), format!("hL{k}")).map_err(io)?;
            }
            writeln!(w).map_err(io)?;
            heights.push(HeightFile {
                locations: fo.locations.clone(),
                every: fo.every,
                up,
                floor,
                top,
                ds: 0.25 * case.sph.spacing as Real,
                w,
            });
        }
        Ok(Self {
            probes,
            forces,
            heights,
            precision: case.control.write_precision,
        })
    }

    fn sample(&mut self, stepper: &dyn Stepper, t: f64, step: u64) -> std::io::Result<()> {
        let prec = self.precision;
        for (locs, every, files) in &mut self.probes {
            if step % *every != 0 {
                continue;
            }
            let vals: Vec<_> = locs
                .iter()
                // a dry point (in air) reads nan, distinct from a wet point at p = 0
                .map(|x| {
                    stepper
                        .sample(x)
                        .unwrap_or((Real::NAN, Vec3::repeat(Real::NAN), Real::NAN))
                })
                .collect();
            for (field, w) in files.iter_mut() {
                write!(w, "{:>16}", format_g(t, 12))?;
                for (p, u, rho) in &vals {
                    match field.as_str() {
                        "p" => write!(w, " {:>14}", format_g(*p as f64, prec))?,
                        "rho" => write!(w, " {:>14}", format_g(*rho as f64, prec))?,
                        _ => write!(
                            w,
                            " ({} {} {})",
                            format_g(u.x as f64, prec),
                            format_g(u.y as f64, prec),
                            format_g(u.z as f64, prec)
                        )?,
                    }
                }
                writeln!(w)?;
            }
        }
        for hf in &mut self.heights {
            if step % hf.every != 0 {
                continue;
            }
            write!(hf.w, "{:>16}", format_g(t, 12))?;
            for x0 in &hf.locations {
                let h0 = x0.dot(&hf.up);
                let base = x0 - hf.up * (h0 - hf.floor);
                let n = ((hf.top - hf.floor) / hf.ds).ceil() as usize;
                let mut hb = 0.0f64;
                for k in 0..n {
                    let x = base + hf.up * ((k as Real + 0.5) * hf.ds);
                    // a solid counts as filled: the line's "interface" is the top of the water
                    // or of the solid beneath it, whichever is higher
                    hb += stepper.fraction(&x).unwrap_or(1.0) as f64 * hf.ds as f64;
                }
                let hl = hb - (h0 - hf.floor) as f64;
                write!(
                    hf.w,
                    " {:>14} {:>14}",
                    format_g(hb, prec),
                    format_g(hl, prec)
                )?;
            }
            writeln!(hf.w)?;
        }
        let loads = stepper.loads();
        for f in &mut self.forces {
            if step % f.every != 0 || loads.is_empty() {
                continue;
            }
            // the moment about CofR from the moments about the origin: M_c = M_0 − c × F
            let c = [f.cofr.x as f64, f.cofr.y as f64, f.cofr.z as f64];
            let cross = |a: [f64; 3], b: [f64; 3]| {
                [
                    a[1] * b[2] - a[2] * b[1],
                    a[2] * b[0] - a[0] * b[2],
                    a[0] * b[1] - a[1] * b[0],
                ]
            };
            let (mut fp, mut fv, mut mp, mut mv) =
                ([0.0f64; 3], [0.0f64; 3], [0.0f64; 3], [0.0f64; 3]);
            for &s in &f.solids {
                let l = &loads[s];
                for q in 0..3 {
                    fp[q] += l.pressure[q];
                    fv[q] += l.viscous[q];
                    mp[q] += l.pressure_moment[q];
                    mv[q] += l.viscous_moment[q];
                }
            }
            let (cp, cv) = (cross(c, fp), cross(c, fv));
            for q in 0..3 {
                mp[q] -= cp[q];
                mv[q] -= cv[q];
            }
            for (w, p, v) in [(&mut f.force, fp, fv), (&mut f.moment, mp, mv)] {
                write!(w, "{:>16}", format_g(t, 12))?;
                for q in 0..3 {
                    write!(w, " {:>14}", format_g(p[q] + v[q], prec))?;
                }
                for x in p.iter().chain(v.iter()) {
                    write!(w, " {:>14}", format_g(*x, prec))?;
                }
                writeln!(w)?;
            }
        }
        Ok(())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        for (_, _, files) in &mut self.probes {
            for (_, w) in files {
                w.flush()?;
            }
        }
        for f in &mut self.forces {
            f.force.flush()?;
            f.moment.flush()?;
        }
        for h in &mut self.heights {
            h.w.flush()?;
        }
        Ok(())
    }
}

fn solve_case(case: &Case, opts: &SolveOptions) -> Result<SolveSummary> {
    let c = &case.control;
    let setup = case.solver_setup();
    let cloud = case.sph.cloud.clone();
    let progress = Progress::new(1000, opts.quiet);

    // starting state: a time folder (restart) or a fresh seeding
    let folders = time_folders(&case.dir, &cloud)?;
    let start_folder = match c.start_from {
        StartFrom::LatestTime => folders.last().cloned(),
        StartFrom::FirstTime => folders.first().cloned(),
        StartFrom::StartTime => folders
            .iter()
            .find(|(t, _)| (t - c.start_time).abs() <= 1e-12 * c.start_time.abs().max(1.0))
            .cloned(),
    };
    let (particles, mut t, mut step, restarted, start_name) = match &start_folder {
        Some((_, name)) => {
            let (ps, t, step) = read_state(&case.dir.join(name), &cloud)?;
            progress.line(&format!(
                "Resuming from time folder {name} (t = {t} s, step {step}, {} particles)",
                ps.len()
            ));
            (ps, t, step, true, name.clone())
        }
        None => {
            let ps = case.initial_particles(&setup);
            if ps.is_empty() {
                return Err(Error::Setup(format!(
                    "{}: seeding at particleSpacing {} m produced no particle: check the fluid blocks of system/geometryDict",
                    case.dir.display(),
                    setup.spacing
                )));
            }
            progress.line(&format!(
                "Seeded {} particles at spacing {} m (mass {:.4e} kg)",
                ps.len(),
                setup.spacing,
                setup.mass
            ));
            (
                ps,
                c.start_time,
                0,
                false,
                time_name(c.start_time, c.time_precision),
            )
        }
    };
    let n = particles.len();
    let (lo, hi) = (case.geometry.domain.min, case.geometry.domain.max);
    ff::write_box_mesh(&case.dir, lo, hi)?;

    let vtk_dir = case.dir.join("VTK");
    let series = if restarted {
        Series::resume(&vtk_dir, "particles", "vtu", t)?
    } else {
        Series::new(&vtk_dir, "particles", "vtu")
    };
    let mut writer = Writer {
        case,
        series,
        written: Vec::new(),
        last_name: None,
        first_folder: Some(
            folders
                .first()
                .map(|f| f.1.clone())
                .unwrap_or_else(|| start_name.clone()),
        ),
    };
    let mut probes = ProbeFiles::open(case, &start_name)?;
    for pr in &case.control.probes {
        for x in &pr.locations {
            let g = &case.geometry;
            let where_ = if !g.domain.contains(x) {
                Some("outside the domain".to_string())
            } else {
                g.obstacles
                    .iter()
                    .find(|(_, o)| match o {
                        Solid::Box(b) => (0..3).all(|k| x[k] > b.min[k] && x[k] < b.max[k]),
                        Solid::Mesh(m) => m.contains(x),
                    })
                    .map(|(n, _)| format!("inside obstacle '{n}'"))
            };
            if let Some(w) = where_ {
                // a warning, not an error: the probe reads nan while dry
                eprintln!(
                    "sph-solve: warning: system/controlDict: probe ({} {} {}) of '{}' is {w}; it will read nan",
                    x.x, x.y, x.z, pr.name
                );
            }
        }
    }

    let mut stepper = new_stepper(setup.clone(), particles);
    if let Some(b) = stepper.boundary() {
        // the static boundary particles, their own file beside the fluid series
        write_particles_vtu(
            &vtk_dir.join("boundary.vtu"),
            &b.x,
            vec![
                PointArray::Scalar("psi", b.psi.clone()),
                PointArray::Int("solid", b.owner.iter().map(|&o| o as i32).collect()),
            ],
        )?;
    }
    stepper.compute();
    if !restarted {
        writer.write(stepper.as_ref(), t, step, c.delta_t)?;
    }
    let t_start = t;
    let step_start = step;
    let end = c.end_time;
    let eps_t = 1e-9 * c.write_interval.min(c.delta_t);
    let interval = c.write_interval;
    let mut warned = false;
    let loop_start = std::time::Instant::now();
    let mut last_report = (loop_start, step);
    let mut last_stats = (0u64, 0u64, 0u64);

    while t < end - eps_t {
        probes
            .sample(stepper.as_ref(), t, step)
            .map_err(|e| IoError::os(&case.dir.join("postProcessing"), e))?;
        let (v_max, a_max) = stepper.extremes();
        let stable = setup.limits.stable_dt(v_max, a_max);
        let mut dt = if c.adjust_time_step {
            stable.min(c.max_delta_t)
        } else {
            c.delta_t
        };
        if !c.adjust_time_step && dt > stable * 1.5 && !warned {
            warned = true;
            progress.line(&format!("Warning: deltaT {dt:.3e} s exceeds the stable step {stable:.3e} s (maxCo {}); consider adjustTimeStep yes", c.max_co));
        }
        // the next target time: a write time for adjustableRunTime, else the end time
        let mut target = end;
        if c.write_control == WriteControl::AdjustableRunTime {
            let k = ((t + eps_t) / interval).floor() + 1.0;
            target = target.min(k * interval);
        }
        let (dt_land, lands) = land_on(t, target, dt);
        dt = dt_land;
        stepper.advance(dt, step + 1, t + dt)?;
        step += 1;
        t = if lands { target } else { t + dt };
        stepper.compute();

        let due = match c.write_control {
            WriteControl::TimeStep => step % (interval as u64) == 0,
            WriteControl::RunTime | WriteControl::AdjustableRunTime => {
                let k_prev = ((t - dt + eps_t) / interval).floor();
                let k_now = ((t + eps_t) / interval).floor();
                k_now > k_prev
            }
        } || t >= end - eps_t;
        if due {
            let name = writer.write(stepper.as_ref(), t, step, dt)?;
            probes
                .flush()
                .map_err(|e| IoError::os(&case.dir.join("postProcessing"), e))?;
            let el = loop_start.elapsed().as_secs_f64();
            let sps = (step - step_start) as f64 / el.max(1e-9);
            let left = if t > t_start {
                el * (end - t) / (t - t_start)
            } else {
                0.0
            };
            let solver = match stepper.solver_stats() {
                Some(st) => {
                    // iterations per step since the last write, and this step's errors
                    let (s0, i0, v0) = last_stats;
                    let k = (st.steps - s0).max(1) as f64;
                    last_stats = (st.steps, st.iterations, st.iterations_v);
                    format!(
                        "  iter {:.1}+{:.1}  err {:.3}%/{:.3}%",
                        (st.iterations - i0) as f64 / k,
                        (st.iterations_v - v0) as f64 / k,
                        100.0 * st.density_error,
                        100.0 * st.divergence_error
                    )
                }
                None => String::new(),
            };
            progress.line(&format!(
                "Time = {name:<10} step {step:>7}  dt {dt:.3e} s{solver}  {sps:8.1} steps/s  {:.3e} particle-steps/s  elapsed {el:.1} s  left ~{left:.0} s",
                sps * n as f64
            ));
        }
        let now = std::time::Instant::now();
        if now.duration_since(last_report.0).as_millis() > 200 {
            let sps =
                (step - last_report.1) as f64 / now.duration_since(last_report.0).as_secs_f64();
            last_report = (now, step);
            let frac = if end > t_start {
                (t - t_start) / (end - t_start)
            } else {
                1.0
            };
            progress.update(
                (frac * 1000.0) as u64,
                format!("t = {} s  dt {dt:.2e} s  {sps:.0} steps/s", format_g(t, 6)),
            );
        }
    }
    // the state at the end time is sampled too (the loop samples at the start of each step)
    if step > step_start {
        probes
            .sample(stepper.as_ref(), t, step)
            .map_err(|e| IoError::os(&case.dir.join("postProcessing"), e))?;
    }
    probes
        .flush()
        .map_err(|e| IoError::os(&case.dir.join("postProcessing"), e))?;
    progress.finish();
    let wall = loop_start.elapsed().as_secs_f64();
    let steps = step - step_start;
    Ok(SolveSummary {
        particles: n,
        steps,
        start_time: t_start,
        end_time: t,
        mean_dt: if steps > 0 {
            (t - t_start) / steps as f64
        } else {
            0.0
        },
        wall_seconds: wall,
        particle_steps_per_second: if wall > 0.0 {
            (steps as f64 * n as f64) / wall
        } else {
            0.0
        },
        written: writer.written,
        bytes_per_particle: stepper.memory_bytes() as f64 / n.max(1) as f64,
        wall_crossings: stepper.wall_crossings(),
        pressure_solver: stepper.solver_stats(),
        restarted,
    })
}
