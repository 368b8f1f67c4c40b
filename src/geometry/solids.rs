//! The solid shapes and their inside and distance tests: the shapes of fluid blocks (boxes,
//! spheres, closed surfaces), the obstacles (boxes or closed surfaces) with the lattice test
//! that fluid seeding and boundary sampling share, and the walls of a case (the domain box,
//! fluid inside, and the obstacles, fluid outside) with the distances from a particle to them.

use super::trisurface::TriSurface;
use crate::math::{Aabb, Mat3, Real, Vec3};
use std::sync::Arc;

/// Shape of a fluid block.
#[derive(Debug, Clone)]
pub enum Shape {
    /// `type triSurface; file "water.stl";` (in `constant/triSurface/`)
    Mesh(Arc<TriSurface>),
    /// `type box; min (..); max (..);`
    Box(Aabb),
    /// `type sphere; centre (..); radius r;`
    Sphere {
        /// Centre \[m\].
        centre: Vec3,
        /// Radius \[m\].
        radius: Real,
    },
}

impl Shape {
    /// Axis-aligned box holding the shape.
    pub fn bounds(&self) -> Aabb {
        match self {
            Shape::Mesh(m) => m.bounds,
            Shape::Box(b) => *b,
            Shape::Sphere { centre, radius } => Aabb {
                min: centre - Vec3::repeat(*radius),
                max: centre + Vec3::repeat(*radius),
            },
        }
    }
    /// The fraction of its bounding box the shape fills (for the particle estimate).
    pub fn fill_fraction(&self) -> f64 {
        match self {
            Shape::Box(_) => 1.0,
            Shape::Sphere { .. } => std::f64::consts::PI / 6.0,
            Shape::Mesh(m) => {
                let b = m.bounds;
                let v: f64 = (0..3).map(|k| (b.max[k] - b.min[k]) as f64).product();
                if v > 0.0 {
                    (m.signed_volume().abs() / v).clamp(0.0, 1.0)
                } else {
                    0.0
                }
            }
        }
    }
    /// `true` when `x` lies in the shape (on its surface included, for boxes and spheres).
    pub fn contains(&self, x: &Vec3) -> bool {
        match self {
            Shape::Mesh(m) => m.contains(x),
            Shape::Box(b) => b.contains(x),
            Shape::Sphere { centre, radius } => (x - centre).norm_squared() <= radius * radius,
        }
    }
    /// Height of the shape's highest point along `up`.
    pub fn top(&self, up: &Vec3) -> Real {
        match self {
            Shape::Mesh(m) => m
                .vertices
                .iter()
                .map(|v| Vec3::new(v[0] as Real, v[1] as Real, v[2] as Real).dot(up))
                .fold(Real::MIN, Real::max),
            Shape::Box(b) => {
                let corners = [b.min, b.max];
                let mut t = Real::MIN;
                for i in 0..8 {
                    let c = Vec3::new(
                        corners[i & 1].x,
                        corners[(i >> 1) & 1].y,
                        corners[(i >> 2) & 1].z,
                    );
                    t = t.max(c.dot(up));
                }
                t
            }
            Shape::Sphere { centre, radius } => centre.dot(up) + radius,
        }
    }
}

/// `true` when `x` lies in the box obstacle `o` (its faces included).
#[inline]
pub fn in_obstacle(x: &Vec3, o: &Aabb) -> bool {
    o.contains(x)
}

/// The number of lattice cells of spacing `dx` along a length `len` measured in spacings
/// (`len/dx`, in f64 from the f32 inputs), rounded when it lies within 1e-4 of a whole number:
/// 1.61 m / 2 mm is 805 cells, not the 804.99994 that f32 division floors to 804.
pub fn lattice_units(len: Real, dx: Real) -> f64 {
    super::lattice_cells::snap(len as f64 / dx as f64)
}

/// A solid obstacle: a box, or a closed triangle surface (boundary particles only).
#[derive(Debug, Clone)]
pub enum Solid {
    /// An axis-aligned box.
    Box(Aabb),
    /// A closed triangle surface.
    Mesh(Arc<TriSurface>),
}

impl Solid {
    /// The box, for the methods that handle boxes only.
    pub fn as_box(&self) -> Option<&Aabb> {
        match self {
            Solid::Box(b) => Some(b),
            Solid::Mesh(_) => None,
        }
    }
    /// The solid's corners: the box's eight, or the mesh's vertices (the points where a convex
    /// part of it first meets a plane or another solid: the contact points of floating bodies).
    pub fn corners(&self) -> Vec<[f64; 3]> {
        match self {
            Solid::Box(b) => (0..8)
                .map(|i| {
                    let pick = |k: usize| {
                        if i >> k & 1 == 0 {
                            b.min[k] as f64
                        } else {
                            b.max[k] as f64
                        }
                    };
                    [pick(0), pick(1), pick(2)]
                })
                .collect(),
            Solid::Mesh(m) => m.vertices.clone(),
        }
    }
}

