//! Signed distance to a closed triangle surface: the closest point on the surface, found in a
//! bounding-volume hierarchy over the triangles, with its sign from the angle-weighted
//! pseudo-normal of the feature (face, edge or vertex) the closest point lies on, after
//! Bærentzen & Aanæs (2005), "Signed distance computation using the angle weighted
//! pseudonormal", IEEE TVCG 11(3), 243–253: theorem 1 (for a closed 2-manifold,
//! `(p − c)·n_c > 0` for every `p` outside, where `c` is the closest point and `n_c` the
//! pseudo-normal there), eq. 1 (the vertex pseudo-normal `Σ_t α_t n_t`, the face normals weighted
//! by the incident angles) and the edge pseudo-normal `n_1 + n_2` (the two faces' normals;
//! both are weighted by π).
//!
//! The closest point on one triangle is found by the Voronoi regions of its corners, edges and
//! face (Ericson 2005, "Real-Time Collision Detection", sec. 5.1.5), which also names the
//! feature. The hierarchy splits the triangles at the median centroid along the longest axis
//! of their centroids' box, four triangles a leaf; a query descends nearer child first and
//! skips boxes farther than the best distance so far.

/// Which part of a triangle a closest point lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Feature {
    Face,
    /// Edge `k`: from corner `k` to corner `(k + 1) % 3`.
    Edge(usize),
    /// Corner `k`.
    Vertex(usize),
}

#[derive(Debug, Clone)]
struct Node {
    lo: [f64; 3],
    hi: [f64; 3],
    /// Leaf: the first of `count` entries of `order`; inner node: the left child (the right
    /// one follows it).
    start: u32,
    /// Triangles of a leaf; 0 for an inner node.
    count: u32,
}

/// The closest point on a surface to a query point.
#[derive(Debug, Clone, Copy)]
pub struct Closest {
    /// Signed distance \[m\]: negative inside the surface.
    pub distance: f64,
    /// The closest point on the surface \[m\].
    pub point: [f64; 3],
    /// The pseudo-normal there (unit, outward).
    pub normal: [f64; 3],
}

/// The hierarchy and the pseudo-normals of one closed surface.
#[derive(Debug, Clone, Default)]
pub struct SignedDistance {
    nodes: Vec<Node>,
    order: Vec<u32>,
    /// Unit face normals, one per triangle.
    face_n: Vec<[f64; 3]>,
    /// Edge pseudo-normals, three per triangle (edge k from corner k).
    edge_n: Vec<[[f64; 3]; 3]>,
    /// Vertex pseudo-normals.
    vert_n: Vec<[f64; 3]>,
}

