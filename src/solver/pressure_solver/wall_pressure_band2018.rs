//! The wall stiffness of DFSPH's boundary samples, extrapolated from the fluid inside the
//! pressure solve, after S. Band, C. Gissler, M. Ihmsen, J. Cornelis, A. Peer & M. Teschner
//! (2018), "Pressure boundaries for implicit incompressible SPH", ACM TOG 37(2) (the
//! moving-least-squares extrapolation of the fluid pressure to the boundary samples).
//!
//! Each step (the positions are fixed during the solves), every boundary sample `b` within the
//! support of a fluid particle gets weights `c_bf` over its fluid neighbours `f`, so that its
//! stiffness is `κ_b = Σ_f c_bf κ_f`. They come from the linear fit `κ(x) ≈ a + β·(x − x_b)/h`
//! that minimises
//!
//! `Σ_f W_bf (κ_f − a − β·d_f)² + λ |β|²`, `d_f = (x_f − x_b)/h`, `λ = ε Σ_f W_bf`,
//!
//! and `κ_b = a`: the weighted linear MLS fit of Band et al. with a ridge on the gradient. With
//! `A = Σ_f W_bf p_f p_fᵀ + λ diag(0, 1, 1, 1)`, `p_f = (1, d_f)`, and `y = A⁻¹ e_1`:
//! `c_bf = W_bf y·p_f`.
//!
//! * Exact for any `κ` linear along the directions the neighbourhood spans, with no gravity
//!   term: a block in free fall (`κ ≡ 0`) gives `κ_b = 0` beside a wall and under a lid.
//! * Where the neighbourhood spans a direction poorly (a first-layer wall sample at h = 2Δx
//!   sees one fluid layer across the wall; a thin sheet; one or two neighbours) the gradient
//!   along it goes to 0 and the fit to the Shepard average there: the ridge replaces Band et
//!   al.'s switch to Shepard weights for an ill-conditioned moment matrix, and varies smoothly.
//!   At rest the solve then finds the fluid stiffness that balances these walls (measured in
//!   `docs/methods.md`: the resting column's probes within 2 %).
//! * The weight of the fluid between the fit and the sample: in the density solve a sample's
//!   stiffness is `κ_b = Σ_f c_bf κ_f + o_b`, `o_b = g_b·(x_b − Σ_f c_bf x_f)` (`g_b = g −
//!   a_b`, `a_b` the acceleration of a moving solid): the fit of the fluid's stiffness carried
//!   hydrostatically to the sample's level, `Σ_f c_bf (κ_f + g_b·(x_b − x_f))` (`Σ_f c_bf = 1`),
//!   Adami, Hu & Adams (2012), eq. 27, along the directions the fit does not span (where it
//!   spans them, `Σ_f c_bf x_f = x_b` and `o_b = 0`). So the extrapolation is exact for any
//!   hydrostatic field, on floors (`o_b > 0`) and under lids and overhangs (`o_b < 0`) alike:
//!   without `o_b` the ridge's Shepard limit reads the fluid's stiffness half a layer away, low
//!   above a body and high below it (a submerged block's buoyancy +6.3 % in a converged solve).
//!   It also keeps a sheet one particle thick on a floor up: its expanded particles get no
//!   stiffness, and the floor's `o_b` alone carries its weight. In free fall `κ ≡ 0`, and the
//!   lid's `o_b < 0` is clamped away (below). The divergence solve has no gravity, and no `o_b`.
//! * No suction: the solve applies `max(Σ_f c_bf κ_f + o_b, 0)`. The unclamped total is kept
//!   per sample and each sweep applies the change of its clamped value.
//!
//! Within the solves only the increments matter: a sweep's fluid increments `Δκ_f` move each
//! sample by `Σ_f c_bf Δκ_f`. The per-sample sums run over the fluid grid in its order, so the
//! result does not depend on the thread count.

use crate::kernel::KernelSet;
use crate::math::{Real, Vec3};
use crate::neighbors::{CellGrid, NeighborLists};
use crate::solver::boundary::particles_akinci2012::BoundaryParticles;
use nalgebra::{Matrix4, Vector4};
use rayon::prelude::*;