/// The twelve triangles of a box over its corners numbered as [`Solid::corners`] numbers
/// them (corner `i` lies at the maximum along axis `k` where bit `k` of `i` is set),
/// counter-clockwise seen from outside, two a face.
pub const BOX_TRIANGLES: [[u32; 3]; 12] = [
    [0, 4, 6],
    [0, 6, 2], // x = min
    [1, 3, 7],
    [1, 7, 5], // x = max
    [0, 1, 5],
    [0, 5, 4], // y = min
    [2, 6, 7],
    [2, 7, 3], // y = max
    [0, 2, 3],
    [0, 3, 1], // z = min
    [4, 5, 7],
    [4, 7, 6], // z = max
];

/// The solid surfaces of a case.
#[derive(Debug, Clone)]
pub struct Walls {
    /// Domain box (fluid inside).
    pub domain: Aabb,
    /// Obstacles (fluid outside), in geometryDict order.
    pub obstacles: Vec<Solid>,
    /// Where each moving obstacle stands now (index: obstacle; empty or `None`: at rest as
    /// given). The solver sets them every step from the motion laws.
    pub poses: Vec<Option<WallPose>>,
}

/// The rigid placement of a moving obstacle: the point `X` of the solid as given lies at
/// `x = R (X − o) + o + d`, and the solid moves there with `v(x) = ḋ + ω × (x − o − d)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallPose {
    /// `R`.
    pub rot: Mat3,
    /// `o` \[m\].
    pub origin: Vec3,
    /// `d` \[m\].
    pub d: Vec3,
    /// `ḋ` [m/s].
    pub v: Vec3,
    /// ω [rad/s].
    pub omega: Vec3,
}

impl WallPose {
    /// The point of the solid as given that lies at `x`.
    #[inline(always)]
    pub fn to_body(&self, x: &Vec3) -> Vec3 {
        self.rot.tr_mul(&(x - self.origin - self.d)) + self.origin
    }
    /// The solid's velocity at `x`.
    #[inline(always)]
    pub fn velocity_at(&self, x: &Vec3) -> Vec3 {
        self.v + self.omega.cross(&(x - self.origin - self.d))
    }
    /// Where the point `x0` of the solid as given lies now.
    #[inline(always)]
    pub fn to_world(&self, x0: &Vec3) -> Vec3 {
        self.rot * (x0 - self.origin) + self.origin + self.d
    }
}

impl Walls {
    /// Calls `f(d, n)` for every surface closer than `cutoff`, with `d` the signed distance
    /// (negative once the particle has crossed into the solid) and `n` the unit normal pointing
    /// into the fluid.
    #[inline(always)]
    pub fn for_each_contact(&self, x: &Vec3, cutoff: Real, mut f: impl FnMut(Real, Vec3)) {
        self.for_each_contact_of(x, cutoff, |_, d, n| f(d, n));
    }

    /// [`Walls::for_each_contact`] with the solid of each surface: `f(s, d, n)`, `s` 0 for the
    /// domain walls and `k + 1` for obstacle `k`. Mesh obstacles are included: the closest point
    /// on the mesh, its signed distance and the direction to it (Bærentzen & Aanæs 2005).
    #[inline(always)]
    pub fn for_each_contact_of(
        &self,
        x: &Vec3,
        cutoff: Real,
        mut f: impl FnMut(usize, Real, Vec3),
    ) {
        for k in 0..3 {
            let d_lo = x[k] - self.domain.min[k];
            if d_lo < cutoff {
                let mut n = Vec3::zeros();
                n[k] = 1.0;
                f(0, d_lo, n);
            }
            let d_hi = self.domain.max[k] - x[k];
            if d_hi < cutoff {
                let mut n = Vec3::zeros();
                n[k] = -1.0;
                f(0, d_hi, n);
            }
        }
        for (s, o) in self.obstacles.iter().enumerate() {
            if let Some(Some(p)) = self.poses.get(s) {
                // a moving solid: the contact in the solid's own frame, the normal turned back
                let xb = p.to_body(x);
                match o {
                    Solid::Box(b) => box_contact(&xb, b, cutoff, |d, n| f(s + 1, d, p.rot * n)),
                    Solid::Mesh(m) => mesh_contact(&xb, m, cutoff, |d, n| f(s + 1, d, p.rot * n)),
                }
                continue;
            }
            match o {
                Solid::Box(b) => box_contact(x, b, cutoff, |d, n| f(s + 1, d, n)),
                Solid::Mesh(m) => mesh_contact(x, m, cutoff, |d, n| f(s + 1, d, n)),
            }
        }
    }

