//! Anisotropic kernels of Yu & Turk (2010), "Reconstructing surfaces of particle-based fluids
//! using anisotropic kernels", SCA '10, pp. 217–225 (journal version: ACM TOG 32(1), 2013).
//!
//! For every particle `i`, over the neighbours `j` within `r_i = 2h` (`h` = the isotropic support
//! radius, [`super::SurfaceParams::kernel_radius`]):
//!
//! 1. weights `w_ij = 1 − (‖x_i − x_j‖ / r_i)³` for `‖x_i − x_j‖ < r_i`, else 0 (the weighting
//!    function the paper defines with its covariance; the sums include `j = i`, `w_ii = 1`);
//! 2. weighted mean `x_i^w = Σ_j w_ij x_j / Σ_j w_ij` and the *Laplacian smoothing* of the kernel
//!    centre `x̄_i = (1 − λ) x_i + λ x_i^w` (eq. 6);
//! 3. weighted covariance `C_i = Σ_j w_ij (x_j − x_i^w)(x_j − x_i^w)ᵀ / Σ_j w_ij` (eq. 7);
//! 4. eigen-decomposition `C_i = R diag(σ1, σ2, σ3) Rᵀ`, `σ1 ≥ σ2 ≥ σ3` ([`super::eigen3`]);
//! 5. the stretch clamp and scaling (eq. 15):
//!    `Σ̃ = k_s diag(σ1, max(σ2, σ1/k_r), max(σ3, σ1/k_r))` if `N_i > N_ε`, else `Σ̃ = k_n I`,
//!    with `N_i` the number of neighbours (self excluded) inside `r_i`;
//! 6. `G_i = (1/h) R Σ̃⁻¹ Rᵀ` and the kernel `W_i(r) = det(G_i) P(‖G_i r‖)` (the paper's anisotropic
//!    kernel definition; `P` is the unit-support profile of the chosen kernel set).
//!
//! Equation numbers are those of the SCA '10 paper as we recall them (eq. 6 smoothing, eq. 7
//! covariance, eq. 15 Σ̃); we could not re-check them against the paper while writing this, and
//! the TOG 2013 version numbers differently, so treat them as pointers, not quotations.
//!
//! ## The one deliberate deviation: `k_s` is made dimensionless
//! In the paper `σ_k` are eigenvalues of a covariance \[m²\] while `Σ̃` must be dimensionless
//! (`G = I/h` is the isotropic kernel), so their `k_s` (1400) carries units of 1/length² and is
//! tied to their scene's scale. We divide by the covariance eigenvalue of a *full* neighbourhood
//! of uniform density in the continuum limit, `σ_full = E_w[x²] = (1/3)·(∫w r⁴dr / ∫w r²dr) =
//! 0.15 r_i²`, i.e. `Σ̃ = ks · diag(…)/σ_full`, so that `ks = 1` gives an interior particle exactly
//! the isotropic kernel and only particles with a lopsided neighbourhood (the surface) are
//! flattened. Paper's value ↔ ours: `ks_paper = ks / (0.15 r_i²)`; their `k_s = 1400` equals our
//! `ks = 1` at `r_i ≈ 0.069` (`h ≈ 0.035`) of their scene units (we do not know their scale, so
//! we cannot say whether their interior kernels were exactly isotropic).
//!
//! ## Where the volume goes, and our correction (`volumeCorrection`)
//! Measured on a lattice sphere of radius 12 d (7 145 particles, `cellSize 0.5`): with
//! λ = 0 (no centre smoothing) the anisotropic surface encloses N d³ within −0.5 %, as the
//! isotropic one does (−0.7 %): neither the kernel scaling `ks` nor the iso-value against
//! the `det G` normalisation loses volume. The loss is all in the centre smoothing (eq. 6):
//! it is one step of Laplacian smoothing, and at a free surface the neighbourhood is
//! one-sided, so an outer-layer particle's weighted mean lies ≈ 0.32 r_i ≈ 1.3 d inside it and
//! λ = 0.9 pulls the whole outer layer in by ≈ 1.1 d; the flattened kernels hug the moved
//! layer, and the paper's method loses 24 % of the sphere's volume.
//!
//! The smoothing is still needed: it condenses the outer layers, and without it the
//! flattened kernels of a jittered surface leave voids between the first and second layers
//! (measured: λ = 0 gives closed pockets of 1–3 d³ under a jittered slab). So we keep the
//! kernels of the paper and move the surface back instead:
//! 1. the *bias* of each centre shift is the part that a uniform fluid half-space explains,
//!    `b_i = λ min(β(f_i) r_i, |m_i|) m̂_i`, where `m_i = x_i^w − x_i` is the weighted mean
//!    offset, `f_i` the weighted fill and `β` the half-space offset for that fill
//!    ([`half_space_bias`], closed form); it never exceeds the actual shift, so the two-sided
//!    neighbourhoods of sheets and spray get none;
//! 2. the bias field is averaged over the same neighbourhood with weights `w_ij |b_j|⁸`, a
//!    soft maximum: the outer layer's bias is carried to the layers below it instead of being
//!    diluted by them, and the single particles' noise averages out (without this step the
//!    top face of a jittered block tilts by 1.8° instead of 0.6°);
//! 3. each mesh vertex moves by `−(b̄·n) n`, with `b̄` the Shepard (1968) interpolation of the
//!    averaged bias at the vertex (in the normal pass of [`super::marching_cubes`]).
//!
//! Measured: lattice sphere R = 12 d +0.2 %, jittered (±0.1 d) +0.2 %, R = 10 d −0.3 %,
//! jittered block + sphere −1.4 % (the block's 12 edges are rounded); paper without the
//! correction −24 %. `volumeCorrection no` gives the paper's method.
//!
//! The optional second pass `mu < 0` is Taubin's (1995, "A signal processing approach to fair
//! surface design", SIGGRAPH '95, §4: the λ|μ algorithm) inflating step on the centres,
//! `x̄̄_i = x̄_i + μ (Σ_j w_ij x̄_j / Σ_j w_ij − x̄_i)`: our earlier answer to the shrinkage. It
//! takes back most of the shrinkage (−9 % at R = 12 d) but leaves a rougher surface (top-face
//! tilt 3.6° against the paper's 0.6°), so it is off by default.
//!
//! ## Parameters (names as in the paper)
//! | name | unit | default | meaning, and why this default |
//! |---|---|---|---|
//! | `lambda` (λ) | 1 | 0.9 | centre smoothing weight, eq. 6; the paper's value (in our reading). Smaller values keep the particle-scale bumps: λ = 0.5 (single pass) leaves a mean normal error of 6.8° and still shrinks by 0.6 d |
//! | `mu` (μ) | 1 | 0 | optional Taubin inflation step on the centres (above); off, since `volumeCorrection` keeps the volume without roughening the surface |
//! | `volumeCorrection` | bool | yes | move the mesh back by the averaged bias of the centre smoothing (above); `no` = the paper's surface |
//! | `kr` (k_r) | 1 | 4 | largest allowed ratio σ1/σk: caps the flattening at 4:1, the paper's value; higher values give thinner, spikier sheets at splashes |
//! | `ks` (k_s) | 1 | 1.0 | overall scale of Σ̃, dimensionless as explained above: 1 keeps interior kernels equal to the isotropic ones, so the bulk colour stays ≈ 1, the iso-value keeps its meaning and the splat cost equals the isotropic one. 1.5 smooths more (normal error 3.5° on the sphere) at 3.4× the splat cost |
//! | `kn` (k_n) | 1 | 0.5 | kernel radius factor for sparse particles (`N ≤ N_ε`): their support becomes `k_n h`; the paper's value; isolated droplets render as small spheres rather than blobs of radius h |
//! | `neps` (N_ε) | particles | 25 | neighbour count at or below which a particle is "sparse". The paper's value; a full neighbourhood with the defaults (r_i = 2h = 4 spacings) holds ≈ 260 particles, a flat free surface ≈ 130, so only spray and thin filaments fall under it |
//! | `radius_factor` | 1 | 2 | `r_i / h`, the WPCA neighbourhood radius in units of the kernel support: the paper's `r_i = 2h` |

