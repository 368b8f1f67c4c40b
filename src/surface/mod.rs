//! Surface reconstruction: particles → colour field on a sparse grid → marching cubes → an
//! indexed, closed, outward-oriented triangle mesh with analytic normals.
//!
//! # Pipeline
//! 1. **Kernels.** Each particle `j` gets a kernel centre `r̄_j` and a kernel `W_j`
//!    ([`colour_field::Splat`]):
//!    * [`Method::Isotropic`]: `r̄_j = r_j`, `W_j = W(·, h)` of the chosen kernel set;
//!    * [`Method::Anisotropic`]: Yu & Turk (2010) — the particles are cell-sorted
//!      ([`crate::neighbors::CellGrid`], cell = `r_i = 2h`), and for every particle the weighted
//!      mean smooths the centre (λ, plus our Taubin inflation step μ against shrinkage), the
//!      weighted covariance's eigen-decomposition ([`eigen3`]) stretches the kernel along the
//!      surface and flattens it across (`kr`, `ks`, `kn`, `neps`) — see
//!      [`anisotropic_yu_turk2010`]. The cell grid stores cells only where the particles are (a
//!      sparse cell table when they are spread thinly), so two particles 1 km apart cost two
//!      cells, not a dense grid over the box between them (once 62 TB).
//! 2. **Colour field** `c(r) = Σ_j (m_j/ρ_j) W_j(r − r̄_j)` ([`colour_field`]), evaluated on the
//!    vertices of a sparse grid of 16³-cell blocks kept in a hash map ([`sparse_grid`]); each
//!    kernel touches only the vertices inside its ellipsoid (row chords of its tight AABB). The
//!    blocks are processed independently and dropped once meshed, so the grid never exists
//!    whole: memory is the particles, the kernels, the block lists and the mesh. The only
//!    size limit is the `i32` vertex index: a span of more than 2³⁰ cells is refused
//!    ([`SurfaceError::TooLarge`]).
//! 3. **Marching cubes** per block ([`marching_cubes`]) with a 256-case table generated from the
//!    cube's face topology ([`marching_cubes::tables`]): one vertex per crossed grid edge,
//!    shared across cells and blocks (no duplicates, no cracks), triangles counter-clockwise
//!    seen from outside (normals out of the water).
//! 4. **Normals** `n = −∇c/|∇c|` analytically from the kernel gradients at each mesh vertex;
//!    optional Shepard-normalised velocity per vertex; with anisotropic kernels, each vertex
//!    moved back by the interpolated bias of the centre smoothing, so the volume is kept.
//! 5. **Post-processing** ([`postprocess`]): removal of pieces smaller than
//!    `minPieceParticles` particle volumes, topology-preserving contraction of marching-cubes
//!    slivers and barnacles, Taubin λ|μ smoothing of the vertices, the piece filter again,
//!    optional normal smoothing.
//!
//! Before step 1, with `spray drop` or `spray spheres`, the particles with fewer than
//! `minNeighbours` neighbours are set aside ([`spray`]); `spheres` meshes each as an icosphere
//! of its volume after step 5.
//!
//! Blocks are processed in parallel (rayon); vertex numbering follows block key order and local
//! edge order, and each vertex's sums run over particles in a fixed order, so the mesh is
//! bitwise identical for any thread count.
//!
//! # Parameters
//! | parameter | unit | default ([`SurfaceParams::for_spacing`]`(d)`) | reason |
//! |---|---|---|---|
//! | `method` | – | `Anisotropic(YuTurk2010::default())` | smooth surfaces that keep thin sheets and sharp features where isotropic kernels give blobs (Yu & Turk 2010, "Reconstructing surfaces of particle-based fluids using anisotropic kernels") |
//! | `kernel` | – | `cubicSpline` | the M4 spline has the widest, most Gaussian-like core of the offered C² compact kernels at a given support, hence the least bumpy isotropic field; cheap to evaluate. `wendlandC2` is a fine alternative (`muller2003` poly6 works, but its narrow core makes isotropic surfaces bumpier) |
//! | `particle_spacing` | m | `d` | reference length: defaults below are multiples of it, and the particle volume is `d³` when `mass ≤ 0` |
//! | `kernel_radius` | m (absolute) | `2 d` | the support `h` of the isotropic kernel (= 2 × the smoothing length of the cubic spline); spans ≈ 4 particles across a diameter, the usual SPH neighbourhood (≈ 30 neighbours); the anisotropic WPCA radius is `2h` |
//! | `cell_size` | m (absolute) | `d / 2` | marching-cubes cell; `h/4` resolves the kernel's fall-off with 4 cells and keeps the surface's grid error (≈ cell²·curvature) far below the particle scale. Cost grows as `cell⁻³` |
//! | `iso_value` | 1 | `0.5` | level of the colour field (≈ 1 in the bulk): at a flat free surface the half-space integral of any normalised symmetric kernel is ½ exactly where the continuum fluid ends, `d/2` beyond the last particle layer, so 0.5 puts the surface where the particles' volume ends. Measured (isotropic, lattice sphere R = 10 d): radius −0.035 d, volume −1.0 % of N d³. With anisotropic kernels the surface hugs the outer layer and the iso-value moves it little (0.2…0.5 changes the radius by < 0.1 d); see [`anisotropic_yu_turk2010`] for its offset |
//! | `attributes` | – | `false` | interpolate velocity to the vertices (costs one more kernel sum per vertex) |
//! | `post` | – | [`PostProcess::default`] | Taubin smoothing (20 pairs), pieces under 8 particle volumes removed, no normal smoothing: see [`postprocess`] |
//!
//! Anisotropy parameters (`lambda`, `kr`, `ks`, `kn`, `neps`, `radius_factor`): see the table in
//! [`anisotropic_yu_turk2010`].

