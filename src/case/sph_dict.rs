//! `system/sphDict`: resolution and the method of every solver family, each chosen by name
//! through its family in [`crate::registry`] and built by the method's own builder
//! ([`super::methods::select`]).

use super::foam::{Dict, FoamError};
use super::methods::{select, SOLVER_FAMILIES};
use super::physical::Physical;
use super::warning::Warning;
use crate::geometry::Geometry;
use crate::solver::boundary::friction::Friction;
use crate::solver::boundary::Boundary;
use crate::solver::{
    boundary, density_diffusion, eos, integrator, pressure_force, pressure_solver, shifting,
    surface_tension, viscosity,
};
use crate::solver::{MethodContext, Methods};

/// Everything `system/sphDict` selects, resolved.
#[derive(Debug, Clone)]
pub struct SphSettings {
    /// Lattice spacing Δx \[m\] (`particleSpacing`).
    pub spacing: f64,
    /// Support radius h \[m\] = `supportFactor` · Δx.
    pub support: f64,
    /// The methods with their parameters.
    pub methods: Methods,
    /// Name of the particle cloud (`cloudName`, default `water`).
    pub cloud: String,
    /// Values sphDict sets that the chosen methods do not read.
    pub warnings: Vec<Warning>,
}

/// Top-level keys of sphDict besides the family sub-dictionaries.
pub const KEYS: &[&str] = &["FoamFile", "particleSpacing", "supportFactor", "cloudName"];

/// What every reader of a sphDict checks first: its keys (the top-level ones and the
/// families'), then `particleSpacing` \[m\], which must be positive.
pub(super) fn keys_and_spacing(d: &Dict) -> Result<f64, FoamError> {
    let mut keys: Vec<&str> = KEYS.to_vec();
    keys.extend(SOLVER_FAMILIES.iter().map(|f| f.key()));
    d.check_keys(&keys)?;
    let spacing = d.scalar("particleSpacing")?;
    if !(spacing > 0.0 && spacing.is_finite()) {
        return Err(d.error_at(
            "particleSpacing",
            format!(
                "particleSpacing must be positive, found {}",
                crate::case::time_name::echo(spacing)
            ),
        ));
    }
    // the solver holds positions in single precision
    if !(1e-30..=1e30).contains(&spacing) {
        return Err(d.error_at(
            "particleSpacing",
            format!(
                "particleSpacing {} m is out of range: expected 1e-30 to 1e30 m (single precision); is the geometry in the right unit?",
                crate::case::time_name::echo(spacing)
            ),
        ));
    }
    Ok(spacing)
}

impl SphSettings {
    /// Reads sphDict; derived defaults use the physical properties and the geometry.
    pub fn from_dict(d: &Dict, phys: &Physical, geom: &Geometry) -> Result<Self, FoamError> {
        let spacing = keys_and_spacing(d)?;
        let factor = d.scalar_or("supportFactor", 2.0)?;
        if !(1.0..=5.0).contains(&factor) {
            return Err(d.error_at(
                "supportFactor",
                format!("supportFactor (h/Δx) must lie in [1, 5], found {factor}"),
            ));
        }
        let support = factor * spacing;
        let ctx = MethodContext {
            spacing,
            support,
            g: phys.g_norm(),
            fluid_height: geom.fluid_height(phys.g) as f64,
            nu: phys.nu,
            sigma: phys.sigma,
        };
        let mut warnings = Vec::new();
        let w = &mut warnings;
        let methods = Methods {
            kernel: select(d, &crate::kernel::FAMILY, &(), w)?,
            eos: select(d, &eos::FAMILY, &ctx, w)?,
            density: select(d, &density_diffusion::FAMILY, &ctx, w)?,
            pressure_force: select(d, &pressure_force::FAMILY, &ctx, w)?,
            viscosity: select(d, &viscosity::FAMILY, &ctx, w)?,
            surface_tension: select(d, &surface_tension::FAMILY, &ctx, w)?,
            boundary: select(d, &boundary::FAMILY, &ctx, w)?,
            friction: select(d, &boundary::friction::FAMILY, &ctx, w)?,
            integrator: select(d, &integrator::FAMILY, &ctx, w)?,
            pressure_solver: select(d, &pressure_solver::FAMILY, &ctx, w)?,
            shifting: select(d, &shifting::FAMILY, &ctx, w)?,
            settling: select(d, &crate::solver::settling::FAMILY, &ctx, w)?,
        };
        if methods.pressure_solver.implicit() {
            // the implicit solver sets the velocities itself and its step is long: a stiff
            // penalty spring would limit the step, and the explicit update does not apply
            let clash = if matches!(methods.boundary, Boundary::Penalty { .. }) {
                Some((boundary::FAMILY.key, "boundary penalty is a stiff spring that would limit the implicit solver's step; use akinci2012, elastic or inelastic with pressureSolver dfsph"))
            } else if methods.integrator == integrator::Integrator::ExplicitEuler {
                Some((integrator::FAMILY.key, "pressureSolver dfsph integrates with symplectic Euler (velocity first); use timeIntegration symplecticEuler"))
            } else {
                None
            };
            if let Some((key, msg)) = clash {
                return Err(d.subdict_opt(key).unwrap_or(d).error_at(
                    if d.subdict_opt(key).is_some() {
                        "type"
                    } else {
                        key
                    },
                    msg,
                ));
            }
        }
        if !matches!(methods.boundary, Boundary::Particles { .. }) {
            // methods that act through the boundary particles
            for (needs, key, why) in [
                (
                    matches!(methods.friction, Friction::NoSlip { .. }),
                    boundary::friction::FAMILY.key,
                    "wallFriction noSlip acts through boundary particles: it needs boundary akinci2012",
                ),
                (
                    methods.shifting.active(),
                    shifting::FAMILY.key,
                    "particleShifting counts the walls through their boundary particles (without them it would draw the particles into the walls): it needs boundary akinci2012",
                ),
            ] {
                if needs {
                    return Err(match d.subdict_opt(key) {
                        Some(sub) => sub.error_at("type", why),
                        None => d.error_at(key, why),
                    });
                }
            }
        }
        if matches!(methods.shifting, shifting::Shifting::Sun2017(_))
            && !methods.pressure_solver.implicit()
        {
            if let Some(e) = d.get(shifting::FAMILY.key) {
                // measured (docs/methods.md): continuity density does not follow the shift
                warnings.push(Warning::remark(format!(
                    "{}: particleShifting sun2017 is not validated with pressureSolver wcsph: in the resting column a particle rose 9.9 spacings above the surface (docs/methods.md); use it with dfsph",
                    e.pos
                )));
            }
        }
        if methods.pressure_solver.implicit() {
            // the implicit solver corrects the velocities with its own stiffness from the
            // summed density (Bender & Koschier 2017): these families do not act
            for (key, why) in [
                (
                    density_diffusion::FAMILY.key,
                    "pressureSolver dfsph uses summation density",
                ),
                (
                    pressure_force::FAMILY.key,
                    "pressureSolver dfsph applies its own pressure impulse",
                ),
            ] {
                if let Some(e) = d.get(key) {
                    let inert = key != density_diffusion::FAMILY.key
                        || methods.density != density_diffusion::DensityDiffusion::None;
                    if inert {
                        warnings.push(Warning::ignored(&e.pos, key, why));
                    }
                }
            }
        }
        Ok(Self {
            spacing,
            support,
            methods,
            cloud: super::names::name_or(d, "cloudName", "water")?,
            warnings,
        })
    }
}
