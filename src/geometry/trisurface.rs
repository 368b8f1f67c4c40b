//! Closed triangle surfaces (`constant/triSurface/*.stl|obj`, OpenFOAM's place for them) and
//! the inside test that seeds fluid in them and samples them into boundary particles.
//!
//! Inside test: the generalized winding number of Jacobson, Kavan & Sorkine-Hornung (2013),
//! "Robust inside-outside segmentation using generalized winding numbers", ACM TOG 32(4),
//! eq. 3–4: `w(p) = (1/4π) Σ_t Ω_t(p)`, the solid angles of the triangles seen from `p`, each
//! by the formula of Van Oosterom & Strackee (1983), "The solid angle of a plane triangle",
//! IEEE Trans. Biomed. Eng. 30(2): `tan(Ω/2) = a·(b × c) / (|a||b||c| + (a·b)|c| + (b·c)|a| +
//! (c·a)|b|)` with `a, b, c` the corners relative to `p`. `w` is 1 inside a closed, outward-
//! oriented surface and 0 outside, and degrades gracefully near small defects; a point is
//! inside when `w > ½`.
//!
//! Tie rule: a point on the surface is inside, as the boundary of a `type box` is (closed
//! intervals). On a triangle's plane the solid angle is undefined (±2π within the triangle, its
//! sign that of a rounding error: a lattice point on a face once counted inside or outside by
//! chance), so a point whose triple product `a·(b × c)` is exactly zero and that lies in the
//! closed triangle (orientation tests in the plane of the triangle's dominant normal axis) is on
//! the surface. For faces on lattice planes the test is exact: corners and point share the
//! coordinate across the face, so the triple product is exactly 0.
//!
//! Files are read with the `stl_io` (ASCII and binary STL) and `tobj`
//! (OBJ) crates; a surface that is empty, open or non-manifold (an edge not shared by exactly
//! two triangles) is an error naming the file.

