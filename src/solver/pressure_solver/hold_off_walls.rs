//! Holding expanded particles off the walls: `holdOffWalls` of DFSPH
//! ([`super::dfsph_bender2017`], Bender & Koschier 2015/2017), a rule of ours on top of its
//! divergence-free solver.
//!
//! With summation density a particle of a free surface, a sheet or a splash is expanded
//! (ρ < ρ0), so the constant-density solver (ρ* clamped at ρ0) does not push it back from a
//! wall until it is well past the face; and in the divergence-free solver the expansion of its
//! fluid neighbourhood, `Σ_j m (v_i − v_j)·∇W_ij < 0`, cancels its approach to the wall, the
//! wall part `Σ_b ψ_b (v_i − v_b)·∇W_ib > 0`, in the total. These were the backstop's catches:
//! on `cases/damBreak` under DFSPH to t = 0.6 s, 462, at a median density of 0.95 ρ0.
//!
//! The rule: an expanded particle whose boundary density `Σ_b ψ_b W_ib` exceeds that of a
//! particle [`WALL_GAP`] spacings from a flat wall ([`wall_density_at`]) has the larger of its
//! `Dρ/Dt` and the wall part driven to zero: it may slide along the wall or leave it, not
//! approach it further. Measured (docs/methods.md): that run 462 → 1 catch;
//! `cases/damBreakLobovsky` 288 → 0, Martin & Moyce (DFSPH) 49 → 0; the cost, a submerged mesh
//! sphere's DFSPH buoyancy −2.15 … −2.78 % → −2.04 … −3.54 % of ρ|g|V over five placements
//! (means −2.65 → −3.10 %), which is why it is off by default.

use crate::kernel::KernelSet;
use crate::math::Real;

/// The distance from a wall, in spacings, nearer than which an expanded particle may not
/// approach it further: the rest distance of a lattice particle's centre from a wall.
pub const WALL_GAP: Real = 0.5;

/// The boundary density above which an expanded particle is nearer a wall than [`WALL_GAP`]
/// spacings: [`wall_density_at`] there, for samples of the lattice mass `m`.
pub fn threshold<K: KernelSet>(k: &K, m: Real, dx: Real) -> Real {
    wall_density_at(k, m, dx, WALL_GAP * dx)
}

/// The boundary part of the density, `Σ_b ψ W`, of a fluid particle at distance `d` from a
/// flat wall whose samples fill the lattice of spacing `dx` beyond it (`psi` each, at depths
/// (c − ½) dx, as many layers as the support reaches).
pub fn wall_density_at<K: KernelSet>(k: &K, psi: Real, dx: Real, d: Real) -> Real {
    let h = k.support();
    let n = (h / dx).ceil() as i32 + 1;
    let mut s = 0.0;
    for a in -n..=n {
        for b in -n..=n {
            for c in 1..=n {
                let z = d + (c as Real - 0.5) * dx;
                let r2 = (a * a + b * b) as Real * dx * dx + z * z;
                if r2 < h * h {
                    s += psi * k.w(r2);
                }
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{lattice_mass, CubicSpline};

    #[test]
    fn a_wall_completes_the_lattice_and_its_density_falls_with_distance() {
        // a particle of the first layer, half a spacing from the wall: its fluid half-lattice
        // plus the wall's samples must sum to ρ0 (the lattice mass makes a complete lattice ρ0)
        let dx = 0.01;
        let k = CubicSpline::new(2.0 * dx);
        let m = lattice_mass(&k, dx, 1000.0);
        let n = 3;
        let mut fluid = 0.0;
        for a in -n..=n {
            for b in -n..=n {
                for c in 0..=n {
                    let r2 = ((a * a + b * b + c * c) as Real) * dx * dx;
                    fluid += m * k.w(r2);
                }
            }
        }
        let wall = threshold(&k, m, dx);
        println!(
            "first layer: fluid {fluid:.3} + wall {wall:.3} = {:.3} kg/m³ (expected 1000)",
            fluid + wall
        );
        assert!((fluid + wall - 1000.0).abs() < 1e-3 * 1000.0);
        let (near, far) = (
            wall_density_at(&k, m, dx, 0.25 * dx),
            wall_density_at(&k, m, dx, dx),
        );
        assert!(near > wall && wall > far && far > 0.0);
    }
}
