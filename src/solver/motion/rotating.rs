//! `motion { type rotating; origin (0 0 0); axis (0 0 1); omega 2; }`: rotation at a constant
//! angular velocity `ω` about the axis through `origin` (OpenFOAM's `rotatingMotion`), angle
//! `ω t`, right-handed about `axis`; the wall's acceleration is the centripetal `ω × (ω × r)`.

use super::{DQuat, DVec3, Kinematics};
use crate::registry::{param, Default::*, Method, Range};

/// Declaration of `rotating`.
pub const METHOD: Method = Method {
    name: "rotating",
    summary: "rotation at a constant angular velocity about a fixed axis",
    citation: "-",
    params: &[
        param(
            "origin",
            "m",
            Required,
            Range::Any,
            "a point on the axis (x y z)",
        ),
        param(
            "axis",
            "-",
            Required,
            Range::Any,
            "the axis direction (x y z), any non-zero length",
        ),
        param(
            "omega",
            "rad/s",
            Required,
            Range::Any,
            "the angular velocity, right-handed about axis",
        ),
    ],
};

/// `rotating`, as chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotating {
    /// A point on the axis \[m\].
    pub origin: DVec3,
    /// Unit axis.
    pub axis: nalgebra::Unit<DVec3>,
    /// ω [rad/s].
    pub omega: f64,
}

impl Rotating {
    /// The law; `Err` names the key that is out of range.
    pub fn new(
        origin: [f64; 3],
        axis: [f64; 3],
        omega: f64,
    ) -> Result<Self, (&'static str, String)> {
        let a = DVec3::from(axis);
        if a.norm().is_nan() || a.norm() <= 1e-12 {
            return Err(("axis", "the axis must be a non-zero vector".into()));
        }
        Ok(Self {
            origin: DVec3::from(origin),
            axis: nalgebra::Unit::new_normalize(a),
            omega,
        })
    }
    /// The kinematics at `t`.
    pub fn at(&self, t: f64) -> Kinematics {
        Kinematics {
            rot: DQuat::from_axis_angle(&self.axis, self.omega * t),
            omega: self.axis.into_inner() * self.omega,
            ..Kinematics::rest(self.origin)
        }
    }
}
