//! The cells of the fluid lattice against the solids: which cells are open, which lie wholly
//! in one solid, and the parts of a cell that solids cut. The fluid seeding
//! ([`super::seeding`]) fills the open cells only, and the boundary sampling
//! (`solver::boundary::sampling_cut_cell`) puts one sample in each solid part (of each octant
//! where meshes alone cut a cell), so the two partition space between them: no cell holds
//! more than its own volume of matter, wherever a face lies relative to the lattice.
//!
//! The cell of lattice point `min + (i + ½) Δx` is the cube of side Δx around it; here
//! everything is in lattice units (the domain's corner at 0, one spacing 1).
//!
//! * Boxes and the domain's exterior: the intersection of a cell with an axis-aligned box is a
//!   box, so these parts are exact (the exterior's part is the cell less its part inside the
//!   domain; where solids overlap, the earlier solid in the order domain, obstacles keeps the
//!   overlap, by inclusion–exclusion over boxes).
//! * Meshes: the signed distance ([`super::signed_distance_baerentzen2005`]) at a cube's
//!   centre decides a cube lying wholly inside or outside (|d| above its half-diagonal); other
//!   cubes are split in eight, [`MESH_DEPTH`] times, and a last cube of edge `e` is counted as
//!   the fraction `½ − d/e` (exact for a face parallel to the cube's), at its centre.
//!
//! Faces on lattice planes give every cell the fraction 0 or 1 exactly; face positions within
//! [`SNAP`] spacings of a lattice plane count as on it.

use super::{Solid, TriSurface};
use crate::math::{Aabb, Real};

/// Times a lattice cell cut by a mesh is split in eight (the last cubes are Δx/8 wide). The
/// sphere test of `solver::boundary::sampling_cut_cell` fixes the quadrature error this gives.
pub const MESH_DEPTH: u32 = 3;

/// Distance to a lattice plane, in spacings, within which a face lies on it.
pub const SNAP: f64 = 1e-4;

/// Solid volume of a cell, in cells, below which the cell counts as open (the mesh
/// quadrature's rounding on a face that lies on a lattice plane).
pub const OPEN_BELOW: f64 = 1e-4;

/// What a cell of the lattice is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CellClass {
    /// No solid in it.
    Open,
    /// Wholly in one solid (0 the domain's exterior, `k + 1` obstacle `k`).
    Solid(u16),
    /// Cut by one solid or more: [`LatticeCells::parts`] says how.
    Cut,
}

/// The solids of a case on the lattice of spacing `dx` anchored at the domain's corner.
pub struct LatticeCells<'a> {
    regions: Vec<Region<'a>>,
    /// The domain's extent, in spacings (snapped).
    pub ext: [f64; 3],
    /// Cells per axis that reach into the domain, `ceil(ext)`.
    pub n: [i64; 3],
    /// The domain's corner \[m\] and the spacing \[m\].
    pub origin: [f64; 3],
    /// The spacing \[m\].
    pub h: f64,
}

impl<'a> LatticeCells<'a> {
    /// The domain's walls and the `obstacles` (in geometryDict order) on the lattice of
    /// spacing `dx`.
    pub fn new(domain: &Aabb, obstacles: impl IntoIterator<Item = &'a Solid>, dx: Real) -> Self {
        let (o, h) = (domain.min.map(|v| v as f64), dx as f64);
        let ext: [f64; 3] =
            std::array::from_fn(|k| super::lattice_units(domain.max[k] - domain.min[k], dx));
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
        Self {
            regions,
            ext,
            n: ext.map(|e| e.ceil().max(0.0) as i64),
            origin: [o.x, o.y, o.z],
            h,
        }
    }

    /// The class of cell `c` (cells outside `0..n` are the exterior's).
    pub fn class(&self, c: [i64; 3]) -> CellClass {
        if !(0..3).all(|k| c[k] >= 0 && c[k] < self.n[k]) {
            return CellClass::Solid(0);
        }
        let q = Cube::cell(c);
        for (s, r) in self.regions.iter().enumerate() {
            match r.cover(&q) {
                Cover::Empty => {}
                Cover::Full => return CellClass::Solid(s as u16),
                Cover::Partial => return CellClass::Cut,
            }
        }
        CellClass::Open
    }

    /// The solid parts of cell `c`.
    pub fn parts(&self, c: [i64; 3]) -> Vec<Part> {
        cell_parts(&self.regions, &Cube::cell(c))
    }

    /// The solid parts of cube `q` (lattice units).
    pub fn parts_in(&self, q: &Cube) -> Vec<Part> {
        cell_parts(&self.regions, q)
    }

    /// `true` when cell `c` holds no solid (less than [`OPEN_BELOW`] of its volume): the
    /// cells the fluid is seeded in.
    pub fn is_open(&self, c: [i64; 3]) -> bool {
        match self.class(c) {
            CellClass::Open => true,
            CellClass::Solid(_) => false,
            CellClass::Cut => self.parts(c).iter().map(|p| p.vol).sum::<f64>() < OPEN_BELOW,
        }
    }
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

/// An axis-aligned cube in lattice units (cell `c` spans `c .. c + 1`).
#[derive(Debug, Clone, Copy)]
pub struct Cube {
    /// Lower corner.
    pub lo: [f64; 3],
    /// Upper corner.
    pub hi: [f64; 3],
}

impl Cube {
    /// The cell of lattice index `c`.
    pub fn cell(c: [i64; 3]) -> Self {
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
    /// Its centre.
    pub fn centre(&self) -> [f64; 3] {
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

/// One solid's part of a cell.
#[derive(Debug, Clone, Copy)]
pub struct Part {
    /// The solid: 0 the domain's exterior, `k + 1` obstacle `k`.
    pub owner: u16,
    /// Volume, in cells.
    pub vol: f64,
    /// First moment, in lattice units (the centroid is `m / vol`).
    pub m: [f64; 3],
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

/// `u` snapped to a whole number within [`SNAP`]: a face that close to a lattice plane is
/// on it (the f32 rounding of `L/Δx`: 1.61 m / 2 mm is 805 cells, not 804.99994).
pub fn snap(u: f64) -> f64 {
    let r = u.round();
    if (u - r).abs() < SNAP {
        r
    } else {
        u
    }
}