use rayon::prelude::*;

use super::colour_field::Splat;
use super::eigen3::sym_eigen3;
use crate::math::{Mat3, Real, Vec3};
use crate::memory::{reserve, AllocError};
use crate::neighbors::CellGrid;
use crate::registry::{param, Default::*, Entry, Method, ParamError, Range};

/// Registry entry `anisotropic` of the `reconstruction` family.
pub(super) const ENTRY: Entry<super::Method, ()> = Entry {
    method: Method {
        name: "anisotropic",
        summary: "Yu & Turk kernels: smoothed centres, WPCA covariance, stretched ellipsoids",
        citation: "Yu & Turk 2010, sec. 3-4 (eqs. 6, 7, 15); volume transport: ours, Shepard 1968; Taubin 1995 for mu",
        params: &[
            param(
                "lambda",
                "-",
                Value(0.9),
                Range::Closed(0.0, 1.0),
                "centre smoothing weight λ (paper's value)",
            ),
            param(
                "mu",
                "-",
                Value(0.0),
                Range::Closed(-10.0, 0.0),
                "optional inflating second smoothing step on the centres (Taubin λ|μ); 0 = paper",
            ),
            param(
                "volumeCorrection",
                "bool",
                Value(1.0),
                Range::Any,
                "move the mesh back by the interpolated half-space bias of the centre smoothing, so it keeps the volume",
            ),
            param(
                "kr",
                "-",
                Value(4.0),
                Range::Closed(1.0, 1e6),
                "largest stretch ratio σ1/σk (paper's value)",
            ),
            param(
                "ks",
                "-",
                Value(1.0),
                Range::Positive,
                "kernel scale relative to a full neighbourhood (interior kernels = isotropic)",
            ),
            param(
                "kn",
                "-",
                Value(0.5),
                Range::Positive,
                "support factor of sparse particles (paper's value)",
            ),
            param(
                "neps",
                "-",
                Value(25.0),
                Range::NonNegative,
                "neighbour count at or below which a particle is sparse (paper's value)",
            ),
            param(
                "radiusFactor",
                "-",
                Value(2.0),
                Range::Positive,
                "WPCA radius r_i in units of the kernel support h",
            ),
        ],
    },
    build: |p, _| {
        let def = YuTurk2010::default();
        let yt = YuTurk2010 {
            lambda: p.get_or("lambda", def.lambda as f64) as Real,
            mu: p.get_or("mu", def.mu as f64) as Real,
            volume_correction: p.flag("volumeCorrection"),
            kr: p.get_or("kr", def.kr as f64) as Real,
            ks: p.get_or("ks", def.ks as f64) as Real,
            kn: p.get_or("kn", def.kn as f64) as Real,
            neps: p.get_or("neps", def.neps as f64).max(0.0) as usize,
            radius_factor: p.get_or("radiusFactor", def.radius_factor as f64) as Real,
        };
        yt.validate().map_err(|message| ParamError {
            key: "type",
            message,
        })?;
        Ok(super::Method::Anisotropic(yt))
    },
};