pub mod anisotropic_yu_turk2010;
pub mod colour_field;
pub mod eigen3;
pub mod interior;
pub mod marching_cubes;
pub mod mesh;
pub mod postprocess;
pub mod sparse_grid;
pub mod spray;

use std::time::Instant;

use rayon::prelude::*;

pub use anisotropic_yu_turk2010::YuTurk2010;
pub use mesh::{topology, Mesh, Topology};
pub use postprocess::{PostProcess, Smoothing, Taubin1995};

use crate::kernel::{KernelChoice, KernelSet};
use crate::math::{Real, Vec3};
use crate::memory::reserve;
use crate::neighbors::CellGrid;
use crate::registry::{Entry, Family};
use colour_field::Splat;

/// The `reconstruction` family of `system/surfaceDict`: one line per method.
pub static FAMILY: Family<Method, ()> = Family {
    key: "reconstruction",
    default: "anisotropic",
    entries: &[ISOTROPIC, anisotropic_yu_turk2010::ENTRY],
};

const ISOTROPIC: Entry<Method, ()> = Entry {
    method: crate::registry::Method {
        name: "isotropic",
        summary: "colour field c = Σ m_j/ρ_j W(r − r_j, h) with spherical kernels",
        citation: "Müller, Charypar & Gross 2003, eq. 15; marching cubes: Lorensen & Cline 1987",
        params: &[],
    },
    build: |_, _| Ok(Method::Isotropic),
};
use marching_cubes::{assemble, process_block, BlockMesh, Ctx, Scratch};
use sparse_grid::{build_block_lists, GridSpec, BLOCK};

/// How the kernels are built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Spherical kernels of support `kernel_radius` at the particle positions.
    Isotropic,
    /// Yu & Turk (2010) anisotropic kernels.
    Anisotropic(YuTurk2010),
}

/// Reconstruction parameters (see the module table for units, defaults and reasons).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceParams {
    /// Isotropic or anisotropic kernels.
    pub method: Method,
    /// Kernel set whose value kernel is the radial profile `P`.
    pub kernel: KernelChoice,
    /// Particle spacing `d` \[m\]: reference length; particle volume when `mass ≤ 0`.
    pub particle_spacing: Real,
    /// Support radius `h` of the isotropic kernel \[m\] (absolute).
    pub kernel_radius: Real,
    /// Marching-cubes cell edge \[m\] (absolute).
    pub cell_size: Real,
    /// Iso-value of the colour field (dimensionless, in (0, 1)).
    pub iso_value: Real,
    /// Interpolate per-vertex attributes (velocity) when the input has them.
    pub attributes: bool,
    /// Mesh smoothing, small-piece removal and normal smoothing after marching cubes.
    pub post: PostProcess,
    /// What happens to particles with too few neighbours ([`spray`]).
    pub spray: spray::Spray,
}

