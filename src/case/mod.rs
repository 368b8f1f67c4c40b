//! The case directory: the FoamFile dictionary parser and the typed, validated set-up read
//! from `system/controlDict`, `system/sphDict`, `system/geometryDict`,
//! `constant/physicalProperties` and `constant/g`, plus OpenFOAM time-folder naming.
//! Opening a case also runs the size guards of seeding ([`Geometry::check_seeding`],
//! [`Geometry::check_wall_sampling`]), so a spacing far too fine for the blocks or the domain
//! is refused with the estimate before any folder is read or written.

pub mod control;
pub mod decompose;
pub mod foam;
pub mod geometry;
pub mod methods;
pub mod names;
pub mod physical;
mod rigid_body;
pub mod sph_dict;
pub mod surface_dict;
pub mod time_name;
pub mod warning;

use crate::geometry::Walls;
use crate::math::vec3;
use crate::particles::ParticleSet;
use crate::solver::hydrostatic_start::{self, Column};
use crate::solver::Setup;
use foam::FoamError;
use std::path::{Path, PathBuf};

pub use crate::geometry::Geometry;
pub use control::Control;
pub use physical::Physical;
pub use sph_dict::SphSettings;
pub use warning::Warning;

/// Errors while reading a case.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    /// The folder is not a case.
    #[error("{dir}: not a case directory: missing {missing} (expected system/controlDict, system/sphDict, system/geometryDict, constant/physicalProperties, constant/g)")]
    NotACase {
        /// Case folder.
        dir: PathBuf,
        /// The first missing file.
        missing: String,
    },
    /// A dictionary could not be read or is invalid (the message names file:line:col).
    #[error(transparent)]
    Dict(#[from] FoamError),
}

/// A fully read and validated case.
#[derive(Debug, Clone)]
pub struct Case {
    /// Case folder.
    pub dir: PathBuf,
    /// `system/controlDict`
    pub control: Control,
    /// `constant/physicalProperties` + `constant/g`
    pub physical: Physical,
    /// `system/geometryDict`
    pub geometry: Geometry,
    /// `system/sphDict`
    pub sph: SphSettings,
    /// The obstacles in prescribed motion and the floating bodies (`motion` in
    /// system/geometryDict).
    pub motions: Vec<crate::solver::motion::BodyMotion>,
    /// Values the case sets that the chosen methods do not use (printed as warnings: users
    /// compare physical numbers and must know which ones act).
    pub warnings: Vec<Warning>,
}

impl Case {
    /// The solver's set-up: the methods of sphDict with the physical properties, the walls
    /// of geometryDict and the time-step controls of controlDict.
    pub fn solver_setup(&self) -> Setup {
        let mut setup = Setup::new(
            &self.sph.methods,
            self.sph.spacing,
            self.sph.support,
            self.physical.rho0,
            vec3(self.physical.g),
            Walls {
                domain: self.geometry.domain,
                obstacles: self
                    .geometry
                    .obstacles
                    .iter()
                    .map(|(_, b)| b.clone())
                    .collect(),
                poses: Vec::new(),
            },
            self.control.max_co,
            self.control.max_delta_t,
        );
        setup.loads = !self.control.forces.is_empty();
        setup.motions = self.motions.clone();
        setup
    }

    /// The particles of a fresh start: the blocks seeded on the lattice, resting blocks in
    /// their hydrostatic state. Panics when the memory runs out; the binaries use
    /// [`Case::try_initial_particles`].
    pub fn initial_particles(&self, setup: &Setup) -> ParticleSet {
        self.try_initial_particles(setup)
            .unwrap_or_else(|e| panic!("{e}"))
            .0
    }

    /// [`Case::initial_particles`] with the particle arrays allocated fallibly, and per fluid
    /// block the lattice points an obstacle took (no particle there).
    pub fn try_initial_particles(
        &self,
        setup: &Setup,
    ) -> Result<(ParticleSet, Vec<usize>), crate::memory::AllocError> {
        let seeded = self.geometry.try_seed(setup.spacing, setup.rho0)?;
        let (mut ps, block_of) = (seeded.particles, seeded.block_of);
        let cols = self.geometry.columns(self.physical.g);
        let index: Vec<u32> = {
            // block → column index, u32::MAX for blocks without a hydrostatic start
            let mut k = 0u32;
            cols.iter()
                .map(|c| match c {
                    Some(_) => {
                        k += 1;
                        k - 1
                    }
                    None => u32::MAX,
                })
                .collect()
        };
        let columns: Vec<Column> = cols.iter().flatten().copied().collect();
        let column_of: Vec<u32> = block_of.iter().map(|&b| index[b as usize]).collect();
        // only WCSPH's summation density reads the compression from the positions; an
        // implicit solver keeps ρ0 and starts from the hydrostatic stiffness κ = p/ρ
        hydrostatic_start::apply(
            !setup.density.continuity() && !setup.pressure_solver.implicit(),
            &mut ps.x,
            &mut ps.rho,
            &mut ps.p,
            &column_of,
            &columns,
            &setup.g,
            &setup.eos,
        );
        if let Some(pert) = &self.geometry.perturbation {
            for (x, &id) in ps.x.iter_mut().zip(&ps.id) {
                *x += pert.offset(id, setup.spacing);
            }
        }
        Ok((ps, seeded.dropped))
    }