/// Parameters of the Yu & Turk (2010) anisotropic kernels (see the module table).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct YuTurk2010 {
    /// λ, centre smoothing weight (eq. 6), in [0, 1].
    pub lambda: Real,
    /// k_r, maximal stretch ratio σ1/σk, ≥ 1.
    pub kr: Real,
    /// k_s, scale of Σ̃ relative to a full neighbourhood (dimensionless, see module doc).
    pub ks: Real,
    /// k_n, support factor of sparse particles.
    pub kn: Real,
    /// N_ε, neighbour count at or below which a particle is sparse.
    pub neps: usize,
    /// r_i / h, WPCA neighbourhood radius in units of the kernel support.
    pub radius_factor: Real,
    /// μ ≤ 0, weight of a second, *inflating* smoothing step (Taubin 1995, λ|μ); 0 = the
    /// paper's single pass. Not part of Yu & Turk: see the module doc.
    pub mu: Real,
    /// Move every mesh vertex back by the kernel-weighted mean displacement of the kernel
    /// centres (see the module doc), so that centre smoothing keeps the fluid's volume.
    pub volume_correction: bool,
}

impl Default for YuTurk2010 {
    fn default() -> Self {
        Self {
            lambda: 0.9,
            kr: 4.0,
            ks: 1.0,
            kn: 0.5,
            neps: 25,
            radius_factor: 2.0,
            mu: 0.0,
            volume_correction: true,
        }
    }
}