impl SurfaceParams {
    /// The defaults for particle spacing `d` \[m\]: anisotropic, cubic spline, `h = 2d`,
    /// `cell = d/2`, iso 0.5.
    pub fn for_spacing(d: Real) -> Self {
        Self {
            method: Method::Anisotropic(YuTurk2010::default()),
            kernel: KernelChoice::CubicSpline,
            particle_spacing: d,
            kernel_radius: 2.0 * d,
            cell_size: 0.5 * d,
            iso_value: 0.5,
            attributes: false,
            post: PostProcess::default(),
            spray: spray::Spray::None,
        }
    }

    /// Same parameters with isotropic kernels.
    pub fn isotropic(mut self) -> Self {
        self.method = Method::Isotropic;
        self
    }

    /// Checks every parameter's range and their combinations, before any particle is read.
    pub fn validate(&self) -> Result<(), SurfaceError> {
        let bad = |m: String| Err(SurfaceError::InvalidParameter(m));
        if !(self.kernel_radius > 0.0 && self.kernel_radius.is_finite()) {
            return bad(format!(
                "kernel_radius = {} m must be > 0",
                self.kernel_radius
            ));
        }
        if !(self.cell_size > 0.0 && self.cell_size.is_finite()) {
            return bad(format!("cell_size = {} m must be > 0", self.cell_size));
        }
        if self.kernel_radius / self.cell_size > 64.0 {
            return bad(format!(
                "kernel_radius/cell_size = {} > 64: each particle would touch > 10⁶ grid vertices",
                self.kernel_radius / self.cell_size
            ));
        }
        if !(self.iso_value > 0.0 && self.iso_value.is_finite()) {
            return bad(format!("iso_value = {} must be > 0", self.iso_value));
        }
        if let Method::Anisotropic(p) = &self.method {
            p.validate().map_err(SurfaceError::InvalidParameter)?;
        }
        self.post
            .validate()
            .map_err(SurfaceError::InvalidParameter)?;
        Ok(())
    }
}

/// The particles to reconstruct from.
#[derive(Debug, Clone, Copy)]
pub struct ParticleInput<'a> {
    /// Positions \[m\].
    pub x: &'a [Vec3],
    /// Densities [kg/m³]; `None` → every particle has `rho0`.
    pub rho: Option<&'a [Real]>,
    /// Velocities [m/s], for the vertex attribute.
    pub v: Option<&'a [Vec3]>,
    /// Particle mass \[kg\] (all equal); `≤ 0` → volume `particle_spacing³`.
    pub mass: Real,
    /// Rest density [kg/m³].
    pub rho0: Real,
}

/// Counts and timings of one reconstruction. Times are wall-clock seconds; the splat and
/// marching-cubes work run fused per block, and `t_splat` / `t_mc` split that phase's wall time
/// in proportion to the thread-time each part took.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SurfaceStats {
    /// Particles in.
    pub particles: usize,
    /// Particles flagged sparse (`N ≤ N_ε`, anisotropic only).
    pub sparse_particles: usize,
    /// Particles deep inside the water ([`interior`]): no anisotropy computed, their kernels
    /// mark the grid as inside instead of being evaluated.
    pub deep_particles: usize,
    /// Grid vertices owned by the stored blocks (`blocks · 16³`).
    pub grid_vertices_touched: u64,
    /// Kernel evaluations on grid vertices.
    pub kernel_evaluations: u64,
    /// Blocks stored.
    pub blocks: usize,
    /// Mesh vertices.
    pub vertices: usize,
    /// Mesh triangles.
    pub triangles: usize,
    /// Cell-sort of the particles and the deep-particle test \[s\].
    pub t_neighbors: f64,
    /// WPCA, eigen-decompositions, kernel set-up \[s\].
    pub t_anisotropy: f64,
    /// Block lists \[s\].
    pub t_blocks: f64,
    /// Colour-field evaluation on the grid \[s\].
    pub t_splat: f64,
    /// Marching cubes, normals, attributes \[s\].
    pub t_mc: f64,
    /// Global vertex numbering and reference resolution \[s\].
    pub t_assemble: f64,
    /// Mesh smoothing, piece removal, normal smoothing \[s\].
    pub t_post: f64,
    /// Pieces removed as smaller than `minPieceParticles` particle volumes.
    pub pieces_removed: usize,
    /// Particles classified as spray (dropped or meshed as spheres; 0 with `spray none`).
    pub spray_particles: usize,
    /// Short edges and valence-3 vertices contracted by the sliver removal.
    pub collapsed: usize,
    /// Everything \[s\].
    pub t_total: f64,
}