/// Samples per parallel work item.
const SAMPLE_CHUNK: usize = 256;

/// The ridge `ε`: `λ = ε Σ_f W_bf`, against the moments `Σ W d d` of the gradient (in units of
/// h²): a lattice neighbourhood spanning a direction has moments ~0.1 Σ W, one fluid layer
/// with positional noise of 0.05 Δx ~ 6·10⁻⁴ Σ W (the choice: `docs/methods.md`).
const RIDGE: f64 = 3e-2;

/// The samples of one work item with their weights and the solve's running stiffness.
#[derive(Debug, Default)]
struct Chunk {
    /// Sample indices.
    ids: Vec<u32>,
    /// Entries `start[l]..start[l + 1]` of `fluid`/`weight` belong to sample `ids[l]`.
    start: Vec<u32>,
    /// Fluid neighbours (sorted fluid indices), in grid order.
    fluid: Vec<u32>,
    /// `c_bf`.
    weight: Vec<Real>,
    /// The solve's unclamped total.
    total: Vec<Real>,
    /// The clamped total applied so far.
    applied: Vec<Real>,
    /// The last sweep's applied change.
    delta: Vec<Real>,
    /// The hydrostatic offset `o_b` of the density solve [m²/s²].
    offset: Vec<Real>,
}

/// The extrapolation weights of this step's active samples and their stiffness in the solves.
#[derive(Debug, Default)]
pub struct WallPressure {
    chunks: Vec<Chunk>,
    /// Per sample: its position among the active samples (`u32::MAX`: inactive).
    slot: Vec<u32>,
    /// Per sample: the stiffness `κ_b` [m²/s²] the last step's solves applied (both together),
    /// 0 for samples no fluid reached; the wall loads read it.
    pub kappa_b: Vec<Real>,
    /// The running solve adds `o_b` (the density solve) or not.
    hydrostatic: bool,
}

