//! The force pass of both steppers, over the neighbour lists the density pass built: pressure
//! (WCSPH's; DFSPH applies its own in the solves), viscosity, surface tension, gravity and the
//! boundary terms, with the loads on the solids.

use super::boundary::particles_akinci2012::BoundaryParticles;
use super::boundary::penalty::Penalty;
use super::boundary::{self, Boundary};
use super::fluid_system::FluidSystem;
use super::load_sums::{counted, LoadRun};
use super::pressure_force::becker2007::Becker2007;
use super::pressure_force::{PressureForce, PressureTerm};
use super::pressure_solver::dfsph_bender2017;
use super::surface_tension::{SurfaceSums, SurfaceTension, SurfaceTerm};
use super::viscosity::{Viscosity, ViscosityTerm};
use super::{CHUNK, LOAD_COMPONENTS};
use crate::kernel::KernelSet;
use crate::math::{flat, to_lanes, vec3_lanes, Lanes, Real, Vec3, LANES};
use crate::neighbors::NeighborLists;
use rayon::prelude::*;
use wide::CmpGt;

/// One fluid pair of the force pass, as the methods' pair terms read it.
pub struct Pair {
    /// `x_i − x_j`
    pub x_ij: Vec3,
    /// `|x_ij|²`
    pub r2: Real,
    /// `|x_ij|`, when a term of the pass needs it (else 0: DFSPH's cached pair factors).
    pub r: Real,
    /// `∇W_ij`
    pub grad_w: Vec3,
    /// `v_i`
    pub v_i: Vec3,
    /// `v_j`
    pub v_j: Vec3,
    /// `ρ_i`
    pub rho_i: Real,
    /// `ρ_j`
    pub rho_j: Real,
}

/// Four fluid pairs of the vectorised force pass, lane for lane what [`Pair`] holds.
pub struct LanePair {
    /// `x_i − x_j`
    pub x_ij: [Lanes; 3],
    /// `|x_ij|²`
    pub r2: Lanes,
    /// `∇W_ij`
    pub grad_w: [Lanes; 3],
    /// `v_i` in every lane
    pub v_i: [Lanes; 3],
    /// `v_j`
    pub v_j: [Lanes; 3],
    /// `ρ_i` in every lane
    pub rho_i: Lanes,
    /// `ρ_j`
    pub rho_j: Lanes,
}

/// DFSPH: the solves apply the pressure; the force pass carries its boundary terms to the
/// loads only.
#[derive(Clone, Copy)]
struct Implicit;

impl PressureTerm for Implicit {
    #[inline(always)]
    fn explicit(&self) -> bool {
        false
    }
    #[inline(always)]
    fn pair(&self, _i: (Real, Real), _j: (Real, Real, Real), _grad_w: Vec3) -> Vec3 {
        Vec3::zeros()
    }
    #[inline(always)]
    fn scale(&self, m: Real, _rho_i: Real) -> Real {
        -m
    }
}

impl<K: KernelSet> FluidSystem<K> {
    /// The force pass, monomorphised for the shipped cases' methods (artificial viscosity,
    /// cohesion, WCSPH or DFSPH pressure) and over the method enums (one `match` per call) for
    /// the others: the per-pair tests of the methods' kinds, reloaded from the stack in the
    /// force loop, cost ~30 % of its instructions (callgrind).
    pub(super) fn forces(&mut self, pair_cache: Option<&dfsph_bender2017::Work>) {
        self.mirror_wall_velocities();
        let st = &self.setup;
        let implicit = st.pressure_solver.implicit();
        match (st.viscosity, st.surface_tension) {
            (Viscosity::Artificial(vi), SurfaceTension::Becker2007(sf))
                if !implicit && st.pressure_force == PressureForce::Becker2007 =>
            {
                self.forces_with(vi, sf, Becker2007, pair_cache)
            }
            // the same methods under DFSPH (`cases/damBreak` with `pressureSolver dfsph`)
            (Viscosity::Artificial(vi), SurfaceTension::Becker2007(sf)) if implicit => {
                self.forces_with(vi, sf, Implicit, pair_cache)
            }
            (vi, sf) if implicit => self.forces_with(vi, sf, Implicit, pair_cache),
            (vi, sf) => self.forces_with(vi, sf, st.pressure_force, pair_cache),
        }
    }

