//! The fluid's loads on floating bodies and the bodies' step, between the fluid's step and its
//! position update (explicit staggered coupling):
//!
//! * WCSPH: the loads of the step's force pass ([`super::forces`], the same per-sample sums the
//!   `forces` function object writes): `+m` times the fluid's boundary pressure and friction
//!   terms, the exact reaction of what the samples exerted on the fluid for this step.
//! * DFSPH: the wall friction of the force pass, and the pressure impulse the step's two solves
//!   applied through the body's samples, over `Δt` ([`FluidSystem::implicit_wall_loads`], after
//!   the solves, at the positions and with the stiffnesses they used), so again the exact
//!   reaction of this step's fluid momentum change at the body.
//!
//! Then the bodies are kicked, meet their contacts and drift to the step's end
//! ([`super::boundary::moving_solids::MovingSolids::advance_floating`]); the samples are placed
//! there before the fluid particles move (their backstop tests the moved surfaces).

use super::fluid_system::FluidSystem;
use super::load_sums::{self, counted, LoadRun};
use super::{Halo, SolidLoad, CHUNK};
use crate::kernel::KernelSet;
use crate::math::Real;
use crate::solver::motion::DVec3;
use rayon::prelude::*;

/// Numbers per solid in the per-chunk sums of [`FluidSystem::implicit_wall_loads`]: force and
/// moment about the origin.
const COMPONENTS: usize = 6;

/// The pressure loads of the integer sums `fixed` ([`COMPONENTS`] per solid).
fn reactions(fixed: &[i128]) -> Vec<SolidLoad> {
    let f = load_sums::vector;
    fixed
        .chunks_exact(COMPONENTS)
        .map(|v| SolidLoad {
            pressure: f(v, 0),
            pressure_moment: f(v, 1),
            ..SolidLoad::default()
        })
        .collect()
}

fn d(v: &[f64; 3]) -> DVec3 {
    DVec3::new(v[0], v[1], v[2])
}

impl<K: KernelSet> FluidSystem<K> {
    /// The pressure load on every floating body from the implicit solves just done: per fluid
    /// particle `i` and sample `b` of a floating body, `m ψ_b (κ_i/ρ_i + κ_b/ρ_i) ∇W_ib` with
    /// `κ_i` both solves' summed stiffness (`kappa + kappa_v`) and `κ_b` the samples' stiffness
    /// the solves applied (`kappa_b`), into `self.reaction` (index: solid; pressure force and
    /// moment about the origin only). Summed exactly ([`super::load_sums`]) over the particles
    /// the system counts.
    pub(super) fn implicit_wall_loads(&mut self, kappa_b: &[Real]) {
        let (Some(b), Some(m)) = (self.bnd.as_ref(), self.moving.as_ref()) else {
            return;
        };
        let floating = m.floating_solids();
        let ns = b.solids();
        let stride = ns * COMPONENTS;
        let n = self.ps.len();
        let (k, bl, mass) = (&self.k, &self.bl, self.setup.mass);
        let (x, rho, kappa, kappa_v) = (&self.ps.x, &self.ps.rho, &self.ps.kappa, &self.ps.kappa_v);
        let region = self.load_region.as_ref();
        self.reaction_parts.clear();
        self.reaction_parts.resize(n.div_ceil(CHUNK) * stride, 0);
        self.reaction_parts
            .par_chunks_mut(stride)
            .enumerate()
            .for_each(|(c, part)| {
                for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                    if bl.len(i) == 0 || !counted(region, &x[i]) {
                        continue;
                    }
                    let mut run = LoadRun::<COMPONENTS>::new();
                    let (xi, rhoi) = (x[i], rho[i]);
                    let ki = kappa[i] + kappa_v.get(i).copied().unwrap_or(0.0);
                    let pi_rho2 = ki / rhoi;
                    bl.for_each(i, |_, j| {
                        let o = b.owner[j] as usize;
                        if !floating[o] {
                            return;
                        }
                        let xib = xi - b.x[j];
                        let r2 = xib.norm_squared();
                        if r2 <= 1e-24 {
                            return;
                        }
                        let inv_r = 1.0 / r2.sqrt();
                        let gw = xib * k.grad_scale(r2 * inv_r, inv_r);
                        let kb = kappa_b.get(j).copied().unwrap_or(0.0);
                        // as the force pass writes the loads (forces.rs, boundary_terms)
                        let fp = gw * (b.psi[j] * (pi_rho2 + kb / rhoi)) * mass;
                        let mp = b.x[j].cross(&fp);
                        let mut terms = [0.0f64; COMPONENTS];
                        for q in 0..3 {
                            terms[q] = fp[q] as f64;
                            terms[3 + q] = mp[q] as f64;
                        }
                        run.add(o, terms, part);
                    });
                    run.flush(part);
                }
            });
        load_sums::add_parts(&mut self.reaction_fixed, &self.reaction_parts, stride);
        self.reaction = reactions(&self.reaction_fixed);
    }

    /// Steps the floating bodies by `dt` (the step in double precision, as the time adds it) to
    /// the step's end `time` with this step's loads: the force
    /// pass's (`self.loads`), with the pressure part from [`FluidSystem::implicit_wall_loads`]
    /// when `implicit`, over every rank's particles when the system is a subdomain's window
    /// (`halo`). Nothing without floating bodies.
    pub(super) fn advance_bodies(
        &mut self,
        (dt, time): (f64, f64),
        implicit: bool,
        halo: &dyn Halo,
    ) {
        let Some(m) = self.moving.as_mut().filter(|m| m.has_floating()) else {
            return;
        };
        // this rank's sums are of its own particles: the whole fluid's load is their sum
        let (mut fixed, mut reaction_fixed) =
            (self.loads_fixed.clone(), self.reaction_fixed.clone());
        halo.sum_loads(&mut fixed);
        let loads = super::solid_loads(&fixed);
        let reaction = if implicit {
            halo.sum_loads(&mut reaction_fixed);
            reactions(&reaction_fixed)
        } else {
            Vec::new()
        };
        let (loads, reaction) = (&loads, &reaction);
        let load_of = |s: usize| {
            let l = loads.get(s).copied().unwrap_or_default();
            let p = if implicit {
                reaction.get(s).copied().unwrap_or_default()
            } else {
                l
            };
            (
                d(&p.pressure) + d(&l.viscous),
                d(&p.pressure_moment) + d(&l.viscous_moment),
            )
        };
        let g = self.setup.g;
        let g = DVec3::new(g.x as f64, g.y as f64, g.z as f64);
        // contacts within a spacing of the solids' rest distance, one spacing
        let dx = self.setup.spacing;
        m.advance_floating((dt, time), load_of, &self.setup.walls, g, (dx, dx));
    }
}