impl WallPressure {
    /// Finds the samples in the fluid's boundary lists `bl` and their weights over the fluid at
    /// `x` (cell-sorted in `grid`), and their hydrostatic offsets under gravity `g` less the
    /// samples' accelerations `accel` (empty: walls at rest).
    #[allow(
        clippy::too_many_arguments,
        reason = "the kernel, the two particle sets with the lists between them, and the loads"
    )]
    pub fn prepare<K: KernelSet>(
        &mut self,
        k: &K,
        grid: &CellGrid,
        b: &BoundaryParticles,
        x: &[Vec3],
        bl: &NeighborLists,
        g: Vec3,
        accel: &[Vec3],
    ) {
        let n = b.len();
        self.slot.clear();
        self.slot.resize(n, u32::MAX);
        self.kappa_b.resize(n, 0.0);
        for c in &bl.chunks {
            c.for_each_entry(|s| self.slot[s] = 0);
        }
        let mut active = 0u32;
        for s in self.slot.iter_mut().filter(|s| **s == 0) {
            *s = active;
            active += 1;
        }
        self.chunks
            .resize_with((active as usize).div_ceil(SAMPLE_CHUNK), Chunk::default);
        self.chunks.iter_mut().for_each(|c| c.ids.clear());
        for (s, &a) in self.slot.iter().enumerate() {
            if a != u32::MAX {
                self.chunks[a as usize / SAMPLE_CHUNK].ids.push(s as u32);
            }
        }
        let h = k.support();
        self.chunks.par_iter_mut().for_each(|c| {
            c.start.clear();
            c.fluid.clear();
            c.weight.clear();
            c.offset.clear();
            for &s in &c.ids {
                c.start.push(c.fluid.len() as u32);
                let xb = b.x[s as usize];
                let first = c.fluid.len();
                let mut m = Matrix4::<f64>::zeros();
                grid.for_each_neighbor(x, &xb, h, |f, _, r2| {
                    let w = k.w(r2);
                    if w <= 0.0 {
                        return;
                    }
                    let p = basis(&x[f], &xb, h);
                    m += p * p.transpose() * w as f64;
                    c.fluid.push(f as u32);
                    c.weight.push(w);
                });
                let lambda = RIDGE * m[(0, 0)];
                for q in 1..4 {
                    m[(q, q)] += lambda;
                }
                let y = match m.cholesky() {
                    Some(ch) if lambda > 0.0 => ch.solve(&Vector4::x()),
                    _ => Vector4::zeros(),
                };
                // Σ_f c_bf (x_f − x_b), in units of h
                let mut moved = [0.0f64; 3];
                for e in first..c.fluid.len() {
                    let p = basis(&x[c.fluid[e] as usize], &xb, h);
                    let cw = c.weight[e] as f64 * y.dot(&p);
                    c.weight[e] = cw as Real;
                    (0..3).for_each(|q| moved[q] += cw * p[q + 1]);
                }
                let gb = g - accel.get(s as usize).copied().unwrap_or_else(Vec3::zeros);
                let o = -(0..3).map(|q| gb[q] as f64 * moved[q]).sum::<f64>() * h as f64;
                c.offset.push(o as Real);
            }
            c.start.push(c.fluid.len() as u32);
            let n = c.ids.len();
            c.total.resize(n, 0.0);
            c.applied.resize(n, 0.0);
            c.delta.resize(n, 0.0);
        });
    }

    /// Starts a solve: the running totals at zero, nothing applied yet; the offset the
    /// hydrostatic `o_b` (`hydrostatic`, the density solve, whose unit of κ is 1) or zero.
    pub fn begin(&mut self, hydrostatic: bool) {
        self.hydrostatic = hydrostatic;
        self.chunks.par_iter_mut().for_each(|c| {
            for l in 0..c.ids.len() {
                c.total[l] = 0.0;
                c.applied[l] = 0.0;
                c.delta[l] = 0.0;
            }
        });
    }

    /// One sweep: the fluid increments `Δκ_f = q_f ρ_f` (in the solve's units) move every
    /// sample's total by `Σ_f c_bf Δκ_f`; `delta` becomes the change of the clamped total.
    pub fn update(&mut self, q: &[Real], rho: &[Real]) {
        let hydrostatic = self.hydrostatic;
        self.chunks.par_iter_mut().for_each(|c| {
            for l in 0..c.ids.len() {
                let (a, e) = (c.start[l] as usize, c.start[l + 1] as usize);
                let mut s: Real = 0.0;
                for (&f, &w) in c.fluid[a..e].iter().zip(&c.weight[a..e]) {
                    let f = f as usize;
                    s += w * q[f] * rho[f];
                }
                c.total[l] += s;
                let offset = if hydrostatic { c.offset[l] } else { 0.0 };
                let now = (c.total[l] + offset).max(0.0);
                c.delta[l] = now - c.applied[l];
                c.applied[l] = now;
            }
        });
    }

    /// The last sweep's change of sample `b`'s applied stiffness (0 for an inactive sample).
    #[inline(always)]
    pub fn delta(&self, b: usize) -> Real {
        match self.slot[b] {
            u32::MAX => 0.0,
            a => {
                let a = a as usize;
                self.chunks[a / SAMPLE_CHUNK].delta[a % SAMPLE_CHUNK]
            }
        }
    }

    /// Ends a solve: adds what it applied, times `to_kappa` (the solve's unit of κ), to
    /// `kappa_b`, which `first` (the step's first solve) resets.
    pub fn finish(&mut self, to_kappa: Real, first: bool) {
        if first {
            self.kappa_b.iter_mut().for_each(|k| *k = 0.0);
        }
        for c in &self.chunks {
            for (&s, &a) in c.ids.iter().zip(&c.applied) {
                self.kappa_b[s as usize] += a * to_kappa;
            }
        }
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        let per: usize = self
            .chunks
            .iter()
            .map(|c| {
                (c.ids.capacity() + c.start.capacity() + c.fluid.capacity()) * 4
                    + (c.weight.capacity()
                        + c.total.capacity()
                        + c.applied.capacity()
                        + c.delta.capacity()
                        + c.offset.capacity())
                        * 4
            })
            .sum();
        per + (self.slot.capacity() + self.kappa_b.capacity()) * 4
    }
}

