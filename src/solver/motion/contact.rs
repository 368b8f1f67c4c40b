//! Contact of floating bodies with the domain walls, the obstacles (at rest or in prescribed
//! motion) and each other: inelastic impulses with Coulomb friction at the bodies' corners,
//! solved at the velocity level after each step's kick (impulse-based rigid-body contact,
//! Mirtich & Canny 1995, "Impulse-based simulation of rigid bodies", Proc. I3D; iterated over
//! the contacts with accumulated, clamped impulses as in Guendelman, Bridson & Fedkiw 2003,
//! "Nonconvex rigid bodies with stacking", ACM TOG 22(3), sec. 6).
//!
//! * **Contacts.** A body's corners (a box's eight, a mesh's vertices) against every other
//!   solid's surface ([`Walls::for_each_contact_with`]), and the other solids' corners against
//!   the body's surface; each within `margin` of the surface offset by the clearance gives a
//!   contact with the gap `d` from that offset (negative closer) and the unit normal `n` from
//!   the other solid towards the body.
//! * **Clearance.** Solids come to rest one particle spacing apart: the gap of one fluid layer
//!   on the lattice (the samples of both solids and the layer between them at the rest
//!   spacing, so the layer is at rest density). Closer, no particle fits between the samples,
//!   and the last layer is squeezed through a wall (measured, a box of density 1200 landing on
//!   the floor of a 0.08 m deep tank at Δx = 1 cm with no clearance: 387 backstop catches at
//!   the floor in DFSPH during the landing).
//! * **Impulses.** For each contact the normal impulse makes the relative normal velocity at
//!   least `−d/Δt` (for `d ≥ 0`: the step may close the gap but not pass it; inside, `−β d/Δt`
//!   pushes out over 1/β steps, `β` = 0.2, the position drift correction of Baumgarte 1972,
//!   "Stabilization of constraints and integrals of motion in dynamical systems", Comput.
//!   Methods Appl. Mech. Eng. 1), `j = (v_target − v_n)/K`, `K = n·M⁻¹n + (r × n)·I⁻¹(r × n)`
//!   summed over both bodies (M⁻¹, I⁻¹ as the constraints leave them); the friction impulse
//!   opposes the tangential slip, `|j_t| ≤ μ j_n`. The impulses accumulate over
//!   [`ITERATIONS`] sweeps over the contacts in a fixed order, the accumulated normal impulse
//!   clamped at 0 (contacts push, never pull).
//! * What it misses: an edge of one solid across an edge of another with no corner inside
//!   (two boxes crossed edge to edge); a body thinner than the step's travel. A body's boundary
//!   samples exert no force on another solid's samples: only this contact keeps solids apart.

use super::rigid_body::{DMat3, RigidBody, RigidState};
use super::DVec3;
use crate::geometry::Walls;
use crate::math::{Real, Vec3};

/// Sweeps over the contacts per step.
pub const ITERATIONS: usize = 10;

/// The fraction of a penetration removed per step.
const BETA: f64 = 0.2;

/// One contact between floating body `a` and another solid.
#[derive(Debug, Clone, Copy)]
pub struct Contact {
    /// The body (its index in the floating bodies).
    pub a: usize,
    /// The other floating body, or `None`: the domain walls or an obstacle moving by its law
    /// (or at rest) at velocity `vb` at the point.
    pub b: Option<usize>,
    /// The contact point \[m\].
    pub point: DVec3,
    /// Unit normal from the other solid towards body `a`.
    pub n: DVec3,
    /// The gap along `n` \[m\] (negative: inside).
    pub gap: f64,
    /// The other solid's velocity at the point when it is not a floating body [m/s].
    pub vb: DVec3,
}

/// A floating body in the contact solve: its solid index (`k + 1` for obstacle `k`), law and
/// state.
pub struct Float<'a> {
    /// The solid (the samples' owner).
    pub solid: usize,
    /// The body.
    pub body: &'a RigidBody,
    /// Its state (the kick done; the impulses change `v` and `l`).
    pub state: &'a mut RigidState,
}

