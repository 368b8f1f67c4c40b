//! Boundary samples by cut-cell quadrature of the solids on the fluid lattice.
//!
//! What a fluid particle needs from a solid is its share of the kernel sum,
//! `ρ0 ∫_solid W(x − y) dy`: the integral that Koschier & Bender (2017), "Density maps for
//! improved SPH boundary handling", SCA, eq. 7, and Bender, Kugelstadt, Weiler & Koschier
//! (2019), "Volume maps: an implicit boundary representation for SPH", MIG, eq. 9, precompute
//! on a grid. Here it is discretised on the cells of the fluid lattice itself (the cell of
//! lattice point `min + (i + ½) Δx` is the cube of side Δx around it): every cell that
//! intersects a solid (the domain's exterior, a box obstacle, a mesh obstacle) and lies within
//! `layers` spacings of open space gets one sample per solid, at the centroid of that solid's
//! part of the cell, with `ψ_b = m · (volume fraction of the cell)`, `m` the lattice mass. The
//! midpoint rule on the cell's solid part is exact for the cell's volume and first moment, so
//! the solid's volume, and the centre of the load on it, are those of the geometry, at any
//! spacing and off the lattice.
//!
//! * Boxes and the domain's exterior: the intersection of a cell with an axis-aligned box is a
//!   box, so these parts are exact (the exterior's part is the cell less its part inside the
//!   domain; where solids overlap, the earlier solid in the order domain, obstacles keeps the
//!   overlap, by inclusion–exclusion over boxes).
//! * Meshes: the signed distance (`geometry::signed_distance_baerentzen2005`) at a cube's centre
//!   decides a cube lying wholly inside or outside (|d| above its half-diagonal); other cubes
//!   are split in eight, [`MESH_DEPTH`] times, and a last cube of edge `e` is counted as the
//!   fraction `½ − d/e` (exact for a face parallel to the cube's), at its centre.
//!
//! Faces on lattice planes give every cell the fraction 0 or 1 exactly, so such cases keep the
//! samples of the lattice sampling this replaced; face positions within 1e-4 Δx of a lattice
//! plane count as on it (the f32 rounding of `L/Δx`).

use crate::geometry::{Solid, TriSurface};
use crate::math::{Aabb, Real, Vec3};
use rayon::prelude::*;
use std::collections::HashMap;

/// Times a lattice cell cut by a mesh is split in eight (the last cubes are Δx/8 wide). The
/// sphere test in this file fixes the quadrature error this gives.
pub const MESH_DEPTH: u32 = 3;

/// The samples: positions, `ψ_b` and owners (0 the domain walls, `k + 1` obstacle `k`), in
/// lattice order.
#[derive(Debug, Default)]
pub struct Samples {
    /// Positions \[m\].
    pub x: Vec<Vec3>,
    /// `ψ_b` \[kg\].
    pub psi: Vec<Real>,
    /// Solid of each sample.
    pub owner: Vec<u16>,
}

/// A solid in lattice units (the domain's corner at 0, one spacing 1).
enum Region<'a> {
    /// Outside the domain `[0, hi]`.
    Exterior([f64; 3]),
    /// A box obstacle.
    Box(Cube),
    /// A mesh obstacle, its bounds in lattice units and the lattice (corner, spacing) in metres.
    Mesh(&'a TriSurface, Cube, [f64; 3], f64),
}

#[derive(Debug, Clone, Copy)]
struct Cube {
    lo: [f64; 3],
    hi: [f64; 3],
}