    /// [`FluidSystem::forces`] for viscosity `visc`, surface tension `sten` and pressure `pm`;
    /// all three vectorised ([`ViscosityTerm::LANES`], …) take the four-pairs-at-a-time loop.
    fn forces_with<V: ViscosityTerm, S: SurfaceTerm, P: PressureTerm>(
        &mut self,
        visc: V,
        sten: S,
        pm: P,
        pair_cache: Option<&dfsph_bender2017::Work>,
    ) {
        let (k, st) = (&self.k, &self.setup);
        let (nl, bl) = (&self.nl, &self.bl);
        let (x, v, rho, p, pr2) = (
            &self.ps.x,
            &self.ps.v,
            &self.ps.rho,
            &self.ps.p,
            &self.p_over_rho2,
        );
        let m = st.mass;
        let penalty = match st.boundary {
            Boundary::Penalty {
                radius,
                stiffness,
                damping,
                max_acceleration,
                ..
            } => Some(Penalty {
                radius: radius as Real,
                stiffness: stiffness as Real,
                damping: damping as Real,
                max_acceleration: max_acceleration as Real,
            }),
            _ => None,
        };
        let (g, walls) = (st.g, &st.walls);
        let inv_m = 1.0 / m;
        let bnd = self.bnd.as_ref();
        let wall_nu = st.wall_nu;
        let wall_v = self.wall_v.as_slice();
        // the solids whose loads are summed (empty: all of them)
        let load_mask = self.load_mask.as_slice();
        // loads on the solids: per chunk and solid, [pressure force, viscous force, pressure
        // moment, viscous moment] about the origin, integers (load_sums.rs) of the particles
        // the system counts (a decomposed run's rank: its own)
        let n_solids = if st.loads {
            bnd.map_or(0, |b| b.solids())
        } else {
            0
        };
        let stride = (n_solids * LOAD_COMPONENTS).max(1);
        self.load_parts.clear();
        self.load_parts
            .resize(self.acc.len().div_ceil(CHUNK) * stride, 0);
        let region = self.load_region.as_ref();
        self.acc
            .par_chunks_mut(CHUNK)
            .zip(self.load_parts.par_chunks_mut(stride))
            .enumerate()
            .for_each(|(c, (out, loads))| {
                // the methods' choices as constants where the types fix them (here, inside
                // the closure: read through its captures they stayed loads from memory)
                let (visc, sten, pm) = (visc, sten, pm);
                // an implicit solver applies the pressure itself: here its boundary terms enter
                // the loads only (with p_b/ρ_b² = 0, the fluid particle's own κ_i/ρ_i on the wall)
                let explicit_pressure = pm.explicit();
                let pair_cache = if explicit_pressure { None } else { pair_cache };
                // the implicit solves' wall stiffness per sample (empty for WCSPH)
                let kappa_b: &[Real] = pair_cache.map_or(&[], |w| w.wall.kappa_b.as_slice());
                let needs_r = visc.needs_r() || sten.needs_r();
                // the shipped set-up four neighbours at a time (vectorised), the others one
                // pair at a time
                let lanes = V::LANES && S::LANES && P::LANES;
                let mut js = Vec::new();
                for (l, out_l) in out.iter_mut().enumerate() {
                    let i = c * CHUNK + l;
                    let (xi, vi, rhoi, pi) = (x[i], v[i], rho[i], p[i]);
                    let pi_rho2 = pr2[i];
                    let mut a_p = Vec3::zeros();
                    let mut a_v = Vec3::zeros();
                    let mut sums = SurfaceSums::default();
                    let cached = pair_cache.map(|w| (w.pair_factors(nl, i), w.codec));
                    if lanes {
                        nl.decode(i, &mut js);
                        let fluid: FluidArrays = (x, v, rho, pr2);
                        let (a, b, c) =
                            lane_pairs(k, &visc, &sten, &js, fluid, (&xi, &vi, rhoi, pi_rho2));
                        (a_p, a_v, sums.cohesion) = (a, b, c);
                    } else {
                        nl.for_each(i, |n, j| {
                            let xij = xi - x[j];
                            let r2 = xij.norm_squared();
                            if r2 <= 1e-24 {
                                return;
                            }
                            // the implicit solver's pair factors m·grad_scale spare the square
                            // root unless a term needs r itself
                            let (r, gw) = match cached {
                                Some((f, codec)) if !needs_r => {
                                    (0.0, xij * (codec.decode(f[n]) * inv_m))
                                }
                                _ => {
                                    let inv_r = 1.0 / r2.sqrt();
                                    let r = r2 * inv_r;
                                    (r, xij * k.grad_scale(r, inv_r))
                                }
                            };
                            if explicit_pressure {
                                a_p += pm.pair((pi, pi_rho2), (p[j], pr2[j], rho[j]), gw);
                            }
                            let pair = Pair {
                                x_ij: xij,
                                r2,
                                r,
                                grad_w: gw,
                                v_i: vi,
                                v_j: v[j],
                                rho_i: rhoi,
                                rho_j: rho[j],
                            };
                            visc.add_pair(&mut a_v, k, &pair);
                            sten.add_pair(&mut sums, k, &pair, m);
                        });
                    }
                    let mut a = a_p * pm.scale(m, rhoi) + g;
                    a += visc.acceleration(a_v, m, rhoi);
                    a += sten.acceleration(&mut sums, k, m, rhoi);
                    if let Some(b) = bnd {
                        let n_counted = if counted(region, &xi) { n_solids } else { 0 };
                        let consts = (m, wall_nu, n_counted, explicit_pressure);
                        let fluid_i = (xi, vi, rhoi, pi_rho2);
                        let bnd = (b, bl, kappa_b, wall_v, load_mask);
                        boundary_terms(k, bnd, i, fluid_i, consts, &mut a, loads);
                    }
                    *out_l = match &penalty {
                        Some(pen) => pen.acceleration(walls, &xi, &vi, a),
                        None => a,
                    };
                }
            });
    }
}