impl YuTurk2010 {
    /// Checks the parameter ranges; returns a message for the first bad one.
    pub fn validate(&self) -> Result<(), String> {
        if !(0.0..=1.0).contains(&self.lambda) {
            return Err(format!("lambda = {} must lie in [0, 1]", self.lambda));
        }
        if !(self.kr >= 1.0 && self.kr.is_finite()) {
            return Err(format!("kr = {} must be ≥ 1", self.kr));
        }
        if !(self.ks > 0.0 && self.ks.is_finite()) {
            return Err(format!("ks = {} must be > 0", self.ks));
        }
        if !(self.kn > 0.0 && self.kn.is_finite()) {
            return Err(format!("kn = {} must be > 0", self.kn));
        }
        if !(self.mu <= 0.0 && self.mu.is_finite()) {
            return Err(format!("mu = {} must be ≤ 0", self.mu));
        }
        if !(self.radius_factor > 0.0 && self.radius_factor.is_finite()) {
            return Err(format!("radiusFactor = {} must be > 0", self.radius_factor));
        }
        Ok(())
    }

    /// The WPCA neighbourhood radius `r_i` \[m\] for kernel support `h` \[m\].
    pub fn neighbourhood_radius(&self, h: Real) -> Real {
        self.radius_factor * h
    }
}

/// Per-particle diagnostics of the WPCA, for tests and statistics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wpca {
    /// Neighbours inside r_i, self excluded; `u32::MAX` for a deep particle, whose sums
    /// were skipped ([`super::interior`]).
    pub neighbours: u32,
    /// Eigenvalues of C \[m²\], descending.
    pub sigma: [Real; 3],
    /// Σ̃ (dimensionless), in the order of `sigma`.
    pub sigma_tilde: [Real; 3],
    /// The part of the centre's smoothing shift \[m\] that a uniform fluid half-space explains
    /// (`λ · min(bias, |m|) m̂`, [`half_space_bias`]): the systematic inward pull at a surface.
    pub bias: Vec3,
    /// `Σ_j w_ij V_j / ∫ w dV`: 1 in the bulk, ½ on a flat surface.
    pub fill: Real,
}