/// Why a reconstruction failed.
#[derive(Debug, thiserror::Error)]
pub enum SurfaceError {
    /// A parameter is out of range.
    #[error("invalid surface parameter: {0}")]
    InvalidParameter(String),
    /// An optional particle array does not match the positions.
    #[error("{name} has {got} entries but there are {expected} positions")]
    LengthMismatch {
        /// Which array.
        name: &'static str,
        /// Its length.
        got: usize,
        /// Number of positions.
        expected: usize,
    },
    /// A position, density or volume is not finite/positive.
    #[error("particle {index}: {what}")]
    BadParticle {
        /// Particle index in the input.
        index: usize,
        /// What is wrong.
        what: String,
    },
    /// The grid would exceed the index range.
    #[error("grid too large: {0}")]
    TooLarge(String),
    /// A per-particle buffer could not be allocated.
    #[error("{0}")]
    Memory(#[from] crate::memory::AllocError),
    /// A consistency check failed (a bug: please report).
    #[error("internal error: {0}")]
    Internal(String),
}

/// Reconstructs the surface of `input` (empty input → empty mesh).
pub fn reconstruct(
    input: &ParticleInput,
    params: &SurfaceParams,
) -> Result<(Mesh, SurfaceStats), SurfaceError> {
    let Some(min_nb) = params.spray.min_neighbours() else {
        return crate::with_kernel!(params.kernel, K => reconstruct_with::<K>(input, params));
    };
    // spray: classify, reconstruct the rest, then (for `spheres`) mesh the spray
    let t_start = Instant::now();
    params.validate()?;
    check_input(input)?;
    let is_spray = spray::classify(input.x, params.kernel_radius, min_nb);
    let keep: Vec<usize> = (0..input.x.len()).filter(|&i| !is_spray[i]).collect();
    let pick = |a: &[Vec3], idx: &[usize]| -> Vec<Vec3> { idx.iter().map(|&i| a[i]).collect() };
    let x = pick(input.x, &keep);
    let rho: Option<Vec<Real>> = input.rho.map(|r| keep.iter().map(|&i| r[i]).collect());
    let v: Option<Vec<Vec3>> = input.v.map(|v| pick(v, &keep));
    let rest = ParticleInput {
        x: &x,
        rho: rho.as_deref(),
        v: v.as_deref(),
        ..*input
    };
    let (mut mesh, mut stats) =
        crate::with_kernel!(params.kernel, K => reconstruct_with::<K>(&rest, params))?;
    stats.particles = input.x.len();
    stats.spray_particles = input.x.len() - keep.len();
    if let spray::Spray::Spheres { subdivisions, .. } = params.spray {
        let t5 = Instant::now();
        let idx: Vec<usize> = (0..input.x.len()).filter(|&i| is_spray[i]).collect();
        let vols: Vec<Real> = if idx.is_empty() {
            Vec::new()
        } else {
            let rule = volume_rule(input, params)?;
            idx.iter()
                .map(|&i| particle_volume(input, rule, i))
                .collect::<Result<_, _>>()?
        };
        let vel = (params.attributes && input.v.is_some()).then(|| pick(input.v.unwrap(), &idx));
        spray::append_spheres(
            &mut mesh,
            &pick(input.x, &idx),
            &vols,
            vel.as_deref(),
            subdivisions,
        );
        stats.t_post += t5.elapsed().as_secs_f64();
        stats.vertices = mesh.vertices.len();
        stats.triangles = mesh.triangles.len();
    }
    stats.t_total = t_start.elapsed().as_secs_f64();
    Ok((mesh, stats))
}

/// Array lengths and finite positions.
fn check_input(input: &ParticleInput) -> Result<(), SurfaceError> {
    let n = input.x.len();
    if let Some(r) = input.rho {
        if r.len() != n {
            return Err(SurfaceError::LengthMismatch {
                name: "rho",
                got: r.len(),
                expected: n,
            });
        }
    }
    if let Some(v) = input.v {
        if v.len() != n {
            return Err(SurfaceError::LengthMismatch {
                name: "v",
                got: v.len(),
                expected: n,
            });
        }
    }
    if let Some(i) = input
        .x
        .iter()
        .position(|p| !p.iter().all(|c| c.is_finite()))
    {
        return Err(SurfaceError::BadParticle {
            index: i,
            what: "non-finite position".into(),
        });
    }
    Ok(())
}

/// How the particle volumes come about, checked once: `Some(d³)` for every particle when the
/// input has no mass, `None` for `m/ρ_i`.
fn volume_rule(
    input: &ParticleInput,
    params: &SurfaceParams,
) -> Result<Option<Real>, SurfaceError> {
    if input.mass > 0.0 {
        #[allow(
            clippy::neg_cmp_op_on_partial_ord,
            reason = "a NaN rho0 must be refused too"
        )]
        if !(input.rho0 > 0.0) && input.rho.is_none() {
            return Err(SurfaceError::InvalidParameter(format!(
                "rho0 = {} must be > 0 when no densities are given",
                input.rho0
            )));
        }
        Ok(None)
    } else {
        let d = params.particle_spacing;
        if !(d > 0.0 && d.is_finite()) {
            return Err(SurfaceError::InvalidParameter(format!(
                "mass ≤ 0 needs particle_spacing > 0 (got {d})"
            )));
        }
        Ok(Some(d * d * d))
    }
}

