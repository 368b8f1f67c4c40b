//! Boundary samples by cut-cell quadrature of the solids on the fluid lattice.
//!
//! What a fluid particle needs from a solid is its share of the kernel sum,
//! `ρ0 ∫_solid W(x − y) dy`: the integral that Koschier & Bender (2017), "Density maps for
//! improved SPH boundary handling", SCA, eq. 7, and Bender, Kugelstadt, Weiler & Koschier
//! (2019), "Volume maps: an implicit boundary representation for SPH", MIG, eq. 9, precompute
//! on a grid. Here it is discretised on the cells of the fluid lattice itself
//! ([`crate::geometry::lattice_cells`]): every cell that intersects a solid (the domain's
//! exterior, a box obstacle, a mesh obstacle) and lies within `layers` spacings of open space
//! gets one sample per solid, at the centroid of that solid's part of the cell, with
//! `ψ_b = m · (volume fraction of the cell)`, `m` the lattice mass. The midpoint rule on the
//! cell's solid part is exact for the cell's volume and first moment, so the solid's volume,
//! and the centre of the load on it, are those of the geometry, at any spacing and off the
//! lattice. The fluid is seeded in the open cells only, so a cut cell holds its solid part and
//! no fluid particle: seeding and sampling partition the lattice's cells.
//!
//! A cell that meshes alone cut gets one sample per solid part of each of its eight octants
//! instead. A curved face cuts a cell obliquely, and one point for its part, exact for the
//! part's volume and first moment, is not exact for the kernel sum a fluid particle half a
//! spacing away takes of it (the kernel is curved over a cell at h = 2Δx): a submerged mesh
//! sphere of radius 3–4 Δx, five placements off the lattice, DFSPH converged, carried −1.9 …
//! −3.4 % of ρ|g|V with one sample per part and carries −0.6 … −1.5 % with the octants
//! (docs/methods.md, Boundaries). Boxes' cut cells keep one sample per part: their faces are
//! axis-aligned, and a part is exact along the face.
//!
//! A box's part of a cut cell lighter than half a cell is merged with the same box's solid in
//! the cell behind it ([`MERGE_BELOW`]): the merged sample keeps both parts' volume and first
//! moment, and no sample sits within a quarter spacing of a box face, where a fluid particle
//! reaching the face would meet a light sample almost on top of it (docs/methods.md, the
//! backstop's catches at such a face). A mesh's parts are kept as they are.
//!
//! Faces on lattice planes give every cell the fraction 0 or 1 exactly, so such cases keep the
//! samples of the lattice sampling this replaced.

use crate::geometry::lattice_cells::{CellClass, Cube, LatticeCells, Part};
use crate::geometry::Solid;
use crate::math::{Aabb, Real, Vec3};
use crate::memory::{filled, push, AllocError};
use rayon::prelude::*;
use std::collections::HashMap;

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

const OPEN: u16 = 0;
const MIXED: u16 = u16::MAX;