use super::signed_distance_baerentzen2005::{Closest, SignedDistance};
use crate::math::{Aabb, Real, Vec3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A surface that cannot be used.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {msg}")]
pub struct SurfaceError {
    /// The file.
    pub path: PathBuf,
    /// What is wrong and what was expected.
    pub msg: String,
}

/// A closed triangle surface, in f64 for the inside test.
#[derive(Debug, Clone)]
pub struct TriSurface {
    /// The file it was read from.
    pub path: PathBuf,
    /// Vertices \[m\].
    pub vertices: Vec<[f64; 3]>,
    /// Triangles (vertex indices, counter-clockwise seen from outside).
    pub triangles: Vec<[u32; 3]>,
    /// Bounding box.
    pub bounds: Aabb,
    /// Closest points and signed distances (Bærentzen & Aanæs 2005).
    sdf: SignedDistance,
}

fn sub(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn norm(a: &[f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// `true` when the origin, in the plane of the triangle with corners `a, b, c` (relative to
/// it), lies inside the triangle or on its edges: the three 2-D orientations (the plane
/// projected along the normal's largest component) share a sign or are zero.
fn origin_in_closed_triangle(a: &[f64; 3], b: &[f64; 3], c: &[f64; 3]) -> bool {
    let n = cross(&sub(b, a), &sub(c, a));
    let k = (0..3)
        .max_by(|&i, &j| n[i].abs().total_cmp(&n[j].abs()))
        .unwrap_or(2);
    let (u, v) = ((k + 1) % 3, (k + 2) % 3);
    let o = |p: &[f64; 3], q: &[f64; 3]| p[u] * q[v] - p[v] * q[u];
    let s = [o(a, b), o(b, c), o(c, a)];
    s.iter().all(|&x| x >= 0.0) || s.iter().all(|&x| x <= 0.0)
}

impl TriSurface {
    /// Reads an STL (ASCII or binary) or OBJ file and checks that it is a closed 2-manifold.
    pub fn read(path: &Path) -> Result<Self, SurfaceError> {
        let err = |msg: String| SurfaceError {
            path: path.to_path_buf(),
            msg,
        };
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        let (vertices, triangles): (Vec<[f64; 3]>, Vec<[usize; 3]>) = match ext.as_str() {
            "stl" => {
                let mut f = std::fs::File::open(path)
                    .map_err(|e| err(format!("cannot open the surface file: {e}")))?;
                let m = stl_io::read_stl(&mut f)
                    .map_err(|e| err(format!("not a readable STL file (ASCII or binary): {e}")))?;
                (
                    m.vertices
                        .iter()
                        .map(|v| [v[0] as f64, v[1] as f64, v[2] as f64])
                        .collect(),
                    m.faces.iter().map(|t| t.vertices).collect(),
                )
            }
            "obj" => {
                let opts = tobj::LoadOptions {
                    triangulate: true,
                    single_index: true,
                    ..Default::default()
                };
                let (models, _) = tobj::load_obj(path, &opts)
                    .map_err(|e| err(format!("not a readable OBJ file: {e}")))?;
                let (mut v, mut t) = (Vec::new(), Vec::new());
                for m in models {
                    let base = v.len();
                    v.extend(
                        m.mesh
                            .positions
                            .chunks_exact(3)
                            .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64]),
                    );
                    t.extend(m.mesh.indices.chunks_exact(3).map(|i| {
                        [
                            base + i[0] as usize,
                            base + i[1] as usize,
                            base + i[2] as usize,
                        ]
                    }));
                }
                (v, t)
            }
            other => {
                return Err(err(format!(
                    "unknown surface format '.{other}'; expected .stl or .obj"
                )))
            }
        };
        Self::new(path, vertices, triangles)
    }

    /// A surface from vertices and triangles: welds vertices with equal coordinates (`-0` is
    /// `0`) and checks it.
    pub fn new(
        path: &Path,
        vertices: Vec<[f64; 3]>,
        triangles: Vec<[usize; 3]>,
    ) -> Result<Self, SurfaceError> {
        let err = |msg: String| SurfaceError {
            path: path.to_path_buf(),
            msg,
        };
        if triangles.is_empty() {
            return Err(err("the surface has no triangle".into()));
        }
        // weld vertices with identical coordinates (STL repeats them per facet)
        let mut id: HashMap<[u64; 3], u32> = HashMap::new();
        let mut verts = Vec::new();
        let mut remap = Vec::with_capacity(vertices.len());
        for v in &vertices {
            if !v.iter().all(|c| c.is_finite()) {
                return Err(err(format!("a vertex is not finite: {v:?}")));
            }
            // by value, not by bit pattern: `-0` and `0` are one coordinate (an exporter
            // that writes `-0` on some facets would otherwise open the surface there)
            let bits = |c: f64| {
                if c == 0.0 {
                    0.0f64.to_bits()
                } else {
                    c.to_bits()
                }
            };
            let key = [bits(v[0]), bits(v[1]), bits(v[2])];
            let k = *id.entry(key).or_insert_with(|| {
                verts.push(*v);
                (verts.len() - 1) as u32
            });
            remap.push(k);
        }
        let mut tris = Vec::with_capacity(triangles.len());
        for t in &triangles {
            if t.iter().any(|&i| i >= remap.len()) {
                return Err(err(format!("a triangle refers to a missing vertex: {t:?}")));
            }
            let t = [remap[t[0]], remap[t[1]], remap[t[2]]];
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                continue; // degenerate: no area, no solid angle
            }
            tris.push(t);
        }
        if tris.is_empty() {
            return Err(err(
                "every triangle of the surface is degenerate (no area)".into()
            ));
        }
        // closed 2-manifold: every edge shared by exactly two triangles, in opposite directions
        let mut edges: HashMap<(u32, u32), (u32, u32)> = HashMap::new();
        for t in &tris {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let e = edges.entry((a.min(b), a.max(b))).or_insert((0, 0));
                if a < b {
                    e.0 += 1;
                } else {
                    e.1 += 1;
                }
            }
        }
        let mut bad: Vec<_> = edges
            .iter()
            .filter(|(_, &(f, r))| f + r != 2 || f != 1)
            .map(|(&(a, b), &(f, r))| (a, b, f + r))
            .collect();
        bad.sort();
        if let Some(&(a, b, n)) = bad.first() {
            let pa = verts[a as usize];
            let pb = verts[b as usize];
            let what = if n == 1 {
                "open (a hole)"
            } else if n == 2 {
                "inconsistently oriented"
            } else {
                "non-manifold"
            };
            return Err(err(format!(
                "the surface must be closed and manifold, but it is {what}: {} edges are not shared by exactly two consistently oriented triangles, e.g. the edge ({} {} {})–({} {} {}) has {n}",
                bad.len(),
                pa[0], pa[1], pa[2], pb[0], pb[1], pb[2]
            )));
        }
        let mut lo = [f64::MAX; 3];
        let mut hi = [f64::MIN; 3];
        for v in &verts {
            for k in 0..3 {
                lo[k] = lo[k].min(v[k]);
                hi[k] = hi[k].max(v[k]);
            }
        }
        let mut s = Self {
            path: path.to_path_buf(),
            vertices: verts,
            triangles: tris,
            bounds: Aabb {
                min: Vec3::new(lo[0] as Real, lo[1] as Real, lo[2] as Real),
                max: Vec3::new(hi[0] as Real, hi[1] as Real, hi[2] as Real),
            },
            sdf: SignedDistance::default(),
        };
        // a closed surface with no volume (all vertices in one plane: a sheet with a front and
        // a back) bounds no solid; its inside test would seed the lattice points on its plane
        let extent = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
        let volume = s.signed_volume();
        if volume.abs() <= 1e-9 * extent.powi(3) {
            return Err(err(format!(
                "the surface encloses no volume ({volume:e} m³ within a bounding box {} × {} × {} m): its vertices lie in one plane, or it is folded flat; a closed surface must bound a solid",
                hi[0] - lo[0],
                hi[1] - lo[1],
                hi[2] - lo[2]
            )));
        }
        // inward-facing triangles give w = −1 inside: flip them once
        if volume < 0.0 {
            for t in &mut s.triangles {
                t.swap(1, 2);
            }
        }
        s.sdf = SignedDistance::new(&s.vertices, &s.triangles);
        Ok(s)
    }

    /// Enclosed volume \[m³\] (divergence theorem), negative for inward-facing triangles.
    pub fn signed_volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let (a, b, c) = (
                    &self.vertices[t[0] as usize],
                    &self.vertices[t[1] as usize],
                    &self.vertices[t[2] as usize],
                );
                dot(a, &cross(b, c)) / 6.0
            })
            .sum()
    }

    /// The generalized winding number at `p`.
    pub fn winding_number(&self, p: &[f64; 3]) -> f64 {
        self.winding(p).0
    }

    /// The generalized winding number at `p`, and whether `p` lies on a triangle (the tie
    /// rule of the module's documentation).
    fn winding(&self, p: &[f64; 3]) -> (f64, bool) {
        let mut sum = 0.0;
        let mut on = false;
        for t in &self.triangles {
            let a = sub(&self.vertices[t[0] as usize], p);
            let b = sub(&self.vertices[t[1] as usize], p);
            let c = sub(&self.vertices[t[2] as usize], p);
            let (la, lb, lc) = (norm(&a), norm(&b), norm(&c));
            let num = dot(&a, &cross(&b, &c));
            if num == 0.0 && !on {
                on = origin_in_closed_triangle(&a, &b, &c);
            }
            let den = la * lb * lc + dot(&a, &b) * lc + dot(&b, &c) * la + dot(&c, &a) * lb;
            sum += 2.0 * num.atan2(den);
        }
        (sum / (4.0 * std::f64::consts::PI), on)
    }

    /// `true` when `x` lies inside the surface (`w > ½`) or on it.
    pub fn contains(&self, x: &Vec3) -> bool {
        let b = &self.bounds;
        if (0..3).any(|k| x[k] < b.min[k] || x[k] > b.max[k]) {
            return false;
        }
        let (w, on) = self.winding(&[x.x as f64, x.y as f64, x.z as f64]);
        on || w > 0.5
    }

    /// The closest point on the surface to `p` \[m\], with the signed distance (negative
    /// inside) and the outward pseudo-normal there (Bærentzen & Aanæs 2005).
    pub fn closest(&self, p: &[f64; 3]) -> Closest {
        self.sdf
            .closest(&self.vertices, &self.triangles, p)
            .expect("a surface has triangles (checked when it was made)")
    }

    /// Signed distance from `x` to the surface \[m\], negative inside.
    pub fn signed_distance(&self, x: &Vec3) -> f64 {
        self.closest(&[x.x as f64, x.y as f64, x.z as f64]).distance
    }
}

