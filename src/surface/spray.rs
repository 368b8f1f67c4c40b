//! Spray: particles with too few neighbours to make a surface of their own.
//!
//! A particle with fewer than `minNeighbours` other particles within the kernel support
//! `kernelRadius` is spray: a lone droplet or a thin chain of them (a particle in a one-layer
//! sheet has ~12 neighbours within 2 Δx, one in a chain ~4, one inside the water ~33). The
//! colour field of such a particle is a small blob below or just above the iso-value, which
//! marching cubes turns into a few distorted triangles; renderers of SPH fluids therefore
//! draw spray separately. The classification by neighbour count, and the default of fewer
//! than 6, follow the spray class of Ihmsen, Akinci, Akinci & Teschner (2012), "Unified
//! spray, foam and bubbles for particle-based fluids", The Visual Computer 28(6–8). The
//! `spray` family of `system/surfaceDict` says what happens to them:
//!
//! * `none`: they are reconstructed with the rest; the `minPieceParticles` filter removes the
//!   pieces they leave that enclose too little volume;
//! * `drop`: they are left out of the reconstruction;
//! * `spheres`: they are left out of the reconstruction, and each is meshed as a closed
//!   icosphere (an icosahedron subdivided `subdivisions` times) whose enclosed volume is the
//!   particle's volume `m/ρ`, after post-processing, so neither the piece filter nor the
//!   smoothing touches them; vertex normals point radially out, the velocity attribute is the
//!   particle's velocity.
//!
//! The neighbour count uses a cell grid of cell `kernelRadius` and runs in parallel over the
//! particles; each count is exact, so the split does not depend on the thread count.

use rayon::prelude::*;

use super::mesh::Mesh;
use crate::math::{Real, Vec3};
use crate::neighbors::CellGrid;
use crate::registry::{param, Default::*, Entry, Family, Method, Range};

/// The `spray` family of `system/surfaceDict`.
pub static FAMILY: Family<Spray, ()> = Family {
    key: "spray",
    default: "none",
    entries: &[NONE, DROP, SPHERES],
};

const MIN_NEIGHBOURS: crate::registry::Param = param(
    "minNeighbours",
    "-",
    Value(6.0),
    Range::Count,
    "a particle with fewer neighbours within kernelRadius is spray",
);

const NONE: Entry<Spray, ()> = Entry {
    method: Method {
        name: "none",
        summary: "spray is reconstructed with the rest of the water (minPieceParticles removes its small pieces)",
        citation: "-",
        params: &[],
    },
    build: |_, _| Ok(Spray::None),
};

const DROP: Entry<Spray, ()> = Entry {
    method: Method {
        name: "drop",
        summary: "particles with fewer than minNeighbours neighbours are left out of the surface",
        citation: "neighbour-count classification: Ihmsen, Akinci, Akinci & Teschner 2012",
        params: &[MIN_NEIGHBOURS],
    },
    build: |p, _| {
        Ok(Spray::Drop {
            min_neighbours: p.get_or("minNeighbours", 6.0) as u32,
        })
    },
};

const SPHERES: Entry<Spray, ()> = Entry {
    method: Method {
        name: "spheres",
        summary: "particles with fewer than minNeighbours neighbours are meshed as closed icospheres of their own volume",
        citation: "neighbour-count classification: Ihmsen, Akinci, Akinci & Teschner 2012",
        params: &[
            MIN_NEIGHBOURS,
            param(
                "subdivisions",
                "-",
                Value(1.0),
                Range::Closed(0.0, 4.0),
                "icosahedron subdivisions: 0 → 20 triangles, 1 → 80, 2 → 320 (whole number)",
            ),
        ],
    },
    build: |p, _| {
        let s = p.get_or("subdivisions", 1.0);
        if s.fract() != 0.0 {
            return Err(crate::registry::ParamError {
                key: "subdivisions",
                message: format!("subdivisions must be a whole number, found {s}"),
            });
        }
        Ok(Spray::Spheres {
            min_neighbours: p.get_or("minNeighbours", 6.0) as u32,
            subdivisions: s as u32,
        })
    },
};

/// What happens to spray particles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spray {
    /// Reconstructed like every other particle.
    None,
    /// Left out.
    Drop {
        /// Fewer neighbours than this within the kernel support → spray.
        min_neighbours: u32,
    },
    /// Left out of the field, meshed as icospheres.
    Spheres {
        /// Fewer neighbours than this within the kernel support → spray.
        min_neighbours: u32,
        /// Icosahedron subdivisions.
        subdivisions: u32,
    },
}

impl Spray {
    /// The neighbour threshold, `None` for [`Spray::None`].
    pub fn min_neighbours(&self) -> Option<u32> {
        match *self {
            Spray::None => None,
            Spray::Drop { min_neighbours } | Spray::Spheres { min_neighbours, .. } => {
                Some(min_neighbours)
            }
        }
    }
}