/// Samples the walls of `domain` and the `obstacles` on the cells of the fluid lattice of
/// spacing `dx`, the cells within `layers` spacings of a cell with open space, each sample's
/// `ψ` the lattice mass `psi` times its volume fraction. The per-cell classes and the samples
/// are allocated fallibly: an [`AllocError`] (its particle count 0, for the caller to fill in
/// with the fluid's) when the memory runs out.
pub fn sample(
    domain: &Aabb,
    obstacles: &[Solid],
    dx: Real,
    layers: usize,
    psi: Real,
) -> Result<Samples, AllocError> {
    let cells = LatticeCells::new(domain, obstacles, dx);
    let (o, h, n) = (cells.origin, cells.h, cells.n);
    let l = layers as i64;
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
    let cells_n = (dims[0] * dims[1] * dims[2]) as usize;
    let mut class = filled(
        cells_n,
        OPEN,
        "the wall sampling's lattice (2 bytes a cell)",
        0,
    )?;
    class.par_iter_mut().enumerate().for_each(|(f, c)| {
        *c = match cells.class(cell_of(f)) {
            CellClass::Open => OPEN,
            CellClass::Solid(s) => 1 + s,
            CellClass::Cut => MIXED,
        };
    });
    let mixed: Vec<usize> = (0..class.len()).filter(|&f| class[f] == MIXED).collect();
    // boxes only (owner 0 the domain's exterior): a mesh's part is cut obliquely, and
    // merged along an axis its sample would leave the normal
    let is_box = |owner: u16| owner == 0 || matches!(obstacles[owner as usize - 1], Solid::Box(_));
    let parts: Vec<Vec<Part>> = mixed
        .par_iter()
        .map(|&f| quadrature_parts(&cells, cell_of(f), is_box))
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
    // (for whole cells, centre to centre: the lattice rule of whole-cell cases); `u` lies in
    // cell c, so only the cells of `offsets_within` can hold such a centroid
    let r2 = (l * l) as f64 + 1e-9;
    let offsets = offsets_within(l + 1, r2);
    let near_open = |c: [i64; 3], u: &[f64; 3]| {
        offsets.iter().any(|&o| {
            open_centre([c[0] + o[0], c[1] + o[1], c[2] + o[2]])
                .is_some_and(|oc| (0..3).map(|q| (u[q] - oc[q]).powi(2)).sum::<f64>() <= r2)
        })
    };
    let at = |c: [i64; 3]| {
        domain.min + Vec3::new(c[0] as Real + 0.5, c[1] as Real + 0.5, c[2] as Real + 0.5) * dx
    };
    // light parts of boxes merged with the solid behind them (the module notes)
    let in_grid = |c: [i64; 3]| (0..3).all(|q| c[q] >= -l && c[q] < n[q] + l);
    let cells_of = (
        &class[..],
        &idx as &dyn Fn([i64; 3]) -> usize,
        &cell_of as &dyn Fn(usize) -> [i64; 3],
    );
    let merged = merge_light_parts(
        &mixed,
        (&parts, &part_of),
        cells_of,
        &in_grid,
        &near_open,
        &is_box,
    );
    let mut out = Samples::default();
    let what = "the boundary samples";
    let mut add = |x: Vec3, p: Real, owner: u16| -> Result<(), AllocError> {
        push(&mut out.x, x, what, 0)?;
        push(&mut out.psi, p, what, 0)?;
        push(&mut out.owner, owner, what, 0)
    };
    // a part's sample from its volume and first moment (lattice units)
    let sample_at = |vol: f64, m: [f64; 3]| -> Vec3 {
        let x: [f64; 3] = std::array::from_fn(|q| o[q] + m[q] / vol * h);
        Vec3::new(x[0] as Real, x[1] as Real, x[2] as Real)
    };
    for k in -l..n[2] + l {
        for j in -l..n[1] + l {
            for i in -l..n[0] + l {
                let c = [i, j, k];
                let f = idx(c);
                let cl = class[f];
                if cl == OPEN {
                    continue;
                }
                if cl != MIXED {
                    let centre = Cube::cell(c).centre();
                    match merged.into.get(&(f, cl - 1)) {
                        Some(&(v, m)) => {
                            let (v, m) = (1.0 + v, std::array::from_fn(|q| centre[q] + m[q]));
                            add(sample_at(v, m), psi * v as Real, cl - 1)?;
                        }
                        None if near_open(c, &centre) => add(at(c), psi, cl - 1)?,
                        None => {}
                    }
                    continue;
                }
                for (q, p) in parts[part_of[&f]].iter().enumerate() {
                    if merged.from.contains(&(f, q)) {
                        continue;
                    }
                    let extra = merged.into.get(&(f, p.owner));
                    let u = p.m.map(|m| m / p.vol);
                    if p.vol < 1e-6 || !(near_open(c, &u) || extra.is_some()) {
                        continue;
                    }
                    let (v, m) = match extra {
                        None => (p.vol, p.m),
                        Some(&(v, m)) => (p.vol + v, std::array::from_fn(|a| p.m[a] + m[a])),
                    };
                    add(sample_at(v, m), psi * v as Real, p.owner)?;
                }
            }
        }
    }
    Ok(out)
}

/// The parts of cut cell `c` that get a sample each: one per solid, or, where meshes alone
/// cut the cell (no part `is_box`), one per solid and octant (the module notes).
fn quadrature_parts(cells: &LatticeCells, c: [i64; 3], is_box: impl Fn(u16) -> bool) -> Vec<Part> {
    let parts = cells.parts(c);
    if parts.iter().any(|p| is_box(p.owner)) {
        return parts;
    }
    let cube = Cube::cell(c);
    let mid = cube.centre();
    (0..8)
        .flat_map(|o: usize| {
            let half = |k: usize| (o >> k) & 1 == 1;
            let lo = std::array::from_fn(|k| if half(k) { mid[k] } else { cube.lo[k] });
            let hi = std::array::from_fn(|k| if half(k) { cube.hi[k] } else { mid[k] });
            cells.parts_in(&Cube { lo, hi })
        })
        .collect()
}

/// The cell offsets `o` in `-reach..=reach` whose gap to the origin cell, per axis
/// `max(|o| − 1, 0)`, is within `sqrt(r2)`, nearest first: the only cells that can hold a
/// point within `sqrt(r2)` of a point in the origin cell (lattice units).
fn offsets_within(reach: i64, r2: f64) -> Vec<[i64; 3]> {
    let mut offsets: Vec<(i64, [i64; 3])> = Vec::new();
    for a in -reach..=reach {
        for b in -reach..=reach {
            for e in -reach..=reach {
                let gap2 = [a, b, e]
                    .iter()
                    .map(|&o| (o.abs() - 1).max(0).pow(2))
                    .sum::<i64>();
                if gap2 as f64 <= r2 {
                    offsets.push((gap2, [a, b, e]));
                }
            }
        }
    }
    offsets.sort_by_key(|&(gap2, _)| gap2);
    offsets.into_iter().map(|(_, o)| o).collect()
}

/// The cells' classes, a cell's index and the cell of an index.
type CellMaps<'a> = (
    &'a [u16],
    &'a dyn Fn([i64; 3]) -> usize,
    &'a dyn Fn(usize) -> [i64; 3],
);

