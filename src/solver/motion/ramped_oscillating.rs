//! `motion { type rampedOscillating; amplitude (0.01 0 0); period 1; ramp 2; }`: the harmonic
//! translation of `oscillating` with its amplitude raised smoothly from 0 over the first `ramp`
//! seconds, `d(t) = A r(t) sin(ω t)`, `ω = 2π/T`, with the half-cosine ramp
//! `r(t) = ½ (1 − cos(π t / t_r))` for `0 ≤ t < t_r` (0 before, 1 after). Velocity and
//! acceleration are the exact derivatives,
//! `ḋ = A (r' sin ωt + r ω cos ωt)` and `d̈ = A (r'' sin ωt + 2 r' ω cos ωt − r ω² sin ωt)`:
//! the body starts at rest with zero acceleration, so the first wave of a piston wavemaker is
//! not impulsive (a plain `oscillating` piston starts at its full speed `A ω`). This is the
//! piston law of `cases/waveFlume`; the stroke of the piston is `S = 2 |A|`.

use super::{DVec3, Kinematics};
use crate::registry::{param, Default::*, Method, Range};
use std::f64::consts::PI;

/// Declaration of `rampedOscillating`.
pub const METHOD: Method = Method {
    name: "rampedOscillating",
    summary: "harmonic translation d = A r(t) sin(2πt/T), amplitude ramped up by a half cosine",
    citation: "-",
    params: &[
        param(
            "amplitude",
            "m",
            Required,
            Range::Any,
            "the amplitude vector A (x y z) after the ramp",
        ),
        param("period", "s", Required, Range::Positive, "the period T"),
        param(
            "ramp",
            "s",
            Derived("two periods, 2 T"),
            Range::NonNegative,
            "the time t_r over which r(t) = (1 − cos(πt/t_r))/2 rises from 0 to 1 (0: no ramp)",
        ),
    ],
};

/// `rampedOscillating`, as chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RampedOscillating {
    /// A \[m\].
    pub amplitude: DVec3,
    /// T \[s\].
    pub period: f64,
    /// t_r \[s\] (0: no ramp, the law of `oscillating`).
    pub ramp: f64,
}

impl RampedOscillating {
    /// The law (`ramp` `None`: two periods); `Err` names the key that is out of range.
    pub fn new(
        amplitude: [f64; 3],
        period: f64,
        ramp: Option<f64>,
    ) -> Result<Self, (&'static str, String)> {
        if !(period > 0.0 && period.is_finite()) {
            return Err(("period", format!("period must be positive, found {period}")));
        }
        let ramp = ramp.unwrap_or(2.0 * period);
        if !(ramp >= 0.0 && ramp.is_finite()) {
            return Err(("ramp", format!("ramp must be ≥ 0 s, found {ramp}")));
        }
        Ok(Self {
            amplitude: DVec3::from(amplitude),
            period,
            ramp,
        })
    }

    /// The ramp and its first two time derivatives at `t`.
    pub fn ramp_at(&self, t: f64) -> (f64, f64, f64) {
        if t >= self.ramp {
            (1.0, 0.0, 0.0)
        } else if t < 0.0 {
            (0.0, 0.0, 0.0)
        } else {
            let p = PI / self.ramp;
            let (s, c) = (p * t).sin_cos();
            (0.5 * (1.0 - c), 0.5 * p * s, 0.5 * p * p * c)
        }
    }

    /// The kinematics at `t` (no rotation: `centre` is only carried).
    pub fn at(&self, t: f64, centre: DVec3) -> Kinematics {
        let w = 2.0 * PI / self.period;
        let (s, c) = (w * t).sin_cos();
        let (r, r1, r2) = self.ramp_at(t);
        Kinematics {
            d: self.amplitude * (r * s),
            v: self.amplitude * (r1 * s + r * w * c),
            a: self.amplitude * (r2 * s + 2.0 * r1 * w * c - r * w * w * s),
            ..Kinematics::rest(centre)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn starts_at_rest_and_its_derivatives_are_the_displacements() {
        let law = RampedOscillating::new([0.02, 0.0, 0.0], 1.3, Some(2.6)).unwrap();
        let k0 = law.at(0.0, DVec3::zeros());
        println!(
            "t = 0: d {:?} v {:?} a {:?} (expected all 0)",
            k0.d, k0.v, k0.a
        );
        assert_eq!(
            (k0.d, k0.v, k0.a),
            (DVec3::zeros(), DVec3::zeros(), DVec3::zeros())
        );
        // central differences of d and v against v and a, inside the ramp and after it
        let h = 1e-5;
        for t in [0.31, 1.7, 2.59, 4.2] {
            let (m, p, k) = (
                law.at(t - h, DVec3::zeros()),
                law.at(t + h, DVec3::zeros()),
                law.at(t, DVec3::zeros()),
            );
            let v_fd = (p.d - m.d) / (2.0 * h);
            let a_fd = (p.v - m.v) / (2.0 * h);
            println!(
                "t = {t}: v {:.9} fd {:.9}; a {:.9} fd {:.9}",
                k.v.x, v_fd.x, k.a.x, a_fd.x
            );
            assert!((k.v - v_fd).norm() < 1e-8 && (k.a - a_fd).norm() < 1e-6);
        }
        // after the ramp it is `oscillating`
        let plain = super::super::oscillating::Oscillating::new([0.02, 0.0, 0.0], 1.3).unwrap();
        let (a, b) = (law.at(5.0, DVec3::zeros()), plain.at(5.0, DVec3::zeros()));
        assert_eq!((a.d, a.v, a.a), (b.d, b.v, b.a));
        assert_eq!(
            RampedOscillating::new([0.0; 3], 2.0, None).unwrap().ramp,
            4.0
        );
        assert!(RampedOscillating::new([0.0; 3], 2.0, Some(-1.0)).is_err());
    }
}