/// Builds the anisotropic splats of all particles. `x` must be the cell-sorted positions that
/// `grid` was sorted with (any cell size works; r_i is the natural one), `vol[j] = m_j/ρ_j`,
/// `h` the support \[m\]. The covariance and Σ̃ come from the original positions; the kernel
/// centres are the λ-smoothed (and, with `mu ≠ 0`, μ-inflated) positions. Particles flagged in
/// `deep` ([`super::interior::deep_particles`] with a radius ≥ r_i) get the isotropic kernel
/// `Σ̃ = k_s I` at their own position, what the sums of a full ball give, without the sums.
/// Returns the splats and the per-particle diagnostics. Deterministic: every particle's sums run
/// over its neighbours in the grid's fixed order. The per-particle buffers (the kernels and
/// their diagnostics, ~200 bytes a particle at the peak) are allocated fallibly.
pub fn anisotropic_splats(
    x: &[Vec3],
    vol: &[Real],
    deep: &[bool],
    grid: &CellGrid,
    h: Real,
    p: &YuTurk2010,
) -> Result<(Vec<Splat>, Vec<Wpca>), AllocError> {
    let n = x.len();
    let what = "the surface's anisotropic kernels";
    let ri = p.neighbourhood_radius(h);
    let inv_ri = 1.0 / ri;
    let sigma_full = 0.15 * ri * ri;
    let scale = p.ks / sigma_full;
    let inv_ri3 = inv_ri * inv_ri * inv_ri;
    // ∫ w dV over the full ball of radius r_i: (2π/3) r_i³
    let inv_full = 1.0 / (2.0 * std::f64::consts::PI as Real / 3.0 * ri * ri * ri);
    let soa = Soa::new(x, [vol.to_vec()]);

    // the outputs, and the smoothed centres the μ pass reads: three arrays filled in place
    let (mut centres, mut splats, mut wpca) = (Vec::new(), Vec::new(), Vec::new());
    reserve(&mut centres, n, what, n)?;
    reserve(&mut splats, n, what, n)?;
    reserve(&mut wpca, n, what, n)?;
    let mut out = (centres, (splats, wpca));
    out.par_extend((0..x.len()).into_par_iter().map(|i| {
        let xi = x[i];
        if deep[i] {
            // deep in the water: the WPCA of a full ball is the isotropic kernel at x_i
            let st = [p.ks; 3];
            return (
                xi,
                (
                    splat_from(xi, &Mat3::identity(), st, h, vol[i]),
                    Wpca {
                        neighbours: u32::MAX,
                        sigma: [sigma_full; 3],
                        sigma_tilde: st,
                        bias: Vec3::zeros(),
                        fill: 1.0,
                    },
                ),
            );
        }
        let m = moments(&soa, grid, xi, ri, inv_ri3);
        let (sw, swv, s1, s2) = (m.sw, m.swv, m.s1, m.s2);
        // the particle itself is always inside its own ball
        let count = m.count.saturating_sub(1);
        let mean = s1 / sw;
        let centre = xi + mean * p.lambda;
        // the part of the smoothing shift a uniform half-space explains (module doc)
        let m = mean.norm();
        let bias = if m > 0.0 {
            let b = half_space_bias((swv * inv_full) as f64) as Real * ri;
            mean * (p.lambda * b.min(m) / m)
        } else {
            Vec3::zeros()
        };
        let c = Mat3::new(
            s2[0] / sw - mean.x * mean.x,
            s2[3] / sw - mean.x * mean.y,
            s2[4] / sw - mean.x * mean.z,
            s2[3] / sw - mean.x * mean.y,
            s2[1] / sw - mean.y * mean.y,
            s2[5] / sw - mean.y * mean.z,
            s2[4] / sw - mean.x * mean.z,
            s2[5] / sw - mean.y * mean.z,
            s2[2] / sw - mean.z * mean.z,
        );
        let e = sym_eigen3(&c);
        let sigma = e.values;
        let (st, r) = if count as usize > p.neps && sigma[0] > 0.0 {
            let floor = sigma[0] / p.kr;
            (
                [
                    scale * sigma[0],
                    scale * sigma[1].max(floor),
                    scale * sigma[2].max(floor),
                ],
                e.vectors,
            )
        } else {
            ([p.kn; 3], Mat3::identity())
        };
        let splat = splat_from(centre, &r, st, h, vol[i]);
        (
            centre,
            (
                splat,
                Wpca {
                    neighbours: count,
                    sigma,
                    sigma_tilde: st,
                    bias,
                    fill: swv * inv_full,
                },
            ),
        )
    }));
    let (centres, (mut splats, mut wpca)) = out;
    if p.volume_correction {
        let b: Vec<Vec3> = wpca.iter().map(|w| w.bias).collect();
        let pb = Soa::new(
            x,
            [
                b.iter().map(|b| b.norm_squared().powi(4)).collect(),
                b.iter().map(|b| b.x).collect(),
                b.iter().map(|b| b.y).collect(),
                b.iter().map(|b| b.z).collect(),
            ],
        );
        let smooth: Vec<Vec3> = (0..x.len())
            .into_par_iter()
            .map(|i| {
                if wpca[i].fill > FILL_DEEP {
                    return Vec3::zeros();
                }
                let (sw, s1) = soft_max_mean(&pb, grid, x[i], ri, inv_ri3);
                if sw > 0.0 {
                    s1 / sw
                } else {
                    b[i]
                }
            })
            .collect();
        wpca.iter_mut().zip(smooth).for_each(|(w, b)| w.bias = b);
    }
    if p.mu == 0.0 {
        return Ok((splats, wpca));
    }
    // second (Taubin μ) pass with the same weights, applied to the once-smoothed centres
    let c1 = centres;
    splats.par_iter_mut().enumerate().for_each(|(i, s)| {
        let mut sw = 0.0 as Real;
        let mut s1 = Vec3::zeros();
        grid.for_each_neighbor(x, &x[i], ri, |j, _d, d2| {
            let w = 1.0 - d2 * d2.sqrt() * inv_ri3;
            sw += w;
            s1 += (c1[j] - c1[i]) * w;
        });
        s.centre = c1[i] + s1 * (p.mu / sw);
    });
    Ok((splats, wpca))
}

/// Candidates tested at once in the neighbour sums: eight independent partial sums per
/// quantity, so the compiler can run one candidate per SIMD lane (the sums of one particle are
/// still added in a fixed order, so nothing depends on the thread count).
const LANES: usize = 8;

/// One array per coordinate of the cell-sorted particles plus `N` per-particle values.
struct Soa<const N: usize> {
    x: Vec<Real>,
    y: Vec<Real>,
    z: Vec<Real>,
    v: [Vec<Real>; N],
}

impl<const N: usize> Soa<N> {
    fn new(p: &[Vec3], v: [Vec<Real>; N]) -> Self {
        Self {
            x: p.iter().map(|p| p.x).collect(),
            y: p.iter().map(|p| p.y).collect(),
            z: p.iter().map(|p| p.z).collect(),
            v,
        }
    }
}