/// `(1, (x_f − x_b)/h)` in f64.
#[inline(always)]
fn basis(xf: &Vec3, xb: &Vec3, h: Real) -> Vector4<f64> {
    let d = (xf - xb) / h;
    Vector4::new(1.0, d.x as f64, d.y as f64, d.z as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::CubicSpline;

    /// A stiffness field over the fluid.
    type Field<'a> = &'a dyn Fn(&Vec3) -> Real;

    /// The lattice fluid above a floor sample, which sees one fluid layer across the wall: a κ
    /// linear along the wall is returned at the sample, a κ varying across it at the layer;
    /// with gravity in the density solve, the hydrostatic κ at the sample itself.
    #[test]
    fn the_fit_is_exact_for_hydrostatic_and_zero_stiffness() {
        let dx = 0.01;
        let k = CubicSpline::new(2.0 * dx);
        // fluid lattice in y > 0 (0.2 m deep), a sample at y = −dx/2
        let x: Vec<Vec3> = (0..12)
            .flat_map(|kk| (0..20).flat_map(move |j| (0..12).map(move |i| (i, j, kk))))
            .map(|(i, j, kk)| Vec3::new(i as f32 + 0.5, j as f32 + 0.5, kk as f32 + 0.5) * dx)
            .collect();
        let mut grid = CellGrid::new(Vec3::repeat(-0.05), Vec3::repeat(0.25), dx);
        let mut perm = Vec::new();
        grid.sort(&x, &mut perm);
        let x: Vec<Vec3> = perm.iter().map(|&p| x[p as usize]).collect();
        let xb = Vec3::new(0.065, -0.005, 0.065);
        let b = BoundaryParticles::new(vec![xb], vec![1.0], vec![0], dx, 2.0 * dx).unwrap();
        let mut bl = NeighborLists::default();
        bl.prepare(x.len(), crate::solver::CHUNK);
        for (c, ch) in bl.chunks.iter_mut().enumerate() {
            ch.clear(c * crate::solver::CHUNK);
            for l in 0..crate::solver::CHUNK.min(x.len() - c * crate::solver::CHUNK) {
                let i = c * crate::solver::CHUNK + l;
                if (x[i] - xb).norm() < 2.0 * dx {
                    ch.push(i, 0);
                }
                ch.end_particle();
            }
        }
        let mut wp = WallPressure::default();
        wp.prepare(&k, &grid, &b, &x, &bl, Vec3::zeros(), &[]);
        let rho = vec![1.0; x.len()];
        // κ linear along the wall is extrapolated exactly (the neighbourhood spans it); across
        // the wall, where it sees one layer, the fit returns that layer's value
        let cases: [(Field, Real); 2] = [
            (&|p: &Vec3| 5.0 * p.x + 2.0, 5.0 * xb.x + 2.0),
            (&|p: &Vec3| 9.81 * (0.2 - p.y), 9.81 * (0.2 - 0.005)),
        ];
        for (field, want) in cases {
            let q: Vec<Real> = x.iter().map(field).collect();
            wp.begin(false);
            wp.update(&q, &rho);
            wp.finish(1.0, true);
            let got = wp.kappa_b[0];
            println!("κ_b = {got:.5} m²/s², expected {want:.5} (tolerance 2e-3 relative)");
            assert!((got - want).abs() <= 2e-3 * want.abs());
        }
        // with gravity: the hydrostatic field carried to the sample, half a spacing below the
        // fluid's first layer (the fit alone returns that layer's value, 0.5 Δx short)
        wp.prepare(&k, &grid, &b, &x, &bl, Vec3::new(0.0, -9.81, 0.0), &[]);
        let q: Vec<Real> = x.iter().map(|p| 9.81 * (0.2 - p.y)).collect();
        wp.begin(true);
        wp.update(&q, &rho);
        wp.finish(1.0, true);
        let (got, want) = (wp.kappa_b[0], 9.81 * (0.2 - xb.y));
        println!(
            "with gravity: κ_b = {got:.5} m²/s², hydrostatic {want:.5} (tolerance 1e-3 relative)"
        );
        assert!((got - want).abs() <= 1e-3 * want);
    }
}