fn sub(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn add(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn scale(a: &[f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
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
fn unit(a: &[f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    if n > 0.0 {
        scale(a, 1.0 / n)
    } else {
        [0.0; 3]
    }
}

/// Closest point to `p` on triangle `a b c` and the feature it lies on (Ericson 2005, 5.1.5).
fn closest_on_triangle(
    p: &[f64; 3],
    a: &[f64; 3],
    b: &[f64; 3],
    c: &[f64; 3],
) -> ([f64; 3], Feature) {
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let (d1, d2) = (dot(&ab, &ap), dot(&ac, &ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return (*a, Feature::Vertex(0));
    }
    let bp = sub(p, b);
    let (d3, d4) = (dot(&ab, &bp), dot(&ac, &bp));
    if d3 >= 0.0 && d4 <= d3 {
        return (*b, Feature::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (add(a, &scale(&ab, v)), Feature::Edge(0));
    }
    let cp = sub(p, c);
    let (d5, d6) = (dot(&ab, &cp), dot(&ac, &cp));
    if d6 >= 0.0 && d5 <= d6 {
        return (*c, Feature::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (add(a, &scale(&ac, w)), Feature::Edge(2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (add(b, &scale(&sub(c, b), w)), Feature::Edge(1));
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    (add(a, &add(&scale(&ab, v), &scale(&ac, w))), Feature::Face)
}

fn box_distance2(p: &[f64; 3], lo: &[f64; 3], hi: &[f64; 3]) -> f64 {
    (0..3)
        .map(|k| {
            let d = (lo[k] - p[k]).max(p[k] - hi[k]).max(0.0);
            d * d
        })
        .sum()
}

impl SignedDistance {
    /// Builds the hierarchy and pseudo-normals of a closed, consistently oriented surface
    /// (outward counter-clockwise triangles).
    pub fn new(vertices: &[[f64; 3]], triangles: &[[u32; 3]]) -> Self {
        let corner = |t: usize, k: usize| &vertices[triangles[t][k] as usize];
        let mut face_n = Vec::with_capacity(triangles.len());
        let mut vert_n = vec![[0.0; 3]; vertices.len()];
        let mut edge_sum: std::collections::HashMap<(u32, u32), [f64; 3]> =
            std::collections::HashMap::new();
        for (t, tri) in triangles.iter().enumerate() {
            let (a, b, c) = (corner(t, 0), corner(t, 1), corner(t, 2));
            let n = unit(&cross(&sub(b, a), &sub(c, a)));
            face_n.push(n);
            for k in 0..3 {
                let (p, q, r) = (corner(t, k), corner(t, (k + 1) % 3), corner(t, (k + 2) % 3));
                let (u, v) = (unit(&sub(q, p)), unit(&sub(r, p)));
                let angle = dot(&u, &v).clamp(-1.0, 1.0).acos();
                let vn = &mut vert_n[tri[k] as usize];
                *vn = add(vn, &scale(&n, angle));
                let (i, j) = (tri[k], tri[(k + 1) % 3]);
                let e = edge_sum.entry((i.min(j), i.max(j))).or_insert([0.0; 3]);
                *e = add(e, &n);
            }
        }
        let vert_n = vert_n.iter().map(unit).collect();
        let edge_n = triangles
            .iter()
            .map(|tri| {
                std::array::from_fn(|k| {
                    let (i, j) = (tri[k], tri[(k + 1) % 3]);
                    unit(&edge_sum[&(i.min(j), i.max(j))])
                })
            })
            .collect();
        let centroid = |t: u32| {
            let t = t as usize;
            scale(
                &add(corner(t, 0), &add(corner(t, 1), corner(t, 2))),
                1.0 / 3.0,
            )
        };
        let mut s = Self {
            nodes: Vec::new(),
            order: (0..triangles.len() as u32).collect(),
            face_n,
            edge_n,
            vert_n,
        };
        s.nodes.push(Node {
            lo: [0.0; 3],
            hi: [0.0; 3],
            start: 0,
            count: 0,
        });
        // iterative build: (node, first, end) ranges of `order`
        let mut todo = vec![(0usize, 0usize, triangles.len())];
        while let Some((ni, a, b)) = todo.pop() {
            let (mut lo, mut hi) = ([f64::MAX; 3], [f64::MIN; 3]);
            let (mut clo, mut chi) = ([f64::MAX; 3], [f64::MIN; 3]);
            for &t in &s.order[a..b] {
                for k in 0..3 {
                    let v = corner(t as usize, k);
                    for q in 0..3 {
                        lo[q] = lo[q].min(v[q]);
                        hi[q] = hi[q].max(v[q]);
                    }
                }
                let c = centroid(t);
                for q in 0..3 {
                    clo[q] = clo[q].min(c[q]);
                    chi[q] = chi[q].max(c[q]);
                }
            }
            s.nodes[ni].lo = lo;
            s.nodes[ni].hi = hi;
            if b - a <= 4 {
                s.nodes[ni].start = a as u32;
                s.nodes[ni].count = (b - a) as u32;
                continue;
            }
            let axis = (0..3)
                .max_by(|&i, &j| (chi[i] - clo[i]).total_cmp(&(chi[j] - clo[j])))
                .unwrap_or(0);
            let mid = (a + b) / 2;
            s.order[a..b].select_nth_unstable_by(mid - a, |&p, &q| {
                centroid(p)[axis].total_cmp(&centroid(q)[axis])
            });
            let left = s.nodes.len();
            for _ in 0..2 {
                s.nodes.push(Node {
                    lo: [0.0; 3],
                    hi: [0.0; 3],
                    start: 0,
                    count: 0,
                });
            }
            s.nodes[ni].start = left as u32;
            todo.push((left, a, mid));
            todo.push((left + 1, mid, b));
        }
        s
    }

    /// The closest point on the surface to `p`, with the signed distance (negative inside) and
    /// the pseudo-normal there; `None` for an empty surface.
    pub fn closest(
        &self,
        vertices: &[[f64; 3]],
        triangles: &[[u32; 3]],
        p: &[f64; 3],
    ) -> Option<Closest> {
        if self.order.is_empty() {
            return None;
        }
        let mut best = (f64::MAX, [0.0; 3], 0usize, Feature::Face);
        let mut stack = vec![0u32];
        while let Some(ni) = stack.pop() {
            let n = &self.nodes[ni as usize];
            if box_distance2(p, &n.lo, &n.hi) >= best.0 {
                continue;
            }
            if n.count > 0 {
                for &t in &self.order[n.start as usize..(n.start + n.count) as usize] {
                    let tri = &triangles[t as usize];
                    let (c, f) = closest_on_triangle(
                        p,
                        &vertices[tri[0] as usize],
                        &vertices[tri[1] as usize],
                        &vertices[tri[2] as usize],
                    );
                    let d = sub(p, &c);
                    let d2 = dot(&d, &d);
                    if d2 < best.0 {
                        best = (d2, c, t as usize, f);
                    }
                }
            } else {
                // nearer child on top of the stack
                let (l, r) = (n.start, n.start + 1);
                let dl = box_distance2(p, &self.nodes[l as usize].lo, &self.nodes[l as usize].hi);
                let dr = box_distance2(p, &self.nodes[r as usize].lo, &self.nodes[r as usize].hi);
                if dl < dr {
                    stack.extend([r, l]);
                } else {
                    stack.extend([l, r]);
                }
            }
        }
        let (d2, c, t, f) = best;
        let normal = match f {
            Feature::Face => self.face_n[t],
            Feature::Edge(k) => self.edge_n[t][k],
            Feature::Vertex(k) => self.vert_n[triangles[t][k] as usize],
        };
        let outside = dot(&sub(p, &c), &normal) >= 0.0;
        let d = d2.sqrt();
        Some(Closest {
            distance: if outside { d } else { -d },
            point: c,
            normal,
        })
    }
}
