//! Reading a time folder back into a particle state, and checking that the state fits the
//! case it is resumed in.

use super::ff;
use crate::case::foam;
use crate::error::{Error, Result};
use crate::math::Real;
use crate::particles::ParticleSet;
use std::path::Path;

/// What `<time>/uniform/sph` records: the particle spacing \[m\] and mass \[kg\] the state was
/// computed with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UniformSph {
    /// `particleSpacing` \[m\].
    pub spacing: Real,
    /// `particleMass` \[kg\].
    pub mass: Real,
}

/// Reads `<folder>/uniform/sph`; `None` for a folder without it (written before it existed).
pub fn read_uniform_sph(folder: &Path) -> Result<Option<UniformSph>> {
    let path = folder.join("uniform/sph");
    if !path.is_file() {
        return Ok(None);
    }
    let d = foam::read_file(&path)?;
    Ok(Some(UniformSph {
        spacing: d.scalar("particleSpacing")? as Real,
        mass: d.scalar("particleMass")? as Real,
    }))
}

/// Refuses a restart from a folder whose `uniform/sph` records another particle spacing or
/// mass than the case now gives (`spacing`, `mass`: its particles were seeded for other
/// settings, and run with the new mass every density would be wrong). The mass is the lattice
/// mass of the kernel, so a changed `kernel` or `supportFactor` is refused too. Folders without
/// the file (written before it existed) are taken as they are.
pub fn check_state_fits(folder: &Path, spacing: Real, mass: Real) -> Result<()> {
    let Some(UniformSph {
        spacing: dx,
        mass: m,
    }) = read_uniform_sph(folder)?
    else {
        return Ok(());
    };
    let (want_dx, want_m) = (spacing, mass);
    let off = |a: Real, b: Real| (a - b).abs() > 1e-5 * b.abs();
    if off(dx, want_dx) || off(m, want_m) {
        return Err(Error::Restart {
            path: folder.join("uniform/sph"),
            msg: format!(
                "written with particleSpacing {dx} m and particle mass {m:.6e} kg, but the case now gives {want_dx} m and {want_m:.6e} kg (the mass follows particleSpacing, kernel and supportFactor in system/sphDict and rho in constant/physicalProperties): remove the time folders (./Allclean) to seed afresh, or restore the settings to continue"
            ),
        });
    }
    Ok(())
}

/// The scalar field `name` of the cloud folder `lag`, empty when the file is absent; one of
/// another size than the `n` particles is an error.
pub(super) fn read_optional(lag: &Path, name: &str, n: usize) -> Result<Vec<Real>> {
    // `NAME` or, written with writeCompression on, `NAME.gz`
    let Some(f) = ff::find_field(&lag.join(name)) else {
        return Ok(Vec::new());
    };
    let a = ff::read_scalar_field(&f)?;
    if a.len() != n {
        return Err(Error::Restart {
            path: lag.to_path_buf(),
            msg: format!(
                "positions has {n} particles, {name} {}: expected equal sizes",
                a.len()
            ),
        });
    }
    Ok(a)
}

/// Reads the particle state and `(time, step index)` of a time folder.
pub fn read_state(folder: &Path, cloud: &str) -> Result<(ParticleSet, f64, u64)> {
    let ut = foam::read_file(&folder.join("uniform/time"))?;
    let t = ut.scalar("value")?;
    let step = ut.integer_or("index", 0)?.max(0) as u64;
    let lag = folder.join("lagrangian").join(cloud);
    let x = ff::read_positions(&lag.join("positions"))?;
    let v = ff::read_vector_field(&lag.join("U"))?;
    // each field is `NAME` or, written with writeCompression on, `NAME.gz`
    let id = if ff::find_field(&lag.join("origId")).is_some() {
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
    let n = x.len();
    let mut seen = crate::memory::filled(n, false, "the restart's identity check", n)?;
    for &i in &id {
        if (i as usize) >= x.len() || std::mem::replace(&mut seen[i as usize], true) {
            return Err(restart_err(format!(
                "origId is not a permutation of 0..{}: found {i}",
                x.len()
            )));
        }
    }
    // the density is state with continuity density; summation density recomputes it
    let rho = if ff::find_field(&lag.join("rho")).is_some() {
        ff::read_scalar_field(&lag.join("rho"))?
    } else {
        crate::memory::filled(n, 0.0, "the particle arrays", n)?
    };
    if rho.len() != n {
        return Err(restart_err(format!(
            "positions has {n} particles, rho {}: expected equal sizes",
            rho.len()
        )));
    }
    // the implicit solvers' warm start (absent for WCSPH): without it a restart would not be
    // bit for bit
    let (kappa, kappa_v, kappa_prev) = (
        read_optional(&lag, "kappa", n)?,
        read_optional(&lag, "kappaV", n)?,
        read_optional(&lag, "kappaPrev", n)?,
    );
    Ok((
        ParticleSet {
            x,
            v,
            rho,
            p: crate::memory::filled(n, 0.0, "the particle arrays", n)?,
            id,
            kappa,
            kappa_v,
            kappa_prev,
        },
        t,
        step,
    ))
}
