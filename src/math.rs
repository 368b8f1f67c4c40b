//! Precision and small linear-algebra aliases, in one place.
//!
//! Particle state is stored in single precision (`Real = f32`): it halves memory traffic in the
//! neighbour loops, which dominate the run time, and the weakly compressible solver's own error
//! (density fluctuations of ~1 %) is far above f32 rounding. Simulated time is kept in `f64`
//! so that write times such as 0.02 · k land exactly as OpenFOAM's do.

/// Floating-point type of the particle state.
pub type Real = f32;
/// A 3-vector of `Real`.
pub type Vec3 = nalgebra::Vector3<Real>;
/// A 3×3 matrix of `Real`.
pub type Mat3 = nalgebra::Matrix3<Real>;

/// Four `Real`s in one vector register (SSE2 on x86-64, NEON on aarch64, plain arrays
/// elsewhere): the lanes of the vectorised pair loops. Its `+ − × ÷ √` are the IEEE operations
/// of the scalar type lane by lane, so a lane computes bit for bit what the scalar code does.
pub type Lanes = wide::f32x4;
/// Number of lanes in [`Lanes`].
pub const LANES: usize = 4;

/// Rows of [`LANES`] values as vectors. (`array::map(Lanes::from)` was not inlined in the
/// solver's pair loops: a call per block, 9 % of a step.)
#[inline(always)]
pub fn to_lanes<const F: usize>(rows: [[Real; LANES]; F]) -> [Lanes; F] {
    let mut out = [Lanes::ZERO; F];
    for (o, r) in out.iter_mut().zip(rows) {
        *o = Lanes::from(r);
    }
    out
}

/// The components of `v` back to back (x, y, z of each vector in turn).
#[inline(always)]
pub fn flat(v: &[Vec3]) -> &[Real] {
    bytemuck::cast_slice(v)
}

/// Vectors `j[0..4]` of `flat` (as [`flat`] lays them out) as three lane vectors of their x, y
/// and z: one 16-byte load per vector (its three components and the next one's x) and a 4×4
/// transpose, instead of twelve single loads. Needs `3 j + 4 ≤ flat.len()`, i.e. no `j` is
/// the last vector (panics otherwise).
#[inline(always)]
pub fn vec3_lanes(flat: &[Real], j: [usize; LANES]) -> [Lanes; 3] {
    let row = |k: usize| match flat[3 * k..].first_chunk::<LANES>() {
        Some(c) => Lanes::from(*c),
        None => panic!("vec3_lanes: the last vector has no fourth float after it"),
    };
    let [x, y, z, _] = Lanes::transpose([row(j[0]), row(j[1]), row(j[2]), row(j[3])]);
    [x, y, z]
}

/// π in working precision.
pub const PI: Real = std::f32::consts::PI;

/// Converts a `[f64; 3]` read from a dictionary into a working-precision vector.
pub fn vec3(v: [f64; 3]) -> Vec3 {
    Vec3::new(v[0] as Real, v[1] as Real, v[2] as Real)
}

/// An axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Lower corner \[m\].
    pub min: Vec3,
    /// Upper corner \[m\].
    pub max: Vec3,
}

impl Aabb {
    /// `true` when `x` is inside (closed).
    pub fn contains(&self, x: &Vec3) -> bool {
        (0..3).all(|k| x[k] >= self.min[k] && x[k] <= self.max[k])
    }
}
