//! The transcendental functions of the models, the same bits on every platform.
//!
//! `f64::sin` and its siblings call the platform's C math library: glibc on Linux (the same code
//! on x86-64 and aarch64), the MinGW-w64 runtime on Windows. Those differ in the last bits (on
//! 200 000 arguments: sin 0.2 %, cos 0.1 %, tanh 13 %, cbrt 8 %, exp and ln 0.1 % of the results,
//! by 1 to 5 ulp), and in a closed-loop co-simulation a last-bit difference grows into visibly
//! different trajectories. Every model therefore calls these, which delegate to the pure-Rust
//! [`libm`] crate: one implementation, compiled from the same source for every target, built only
//! on IEEE-754 arithmetic, so an FMU computes the same numbers on linux64, win64 and aarch64
//! Linux. (`sqrt`, `abs`, `floor`, `round` and the arithmetic operators are exact in IEEE-754 and
//! stay `f64` methods; Rust never fuses a multiply and an add on its own.)
//!
//! The workspace's `clippy.toml` disallows the `f64` methods, so a new call cannot slip past.

/// Sine of `x` (radians).
#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

/// Cosine of `x` (radians).
#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// `(sin x, cos x)` in one argument reduction.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

/// Where [`sin_cos_near`] uses its series: |δ| ≤ 2⁻⁶, for which the series below are exact
/// to far below rounding (the first term left out is δ⁹/9! ≈ 1e-22 δ for the sine).
const NEAR: f64 = 0.015625;

/// `(sin x, cos x)` from `(sin x0, cos x0)` of a nearby x0: by angle addition with sin δ and
/// cos δ of δ = x − x0 from their Taylor series (a dozen flops instead of an argument reduction
/// and two polynomials), or [`sin_cos`]`(x)` when |δ| > 2⁻⁶. Within 2 ulp of [`sin_cos`], not
/// the same bits.
#[inline]
pub fn sin_cos_near(x: f64, x0: f64, (s0, c0): (f64, f64)) -> (f64, f64) {
    let d = x - x0;
    if d.abs() > NEAR {
        return sin_cos(x);
    }
    let d2 = d * d;
    let sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0)));
    // 1 − cos δ, so that a tiny δ adds to c0 without cancellation.
    let omc = d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0 * (1.0 - d2 / 56.0)));
    (s0 + (c0 * sd - s0 * omc), c0 - (s0 * sd + c0 * omc))
}

/// Tangent of `x` (radians).
#[inline]
pub fn tan(x: f64) -> f64 {
    libm::tan(x)
}

/// Above this |x|, tanh x rounds to ±1: 1 − tanh x < 2 e^(−2x) < 2⁻⁵⁴, half the spacing of
/// the doubles below 1 (libm evaluates expm1 up to |x| = 20 all the same; the test
/// `tanh_saturates_to_the_same_bits` checks its results there).
const TANH_ONE: f64 = 19.1;

/// Hyperbolic tangent of `x`. The smoothed Coulomb terms tanh(q̇ / v_c) are mostly saturated
/// (v_c = 0.01 rad/s), where ±1 is libm's result without its expm1.
#[inline]
pub fn tanh(x: f64) -> f64 {
    if x.abs() > TANH_ONE {
        1.0f64.copysign(x)
    } else {
        libm::tanh(x)
    }
}

/// Cube root of `x` (negative for negative `x`).
#[inline]
pub fn cbrt(x: f64) -> f64 {
    libm::cbrt(x)
}

/// e to the power `x`.
#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// Natural logarithm of `x`.
#[inline]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fixed bits, computed once: any platform (or libm version) that gives other bits fails
    /// here, before it changes a trajectory. (exp(1) is one ulp above the correctly rounded e,
    /// 0x4005bf0a8b145769, which glibc returns: libm is not correctly rounded, only the same
    /// everywhere.)
    #[test]
    fn known_bits() {
        type Case = (&'static str, fn(f64) -> f64, f64, u64);
        let cases: [Case; 7] = [
            ("sin", sin, 1.0, 0x3feaed548f090cee),
            ("cos", cos, 1.0, 0x3fe14a280fb5068c),
            ("tanh", tanh, 0.5, 0x3fdd9353d7568af3),
            ("cbrt", cbrt, 2.0, 0x3ff428a2f98d728b),
            ("exp", exp, 1.0, 0x4005bf0a8b14576a),
            ("ln", ln, 10.0, 0x40026bb1bbb55516),
            ("sin big", sin, 1.0e6, 0xbfd6664b2568d867),
        ];
        for (name, f, x, want) in cases {
            let got = f(x).to_bits();
            assert_eq!(got, want, "{name}({x}) = {got:#018x}, want {want:#018x}");
        }
        assert_eq!(sin_cos(1.0), (sin(1.0), cos(1.0)));
        assert_eq!(cbrt(-8.0), -2.0);
    }

    #[test]
    fn tanh_saturates_to_the_same_bits() {
        let mut x = TANH_ONE;
        while x < 21.0 {
            assert_eq!(libm::tanh(x), 1.0, "{x}");
            assert_eq!(tanh(-x), libm::tanh(-x), "{x}");
            x = f64::from_bits(x.to_bits() + 977_777_777);
        }
        assert_eq!(tanh(0.3), libm::tanh(0.3));
        assert!(tanh(f64::NAN).is_nan());
    }

    #[test]
    fn sin_cos_near_is_sin_cos_to_rounding() {
        let ulps = |a: f64, b: f64| (a - b).abs() / f64::EPSILON;
        for i in -3000..3000 {
            let x0 = i as f64 * 0.00317 + 0.4;
            for d in [0.0, 1e-12, -3e-7, 2e-4, -0.01, 0.015, 0.02, -0.3] {
                let x = x0 + d;
                let (s, c) = sin_cos_near(x, x0, sin_cos(x0));
                let (ws, wc) = sin_cos(x);
                assert!(
                    ulps(s, ws) <= 2.0 && ulps(c, wc) <= 2.0,
                    "{x0} + {d}: {s} {c}"
                );
            }
        }
    }

    /// Agrees with the platform's functions to within a few ulp (a wrong delegation would not).
    #[test]
    #[allow(clippy::disallowed_methods)] // the comparison is the point
    fn close_to_the_platform_functions() {
        let ulps = |a: f64, b: f64| (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs();
        for i in -2000..2000 {
            let x = i as f64 * 0.00731 + 1e-3;
            let (s, c) = sin_cos(x);
            assert!(ulps(s, x.sin()) <= 2 && ulps(c, x.cos()) <= 2, "{x}");
            assert!(
                ulps(sin(x), x.sin()) <= 2 && ulps(cos(x), x.cos()) <= 2,
                "{x}"
            );
            assert!(ulps(tanh(x), x.tanh()) <= 4, "{x}");
            assert!(ulps(tan(x * 0.2), (x * 0.2).tan()) <= 2, "{x}");
            assert!(ulps(cbrt(x), x.cbrt()) <= 1, "{x}");
            assert!(ulps(exp(x * 0.1), (x * 0.1).exp()) <= 1, "{x}");
            assert!(ulps(ln(x.abs()), x.abs().ln()) <= 1, "{x}");
        }
    }
}