    /// Reads every dictionary of the case in `dir`.
    pub fn open(dir: &Path) -> Result<Self, CaseError> {
        Self::open_with(dir, None)
    }

    /// Reads the case, with `sph_dict` (relative to the case, as OpenFOAM's `-dict`) in place
    /// of `system/sphDict` when given.
    pub fn open_with(dir: &Path, sph_dict: Option<&Path>) -> Result<Self, CaseError> {
        let sph_path = sph_dict.map_or_else(|| dir.join("system/sphDict"), |p| dir.join(p));
        check_case_files(dir, &sph_path)?;
        let control_dict = foam::read_file(&dir.join("system/controlDict"))?;
        let control = Control::from_dict(&control_dict)?;
        let props = foam::read_file(&dir.join("constant/physicalProperties"))?;
        let g_dict = foam::read_file(&dir.join("constant/g"))?;
        let physical = Physical::from_dicts(&props, &g_dict)?;
        let geometry_dict = foam::read_file(&dir.join("system/geometryDict"))?;
        let geometry = Geometry::from_dict(&geometry_dict, dir)?;
        let sph_dict = foam::read_file(&sph_path)?;
        let sph = SphSettings::from_dict(&sph_dict, &physical, &geometry)?;
        // the size guard runs here, before any folder is read or written: seeding at a far too
        // fine spacing would otherwise run until memory is exhausted
        geometry
            .check_seeding(sph.spacing as crate::math::Real)
            .map_err(|msg| sph_dict.error_at("particleSpacing", msg))?;
        if let crate::solver::boundary::Boundary::Particles { layers } = &sph.methods.boundary {
            geometry
                .check_wall_sampling(sph.spacing as crate::math::Real, *layers)
                .map_err(|msg| sph_dict.error_at("boundary", msg))?;
        }
        let particles = matches!(
            sph.methods.boundary,
            crate::solver::boundary::Boundary::Particles { .. }
        );
        // mesh obstacles are sampled into boundary particles: the other walls handle boxes only
        if let Some((name, _)) = geometry
            .obstacles
            .iter()
            .find(|(_, o)| matches!(o, crate::geometry::Solid::Mesh(_)))
        {
            if !particles {
                return Err(sph_dict
                    .error_at(
                        "boundary",
                        format!("the triSurface obstacle '{name}' of system/geometryDict needs boundary akinci2012 (the other boundary methods handle boxes only)"),
                    )
                    .into());
            }
        }
        let motions = geometry::read_motions(&geometry_dict, &geometry, dir)?;
        if let (Some(m), false) = (motions.first(), particles) {
            let od = geometry_dict.subdict("obstacles")?.subdict(&m.name)?;
            return Err(od
                .error_at(
                    "motion",
                    format!("the moving obstacle '{}' needs boundary akinci2012 in system/sphDict (the other boundary methods hold solids at rest)", m.name),
                )
                .into());
        }
        if sph.methods.settling.active() {
            // the stage holds time at startTime: water at rest among solids at rest only
            let key = crate::solver::settling::FAMILY.key;
            let at = sph_dict.subdict_opt(key);
            let refuse = |why: String| match at {
                Some(sub) => sub.error_at("type", why),
                None => sph_dict.error_at(key, why),
            };
            if let Some(m) = motions.first() {
                return Err(refuse(format!("settling relaxes water among solids at rest, but obstacle '{}' has a motion in system/geometryDict; use settling none", m.name)).into());
            }
            if let Some(b) = geometry
                .fluid
                .iter()
                .find(|b| b.velocity != crate::math::Vec3::zeros())
            {
                return Err(refuse(format!("settling relaxes water at rest, but fluid block '{}' starts moving (velocity in system/geometryDict); use settling none", b.name)).into());
            }
        }
        // forces function objects name solids of geometryDict and need boundary particles
        for fo in &control.forces {
            let at = control_dict.subdict("functions")?.subdict(&fo.name)?;
            let mut valid: Vec<&str> = vec!["walls"];
            valid.extend(geometry.obstacles.iter().map(|(n, _)| n.as_str()));
            if let Some(bad) = fo.patches.iter().find(|p| !valid.contains(&p.as_str())) {
                return Err(at
                    .error_at(
                        "patches",
                        format!(
                            "unknown patch '{bad}'; valid: {} (walls = the domain walls, the others obstacles of system/geometryDict)",
                            valid.join(", ")
                        ),
                    )
                    .into());
            }
            if !particles {
                return Err(at
                    .error_at(
                        "type",
                        "forces are summed on boundary particles: they need boundary akinci2012 in system/sphDict",
                    )
                    .into());
            }
        }
        let mut warnings: Vec<Warning> =
            [&control_dict, &props, &g_dict, &geometry_dict, &sph_dict]
                .iter()
                .flat_map(|d| d.warnings().iter().cloned().map(Warning::remark))
                .collect();
        warnings.extend(sph.warnings.iter().cloned());
        warnings.extend(unused_values(&props, &physical, &sph));
        Ok(Self {
            dir: dir.to_path_buf(),
            control,
            physical,
            geometry,
            sph,
            motions,
            warnings,
        })
    }
}