/// Calls `f(x, y, z, v)` with the candidates of the cells that the ball `(c, r)` meets, in
/// the grid's order, eight at a time (`LANES`); the last chunk of a row is padded with
/// candidates far outside any ball (`FAR`, with values 0).
#[inline(always)]
fn for_each_chunk<const N: usize>(
    p: &Soa<N>,
    grid: &CellGrid,
    c: &Vec3,
    r: Real,
    mut f: impl FnMut(&[Real; LANES], &[Real; LANES], &[Real; LANES], &[[Real; LANES]; N]),
) {
    grid.for_each_slice(c, r, |range| {
        let (x, y, z) = (
            &p.x[range.clone()],
            &p.y[range.clone()],
            &p.z[range.clone()],
        );
        let v: [&[Real]; N] = std::array::from_fn(|q| &p.v[q][range.clone()]);
        let n = x.len() / LANES * LANES;
        let chunk = |s: &[Real], k: usize| -> [Real; LANES] { s[k..k + LANES].try_into().unwrap() };
        let mut k = 0;
        while k < n {
            let vk = v.map(|s| chunk(s, k));
            f(&chunk(x, k), &chunk(y, k), &chunk(z, k), &vk);
            k += LANES;
        }
        if k < x.len() {
            let pad = |s: &[Real], fill: Real| -> [Real; LANES] {
                let mut a = [fill; LANES];
                a[..s.len() - k].copy_from_slice(&s[k..]);
                a
            };
            let vk = v.map(|s| pad(s, 0.0));
            f(&pad(x, FAR), &pad(y, FAR), &pad(z, FAR), &vk);
        }
    });
}

/// A coordinate [m] no particle has: padding candidates outside every ball (finite, so that
/// `0 · FAR` is 0 and `FAR²` stays finite in f32).
const FAR: Real = 1.0e15;

/// The weighted sums of the WPCA over the ball of radius `ri` around `xi`.
struct Moments {
    /// `Σ w`.
    sw: Real,
    /// `Σ w V`.
    swv: Real,
    /// `Σ w (x_j − x_i)`.
    s1: Vec3,
    /// `Σ w o oᵀ` as `xx, yy, zz, xy, xz, yz`, `o = x_j − x_i`.
    s2: [Real; 6],
    /// Particles inside the ball, itself included.
    count: u32,
}

#[inline(always)]
fn moments(p: &Soa<1>, grid: &CellGrid, xi: Vec3, ri: Real, inv_ri3: Real) -> Moments {
    let r2 = ri * ri;
    let mut a = [[0.0 as Real; LANES]; 11];
    let mut n = [0u32; LANES];
    for_each_chunk(p, grid, &xi, ri, |x, y, z, v| {
        for l in 0..LANES {
            let (ox, oy, oz) = (x[l] - xi.x, y[l] - xi.y, z[l] - xi.z);
            let d2 = ox * ox + oy * oy + oz * oz;
            let inside = d2 < r2;
            let w = if inside {
                1.0 - d2 * d2.sqrt() * inv_ri3
            } else {
                0.0
            };
            a[0][l] += w;
            a[1][l] += w * v[0][l];
            a[2][l] += w * ox;
            a[3][l] += w * oy;
            a[4][l] += w * oz;
            a[5][l] += w * ox * ox;
            a[6][l] += w * oy * oy;
            a[7][l] += w * oz * oz;
            a[8][l] += w * ox * oy;
            a[9][l] += w * ox * oz;
            a[10][l] += w * oy * oz;
            n[l] += inside as u32;
        }
    });
    let t = a.map(|lanes| lanes.iter().sum::<Real>());
    Moments {
        sw: t[0],
        swv: t[1],
        s1: Vec3::new(t[2], t[3], t[4]),
        s2: [t[5], t[6], t[7], t[8], t[9], t[10]],
        count: n.iter().sum(),
    }
}