/// A closed sphere surface: the icosahedron's faces split in four `level` times, the new
/// vertices pushed onto the sphere (20·4^level triangles, outward counter-clockwise). For tests
/// and test cases that need a curved solid.
pub fn icosphere(centre: [f64; 3], radius: f64, level: u32) -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<[f64; 3]> = vec![
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let mut f: Vec<[usize; 3]> = vec![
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
    for _ in 0..level {
        let mut mid: HashMap<(usize, usize), usize> = HashMap::new();
        let mut next = Vec::with_capacity(4 * f.len());
        for tri in &f {
            let mut m = [0; 3];
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                m[k] = *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                    v.push(std::array::from_fn(|q| 0.5 * (v[a][q] + v[b][q])));
                    v.len() - 1
                });
            }
            next.extend([
                [tri[0], m[0], m[2]],
                [tri[1], m[1], m[0]],
                [tri[2], m[2], m[1]],
                m,
            ]);
        }
        f = next;
    }
    let v = v
        .iter()
        .map(|p| {
            let n = norm(p);
            std::array::from_fn(|q| centre[q] + radius * p[q] / n)
        })
        .collect();
    (v, f)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube(flip: bool) -> Vec<[usize; 3]> {
        // unit cube, outward counter-clockwise faces
        let mut t = vec![
            [0, 2, 1],
            [0, 3, 2],
            [4, 5, 6],
            [4, 6, 7],
            [0, 1, 5],
            [0, 5, 4],
            [1, 2, 6],
            [1, 6, 5],
            [2, 3, 7],
            [2, 7, 6],
            [3, 0, 4],
            [3, 4, 7],
        ];
        if flip {
            for f in &mut t {
                f.swap(1, 2);
            }
        }
        t
    }
    fn cube_vertices() -> Vec<[f64; 3]> {
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 1.0],
            [1.0, 1.0, 1.0],
            [0.0, 1.0, 1.0],
        ]
    }

    #[test]
    fn winding_number_is_one_inside_and_zero_outside_either_orientation() {
        for flip in [false, true] {
            let s = TriSurface::new(Path::new("cube.stl"), cube_vertices(), cube(flip)).unwrap();
            let w_in = s.winding_number(&[0.3, 0.6, 0.5]);
            let w_out = s.winding_number(&[1.4, 0.5, 0.5]);
            println!(
                "flip {flip}: volume {:.6}, w inside {w_in:.9}, outside {w_out:.2e}",
                s.signed_volume()
            );
            assert!((w_in - 1.0).abs() < 1e-9 && w_out.abs() < 1e-9);
            assert!((s.signed_volume() - 1.0).abs() < 1e-12);
            assert!(
                s.contains(&Vec3::new(0.99, 0.01, 0.5)) && !s.contains(&Vec3::new(1.01, 0.5, 0.5))
            );
        }
    }

    #[test]
    fn open_and_empty_surfaces_are_errors_naming_the_file() {
        let mut t = cube(false);
        t.pop();
        let e = TriSurface::new(
            Path::new("constant/triSurface/hull.stl"),
            cube_vertices(),
            t,
        )
        .unwrap_err()
        .to_string();
        println!("{e}");
        assert!(e.contains("constant/triSurface/hull.stl") && e.contains("open"));
        let e = TriSurface::new(Path::new("empty.stl"), vec![], vec![])
            .unwrap_err()
            .to_string();
        assert!(e.contains("empty.stl") && e.contains("no triangle"));
    }
}