    /// [`Walls::for_each_contact_of`] for the one solid `s` (0 the domain walls, `k + 1` obstacle
    /// `k`, where it stands now): `f(d, n)` for each of its surfaces closer than `cutoff`.
    pub fn for_each_contact_with(
        &self,
        s: usize,
        x: &Vec3,
        cutoff: Real,
        mut f: impl FnMut(Real, Vec3),
    ) {
        let Some(k) = s.checked_sub(1) else {
            for k in 0..3 {
                let mut n = Vec3::zeros();
                n[k] = 1.0;
                if x[k] - self.domain.min[k] < cutoff {
                    f(x[k] - self.domain.min[k], n);
                }
                if self.domain.max[k] - x[k] < cutoff {
                    f(self.domain.max[k] - x[k], -n);
                }
            }
            return;
        };
        let o = &self.obstacles[k];
        match self.poses.get(k) {
            Some(Some(p)) => {
                let xb = p.to_body(x);
                match o {
                    Solid::Box(b) => box_contact(&xb, b, cutoff, |d, n| f(d, p.rot * n)),
                    Solid::Mesh(m) => mesh_contact(&xb, m, cutoff, |d, n| f(d, p.rot * n)),
                }
            }
            _ => match o {
                Solid::Box(b) => box_contact(x, b, cutoff, f),
                Solid::Mesh(m) => mesh_contact(x, m, cutoff, f),
            },
        }
    }

    /// The velocity of solid `s` (0 the domain walls, `k + 1` obstacle `k`) at `x`: zero but for
    /// a moving obstacle.
    #[inline(always)]
    pub fn velocity_of(&self, s: usize, x: &Vec3) -> Vec3 {
        match s.checked_sub(1).and_then(|k| self.poses.get(k)) {
            Some(Some(p)) => p.velocity_at(x),
            _ => Vec3::zeros(),
        }
    }

    /// Distance to the nearer domain wall on each axis, `cutoff` where both are farther.
    #[inline(always)]
    pub fn domain_distances(&self, x: &Vec3, cutoff: Real) -> [Real; 3] {
        let mut d = [cutoff; 3];
        for (k, dk) in d.iter_mut().enumerate() {
            *dk = (x[k] - self.domain.min[k])
                .min(self.domain.max[k] - x[k])
                .min(cutoff);
        }
        d
    }

    /// [`Walls::for_each_contact`] for the box obstacles only (the methods that use it, the
    /// penalty wall weight, handle boxes only).
    #[inline(always)]
    pub fn for_each_obstacle_contact(&self, x: &Vec3, cutoff: Real, mut f: impl FnMut(Real, Vec3)) {
        for o in self.obstacles.iter().filter_map(Solid::as_box) {
            box_contact(x, o, cutoff, &mut f);
        }
    }
}

/// The surface of box `o` if closer to `x` than `cutoff` (always when `x` is inside):
/// `f(d, n)`, the signed distance and the unit normal into the fluid.
#[inline(always)]
fn box_contact(x: &Vec3, o: &Aabb, cutoff: Real, mut f: impl FnMut(Real, Vec3)) {
    let q = x.sup(&o.min).inf(&o.max);
    let diff = x - q;
    let d2 = diff.norm_squared();
    if d2 > 0.0 {
        if d2 < cutoff * cutoff {
            let d = d2.sqrt();
            f(d, diff / d);
        }
    } else {
        // inside the solid: leave through the nearest face
        let mut best = (Real::MAX, Vec3::zeros());
        for k in 0..3 {
            let a = x[k] - o.min[k];
            if a < best.0 {
                let mut n = Vec3::zeros();
                n[k] = -1.0;
                best = (a, n);
            }
            let b = o.max[k] - x[k];
            if b < best.0 {
                let mut n = Vec3::zeros();
                n[k] = 1.0;
                best = (b, n);
            }
        }
        f(-best.0, best.1);
    }
}

/// The surface of mesh `m` if closer to `x` than `cutoff` (always when `x` is inside): the
/// closest point's signed distance and the unit direction from it into the fluid (the
/// pseudo-normal where `x` lies on the surface). A point outside the mesh's box widened by
/// `cutoff` costs one box test.
#[inline(always)]
fn mesh_contact(x: &Vec3, m: &TriSurface, cutoff: Real, mut f: impl FnMut(Real, Vec3)) {
    let (b, c) = (&m.bounds, cutoff.max(0.0));
    if (0..3).any(|k| x[k] < b.min[k] - c || x[k] > b.max[k] + c) {
        return;
    }
    let p = [x.x as f64, x.y as f64, x.z as f64];
    let cl = m.closest(&p);
    if cl.distance >= cutoff as f64 {
        return;
    }
    let away: [f64; 3] = std::array::from_fn(|k| p[k] - cl.point[k]);
    let len = away.iter().map(|a| a * a).sum::<f64>().sqrt();
    let n = if len > 1e-12 {
        let s = cl.distance.signum() / len;
        Vec3::new(
            (away[0] * s) as Real,
            (away[1] * s) as Real,
            (away[2] * s) as Real,
        )
    } else {
        Vec3::new(
            cl.normal[0] as Real,
            cl.normal[1] as Real,
            cl.normal[2] as Real,
        )
    };
    f(cl.distance as Real, n);
}