impl Cube {
    fn cell(c: [i64; 3]) -> Self {
        let lo = c.map(|v| v as f64);
        Self {
            lo,
            hi: lo.map(|v| v + 1.0),
        }
    }
    fn meet(&self, o: &Cube) -> Option<Cube> {
        let lo: [f64; 3] = std::array::from_fn(|k| self.lo[k].max(o.lo[k]));
        let hi: [f64; 3] = std::array::from_fn(|k| self.hi[k].min(o.hi[k]));
        (0..3).all(|k| hi[k] > lo[k]).then_some(Cube { lo, hi })
    }
    fn within(&self, o: &Cube) -> bool {
        (0..3).all(|k| self.lo[k] >= o.lo[k] && self.hi[k] <= o.hi[k])
    }
    fn vol(&self) -> f64 {
        (0..3).map(|k| self.hi[k] - self.lo[k]).product()
    }
    fn centre(&self) -> [f64; 3] {
        std::array::from_fn(|k| 0.5 * (self.lo[k] + self.hi[k]))
    }
    /// Volume and first moment.
    fn moments(&self) -> (f64, [f64; 3]) {
        let v = self.vol();
        (v, self.centre().map(|c| c * v))
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Cover {
    Empty,
    Full,
    Partial,
}

impl Region<'_> {
    /// How the region covers cube `q`.
    fn cover(&self, q: &Cube) -> Cover {
        match self {
            Region::Exterior(hi) => {
                let d = Cube {
                    lo: [0.0; 3],
                    hi: *hi,
                };
                if q.within(&d) {
                    Cover::Empty
                } else if q.meet(&d).is_none() {
                    Cover::Full
                } else {
                    Cover::Partial
                }
            }
            Region::Box(b) => {
                if q.within(b) {
                    Cover::Full
                } else if q.meet(b).is_none() {
                    Cover::Empty
                } else {
                    Cover::Partial
                }
            }
            Region::Mesh(_, b, _, _) => {
                if q.meet(b).is_none() {
                    return Cover::Empty;
                }
                let r = 0.5
                    * (0..3)
                        .map(|k| (q.hi[k] - q.lo[k]).powi(2))
                        .sum::<f64>()
                        .sqrt();
                let d = self.distance(&q.centre());
                if d < -r {
                    Cover::Full
                } else if d > r {
                    Cover::Empty
                } else {
                    Cover::Partial
                }
            }
        }
    }
    /// Signed distance of a mesh, in spacings (negative inside).
    fn distance(&self, u: &[f64; 3]) -> f64 {
        match self {
            Region::Mesh(m, _, o, dx) => {
                let p = std::array::from_fn(|k| o[k] + u[k] * dx);
                m.closest(&p).distance / dx
            }
            _ => 0.0,
        }
    }
    fn is_mesh(&self) -> bool {
        matches!(self, Region::Mesh(..))
    }
    /// Estimated fraction of a last cube of the mesh quadrature in the region.
    fn leaf_fraction(&self, q: &Cube) -> f64 {
        let v = q.vol();
        match self {
            Region::Exterior(hi) => {
                let d = Cube {
                    lo: [0.0; 3],
                    hi: *hi,
                };
                1.0 - q.meet(&d).map_or(0.0, |c| c.vol()) / v
            }
            Region::Box(b) => q.meet(b).map_or(0.0, |c| c.vol()) / v,
            Region::Mesh(..) => {
                (0.5 - self.distance(&q.centre()) / (q.hi[0] - q.lo[0])).clamp(0.0, 1.0)
            }
        }
    }
}

/// One solid's part of a cell: owner, volume (in cells) and first moment (lattice units).
#[derive(Debug, Clone, Copy)]
struct Part {
    owner: u16,
    vol: f64,
    m: [f64; 3],
}

fn add_part(parts: &mut Vec<Part>, owner: u16, vol: f64, m: [f64; 3]) {
    if let Some(p) = parts.iter_mut().find(|p| p.owner == owner) {
        p.vol += vol;
        (0..3).for_each(|k| p.m[k] += m[k]);
    } else {
        parts.push(Part { owner, vol, m });
    }
}

/// The solid parts of cell `q`, exactly where only boxes (or wholly covering meshes) meet it.
fn cell_parts(regions: &[Region], q: &Cube) -> Vec<Part> {
    let cover: Vec<(usize, Cover)> = regions
        .iter()
        .enumerate()
        .map(|(s, r)| (s, r.cover(q)))
        .filter(|(_, c)| *c != Cover::Empty)
        .collect();
    let mut parts = Vec::new();
    let cut_mesh = cover
        .iter()
        .any(|&(s, c)| c == Cover::Partial && regions[s].is_mesh());
    if cut_mesh || cover.len() > 8 {
        let relevant: Vec<(u16, &Region)> = cover
            .iter()
            .map(|&(s, _)| (s as u16, &regions[s]))
            .collect();
        octree(&relevant, q, MESH_DEPTH, &mut parts);
        return parts;
    }
    // boxes: the exterior's part, then each obstacle's part inside the domain less the
    // earlier obstacles' (inclusion–exclusion over the boxes)
    let inside = match &regions[0] {
        Region::Exterior(hi) => q.meet(&Cube {
            lo: [0.0; 3],
            hi: *hi,
        }),
        _ => Some(*q),
    };
    let (cv, cm) = q.moments();
    let (iv, im) = inside.map_or((0.0, [0.0; 3]), |c| c.moments());
    if cv - iv > 0.0 {
        add_part(
            &mut parts,
            0,
            cv - iv,
            std::array::from_fn(|k| cm[k] - im[k]),
        );
    }
    let Some(inside) = inside else {
        return parts;
    };
    let mut earlier: Vec<Cube> = Vec::new();
    for &(s, c) in cover.iter().filter(|(s, _)| *s > 0) {
        let a = match (&regions[s], c) {
            (Region::Box(b), _) => inside.meet(b),
            (_, Cover::Full) => Some(inside),
            _ => None,
        };
        let Some(a) = a else { continue };
        let others: Vec<Cube> = earlier.iter().filter_map(|e| e.meet(&a)).collect();
        let (mut v, mut m) = (0.0, [0.0; 3]);
        for subset in 0u32..(1 << others.len()) {
            let mut c = Some(a);
            for (j, o) in others.iter().enumerate() {
                if subset & (1 << j) != 0 {
                    c = c.and_then(|c| c.meet(o));
                }
            }
            if let Some(c) = c {
                let sign = if subset.count_ones() % 2 == 0 {
                    1.0
                } else {
                    -1.0
                };
                let (cv, cm) = c.moments();
                v += sign * cv;
                (0..3).for_each(|k| m[k] += sign * cm[k]);
            }
        }
        if v > 0.0 {
            add_part(&mut parts, s as u16, v, m);
        }
        earlier.push(a);
    }
    parts
}

/// The parts of cube `q` among `regions` (the earlier region keeps an overlap), split in eight
/// `depth` more times where a mesh cuts it.
fn octree(regions: &[(u16, &Region)], q: &Cube, depth: u32, parts: &mut Vec<Part>) {
    let mut cut = false;
    for &(s, r) in regions {
        match r.cover(q) {
            Cover::Empty => {}
            Cover::Full if !cut => {
                let (v, m) = q.moments();
                add_part(parts, s, v, m);
                return;
            }
            _ => {
                cut = true;
                break;
            }
        }
    }
    if !cut {
        return;
    }
    if depth == 0 {
        let (v, c) = (q.vol(), q.centre());
        let mut left = 1.0;
        for &(s, r) in regions {
            let f = r.leaf_fraction(q).min(left);
            if f > 0.0 {
                add_part(parts, s, f * v, c.map(|x| x * f * v));
                left -= f;
            }
        }
        return;
    }
    let mid = q.centre();
    for o in 0..8 {
        let pick = |k: usize, lo: bool| {
            if (o >> k) & 1 == 0 {
                if lo {
                    q.lo[k]
                } else {
                    mid[k]
                }
            } else if lo {
                mid[k]
            } else {
                q.hi[k]
            }
        };
        let sub = Cube {
            lo: std::array::from_fn(|k| pick(k, true)),
            hi: std::array::from_fn(|k| pick(k, false)),
        };
        octree(regions, &sub, depth - 1, parts);
    }
}

/// `u` snapped to a whole number within 1e-4.
fn snap(u: f64) -> f64 {
    let r = u.round();
    if (u - r).abs() < 1e-4 {
        r
    } else {
        u
    }
}

const OPEN: u16 = 0;
const MIXED: u16 = u16::MAX;

/// Samples the walls of `domain` and the `obstacles` on the cells of the fluid lattice of
/// spacing `dx`, the cells within `layers` spacings of a cell with open space, each sample's
/// `ψ` the lattice mass `psi` times its volume fraction.
pub fn sample(domain: &Aabb, obstacles: &[Solid], dx: Real, layers: usize, psi: Real) -> Samples {
    let (o, h) = (domain.min.map(|v| v as f64), dx as f64);
    let ext: [f64; 3] =
        std::array::from_fn(|k| crate::geometry::lattice_units(domain.max[k] - domain.min[k], dx));
    let to_units = |b: &Aabb| Cube {
        lo: std::array::from_fn(|k| snap((b.min[k] as f64 - o[k]) / h)),
        hi: std::array::from_fn(|k| snap((b.max[k] as f64 - o[k]) / h)),
    };
    let mut regions = vec![Region::Exterior(ext)];
    for s in obstacles {
        regions.push(match s {
            Solid::Box(b) => Region::Box(to_units(b)),
            Solid::Mesh(m) => Region::Mesh(m, to_units(&m.bounds), [o.x, o.y, o.z], h),
        });
    }
    let l = layers as i64;
    let n: [i64; 3] = ext.map(|e| e.ceil().max(0.0) as i64);
    let dims: [i64; 3] = std::array::from_fn(|k| n[k] + 2 * l);
    let idx = |c: [i64; 3]| ((c[0] + l) + dims[0] * ((c[1] + l) + dims[1] * (c[2] + l))) as usize;
    let cell_of = |f: usize| {
        let f = f as i64;
        [
            f % dims[0] - l,
            (f / dims[0]) % dims[1] - l,
            f / (dims[0] * dims[1]) - l,
        ]
    };
    let interior = |c: [i64; 3]| (0..3).all(|k| c[k] >= 0 && c[k] < n[k]);
    // class of every cell: open, wholly one solid's (1 + owner), or mixed
    let mut class = vec![OPEN; (dims[0] * dims[1] * dims[2]) as usize];
    class.par_iter_mut().enumerate().for_each(|(f, c)| {
        let cell = cell_of(f);
        if !interior(cell) {
            *c = 1;
            return;
        }
        let q = Cube::cell(cell);
        for (s, r) in regions.iter().enumerate() {
            match r.cover(&q) {
                Cover::Empty => {}
                Cover::Full => {
                    *c = 1 + s as u16;
                    return;
                }
                Cover::Partial => {
                    *c = MIXED;
                    return;
                }
            }
        }
    });
    let mixed: Vec<usize> = (0..class.len()).filter(|&f| class[f] == MIXED).collect();
    let parts: Vec<Vec<Part>> = mixed
        .par_iter()
        .map(|&f| cell_parts(&regions, &Cube::cell(cell_of(f))))
        .collect();
    let part_of: HashMap<usize, usize> = mixed.iter().enumerate().map(|(i, &f)| (f, i)).collect();
    // the centroid of each cell's open part, where it has one
    let open_part: Vec<Option<[f64; 3]>> = mixed
        .iter()
        .zip(&parts)
        .map(|(&f, ps)| {
            let centre = Cube::cell(cell_of(f)).centre();
            let v = 1.0 - ps.iter().map(|p| p.vol).sum::<f64>();
            (v > 1e-9).then(|| {
                std::array::from_fn(|q| (centre[q] - ps.iter().map(|p| p.m[q]).sum::<f64>()) / v)
            })
        })
        .collect();
    let open_centre = |c: [i64; 3]| -> Option<[f64; 3]> {
        if !interior(c) {
            return None;
        }
        match class[idx(c)] {
            OPEN => Some(Cube::cell(c).centre()),
            MIXED => open_part[part_of[&idx(c)]],
            _ => None,
        }
    };
    // a sample is kept within `layers` spacings of the centroid of some cell's open part
    // (for whole cells, centre to centre: the lattice rule of whole-cell cases)
    let reach = l + 1;
    let near_open = |c: [i64; 3], u: &[f64; 3]| {
        let r2 = (l * l) as f64 + 1e-9;
        (-reach..=reach).any(|a| {
            (-reach..=reach).any(|b| {
                (-reach..=reach).any(|e| {
                    open_centre([c[0] + a, c[1] + b, c[2] + e])
                        .is_some_and(|oc| (0..3).map(|q| (u[q] - oc[q]).powi(2)).sum::<f64>() <= r2)
                })
            })
        })
    };
    let at = |c: [i64; 3]| {
        domain.min + Vec3::new(c[0] as Real + 0.5, c[1] as Real + 0.5, c[2] as Real + 0.5) * dx
    };
    let mut out = Samples::default();
    for k in -l..n[2] + l {
        for j in -l..n[1] + l {
            for i in -l..n[0] + l {
                let c = [i, j, k];
                let cl = class[idx(c)];
                if cl == OPEN {
                    continue;
                }
                if cl != MIXED {
                    if near_open(c, &Cube::cell(c).centre()) {
                        out.x.push(at(c));
                        out.psi.push(psi);
                        out.owner.push(cl - 1);
                    }
                    continue;
                }
                for p in &parts[part_of[&idx(c)]] {
                    let u = p.m.map(|m| m / p.vol);
                    if p.vol < 1e-6 || !near_open(c, &u) {
                        continue;
                    }
                    let x: [f64; 3] = std::array::from_fn(|q| o[q] + u[q] * h);
                    out.x
                        .push(Vec3::new(x[0] as Real, x[1] as Real, x[2] as Real));
                    out.psi.push(psi * p.vol as Real);
                    out.owner.push(p.owner);
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::trisurface::icosphere;
    use std::path::Path;
    use std::sync::Arc;

    fn aabb(min: [Real; 3], max: [Real; 3]) -> Aabb {
        Aabb {
            min: Vec3::from(min),
            max: Vec3::from(max),
        }
    }

    /// Volume (in cells) and centroid \[m\] of one owner's samples.
    fn volume_and_centre(s: &Samples, owner: u16, m: Real) -> (f64, [f64; 3]) {
        let (mut v, mut c) = (0.0, [0.0; 3]);
        for i in (0..s.x.len()).filter(|&i| s.owner[i] == owner) {
            let w = (s.psi[i] / m) as f64;
            v += w;
            (0..3).for_each(|k| c[k] += w * s.x[i][k] as f64);
        }
        (v, c.map(|x| x / v))
    }

    #[test]
    fn off_lattice_box_and_sphere_have_the_geometrys_volume_and_centroid() {
        // layers deep enough to fill both solids entirely, so the samples' ψ add up to the
        // solid's volume; tolerances fixed first: boxes exact to f32 rounding (1e-5), the mesh
        // quadrature (cubes Δx/8 counted by the plane fraction) within 0.5 % of the volume and
        // 0.02 Δx of the centre
        let dx: Real = 0.01;
        let domain = aabb([0.0; 3], [0.2037, 0.2, 0.2]);
        let bx = aabb([0.0312, 0.0405, 0.0277], [0.0731, 0.0833, 0.0699]);
        let (c, r) = ([0.1413, 0.1271, 0.1088], 0.0337);
        let (v, t) = icosphere(c, r, 4);
        let mesh = Arc::new(TriSurface::new(Path::new("sphere.stl"), v, t).unwrap());
        let solids = [Solid::Box(bx), Solid::Mesh(mesh.clone())];
        let s = sample(&domain, &solids, dx, 12, 1.0);
        let cell = (dx as f64).powi(3);
        let (vb, cb) = volume_and_centre(&s, 1, 1.0);
        let vb_exact: f64 = (0..3)
            .map(|k| (bx.max[k] - bx.min[k]) as f64)
            .product::<f64>()
            / cell;
        println!("box: volume {vb:.6} cells (exact {vb_exact:.6}), centroid {cb:?}");
        assert!((vb / vb_exact - 1.0).abs() < 1e-5);
        for (k, c) in cb.iter().enumerate() {
            let mid = 0.5 * (bx.min[k] + bx.max[k]) as f64;
            assert!((c - mid).abs() < 1e-5 * dx as f64, "box centroid axis {k}");
        }
        let (vs, cs) = volume_and_centre(&s, 2, 1.0);
        let vs_exact = mesh.signed_volume() / cell;
        let off = (0..3).map(|k| (cs[k] - c[k]).powi(2)).sum::<f64>().sqrt() / dx as f64;
        println!(
            "sphere R = {:.2} Δx: volume {vs:.4} cells (mesh {vs_exact:.4}, {:+.3} %), centroid off by {off:.4} Δx",
            r / dx as f64,
            100.0 * (vs / vs_exact - 1.0)
        );
        assert!((vs / vs_exact - 1.0).abs() < 5e-3);
        assert!(off < 0.02);
        // the domain's exterior: the far x face at 20.37 cells, so the cut cells beyond it
        // (away from the other walls) hold 0.63 of a cell, centred at 20.685 cells
        let far: Vec<usize> = (0..s.x.len())
            .filter(|&i| s.owner[i] == 0 && s.x[i].x > 0.2 && s.x[i].x < 0.21)
            .filter(|&i| (1..3).all(|k| s.x[i][k] > 0.0 && s.x[i][k] < 0.2))
            .collect();
        let worst = far
            .iter()
            .map(|&i| ((s.psi[i] - 0.63).abs() / 0.63).max((s.x[i].x - 0.20685).abs() / dx))
            .fold(0.0, Real::max);
        println!(
            "far-wall cut cells: {} samples, ψ/m = 0.63 and x = 20.685 Δx within {worst:.2e}",
            far.len()
        );
        assert!(far.len() == 400 && worst < 1e-4);
    }
}
