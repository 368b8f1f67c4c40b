//! `motion { type oscillating; amplitude (0.01 0 0); period 1; }`: a harmonic translation
//! `d(t) = A sin(2π t / T)`, velocity `A ω cos(ω t)` and acceleration `−A ω² sin(ω t)`,
//! `ω = 2π/T` (OpenFOAM's `oscillatingDisplacement`, given by its period).

use super::{DVec3, Kinematics};
use crate::registry::{param, Default::*, Method, Range};

/// Declaration of `oscillating`.
pub const METHOD: Method = Method {
    name: "oscillating",
    summary: "harmonic translation d = A sin(2πt/T)",
    citation: "-",
    params: &[
        param(
            "amplitude",
            "m",
            Required,
            Range::Any,
            "the amplitude vector A (x y z)",
        ),
        param("period", "s", Required, Range::Positive, "the period T"),
    ],
};

/// `oscillating`, as chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Oscillating {
    /// A \[m\].
    pub amplitude: DVec3,
    /// T \[s\].
    pub period: f64,
}

impl Oscillating {
    /// The law; `Err` names the key that is out of range.
    pub fn new(amplitude: [f64; 3], period: f64) -> Result<Self, (&'static str, String)> {
        if !(period > 0.0 && period.is_finite()) {
            return Err(("period", format!("period must be positive, found {period}")));
        }
        Ok(Self {
            amplitude: DVec3::from(amplitude),
            period,
        })
    }
    /// The kinematics at `t` (no rotation: `centre` is only carried).
    pub fn at(&self, t: f64, centre: DVec3) -> Kinematics {
        let w = 2.0 * std::f64::consts::PI / self.period;
        let (s, c) = (w * t).sin_cos();
        Kinematics {
            d: self.amplitude * s,
            v: self.amplitude * (w * c),
            a: self.amplitude * (-w * w * s),
            ..Kinematics::rest(centre)
        }
    }
}
