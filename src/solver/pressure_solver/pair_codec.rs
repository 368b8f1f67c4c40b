//! The 16-bit code of the DFSPH sweeps' fluid pair factors (`m · grad_scale(r)`), which the
//! Jacobi sweeps of [`super::dfsph_bender2017`] read once per pair and iteration: half the
//! memory traffic of f32 factors, at a relative error of at most 2⁻¹¹.

use crate::math::Real;

/// The 16-bit code of a pair factor `m · grad_scale(r) ≤ 0`: the magnitude's f32 bits with the
/// mantissa rounded to 10 bits and the exponent kept in a window of 64 binades, from 2⁻⁴⁰ to
/// 2²³ times a reference (the factor at r = h/2). Beyond the window a factor saturates (r
/// below h·2⁻²⁰) or becomes negligible (r within 10⁻⁶ h of the support). Decoding is an
/// add, a shift and the sign bit, so the sweeps stay as cheap as with f32 factors.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PairCodec {
    /// The window's lowest biased f32 exponent, shifted into place (`lo << 10`).
    bias: u32,
    /// `bias << 13` with the sign bit: decoding adds it to the shifted code.
    offset: u32,
}

impl PairCodec {
    /// The codec for factors around `reference` (any sign; its magnitude is used).
    // the codec works on f32 bits, whatever precision `Real` is
    #[allow(clippy::unnecessary_cast)]
    pub fn new(reference: Real) -> Self {
        // biased exponent of the reference; the window [e − 40, e + 23] must stay inside the
        // normal f32 exponents and `(code + bias) << 13` inside 32 bits
        let e = ((reference.abs() as f32).to_bits() >> 23) as i32;
        let lo = (e.clamp(41, 231) - 40) as u32;
        Self {
            bias: lo << 10,
            offset: (lo << 23) | 0x8000_0000,
        }
    }
    /// The code of `v` (a non-positive factor; a positive one is stored as 0).
    #[inline(always)]
    #[allow(clippy::unnecessary_cast)] // the codec works on f32 bits, whatever `Real` is
    pub fn encode(self, v: Real) -> u16 {
        let b = ((-v).max(0.0) as f32).to_bits();
        // round to nearest on the 13 dropped bits (a carry into the exponent is exact)
        let c = ((b + (1 << 12)) >> 13) as i64 - self.bias as i64;
        c.clamp(0, u16::MAX as i64) as u16
    }
    /// The factor of code `c` (≤ 0; code 0 is −2⁻⁴⁰ times the reference).
    #[inline(always)]
    pub fn decode(self, c: u16) -> Real {
        // (c << 13) < 2³¹ − (lo << 23): the sum neither carries into nor out of the sign bit
        f32::from_bits(((c as u32) << 13) + self.offset) as Real
    }
}

#[cfg(test)]
mod tests {
    use super::PairCodec;

    #[test]
    fn pair_codes_round_to_half_a_unit_in_the_tenth_bit() {
        let reference = -6.3e6_f32;
        let c = PairCodec::new(reference);
        let mut worst: f32 = 0.0;
        // 2⁻³⁹ … 2²² times the reference, and both ends of the window
        let mut v = reference * 2f32.powi(-39);
        while v.abs() < reference.abs() * 2f32.powi(22) {
            let back = c.decode(c.encode(v));
            assert!(back < 0.0);
            worst = worst.max(((back - v) / v).abs());
            v *= 1.0137;
        }
        println!(
            "worst relative error {worst:e} (bound 2^-11 = {:e})",
            2f32.powi(-11)
        );
        assert!(worst <= 2f32.powi(-11) * 1.0001);
        // below the window: (almost) nothing; above: saturated, not wrapped
        assert!(c.decode(c.encode(0.0)).abs() <= reference.abs() * 2f32.powi(-39));
        assert!(c.decode(c.encode(reference * 1e12)) < reference * 1e6);
        // a positive factor (never from a decreasing kernel) is stored as (almost) zero
        assert_eq!(c.encode(1.0), 0);
    }
}
