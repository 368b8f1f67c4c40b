//! `motion { type linear; velocity (0 1.5 0); start 0; end 0.2; }`: the body translates at a
//! constant velocity from `start` to `end` and stands before and after (OpenFOAM's
//! `linearMotion`, with a time window). The start and stop are impulsive: the wall's
//! acceleration, a Dirac pulse there, is taken as 0 (it enters the wall pressure only).

use super::{DQuat, DVec3, Kinematics};
use crate::registry::{param, Default::*, Method, Range};

/// Declaration of `linear`.
pub const METHOD: Method = Method {
    name: "linear",
    summary: "translation at a constant velocity between two times",
    citation: "-",
    params: &[
        param(
            "velocity",
            "m/s",
            Required,
            Range::Any,
            "the velocity vector (x y z)",
        ),
        param(
            "start",
            "s",
            Value(0.0),
            Range::Any,
            "time the motion starts",
        ),
        param(
            "end",
            "s",
            Derived("never: the motion does not stop"),
            Range::Any,
            "time the motion stops (> start)",
        ),
    ],
};

/// `linear`, as chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linear {
    /// Velocity [m/s].
    pub velocity: DVec3,
    /// Start \[s\].
    pub start: f64,
    /// End \[s\] (infinite: never).
    pub end: f64,
}

impl Linear {
    /// The law; `Err` names the key that is out of range.
    pub fn new(velocity: [f64; 3], start: f64, end: f64) -> Result<Self, (&'static str, String)> {
        if end <= start {
            return Err((
                "end",
                format!("end ({end} s) must be after start ({start} s)"),
            ));
        }
        Ok(Self {
            velocity: DVec3::from(velocity),
            start,
            end,
        })
    }
    /// The kinematics at `t` (no rotation: `centre` is only carried).
    pub fn at(&self, t: f64, centre: DVec3) -> Kinematics {
        let moving = t >= self.start && t < self.end;
        let travelled = t.clamp(self.start, self.end) - self.start;
        Kinematics {
            d: self.velocity * travelled,
            v: if moving {
                self.velocity
            } else {
                DVec3::zeros()
            },
            rot: DQuat::identity(),
            ..Kinematics::rest(centre)
        }
    }
}
