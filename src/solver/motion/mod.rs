//! Prescribed motion of solids: the `motion` sub-dictionary of an obstacle in
//! `system/geometryDict`, with OpenFOAM's solidBody words (`linear`, `oscillating`, `rotating`,
//! `table`) and `rampedOscillating` (a wavemaker's smooth start). One file per law family; each declares its name, parameters (unit, default, range)
//! and the pose it gives at a time `t`.
//!
//! A law gives the rigid map of the body at `t`, `x(t) = R(t) (X − o) + o + d(t)`, from the
//! point `X` of the geometry as the case gives it, with `o` the law's centre of rotation, and the
//! body's velocity and acceleration fields `v(x) = ḋ + ω × r`, `a(x) = d̈ + α × r + ω × (ω × r)`,
//! `r = x − o − d`. The pose is a function of `t` only, never a sum of increments: a restart at
//! `t` places every boundary sample exactly where the uninterrupted run has it.
//!
//! A floating body (`type rigidBody`, [`rigid_body`]) has no law of `t`: its state is
//! integrated from the fluid's loads, gravity and contact ([`contact`]) step by step, and
//! written in every time folder so that a restart continues bit for bit; it reports the same
//! [`Kinematics`] to the wall model.

pub mod contact;
pub mod linear;
pub mod oscillating;
pub mod ramped_oscillating;
pub mod rigid_body;
pub mod rotating;
pub mod table;

use crate::registry::{FamilyInfo, Method};

/// A vector in double precision (the pose is evaluated in f64, then rounded once).
pub type DVec3 = nalgebra::Vector3<f64>;
/// A rotation in double precision.
pub type DQuat = nalgebra::UnitQuaternion<f64>;

/// The rigid motion of a body at one instant: `x = R (X − o) + o + d`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    /// Centre of rotation `o` \[m\] (in the geometry as given).
    pub origin: DVec3,
    /// Displacement `d` \[m\].
    pub d: DVec3,
    /// Rotation `R`.
    pub rot: DQuat,
    /// `ḋ` [m/s]: the velocity of the moved centre of rotation.
    pub v: DVec3,
    /// Angular velocity ω [rad/s].
    pub omega: DVec3,
    /// `d̈` [m/s²].
    pub a: DVec3,
    /// Angular acceleration α [rad/s²].
    pub alpha: DVec3,
}

impl Kinematics {
    /// At rest, not moved.
    pub fn rest(origin: DVec3) -> Self {
        Self {
            origin,
            d: DVec3::zeros(),
            rot: DQuat::identity(),
            v: DVec3::zeros(),
            omega: DVec3::zeros(),
            a: DVec3::zeros(),
            alpha: DVec3::zeros(),
        }
    }
    /// Where the point `x0` of the geometry as given lies now.
    #[inline]
    pub fn place(&self, x0: &DVec3) -> DVec3 {
        self.rot * (x0 - self.origin) + self.origin + self.d
    }
    /// The point of the geometry as given that lies at `x` now (the inverse of
    /// [`Kinematics::place`]).
    #[inline]
    pub fn unplace(&self, x: &DVec3) -> DVec3 {
        self.rot.inverse() * (x - self.origin - self.d) + self.origin
    }
    /// The body's velocity at the point `x` (moved): `ḋ + ω × r`.
    #[inline]
    pub fn velocity_at(&self, x: &DVec3) -> DVec3 {
        self.v + self.omega.cross(&(x - self.origin - self.d))
    }
    /// The body's acceleration at the point `x` (moved): `d̈ + α × r + ω × (ω × r)`.
    #[inline]
    pub fn acceleration_at(&self, x: &DVec3) -> DVec3 {
        let r = x - self.origin - self.d;
        self.a + self.alpha.cross(&r) + self.omega.cross(&self.omega.cross(&r))
    }
}

/// A motion law, as chosen (plain types: the case layer has read and checked it).
#[derive(Debug, Clone, PartialEq)]
pub enum Law {
    /// `type linear`: constant velocity between two times.
    Linear(linear::Linear),
    /// `type oscillating`: `d = A sin(2π t / T)`.
    Oscillating(oscillating::Oscillating),
    /// `type rampedOscillating`: `d = A r(t) sin(2π t / T)`, `r` rising from 0 to 1.
    RampedOscillating(ramped_oscillating::RampedOscillating),
    /// `type rotating`: constant angular velocity about a fixed axis.
    Rotating(rotating::Rotating),
    /// `type table`: displacement (and rotation) interpolated in a table.
    Table(table::Table),
    /// `type rigidBody`: a floating body (its state lives in the solver).
    RigidBody(Box<rigid_body::RigidBody>),
}

impl Law {
    /// The kinematics at `t` about the law's centre of rotation (`centre` where the law has
    /// none of its own: the body's reference point); a floating body's at its start.
    pub fn at(&self, t: f64, centre: DVec3) -> Kinematics {
        match self {
            Law::Linear(l) => l.at(t, centre),
            Law::Oscillating(o) => o.at(t, centre),
            Law::RampedOscillating(o) => o.at(t, centre),
            Law::Rotating(r) => r.at(t),
            Law::Table(tb) => tb.at(t, centre),
            Law::RigidBody(b) => b.kinematics(&b.initial_state()),
        }
    }
    /// The floating body, for `type rigidBody`.
    pub fn rigid_body(&self) -> Option<&rigid_body::RigidBody> {
        match self {
            Law::RigidBody(b) => Some(b),
            _ => None,
        }
    }
    /// The law's name in the dictionary.
    pub fn name(&self) -> &'static str {
        match self {
            Law::Linear(_) => linear::METHOD.name,
            Law::Oscillating(_) => oscillating::METHOD.name,
            Law::RampedOscillating(_) => ramped_oscillating::METHOD.name,
            Law::Rotating(_) => rotating::METHOD.name,
            Law::Table(_) => table::METHOD.name,
            Law::RigidBody(_) => rigid_body::METHOD.name,
        }
    }
}

/// One moving obstacle.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyMotion {
    /// The obstacle's name in geometryDict.
    pub name: String,
    /// Its index among the obstacles (the solid `k + 1` of the boundary samples' owners).
    pub obstacle: usize,
    /// The reference point reported in `motion.dat`: the centre of the obstacle's bounding box
    /// as the case gives it, a floating body's centre of mass \[m\].
    pub centre: DVec3,
    /// The law.
    pub law: Law,
}

impl BodyMotion {
    /// The body's kinematics at `t`.
    pub fn at(&self, t: f64) -> Kinematics {
        self.law.at(t, self.centre)
    }
}

/// The motion laws, for listings and the documentation check: `motion { type NAME; ... }` of
/// an obstacle in geometryDict.
pub struct MotionFamily {
    /// The laws' declarations.
    pub methods: &'static [Method],
}

/// The `motion` family.
pub static FAMILY: MotionFamily = MotionFamily {
    methods: &[
        linear::METHOD,
        oscillating::METHOD,
        ramped_oscillating::METHOD,
        rotating::METHOD,
        table::METHOD,
        rigid_body::METHOD,
    ],
};

impl FamilyInfo for MotionFamily {
    fn key(&self) -> &'static str {
        "motion"
    }
    /// An obstacle without `motion` stands still; there is no `type` for that.
    fn default_method(&self) -> &'static str {
        "-"
    }
    fn methods(&self) -> Vec<&Method> {
        self.methods.iter().collect()
    }
}