/// Parts below [`MERGE_BELOW`] of a cell and where they go: `from` (cell, part index) are
/// merged into `into` (cell, owner) → (volume, first moment) added to that cell's part.
#[derive(Debug, Default)]
struct Merged {
    from: std::collections::HashSet<(usize, usize)>,
    into: HashMap<(usize, u16), (f64, [f64; 3])>,
}

/// A cut cell's solid part lighter than this (in cells) is merged into the solid behind it.
pub const MERGE_BELOW: f64 = 0.5;

/// The light parts of boxes in the `mixed` cells and the cells behind them: the neighbour across the
/// cell face that the part's centroid is nearest to (the axis of its largest offset from the
/// cell's centre), when that neighbour is wholly the same solid or holds a part of it of half
/// a cell or more (so no part is merged twice).
fn merge_light_parts(
    mixed: &[usize],
    (parts, part_of): (&[Vec<Part>], &HashMap<usize, usize>),
    (class, idx, cell_of): CellMaps,
    in_grid: &dyn Fn([i64; 3]) -> bool,
    kept: &dyn Fn([i64; 3], &[f64; 3]) -> bool,
    is_box: &dyn Fn(u16) -> bool,
) -> Merged {
    let mut out = Merged::default();
    for (pi, &f) in mixed.iter().enumerate() {
        let c = cell_of(f);
        let centre = Cube::cell(c).centre();
        for (q, p) in parts[pi].iter().enumerate() {
            let u = p.m.map(|m| m / p.vol);
            if p.vol < 1e-6 || p.vol >= MERGE_BELOW || !is_box(p.owner) || !kept(c, &u) {
                continue;
            }
            let off: [f64; 3] = std::array::from_fn(|a| u[a] - centre[a]);
            let a = (0..3)
                .max_by(|&x, &y| off[x].abs().total_cmp(&off[y].abs()))
                .unwrap_or(0);
            let mut t = c;
            t[a] += if off[a] >= 0.0 { 1 } else { -1 };
            if !in_grid(t) {
                continue;
            }
            let ft = idx(t);
            let target_ok = class[ft] == 1 + p.owner
                || (class[ft] == MIXED
                    && parts[part_of[&ft]]
                        .iter()
                        .any(|tp| tp.owner == p.owner && tp.vol >= MERGE_BELOW));
            if !target_ok {
                continue;
            }
            out.from.insert((f, q));
            let e = out.into.entry((ft, p.owner)).or_insert((0.0, [0.0; 3]));
            e.0 += p.vol;
            (0..3).for_each(|k| e.1[k] += p.m[k]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::trisurface::icosphere;
    use crate::geometry::TriSurface;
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
    fn a_light_cut_part_is_merged_with_the_solid_behind_it() {
        // a floor box whose upstream face lies 0.2 of a cell before a lattice plane (x = 3.8
        // cells): the cut cells hold 0.2 of a cell of solid, whose sample alone would sit 0.1 Δx
        // behind the face. Merged with the cells behind, the first samples sit (1 + 0.2)/2 =
        // 0.6 Δx behind it with ψ/m = 1.2; the solid's volume is unchanged (2 layers deep: the
        // box's samples are those of its 1.2 + 1 cells next to the face and its top and far
        // faces).
        let dx: Real = 0.01;
        let domain = aabb([0.0; 3], [0.2, 0.2, 0.1]);
        let bx = aabb([0.038, 0.0, 0.0], [0.08, 0.04, 0.1]);
        let s = sample(&domain, &[Solid::Box(bx)], dx, 2, 1.0).unwrap();
        let face: Vec<usize> = (0..s.x.len())
            .filter(|&i| s.owner[i] == 1 && s.x[i].x < 0.05 && s.x[i].y < 0.03)
            .collect();
        let nearest = face
            .iter()
            .map(|&i| (s.x[i].x - 0.038) / dx)
            .fold(Real::INFINITY, Real::min);
        let first: Vec<usize> = face
            .iter()
            .copied()
            .filter(|&i| ((s.x[i].x - 0.038) / dx - 0.6).abs() < 1e-3)
            .collect();
        let psi_ok = first.iter().all(|&i| (s.psi[i] - 1.2).abs() < 1e-4);
        println!(
            "upstream face 0.2 Δx before a lattice plane: nearest sample {nearest:.4} Δx behind \
             it (expected 0.6), {} samples there with ψ/m = 1.2: {psi_ok}",
            first.len()
        );
        assert!(
            (nearest - 0.6).abs() < 1e-3,
            "nearest sample {nearest} Δx behind the face"
        );
        assert!(!first.is_empty() && psi_ok);
        // no sample of any solid within a quarter spacing of the face it lies behind
        let light = (0..s.x.len())
            .filter(|&i| s.owner[i] == 1 && s.x[i].x > 0.038 && s.x[i].x < 0.038 + 0.25 * dx)
            .count();
        assert_eq!(light, 0);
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
        let s = sample(&domain, &solids, dx, 12, 1.0).unwrap();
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
