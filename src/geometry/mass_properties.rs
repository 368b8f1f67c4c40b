//! Mass properties of the solids as given: volume, centroid and the second moment of volume
//! about the centroid, `C = ∫ (x − c)(x − c)ᵀ dV`, exact for a box and for a closed triangle
//! surface (a polyhedron), in double precision. A floating body's inertia tensor about its
//! centre of mass is then `I = ρ (tr C · 1 − C)` (uniform density).
//!
//! A closed, outward-oriented triangle surface is the signed sum of the tetrahedra its
//! triangles span with a reference point `o` (the divergence theorem, as Mirtich 1996, "Fast
//! and accurate computation of polyhedral mass properties", J. Graphics Tools 1(2), reduces the
//! volume integrals to the faces). Each tetrahedron `(o, a, b, c)` (corners relative to `o`)
//! contributes its exact moments (Tonon 2004, "Explicit exact formulas for the 3-D tetrahedron
//! inertia tensor in terms of its vertex coordinates", J. Math. Stat. 1(1), eqs. 2–8, in the
//! covariance form): with `D = a·(b × c)` (six times the signed volume) and `s = a + b + c`,
//!
//! `∫ dV = D/6`, `∫ x dV = D s/24`, `∫ x xᵀ dV = D (a aᵀ + b bᵀ + c cᵀ + s sᵀ)/120`.
//!
//! Triangles seen from `o` from behind count negative, so the sum is the polyhedron's for any
//! `o`; `o` is the centre of the bounding box, which keeps the terms of the size of the body.

use super::trisurface::TriSurface;
use crate::math::Aabb;
use nalgebra::{Matrix3, Vector3};

/// Volume, centroid and second moment of a solid of unit density.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// Volume \[m³\].
    pub volume: f64,
    /// Centroid \[m\].
    pub centroid: Vector3<f64>,
    /// `∫ (x − c)(x − c)ᵀ dV` about the centroid \[m⁵\].
    pub second: Matrix3<f64>,
}

impl MassProperties {
    /// The box `b`: `C = V diag(e²)/12`, `e` its edges.
    pub fn of_box(b: &Aabb) -> Self {
        let e = Vector3::from_fn(|k, _| b.max[k] as f64 - b.min[k] as f64);
        let volume = e.x * e.y * e.z;
        let centroid = Vector3::from_fn(|k, _| 0.5 * (b.min[k] as f64 + b.max[k] as f64));
        Self {
            volume,
            centroid,
            second: Matrix3::from_diagonal(&e.component_mul(&e)) * (volume / 12.0),
        }
    }

    /// The closed surface `m` (its triangles outward, as [`TriSurface`] keeps them).
    pub fn of_mesh(m: &TriSurface) -> Self {
        let o = Vector3::from_fn(|k, _| 0.5 * (m.bounds.min[k] as f64 + m.bounds.max[k] as f64));
        let at = |i: u32| Vector3::from(m.vertices[i as usize]) - o;
        let (mut v, mut first, mut second) = (0.0, Vector3::zeros(), Matrix3::zeros());
        for t in &m.triangles {
            let (a, b, c) = (at(t[0]), at(t[1]), at(t[2]));
            let d = a.dot(&b.cross(&c));
            let s = a + b + c;
            v += d / 6.0;
            first += s * (d / 24.0);
            second +=
                (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose())
                    * (d / 120.0);
        }
        let r = first / v;
        Self {
            volume: v,
            centroid: o + r,
            // the parallel-axis shift from o to the centroid
            second: second - r * r.transpose() * v,
        }
    }

    /// The inertia tensor \[kg m²\] of this solid at `density` \[kg/m³\] about the point `about`
    /// (the centroid, or a centre of mass the case gives): `ρ (tr C' · 1 − C')`, `C'` the
    /// second moment about `about` (parallel axes).
    pub fn inertia(&self, density: f64, about: &Vector3<f64>) -> Matrix3<f64> {
        let r = self.centroid - about;
        let c = self.second + r * r.transpose() * self.volume;
        (Matrix3::identity() * c.trace() - c) * density
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::solids::BOX_TRIANGLES;
    use crate::math::Vec3;

    #[test]
    fn a_box_mesh_has_the_box_s_properties() {
        // an off-origin box as a closed mesh of 12 triangles, against the closed forms
        let (lo, hi) = ([0.1, -0.2, 0.3], [0.4, 0.3, 0.45]);
        let p = |i: usize| {
            [
                if i & 1 == 0 { lo[0] } else { hi[0] },
                if i & 2 == 0 { lo[1] } else { hi[1] },
                if i & 4 == 0 { lo[2] } else { hi[2] },
            ]
        };
        let verts: Vec<[f64; 3]> = (0..8).map(p).collect();
        let tris = BOX_TRIANGLES.map(|t| t.map(|i| i as usize)).to_vec();
        let m = TriSurface::new(std::path::Path::new("box"), verts, tris).unwrap();
        let mesh = MassProperties::of_mesh(&m);
        let b = Aabb {
            min: Vec3::new(lo[0] as f32, lo[1] as f32, lo[2] as f32),
            max: Vec3::new(hi[0] as f32, hi[1] as f32, hi[2] as f32),
        };
        let exact = MassProperties::of_box(&b);
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-30);
        println!("mesh {mesh:?}\nbox {exact:?}");
        // the box from f32 corners: agreement to f32's rounding of the corners
        assert!(rel(mesh.volume, exact.volume) < 1e-6);
        assert!((mesh.centroid - exact.centroid).norm() < 1e-7);
        let i_mesh = mesh.inertia(500.0, &mesh.centroid);
        let i_box = exact.inertia(500.0, &exact.centroid);
        assert!((i_mesh - i_box).norm() < 1e-6 * i_box.norm());
        // off-diagonal terms vanish for the axis-aligned box
        assert!(i_mesh[(0, 1)].abs() < 1e-9 * i_box.norm());
    }
}