/// `(Σ w_ij |b_j|⁸, Σ w_ij |b_j|⁸ b_j)` over the ball of radius `ri` around `xi`, with the
/// values `[|b|⁸, b_x, b_y, b_z]` in `p.v` (the soft maximum of the module doc, step 2).
#[inline(always)]
fn soft_max_mean(p: &Soa<4>, grid: &CellGrid, xi: Vec3, ri: Real, inv_ri3: Real) -> (Real, Vec3) {
    let r2 = ri * ri;
    let mut a = [[0.0 as Real; LANES]; 4];
    for_each_chunk(p, grid, &xi, ri, |x, y, z, v| {
        for l in 0..LANES {
            let (ox, oy, oz) = (x[l] - xi.x, y[l] - xi.y, z[l] - xi.z);
            let d2 = ox * ox + oy * oy + oz * oz;
            let w = if d2 < r2 {
                (1.0 - d2 * d2.sqrt() * inv_ri3) * v[0][l]
            } else {
                0.0
            };
            a[0][l] += w;
            a[1][l] += w * v[1][l];
            a[2][l] += w * v[2][l];
            a[3][l] += w * v[3][l];
        }
    });
    let t = a.map(|lanes| lanes.iter().sum::<Real>());
    (t[0], Vec3::new(t[1], t[2], t[3]))
}

/// A particle of larger fill lies deeper than `0.65 r_i` (`fill(0.65) = 0.955`, plus a margin
/// for the lattice noise of the fill) while its kernel reaches at most `h = r_i/2`: its kernel
/// never touches the surface, so its transport is not needed.
const FILL_DEEP: Real = 0.97;