/// `true` for every particle with fewer than `min_neighbours` others within `radius`.
pub fn classify(x: &[Vec3], radius: Real, min_neighbours: u32) -> Vec<bool> {
    let mut grid = CellGrid::around(x, radius);
    let mut perm = Vec::new();
    grid.sort(x, &mut perm);
    let xs: Vec<Vec3> = perm.iter().map(|&p| x[p as usize]).collect();
    let sorted: Vec<bool> = xs
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let mut n = 0u32;
            grid.for_each_neighbor(&xs, p, radius, |j, _, _| {
                if j != i {
                    n += 1;
                }
            });
            n < min_neighbours
        })
        .collect();
    let mut out = vec![false; x.len()];
    for (k, &p) in perm.iter().enumerate() {
        out[p as usize] = sorted[k];
    }
    out
}

/// A unit icosphere: vertices on the unit sphere, outward counter-clockwise triangles.
pub fn unit_icosphere(subdivisions: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let g = (1.0 + (5.0 as Real).sqrt()) / 2.0;
    let mut v: Vec<Vec3> = [
        (-1.0, g, 0.0),
        (1.0, g, 0.0),
        (-1.0, -g, 0.0),
        (1.0, -g, 0.0),
        (0.0, -1.0, g),
        (0.0, 1.0, g),
        (0.0, -1.0, -g),
        (0.0, 1.0, -g),
        (g, 0.0, -1.0),
        (g, 0.0, 1.0),
        (-g, 0.0, -1.0),
        (-g, 0.0, 1.0),
    ]
    .iter()
    .map(|&(a, b, c)| Vec3::new(a, b, c).normalize())
    .collect();
    let mut t: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut mid = std::collections::BTreeMap::<(u32, u32), u32>::new();
        let mut half = |a: u32, b: u32, v: &mut Vec<Vec3>| -> u32 {
            let key = (a.min(b), a.max(b));
            *mid.entry(key).or_insert_with(|| {
                v.push(((v[a as usize] + v[b as usize]) * 0.5).normalize());
                (v.len() - 1) as u32
            })
        };
        let mut next = Vec::with_capacity(t.len() * 4);
        for &[a, b, c] in &t {
            let ab = half(a, b, &mut v);
            let bc = half(b, c, &mut v);
            let ca = half(c, a, &mut v);
            next.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        t = next;
    }
    (v, t)
}

/// Appends one icosphere per particle `(x_k, volume_k, velocity_k)` to `mesh`, each scaled so
/// that the polyhedron encloses the particle's volume.
pub fn append_spheres(
    mesh: &mut Mesh,
    centres: &[Vec3],
    volumes: &[Real],
    velocities: Option<&[Vec3]>,
    subdivisions: u32,
) {
    if centres.is_empty() {
        return;
    }
    let (uv, ut) = unit_icosphere(subdivisions);
    // enclosed volume of the unit polyhedron, Σ a·(b×c)/6
    let poly: f64 = ut
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| uv[i as usize].cast::<f64>());
            a.dot(&b.cross(&c)) / 6.0
        })
        .sum();
    if mesh.normals.len() != mesh.vertices.len() {
        mesh.fill_missing_normals();
    }
    if velocities.is_some() && mesh.velocity.is_none() {
        mesh.velocity = Some(vec![Vec3::zeros(); mesh.vertices.len()]);
    }
    for (k, (&c, &vol)) in centres.iter().zip(volumes).enumerate() {
        let r = ((vol as f64) / poly).cbrt() as Real;
        let base = mesh.vertices.len() as u32;
        for &u in &uv {
            mesh.vertices.push(c + u * r);
            mesh.normals.push(u);
        }
        if let (Some(mv), Some(v)) = (&mut mesh.velocity, velocities) {
            mv.extend(std::iter::repeat_n(v[k], uv.len()));
        }
        mesh.triangles
            .extend(ut.iter().map(|t| t.map(|i| i + base)));
    }
    if velocities.is_none() {
        if let Some(mv) = &mut mesh.velocity {
            mv.resize(mesh.vertices.len(), Vec3::zeros());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn icospheres_are_closed_and_hold_the_volume() {
        for s in 0..3 {
            let mut m = Mesh::default();
            // near the origin: the vertices are f32, and the divergence sum Σ a·(b×c)/6 loses digits
            // with the distance to it
            append_spheres(&mut m, &[Vec3::new(0.01, 0.02, 0.03)], &[2.0e-6], None, s);
            let t = crate::surface::topology(&m);
            println!(
                "subdivisions {s}: {} triangles, volume {:e} (expected 2e-6)",
                m.triangles.len(),
                t.volume
            );
            assert_eq!(m.triangles.len(), 20 * 4usize.pow(s));
            assert!(t.closed && t.manifold && t.oriented);
            assert_eq!(t.euler, 2);
            assert!((t.volume / 2.0e-6 - 1.0).abs() < 1e-4);
        }
    }
}