fn to_real(v: &DVec3) -> Vec3 {
    Vec3::new(v.x as Real, v.y as Real, v.z as Real)
}
fn to_f64(v: &Vec3) -> DVec3 {
    DVec3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// Every contact of the floating bodies where `walls` has every solid now (the floating
/// bodies' poses included), within `margin` \[m\] of the surfaces offset by `clearance` \[m\]:
/// the gaps are measured from `clearance` off the surfaces, where the solids come to rest.
pub fn find(walls: &Walls, bodies: &[Float], margin: Real, clearance: Real) -> Vec<Contact> {
    let mut out = Vec::new();
    let (reach_of, skin) = (margin + clearance, clearance as f64);
    let n_solids = 1 + walls.obstacles.len();
    let floating_of = |s: usize| bodies.iter().position(|f| f.solid == s);
    for (a, fa) in bodies.iter().enumerate() {
        let (body, st) = (fa.body, &*fa.state);
        let world: Vec<DVec3> = body
            .points
            .iter()
            .map(|x| st.rot * (x - body.centre) + st.centre)
            .collect();
        let reach = body
            .points
            .iter()
            .map(|x| (x - body.centre).norm())
            .fold(0.0, f64::max)
            + reach_of as f64;
        for s in (0..n_solids).filter(|&s| s != fa.solid) {
            let other = floating_of(s);
            // a pair of floating bodies once, from the lower index
            if other.is_some_and(|b| b < a) {
                continue;
            }
            // the body's corners against the solid
            for p in &world {
                let x = to_real(p);
                walls.for_each_contact_with(s, &x, reach_of, |d, n| {
                    out.push(Contact {
                        a,
                        b: other,
                        point: *p,
                        n: to_f64(&n),
                        gap: d as f64 - skin,
                        vb: to_f64(&walls.velocity_of(s, &x)),
                    });
                });
            }
            // the obstacle's corners against the body (the domain's lie outside it)
            let Some(k) = s.checked_sub(1) else {
                continue;
            };
            let pose = walls.poses.get(k).copied().flatten();
            for c in walls.obstacles[k].corners() {
                let c = Vec3::new(c[0] as Real, c[1] as Real, c[2] as Real);
                let q = pose.map_or(c, |p| p.to_world(&c));
                let qd = to_f64(&q);
                if (qd - st.centre).norm() > reach {
                    continue;
                }
                walls.for_each_contact_with(fa.solid, &q, reach_of, |d, n| {
                    out.push(Contact {
                        a,
                        b: other,
                        point: qd,
                        n: -to_f64(&n),
                        gap: d as f64 - skin,
                        vb: to_f64(&walls.velocity_of(s, &q)),
                    });
                });
            }
        }
    }
    out
}

/// A body's velocities and inverse masses during the solve.
struct Working {
    v: DVec3,
    w: DVec3,
    centre: DVec3,
    inv_m: DMat3,
    inv_i: DMat3,
    /// Angular impulse about the centre of mass so far.
    h: DVec3,
}

impl Working {
    fn velocity_at(&self, p: &DVec3) -> DVec3 {
        self.v + self.w.cross(&(p - self.centre))
    }
    /// `n·M⁻¹n + (r × n)·I⁻¹(r × n)` at `p` along `n`.
    fn k(&self, p: &DVec3, n: &DVec3) -> f64 {
        let rn = (p - self.centre).cross(n);
        n.dot(&(self.inv_m * n)) + rn.dot(&(self.inv_i * rn))
    }
    fn apply(&mut self, p: &DVec3, j: &DVec3) {
        let rj = (p - self.centre).cross(j);
        self.v += self.inv_m * j;
        self.w += self.inv_i * rj;
        self.h += rj;
    }
}

/// The relative velocity of contact `c`.
fn relative(c: &Contact, w: &[Working]) -> DVec3 {
    let vb = match c.b {
        Some(b) => w[b].velocity_at(&c.point),
        None => c.vb,
    };
    w[c.a].velocity_at(&c.point) - vb
}

/// `K` of contact `c` along `n`, both bodies.
fn k_of(c: &Contact, w: &[Working], n: &DVec3) -> f64 {
    w[c.a].k(&c.point, n) + c.b.map_or(0.0, |b| w[b].k(&c.point, n))
}

/// Impulse `j` on body `a` of contact `c`, `−j` on the other.
fn push(c: &Contact, w: &mut [Working], j: &DVec3) {
    w[c.a].apply(&c.point, j);
    if let Some(b) = c.b {
        w[b].apply(&c.point, &-j);
    }
}

/// Solves the contacts of a step `dt`: the bodies' velocities and angular momenta change by the
/// impulses.
pub fn resolve(bodies: &mut [Float], contacts: &[Contact], dt: f64) {
    if contacts.is_empty() {
        return;
    }
    let mut w: Vec<Working> = bodies
        .iter()
        .map(|f| Working {
            v: f.state.v,
            w: f.body.omega(f.state),
            centre: f.state.centre,
            inv_m: f.body.inverse_mass(),
            inv_i: f.body.inverse_inertia(f.state),
            h: DVec3::zeros(),
        })
        .collect();
    let mu: Vec<f64> = contacts
        .iter()
        .map(|c| {
            let ma = bodies[c.a].body.friction;
            c.b.map_or(ma, |b| (ma * bodies[b].body.friction).sqrt())
        })
        .collect();
    let (mut jn, mut jt) = (
        vec![0.0f64; contacts.len()],
        vec![DVec3::zeros(); contacts.len()],
    );
    for _ in 0..ITERATIONS {
        for (i, c) in contacts.iter().enumerate() {
            let kn = k_of(c, &w, &c.n);
            if kn <= 0.0 {
                continue;
            }
            let target = if c.gap >= 0.0 {
                -c.gap / dt
            } else {
                -BETA * c.gap / dt
            };
            let vn = relative(c, &w).dot(&c.n);
            let new = (jn[i] + (target - vn) / kn).max(0.0);
            let dj = new - jn[i];
            jn[i] = new;
            push(c, &mut w, &(c.n * dj));
            // friction against the slip, within the Coulomb cone of the normal impulse
            let vr = relative(c, &w);
            let slip = vr - c.n * vr.dot(&c.n);
            let s = slip.norm();
            if s <= 1e-12 || mu[i] == 0.0 {
                continue;
            }
            let t = slip / s;
            let kt = k_of(c, &w, &t);
            if kt <= 0.0 {
                continue;
            }
            let mut total = jt[i] - t * (s / kt);
            let cap = mu[i] * jn[i];
            if total.norm() > cap {
                total *= cap / total.norm();
            }
            let d = total - jt[i];
            jt[i] = total;
            push(c, &mut w, &d);
        }
    }
    for (f, w) in bodies.iter_mut().zip(&w) {
        f.state.v = w.v;
        f.state.l += f.body.project_rotation(&w.h);
    }
}