/// The volume `m/ρ_i` of particle `i` under `rule` ([`volume_rule`]).
fn particle_volume(
    input: &ParticleInput,
    rule: Option<Real>,
    i: usize,
) -> Result<Real, SurfaceError> {
    let v = match (rule, input.rho) {
        (Some(v), _) => v,
        (None, Some(r)) => input.mass / r[i],
        (None, None) => input.mass / input.rho0,
    };
    if v > 0.0 && v.is_finite() {
        Ok(v)
    } else {
        Err(SurfaceError::BadParticle {
            index: i,
            what: format!("particle volume m/ρ = {v} is not positive"),
        })
    }
}

fn reconstruct_with<K: KernelSet>(
    input: &ParticleInput,
    params: &SurfaceParams,
) -> Result<(Mesh, SurfaceStats), SurfaceError> {
    let t_start = Instant::now();
    params.validate()?;
    let n = input.x.len();
    let mut stats = SurfaceStats {
        particles: n,
        ..Default::default()
    };
    check_input(input)?;
    if n == 0 {
        return Ok((Mesh::default(), stats));
    }
    let rule = volume_rule(input, params)?;
    let volume_of = |i: usize| particle_volume(input, rule, i);
    let h = params.kernel_radius;
    let want_vel = params.attributes && input.v.is_some();

    // 1. kernels
    let deep: Vec<bool>;
    let (splats, vel, shift): (Vec<Splat>, Option<Vec<Vec3>>, Option<Vec<Vec3>>) =
        match &params.method {
            Method::Isotropic => {
                let t0 = Instant::now();
                let vol: Vec<Real> = (0..n).map(volume_of).collect::<Result<_, _>>()?;
                let r = 2.0 * h;
                let mut grid = CellGrid::around(input.x, r * 0.5);
                let mut perm = Vec::new();
                grid.sort(input.x, &mut perm);
                let xs: Vec<Vec3> = perm.iter().map(|&p| input.x[p as usize]).collect();
                let vs: Vec<Real> = perm.iter().map(|&p| vol[p as usize]).collect();
                let deep_sorted = interior::deep_particles(&xs, &vs, &grid, r);
                let mut d = vec![false; n];
                for (k, &p) in perm.iter().enumerate() {
                    d[p as usize] = deep_sorted[k];
                }
                deep = d;
                stats.t_neighbors = t0.elapsed().as_secs_f64();
                let s = colour_field::isotropic_splats(input.x, &vol, h);
                (s, want_vel.then(|| input.v.unwrap().to_vec()), None)
            }
            Method::Anisotropic(yt) => {
                let t0 = Instant::now();
                let ri = yt.neighbourhood_radius(h);
                // deep particles have a full WPCA ball (r ≥ r_i) and kernels ≥ h inside the
                // surface (r ≥ 2h), see `interior`
                let r = ri.max(2.0 * h);
                // the per-particle buffers, fallibly (the kernels' in anisotropic_splats)
                let what = "the surface's sorted particles";
                let mut grid = CellGrid::around(input.x, r * 0.5);
                let (mut perm, mut xs, mut vol) = (Vec::new(), Vec::new(), Vec::new());
                grid.try_reserve(n)?;
                reserve(&mut perm, n, what, n)?;
                grid.sort(input.x, &mut perm);
                reserve(&mut xs, n, what, n)?;
                xs.extend(perm.iter().map(|&p| input.x[p as usize]));
                reserve(&mut vol, n, what, n)?;
                for &p in &perm {
                    vol.push(volume_of(p as usize)?);
                }
                let vel = if want_vel {
                    let v = input.v.unwrap();
                    let mut sorted = Vec::new();
                    reserve(&mut sorted, n, what, n)?;
                    sorted.extend(perm.iter().map(|&p| v[p as usize]));
                    Some(sorted)
                } else {
                    None
                };
                drop(perm);
                deep = interior::deep_particles(&xs, &vol, &grid, r);
                stats.t_neighbors = t0.elapsed().as_secs_f64();
                let t1 = Instant::now();
                let (s, wpca) =
                    anisotropic_yu_turk2010::anisotropic_splats(&xs, &vol, &deep, &grid, h, yt)?;
                stats.sparse_particles = wpca
                    .iter()
                    .filter(|w| w.neighbours as usize <= yt.neps)
                    .count();
                let shift = yt
                    .volume_correction
                    .then(|| wpca.iter().map(|w| w.bias).collect());
                stats.t_anisotropy = t1.elapsed().as_secs_f64();
                (s, vel, shift)
            }
        };

    // 2. sparse grid
    let t2 = Instant::now();
    let spec = GridSpec::around(&splats, params.cell_size).ok_or_else(|| {
        SurfaceError::TooLarge(format!(
            "the particles span more than 2³⁰ cells of {} m",
            params.cell_size
        ))
    })?;
    let lists = build_block_lists(&spec, &splats);
    stats.blocks = lists.keys.len();
    stats.grid_vertices_touched = lists.keys.len() as u64 * (BLOCK as u64).pow(3);
    stats.t_blocks = t2.elapsed().as_secs_f64();

    // 3.+4. per block: splat, marching cubes, normals, attributes
    let t3 = Instant::now();
    let ctx = Ctx {
        spec: &spec,
        splats: &splats,
        lists: &lists,
        iso: params.iso_value,
        vel: vel.as_deref(),
        shift: shift.as_deref(),
        deep: &deep,
    };
    stats.deep_particles = deep.iter().filter(|&&d| d).count();
    let blocks: Vec<BlockMesh> = (0..lists.keys.len())
        .into_par_iter()
        .map_init(Scratch::new, |sc, b| process_block::<K>(&ctx, b, sc))
        .collect();
    let wall = t3.elapsed().as_secs_f64();
    let (ts, tm) = blocks
        .iter()
        .fold((0.0, 0.0), |(a, b), m| (a + m.t_splat, b + m.t_mc));
    let frac = if ts + tm > 0.0 { ts / (ts + tm) } else { 0.5 };
    stats.t_splat = wall * frac;
    stats.t_mc = wall * (1.0 - frac);
    stats.kernel_evaluations = blocks.iter().map(|b| b.evals).sum();

    let t4 = Instant::now();
    let mut mesh = assemble(blocks, &lists, want_vel).map_err(SurfaceError::Internal)?;
    stats.t_assemble = t4.elapsed().as_secs_f64();
    let t5 = Instant::now();
    let d = params.particle_spacing;
    let post = params.post.apply(&mut mesh, d * d * d, params.cell_size);
    stats.pieces_removed = post.pieces_removed;
    stats.collapsed = post.collapse.edges + post.collapse.barnacles;
    stats.t_post = t5.elapsed().as_secs_f64();
    stats.vertices = mesh.vertices.len();
    stats.triangles = mesh.triangles.len();
    stats.t_total = t_start.elapsed().as_secs_f64();
    Ok((mesh, stats))
}
