//! The lattice seeding: the fluid blocks of a [`Geometry`] filled with particles on one
//! lattice aligned with the domain's lower corner, `min + (i + ½) Δx`, so blocks never overlap
//! particles; a lattice point is fluid when its cell is open
//! ([`LatticeCells::is_open`]: no domain face and no obstacle cuts it). The boundary sampling
//! fills the solid part of every other cell, so no cell holds more than its volume of matter:
//! a fluid particle in a cut cell would sit beside that cell's boundary sample, overfill it,
//! and the pressure solve would blow it off the wall in its first step (DFSPH removes a
//! density error in one step, at a speed of the error over Δt).
//!
//! [`Geometry::seed`] visits only the lattice points inside the blocks' bounding boxes, not the
//! whole domain (a 5 cm block in a 20 m domain costs what the block costs). The lattice stays
//! anchored at the domain's corner and the points are still visited in lattice order, so the
//! particles and their order are those of a sweep over the whole domain.
//! [`Geometry::estimate_particles`] gives the count before anything is allocated, for the
//! case's size guards.

use super::lattice_cells::LatticeCells;
use super::solids::{lattice_units, Shape, Solid};
use crate::math::{vec3, Aabb, Real, Vec3};
use crate::memory::{reserve, AllocError};
use crate::particles::{ParticleSet, MAX_PARTICLES};

/// Lattice index ranges `[lo, hi)` per axis, one per block (empty ranges for blocks outside).
type IndexBox = [[usize; 2]; 3];

/// Merged, ascending union of half-open ranges (`buf` is reused).
fn merge_ranges(ranges: impl Iterator<Item = [usize; 2]>, buf: &mut Vec<[usize; 2]>) {
    buf.clear();
    buf.extend(ranges.filter(|r| r[0] < r[1]));
    buf.sort_unstable();
    let mut w = 0;
    for r in 0..buf.len() {
        if w > 0 && buf[r][0] <= buf[w - 1][1] {
            buf[w - 1][1] = buf[w - 1][1].max(buf[r][1]);
        } else {
            buf[w] = buf[r];
            w += 1;
        }
    }
    buf.truncate(w);
}

/// What [`Geometry::try_seed`] made.
#[derive(Debug, Clone)]
pub struct Seeding {
    /// The particles, ids 0..N−1 in lattice order.
    pub particles: ParticleSet,
    /// Each particle's block index.
    pub block_of: Vec<u32>,
    /// Per block: its lattice points that an obstacle holds (no particle seeded there).
    pub dropped: Vec<usize>,
}

/// A named fluid block.
#[derive(Debug, Clone)]
pub struct FluidBlock {
    /// Name in the dictionary.
    pub name: String,
    /// Its shape.
    pub shape: Shape,
    /// Initial velocity [m/s].
    pub velocity: Vec3,
    /// Start with the hydrostatic pressure of its own weight (`hydrostatic`, default `yes`
    /// for a block at rest, `no` for one in motion).
    pub hydrostatic: bool,
}

/// What a case is seeded from (its `system/geometryDict`): the domain, the fluid blocks and the
/// obstacles.
#[derive(Debug, Clone)]
pub struct Geometry {
    /// The domain box; its faces are walls.
    pub domain: Aabb,
    /// Fluid blocks, in dictionary order.
    pub fluid: Vec<FluidBlock>,
    /// Obstacles (boxes and closed surfaces), in dictionary order.
    pub obstacles: Vec<(String, Solid)>,
    /// Random offsets of the seeded positions (`perturbation`), for ensembles of runs.
    pub perturbation: Option<Perturbation>,
}

/// `perturbation { amplitude a; seed s; }` of geometryDict: every seeded particle is moved by
/// an offset drawn uniformly from `[−a Δx, a Δx]` on each axis, from a generator seeded by
/// `s` and the particle's id (SplitMix64, Steele, Lea & Flood 2014), so the offsets do not
/// depend on the number of threads and one seed always gives the same particles. Runs that
/// differ only in the seed are realisations of one experiment: an impact's pressure peaks
/// differ from one to the next by far more than such an offset (docs/validation.md,
/// section 3), as they did from one repetition of the experiment to the next.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Perturbation {
    /// a, a fraction of Δx in (0, 0.1].
    pub amplitude: Real,
    /// s
    pub seed: u64,
}

impl Perturbation {
    /// The offset of particle `id` at spacing `dx` \[m\].
    pub fn offset(&self, id: u32, dx: Real) -> Vec3 {
        let mut state = self.seed ^ (id as u64).wrapping_mul(0xD1B5_4A32_D192_ED03);
        let mut axis = || {
            // SplitMix64: the top 24 bits as a uniform number in [0, 1)
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 40) as Real / (1u64 << 24) as Real
        };
        let u = Vec3::new(axis(), axis(), axis());
        (u * 2.0 - Vec3::repeat(1.0)) * (self.amplitude * dx)
    }
}