/// The boundary particles' terms of fluid particle `i` at `(x_i, v_i, ρ_i, p_i/ρ_i²)`, added
/// to its acceleration `a`, and their reactions on the solids, added to `loads` (with
/// `n_solids > 0`; in integer units, `load_sums.rs`): the pressure (WCSPH's wall pressures; under DFSPH, whose solves apply it,
/// the loads only, with the samples' stiffness `kappa_b` of the solves) and the no-slip wall
/// friction of kinematic viscosity `wall_nu`; the loads of the solids `mask` marks only (empty:
/// all).
#[inline(always)]
fn boundary_terms<K: KernelSet>(
    k: &K,
    (b, bl, kappa_b, wall_v, mask): (
        &BoundaryParticles,
        &NeighborLists,
        &[Real],
        &[Vec3],
        &[bool],
    ),
    i: usize,
    (xi, vi, rhoi, pi_rho2): (Vec3, Vec3, Real, Real),
    (m, wall_nu, n_solids, explicit_pressure): (Real, Real, usize, bool),
    a: &mut Vec3,
    loads: &mut [i128],
) {
    let (mut a_b, mut a_w) = (Vec3::zeros(), Vec3::zeros());
    let mut run = LoadRun::<LOAD_COMPONENTS>::new();
    bl.for_each(i, |_, j| {
        let xib = xi - b.x[j];
        let r2 = xib.norm_squared();
        if r2 <= 1e-24 {
            return;
        }
        let inv_r = 1.0 / r2.sqrt();
        let r = r2 * inv_r;
        let gw = xib * k.grad_scale(r, inv_r);
        let fp = if explicit_pressure {
            gw * (b.psi[j] * (pi_rho2 + b.p_over_rho2[j]))
        } else {
            // the implicit solves' wall stiffness, extrapolated from the
            // fluid (wall_pressure_band2018): what they applied, for the loads
            let kb = kappa_b.get(j).copied().unwrap_or(0.0);
            gw * (b.psi[j] * (pi_rho2 + kb / rhoi))
        };
        a_b += fp;
        let mut fv = Vec3::zeros();
        if wall_nu > 0.0 {
            let vb = wall_v.get(j).copied().unwrap_or_else(Vec3::zeros);
            fv = boundary::no_slip_morris1997::pair(b.psi[j], &vi, &vb, k.lap_w(r));
            a_w += fv;
        }
        let owner = b.owner[j] as usize;
        if n_solids > 0 && mask.get(owner).copied().unwrap_or(true) {
            // the reaction on the solid: +m × the fluid's pressure term,
            // −m ν/ρ_i × its viscous term, applied at the sample
            let fp = fp * m;
            let fv = fv * (-m * wall_nu / rhoi);
            let xb = b.x[j];
            let (mp, mv) = (xb.cross(&fp), xb.cross(&fv));
            let mut terms = [0.0f64; LOAD_COMPONENTS];
            for q in 0..3 {
                terms[q] = fp[q] as f64;
                terms[3 + q] = fv[q] as f64;
                terms[6 + q] = mp[q] as f64;
                terms[9 + q] = mv[q] as f64;
            }
            run.add(owner, terms, loads);
        }
    });
    run.flush(loads);
    if explicit_pressure {
        *a -= a_b;
    }
    if wall_nu > 0.0 {
        *a += a_w * (wall_nu / rhoi);
    }
}