/// The mean offset, in units of `r_i`, that the weights `w(r) = 1 − (r/r_i)³` give a particle
/// inside a uniform fluid half-space whose weighted fill is `fill = Σ_j w_ij V_j / ∫ w dV`
/// (1 in the bulk, ½ on the continuum's surface); it points away from the surface.
///
/// For a particle at distance `δ = τ r_i` inside a flat surface, the weight missing beyond the
/// surface is `2π r_i³ ∫_τ^1 g(t) dt` and its first moment `2π r_i⁴ ∫_τ^1 t g(t) dt`, with
/// `g(t) = ∫_|t|^1 s (1 − s³) ds = 3/10 − t²/2 + |t|⁵/5` (the ball sliced into planes
/// `z = t r_i`). With `A(t) = 3t/10 − t³/6 + t⁵|t|/30` and `B(t) = 3t²/20 − t⁴/8 + |t|⁷/35`:
/// `fill(τ) = 1/2 + 3 A(τ)` and `bias(τ) = (B(1) − B(τ)) / (1/6 + A(τ))`. We invert `fill`
/// (monotone; bisection) for `τ` and return `bias`. No fluid lies outside a continuum, so a
/// fill below ½ (a particle standing out of its layer, spray) is read as ½: its smoothing is
/// noise removal, not bias. On the surface (`τ = 0`) the bias is `6 B(1) = 0.32`.
pub fn half_space_bias(fill: f64) -> f64 {
    let a = |t: f64| 0.3 * t - t * t * t / 6.0 + t.powi(5) * t.abs() / 30.0;
    let b = |t: f64| 0.15 * t * t - t.powi(4) / 8.0 + t.abs().powi(7) / 35.0;
    if fill.is_nan() || fill >= 1.0 {
        return 0.0;
    }
    let fill = fill.max(0.5);
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if 0.5 + 3.0 * a(mid) < fill {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let tau = 0.5 * (lo + hi);
    ((b(1.0) - b(tau)) / (1.0 / 6.0 + a(tau))).clamp(0.0, 1.0)
}

/// The splat of `G = (1/h) R Σ̃⁻¹ Rᵀ` centred at `centre` for a particle of volume `vol`.
pub fn splat_from(centre: Vec3, r: &Mat3, st: [Real; 3], h: Real, vol: Real) -> Splat {
    // A = GᵀG = (1/h²) R Σ̃⁻² Rᵀ ; A⁻¹ = h² R Σ̃² Rᵀ
    let inv2 = [
        1.0 / (st[0] * st[0]),
        1.0 / (st[1] * st[1]),
        1.0 / (st[2] * st[2]),
    ];
    let ih2 = 1.0 / (h * h);
    let el = |p: usize, q: usize| -> Real {
        (0..3)
            .map(|k| r[(p, k)] * r[(q, k)] * inv2[k])
            .sum::<Real>()
            * ih2
    };
    let ext = |p: usize| -> Real {
        ((0..3)
            .map(|k| r[(p, k)] * r[(p, k)] * st[k] * st[k])
            .sum::<Real>())
        .sqrt()
            * h
    };
    let smin = st[0].min(st[1]).min(st[2]);
    Splat {
        centre,
        a: [el(0, 0), el(1, 1), el(2, 2), el(0, 1), el(0, 2), el(1, 2)],
        amp: vol / (h * h * h * st[0] * st[1] * st[2]),
        ext: Vec3::new(ext(0), ext(1), ext(2)),
        gmax: 1.0 / (h * smin),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{CubicSpline, KernelSet};

    #[test]
    fn splat_of_identity_is_isotropic() {
        let s = splat_from(Vec3::zeros(), &Mat3::identity(), [1.0; 3], 0.1, 1e-3);
        let t = Splat::isotropic(Vec3::zeros(), 0.1, 1e-3);
        for k in 0..6 {
            assert!((s.a[k] - t.a[k]).abs() <= 1e-4 * t.a[0]);
        }
        assert!((s.amp - t.amp).abs() <= 1e-5 * t.amp);
    }

    #[test]
    fn anisotropic_kernel_integrates_to_the_particle_volume() {
        // a rotated, 4:1 flattened kernel: ∫ W = vol (the det G normalisation)
        let r = nalgebra::Rotation3::from_euler_angles(0.4, 0.2, -0.9).into_inner();
        let h = 1.0;
        let s = splat_from(Vec3::zeros(), &r, [1.2, 0.9, 0.3], h, 1.0);
        let k1 = CubicSpline::new(1.0);
        let n = 120;
        let lo = -s.ext;
        let dx = (s.ext * 2.0) / n as Real;
        let mut sum = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    let p = lo
                        + Vec3::new(
                            (i as Real + 0.5) * dx.x,
                            (j as Real + 0.5) * dx.y,
                            (k as Real + 0.5) * dx.z,
                        );
                    sum += s.value(&k1, &p) as f64;
                }
            }
        }
        let integral = sum * (dx.x * dx.y * dx.z) as f64;
        assert!((integral - 1.0).abs() < 5e-3, "∫W = {integral}");
        // the AABB is tight: the support touches each face
        for ax in 0..3 {
            let mut e = Vec3::zeros();
            e[ax] = 1.0;
            // point of the ellipsoid extreme along e: A⁻¹e / sqrt(eᵀA⁻¹e)
            let ainv = (s_mat(&s)).try_inverse().unwrap();
            let p = ainv * e / (e.dot(&(ainv * e))).sqrt();
            assert!(
                (p[ax] - s.ext[ax]).abs() < 1e-4,
                "{} vs {}",
                p[ax],
                s.ext[ax]
            );
            assert!((s.q(&p) - 1.0).abs() < 1e-4);
        }
        let _ = k1.support();
    }

    /// Law: the closed form of the half-space fill and bias equals a direct quadrature of the
    /// weights `1 − r³` over the unit ball cut by the plane `z = τ` (fluid below). Tolerance:
    /// 2e-3 (midpoint rule, 160³ cells).
    #[test]
    fn half_space_bias_matches_quadrature() {
        for tau in [0.0f64, 0.2, 0.45, 0.8] {
            let n = 160;
            let h = 2.0 / n as f64;
            let (mut full, mut s0, mut s1) = (0.0, 0.0, 0.0);
            for i in 0..n {
                for j in 0..n {
                    for k in 0..n {
                        let p = [i, j, k].map(|c| -1.0 + (c as f64 + 0.5) * h);
                        let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
                        if r >= 1.0 {
                            continue;
                        }
                        let w = 1.0 - r * r * r;
                        full += w;
                        if p[2] <= tau {
                            s0 += w;
                            s1 += w * p[2];
                        }
                    }
                }
            }
            let fill = s0 / full;
            let bias = -s1 / s0;
            let got = half_space_bias(fill);
            println!(
                "τ = {tau}: fill {fill:.4}, bias by quadrature {bias:.4}, closed form {got:.4}"
            );
            assert!((got - bias).abs() < 2e-3, "τ = {tau}: {got} vs {bias}");
        }
        assert_eq!(half_space_bias(1.0), 0.0);
        assert!((half_space_bias(0.2) - half_space_bias(0.5)).abs() < 1e-12);
    }

    fn s_mat(s: &Splat) -> Mat3 {
        let a = s.a;
        Mat3::new(a[0], a[3], a[4], a[3], a[1], a[5], a[4], a[5], a[2])
    }
}