impl Geometry {
    /// Cells of the seeding lattice of spacing `dx` along each axis that lie wholly inside the
    /// domain, `min + (i + 1) Δx ≤ max`, with the domain's length in spacings from
    /// [`lattice_units`] (a length within 1e-4 Δx of a whole number of spacings is that
    /// number).
    pub fn lattice_dims(&self, dx: Real) -> [usize; 3] {
        let d = &self.domain;
        [0, 1, 2].map(|k| lattice_units(d.max[k] - d.min[k], dx).floor().max(0.0) as usize)
    }

    /// The lattice cells of spacing `dx` against the domain and the obstacles.
    pub fn cells(&self, dx: Real) -> LatticeCells<'_> {
        LatticeCells::new(&self.domain, self.obstacles.iter().map(|(_, o)| o), dx)
    }

    /// The lattice indices whose points may lie in each block: its bounding box, widened by
    /// one point against rounding, clipped to the lattice. The inside test decides the rest.
    fn index_boxes(&self, dx: Real) -> Vec<IndexBox> {
        let dims = self.lattice_dims(dx);
        let d = &self.domain;
        self.fluid
            .iter()
            .map(|b| {
                let bb = b.shape.bounds();
                [0, 1, 2].map(|k| {
                    // x_i = min + (i + ½) Δx lies in [lo, hi] for i ∈ [(lo − min)/Δx − ½, (hi − min)/Δx − ½]
                    let (o, h) = (d.min[k] as f64, dx as f64);
                    let n = dims[k] as f64;
                    let lo = ((bb.min[k] as f64 - o) / h - 0.5).floor() - 1.0;
                    let hi = ((bb.max[k] as f64 - o) / h - 0.5).ceil() + 2.0;
                    // NaN (a degenerate surface) clamps to an empty range
                    let c = |v: f64| {
                        if v.is_nan() {
                            0
                        } else {
                            v.clamp(0.0, n) as usize
                        }
                    };
                    [c(lo), c(hi)]
                })
            })
            .collect()
    }

    /// The expected particle count of a seeding at spacing `dx`: each block's lattice points
    /// inside the domain times the fraction of its bounding box it fills (overlaps and
    /// obstacles are not subtracted, so it errs high), and the lattice points
    /// [`Geometry::seed`] will visit.
    pub fn estimate_particles(&self, dx: Real) -> (f64, f64) {
        let boxes = self.index_boxes(dx);
        let count = |b: &IndexBox| b.iter().map(|r| (r[1] - r[0]) as f64).product::<f64>();
        let visited: f64 = boxes.iter().map(count).sum();
        let particles = boxes
            .iter()
            .zip(&self.fluid)
            .map(|(b, f)| count(b) * f.shape.fill_fraction())
            .sum();
        (particles, visited)
    }

    /// Seeds particles on the lattice of spacing `dx`: a lattice point becomes a particle of the
    /// first block containing it, unless a solid cuts its cell ([`LatticeCells::is_open`]). Particles are created in lattice order (x fastest), ids 0..N−1; the second vector
    /// holds each particle's block index. Only the points in the union of the blocks' bounding
    /// boxes are visited, still in lattice order, so the result is that of a sweep over the
    /// whole domain. Call [`Geometry::check_seeding`] first: this allocates what it seeds.
    /// Panics when the memory runs out; the binaries use [`Geometry::try_seed`].
    pub fn seed(&self, dx: Real, rho0: Real) -> (ParticleSet, Vec<u32>) {
        let s = self.try_seed(dx, rho0).unwrap_or_else(|e| panic!("{e}"));
        (s.particles, s.block_of)
    }

    /// [`Geometry::seed`], with the particle arrays reserved at the estimate
    /// ([`Geometry::estimate_particles`]) and grown by doubling past it, each allocation
    /// fallible; also counts the lattice points of each block that an obstacle took.
    pub fn try_seed(&self, dx: Real, rho0: Real) -> Result<Seeding, AllocError> {
        let mut set = ParticleSet::default();
        let mut block_of = Vec::new();
        let mut dropped = vec![0usize; self.fluid.len()];
        let estimate = self
            .estimate_particles(dx)
            .0
            .ceil()
            .min(MAX_PARTICLES as f64) as usize;
        let room = |set: &mut ParticleSet, block_of: &mut Vec<u32>, want: usize| {
            set.try_reserve(want, false)?;
            reserve(block_of, want, "the particle arrays", want)
        };
        room(&mut set, &mut block_of, estimate)?;
        let d = &self.domain;
        let boxes = self.index_boxes(dx);
        let cells = self.cells(dx);
        let inside = |r: &[usize; 2], v: usize| r[0] <= v && v < r[1];
        let (mut zs, mut ys, mut xs) = (Vec::new(), Vec::new(), Vec::new());
        merge_ranges(boxes.iter().map(|b| b[2]), &mut zs);
        for &[k0, k1] in &zs {
            for k in k0..k1 {
                let in_k = || boxes.iter().filter(move |b| inside(&b[2], k));
                merge_ranges(in_k().map(|b| b[1]), &mut ys);
                for &[j0, j1] in &ys {
                    for j in j0..j1 {
                        merge_ranges(in_k().filter(|b| inside(&b[1], j)).map(|b| b[0]), &mut xs);
                        for &[i0, i1] in &xs {
                            for i in i0..i1 {
                                let x = d.min
                                    + Vec3::new(i as Real + 0.5, j as Real + 0.5, k as Real + 0.5)
                                        * dx;
                                let Some(bi) = self.fluid.iter().position(|b| b.shape.contains(&x))
                                else {
                                    continue;
                                };
                                if !cells.is_open([i, j, k].map(|v| v as i64)) {
                                    dropped[bi] += 1;
                                    continue;
                                }
                                if set.len() == set.x.capacity() {
                                    let want = 2 * set.len().max(1024);
                                    room(&mut set, &mut block_of, want)?;
                                }
                                set.push(x, self.fluid[bi].velocity, rho0);
                                block_of.push(bi as u32);
                            }
                        }
                    }
                }
            }
        }
        Ok(Seeding {
            particles: set,
            block_of,
            dropped,
        })
    }

    /// Height H of the tallest fluid block above the domain floor, along −g.
    pub fn fluid_height(&self, g: [f64; 3]) -> Real {
        let gv = vec3(g);
        let up = if gv.norm() > 0.0 {
            -gv.normalize()
        } else {
            Vec3::y()
        };
        let floor = Shape::Box(self.domain).top(&(-up));
        self.fluid
            .iter()
            .map(|b| b.shape.top(&up) + floor)
            .fold(0.0, Real::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sweep over the whole domain that [`Geometry::seed`] replaced: the reference.
    fn full_sweep(g: &Geometry, dx: Real, rho0: Real) -> (ParticleSet, Vec<u32>) {
        let mut set = ParticleSet::default();
        let mut block_of = Vec::new();
        let d = &g.domain;
        let [nx, ny, nz] = g.lattice_dims(dx);
        let cells = g.cells(dx);
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let x =
                        d.min + Vec3::new(i as Real + 0.5, j as Real + 0.5, k as Real + 0.5) * dx;
                    let Some(bi) = g.fluid.iter().position(|b| b.shape.contains(&x)) else {
                        continue;
                    };
                    if cells.is_open([i, j, k].map(|v| v as i64)) {
                        set.push(x, g.fluid[bi].velocity, rho0);
                        block_of.push(bi as u32);
                    }
                }
            }
        }
        (set, block_of)
    }

    fn block(name: &str, shape: Shape, u: Real) -> FluidBlock {
        FluidBlock {
            name: name.into(),
            shape,
            velocity: Vec3::new(u, 0.0, 0.0),
            hydrostatic: false,
        }
    }

    fn aabb(min: [Real; 3], max: [Real; 3]) -> Aabb {
        Aabb {
            min: Vec3::from(min),
            max: Vec3::from(max),
        }
    }

    #[test]
    fn seeding_the_blocks_boxes_equals_the_full_domain_sweep() {
        // overlapping boxes (first block wins), a sphere poking out of the domain, a block
        // beyond the domain, an obstacle through a block, an off-lattice domain corner
        let g = Geometry {
            perturbation: None,
            domain: aabb([-0.013, 0.0, 0.002], [0.5, 0.31, 0.2]),
            fluid: vec![
                block("a", Shape::Box(aabb([0.0, 0.0, 0.0], [0.2, 0.1, 0.1])), 1.0),
                block(
                    "b",
                    Shape::Box(aabb([0.15, 0.05, 0.05], [0.3, 0.3, 0.15])),
                    2.0,
                ),
                block(
                    "c",
                    Shape::Sphere {
                        centre: Vec3::new(0.45, 0.28, 0.1),
                        radius: 0.07,
                    },
                    3.0,
                ),
                block("d", Shape::Box(aabb([0.6, 0.0, 0.0], [0.7, 0.1, 0.1])), 4.0),
            ],
            obstacles: vec![(
                "o".into(),
                Solid::Box(aabb([0.1, 0.0, 0.0], [0.12, 0.2, 0.2])),
            )],
        };
        for dx in [0.01, 0.0073, 0.023] {
            let (a, ba) = g.seed(dx, 1000.0);
            let (b, bb) = full_sweep(&g, dx, 1000.0);
            println!("dx {dx}: {} particles, reference {}", a.len(), b.len());
            assert!(!a.is_empty());
            assert_eq!(ba, bb, "block of each particle");
            assert_eq!(a.x, b.x, "positions, in the same order");
            assert_eq!(a.v, b.v);
            let (est, visited) = g.estimate_particles(dx);
            println!("  estimate {est:.0} particles, {visited:.0} lattice points visited");
            assert!(est >= a.len() as f64, "the estimate errs high");
        }
    }
}