/// The fields of up to [`LANES`] neighbours `block` of a particle at `xi`, as lanes: `x_i − x_j`
/// (3), `v_j` (3), `ρ_j`, and `extra_j` (or 0). Padding lanes have `x_ij = 0` (so `r² = 0`,
/// which the pair loops mask) and `ρ_j = 1`. A full block loads each neighbour's position and
/// velocity with one 16-byte load and transposes them ([`vec3_lanes`]): filling the lanes one
/// float at a time through memory cost the force pass ~15 % of its time (the vector loads
/// waited on four scalar stores each).
#[inline(always)]
pub(super) fn gather_block(
    block: &[u32],
    xi: &Vec3,
    x: &[Vec3],
    v: &[Vec3],
    rho: &[Real],
    extra: Option<&[Real]>,
) -> [Lanes; 8] {
    if let [j0, j1, j2, j3] = *block {
        let j = [j0 as usize, j1 as usize, j2 as usize, j3 as usize];
        if j0.max(j1).max(j2).max(j3) as usize + 1 < x.len() {
            // a full block, none the last particle: transposed loads (`vec3_lanes`)
            let [xx, xy, xz] = vec3_lanes(flat(x), j);
            let [vx, vy, vz] = vec3_lanes(flat(v), j);
            let at = |a: &[Real]| Lanes::from([a[j[0]], a[j[1]], a[j[2]], a[j[3]]]);
            return [
                Lanes::splat(xi.x) - xx,
                Lanes::splat(xi.y) - xy,
                Lanes::splat(xi.z) - xz,
                vx,
                vy,
                vz,
                at(rho),
                extra.map_or(Lanes::ZERO, at),
            ];
        }
    }
    let mut f = [[0.0 as Real; LANES]; 8];
    f[6] = [1.0; LANES];
    for (q, &j) in block.iter().enumerate() {
        let j = j as usize;
        let (xj, vj) = (x[j], v[j]);
        f[0][q] = xi.x - xj.x;
        f[1][q] = xi.y - xj.y;
        f[2][q] = xi.z - xj.z;
        f[3][q] = vj.x;
        f[4][q] = vj.y;
        f[5][q] = vj.z;
        f[6][q] = rho[j];
        if let Some(e) = extra {
            f[7][q] = e[j];
        }
    }
    to_lanes(f)
}

/// The fluid arrays the vectorised pair loop reads: `x, v, ρ, p/ρ²`.
type FluidArrays<'a> = (&'a [Vec3], &'a [Vec3], &'a [Real], &'a [Real]);

/// The fluid-pair sums of the force pass four neighbours at a time, for the methods with lane
/// forms (the shipped set-up: Becker & Teschner 2007 symmetric pressure, Monaghan 1992
/// artificial viscosity, Becker & Teschner 2007 cohesion): `(Σ ∇W (p_i/ρ_i² + p_j/ρ_j²),
/// viscous sum, cohesion sum)` of particle `(x_i, v_i, ρ_i, p_i/ρ_i²)`.
/// Each lane computes its pair's terms bit for bit as the one-pair-at-a-time code of the other
/// set-ups does; the sums run per lane (neighbours `q`, `q + 4`, …) and the four lanes are
/// added at the end, a fixed order for any thread count (not the order of a scalar loop, so
/// results differ from one by rounding).
#[inline(always)]
fn lane_pairs<K: KernelSet, V: ViscosityTerm, S: SurfaceTerm>(
    k: &K,
    visc: &V,
    sten: &S,
    js: &[u32],
    (x, v, rho, pr2): FluidArrays,
    (xi, vi, rhoi, pi_rho2): (&Vec3, &Vec3, Real, Real),
) -> (Vec3, Vec3, Vec3) {
    let mut acc = [Lanes::ZERO; 9];
    let v_i = [Lanes::splat(vi.x), Lanes::splat(vi.y), Lanes::splat(vi.z)];
    let rho_i = Lanes::splat(rhoi);
    for block in js.chunks(LANES) {
        let [ex, ey, ez, wx, wy, wz, rj, pj] = gather_block(block, xi, x, v, rho, Some(pr2));
        let r2 = ex * ex + ey * ey + ez * ez;
        let inv_r = Lanes::ONE / r2.sqrt();
        let gs = k.grad_scale_lanes(r2 * inv_r, inv_r);
        let (gx, gy, gz) = (ex * gs, ey * gs, ez * gs);
        let s = Lanes::splat(pi_rho2) + pj;
        let pair = LanePair {
            x_ij: [ex, ey, ez],
            r2,
            grad_w: [gx, gy, gz],
            v_i,
            v_j: [wx, wy, wz],
            rho_i,
            rho_j: rj,
        };
        let [vx, vy, vz] = visc.pair_lanes(&pair);
        let [cx, cy, cz] = sten.pair_lanes(k, &pair);
        // coincident particles (and the padding lanes) add nothing
        let real = r2.cmp_gt(Lanes::splat(1e-24));
        let t = [gx * s, gy * s, gz * s, vx, vy, vz, cx, cy, cz];
        for (a, t) in acc.iter_mut().zip(t) {
            *a += real.blend(t, Lanes::ZERO);
        }
    }
    let mut a = [0.0; 9];
    for (a, acc) in a.iter_mut().zip(acc) {
        *a = acc.reduce_add();
    }
    (
        Vec3::new(a[0], a[1], a[2]),
        Vec3::new(a[3], a[4], a[5]),
        Vec3::new(a[6], a[7], a[8]),
    )
}