/// Refuses a folder that lacks one of the case's files (`sph_path`, the sphDict in use, first).
fn check_case_files(dir: &Path, sph_path: &Path) -> Result<(), CaseError> {
    if !sph_path.is_file() {
        return Err(CaseError::NotACase {
            dir: dir.to_path_buf(),
            missing: sph_path.display().to_string(),
        });
    }
    for f in [
        "system/controlDict",
        "system/geometryDict",
        "constant/physicalProperties",
        "constant/g",
    ] {
        if !dir.join(f).is_file() {
            return Err(CaseError::NotACase {
                dir: dir.to_path_buf(),
                missing: f.to_string(),
            });
        }
    }
    Ok(())
}

/// What a reader of a case's time folders needs of the case (`sph-surface`): the cloud, the
/// particle spacing and the rest density. Read from `system/sphDict` and
/// `constant/physicalProperties` (with `constant/g`) alone, without the geometry, the methods,
/// the seeding guards or the solver's validation, so a case whose run is over can be
/// post-processed whatever its solver settings say now.
#[derive(Debug, Clone)]
pub struct CaseInfo {
    /// Case folder.
    pub dir: PathBuf,
    /// Name of the particle cloud (`cloudName`, default `water`).
    pub cloud: String,
    /// Lattice spacing Δx \[m\] (`particleSpacing`).
    pub spacing: f64,
    /// Rest density ρ0 [kg/m³] (`rho`).
    pub rho0: f64,
}

impl CaseInfo {
    /// Reads the case in `dir` as far as [`CaseInfo`] needs. A folder that is not a case is
    /// refused as [`Case::open`] refuses it; the keys of sphDict are checked, its methods are
    /// not read.
    pub fn open(dir: &Path) -> Result<Self, CaseError> {
        let sph_path = dir.join("system/sphDict");
        check_case_files(dir, &sph_path)?;
        let props = foam::read_file(&dir.join("constant/physicalProperties"))?;
        let g_dict = foam::read_file(&dir.join("constant/g"))?;
        let physical = Physical::from_dicts(&props, &g_dict)?;
        let d = foam::read_file(&sph_path)?;
        let spacing = sph_dict::keys_and_spacing(&d)?;
        Ok(Self {
            dir: dir.to_path_buf(),
            cloud: names::name_or(&d, "cloudName", "water")?,
            spacing,
            rho0: physical.rho0,
        })
    }
}

/// The material constants that `constant/physicalProperties` sets but no chosen method reads:
/// `nu` acts through the viscosity methods that take it as their default (they declare it) and
/// `wallFriction noSlip`, `sigma` only through `surfaceTension muller2003`; each method says
/// whether it reads them.
fn unused_values(props: &foam::Dict, phys: &Physical, sph: &SphSettings) -> Vec<Warning> {
    use crate::solver::boundary::friction::Friction;
    use crate::solver::surface_tension::SurfaceTerm;
    use crate::solver::viscosity::Viscosity;
    let m = &sph.methods;
    let viscosity = m.viscosity.unused_nu(phys.nu);
    let friction = match m.friction {
        Friction::Slip => Some("wallFriction slip has no wall viscosity"),
        Friction::NoSlip { nu } if nu != phys.nu => {
            Some("wallFriction noSlip sets its own nu in system/sphDict")
        }
        Friction::NoSlip { .. } => None,
    };
    let nu_acts = viscosity.is_none() || friction.is_none();
    let nu_why = format!(
        "{} and {} (nu acts through viscosity {} or wallFriction noSlip)",
        viscosity.unwrap_or_default(),
        friction.unwrap_or(""),
        Viscosity::nu_readers().join(", ")
    );
    let sigma_why = m.surface_tension.unused_sigma(phys.sigma);
    let sigma_acts = sigma_why.is_none();
    let sigma_why = sigma_why.unwrap_or_default();
    let mut out = Vec::new();
    for (key, acts, why) in [("nu", nu_acts, nu_why), ("sigma", sigma_acts, sigma_why)] {
        if let (false, Some(e)) = (acts, props.get(key)) {
            out.push(Warning::ignored(&e.pos, key, why));
        }
    }
    out
}
