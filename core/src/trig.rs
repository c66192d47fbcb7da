//! Sine and cosine of an angle in degrees, in single precision only: the one trigonometric
//! kernel of the update (convert's rotation matrices), of the quaternions and of the reach
//! solver, written here so that the host and the firmware run the same arithmetic and get
//! the same bits.
//!
//! Why not libm's `sincosf`: it reduces and evaluates in double precision, which the
//! firmware's Cortex-M4F computes in software (about 1,500 instructions a call and 9 KB of
//! flash with the soft-double helpers), and it takes radians, so an angle in degrees is
//! rounded once more on the way in. Degrees also make the reduction exact: 90 is an
//! integer, so `x - 90·q` loses nothing, a multiple of 90 gives exact 0 and ±1, and the
//! result keeps its relative accuracy next to every zero of the sine and the cosine.
//!
//! Only IEEE-754 single-precision additions, multiplications and comparisons, and integer
//! operations, none of them fused (Rust does not contract `a * b + c`): every target with
//! IEEE single precision (x86-64's SSE, the M4F's FPU, AArch64) computes the same results.
//! `tests` measures the error against libm's double-precision `sin` and `cos` over the
//! whole range of `f32`.

/// `1 / 90`, for the quadrant estimate (its rounding only moves the rounding boundary).
const INV_90: f32 = 1.0 / 90.0;

/// 1.5 · 2²³: adding it to a float of magnitude under 2²² rounds to an integer (to even at
/// a tie) and leaves that integer, plus 2²² + 2²³, in the low mantissa bits.
const ROUND: f32 = 12_582_912.0;

/// Below this magnitude (2²⁴) the quotient by 90 stays under 2¹⁸, so `90·q` is exact and
/// so is `x - 90·q`; at and above it every `f32` is an even integer, reduced by integers.
const FLOAT_REDUCTION_LIMIT: f32 = 16_777_216.0;

/// Degrees to radians, for the reduced angle (within ±47°).
const DEG_TO_RAD: f32 = core::f32::consts::PI / 180.0;

// Minimax coefficients of sin and cos on [-π/4, π/4] in single precision (Cephes' sinf and
// cosf, written as the shortest decimals of the same f32s), with z = t²:
// sin t = t + t·z·(S1 + z·(S2 + z·S3)) and cos t = 1 - z/2 + z²·(C1 + z·(C2 + z·C3)).
// Their own error is under 0.14 (sin) and 0.003 (cos) units of 2⁻²⁴ relative at π/4, 0.42
// and 0.016 at 47° (the widest reduced angle, for inputs near 2²⁴).
const S1: f32 = -1.666_665_5e-1;
const S2: f32 = 8.332_161e-3;
const S3: f32 = -1.951_529_6e-4;
const C1: f32 = 4.166_664_6e-2;
const C2: f32 = -1.388_731_6e-3;
const C3: f32 = 2.443_315_7e-5;

/// `(sin x, cos x)` for `x` in degrees, in single precision, the same bits on every target.
///
/// Within 2 units in the last place of the exact values over all finite `x` (the test
/// measures it), exact at multiples of 90° (0, ±1, and +0 for the zeros, not ±tiny), and
/// `(NaN, NaN)` for an infinite or NaN `x`. Zero gives exactly `(0, 1)`.
// Never inlined: each copy of convert's six Euler orders calls it from 30 places, and with
// a copy of it at each the firmware's image was 3.4 KB larger (44,620 B against 41,204);
// the call costs a few instructions per angle.
#[inline(never)]
pub fn sin_cos_deg(x: f32) -> (f32, f32) {
    if x.abs() < FLOAT_REDUCTION_LIMIT {
        reduced(x)
    } else {
        large(x)
    }
}

/// [`sin_cos_deg`] for `|x| < 2²⁴`: `x = 90·q + r` with `q` the integer nearest to
/// `x / 90` and `r` exact, then the polynomials at `r` and the quadrant `q mod 4`.
#[inline(always)]
fn reduced(x: f32) -> (f32, f32) {
    let shifted = x * INV_90 + ROUND;
    let q = shifted - ROUND;
    // Exact: 90·q is an integer under 2²⁴, and x - 90·q is a multiple of x's last place no
    // larger than 47 in magnitude.
    let r = x - q * 90.0;
    let (s, c) = kernel(r * DEG_TO_RAD);
    // `0.0 - v` rather than `-v`, so that a zero comes out +0 (cos 90° is +0, not -0).
    match shifted.to_bits() & 3 {
        0 => (s, c),
        1 => (c, 0.0 - s),
        2 => (0.0 - s, 0.0 - c),
        _ => (0.0 - c, s),
    }
}

/// The polynomials for `|t| <= 0.83` (47°).
#[inline(always)]
fn kernel(t: f32) -> (f32, f32) {
    let z = t * t;
    let s = t + t * z * (S1 + z * (S2 + z * S3));
    let c = 1.0 - 0.5 * z + z * z * (C1 + z * (C2 + z * C3));
    (s, c)
}

/// [`sin_cos_deg`] for `|x| >= 2²⁴` and for infinities and NaN. A finite `x` here is
/// `m · 2^k` with integers `m < 2²⁴` and `k >= 1`, so `|x| mod 360` is `m mod 360` doubled
/// `k` times modulo 360, all exact in integers; the remainder (below 360) then takes the
/// float path, and the sign of `x` the sine's.
#[cold]
#[inline(never)]
fn large(x: f32) -> (f32, f32) {
    if !x.is_finite() {
        return (f32::NAN, f32::NAN);
    }
    let bits = x.to_bits();
    let exponent = (bits >> 23) & 0xff;
    let mut rem = ((bits & 0x7f_ffff) | 0x80_0000) % 360;
    // The biased exponent is at least 151 here (2²⁴ = 1.0 · 2^(151 - 127)), so k >= 1.
    for _ in 150..exponent {
        rem = rem * 2 % 360;
    }
    let (s, c) = reduced(rem as f32);
    if x < 0.0 {
        (0.0 - s, c)
    } else {
        (s, c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `(sin, cos)` of `x` degrees in double precision from libm: `x mod 360` is exact in
    /// `f64` (`fmod` is), so is its distance `d` to the nearest multiple of 90, and libm's
    /// double-precision sine and cosine of `d` (within ±45°, in radians) are far more
    /// accurate than any single-precision result, relative accuracy included next to the
    /// zeros (where `sin(π)` of a rounded π would not be).
    fn reference(x: f32) -> (f64, f64) {
        let r = libm::fmod(f64::from(x), 360.0);
        let q = libm::round(r / 90.0);
        let d = (r - 90.0 * q).to_radians();
        let (s, c) = (libm::sin(d), libm::cos(d));
        match (q as i64).rem_euclid(4) {
            0 => (s, c),
            1 => (c, -s),
            2 => (-s, -c),
            _ => (-c, s),
        }
    }

    /// The distance from `got` to `want` in units in the last place of `want` as an `f32`
    /// (the gap above its magnitude; the least subnormal below the normals).
    fn ulps(got: f32, want: f64) -> f64 {
        let w = (want as f32).abs();
        let ulp = f64::from(f32::from_bits(w.to_bits() + 1) - w);
        (f64::from(got) - want).abs() / ulp
    }

    /// The worst errors in ulps over `xs`, sine and cosine, with the worst inputs.
    fn worst(xs: impl Iterator<Item = f32>) -> ((f64, f32), (f64, f32)) {
        let (mut ws, mut wc) = ((0.0, 0.0), (0.0, 0.0));
        for x in xs {
            let (s, c) = sin_cos_deg(x);
            let (rs, rc) = reference(x);
            let (es, ec) = (ulps(s, rs), ulps(c, rc));
            assert!(es.is_finite() && ec.is_finite(), "{x}: ({s}, {c})");
            if es > ws.0 {
                ws = (es, x);
            }
            if ec > wc.0 {
                wc = (ec, x);
            }
        }
        (ws, wc)
    }

    // The bound the documentation promises.
    const MAX_ULPS: f64 = 2.0;

    #[test]
    fn accurate_over_the_whole_range_of_f32() {
        // Every 2,003rd bit pattern (about 2.1 million values, both signs, every exponent
        // from the subnormals to the largest finite), skipping infinities and NaN.
        let xs = (0..=u32::MAX)
            .step_by(2_003)
            .map(f32::from_bits)
            .filter(|x| x.is_finite());
        let ((es, xs_), (ec, xc)) = worst(xs);
        assert!(es <= MAX_ULPS, "sin: {es} ulps at {xs_}");
        assert!(ec <= MAX_ULPS, "cos: {ec} ulps at {xc}");
    }

    #[test]
    fn accurate_over_joint_angles_densely() {
        // -720..720 degrees in steps of 1/64 of a degree, and the floats next to 90 and 180
        // (a zero of the cosine and of the sine) on both sides, where rounding shows most.
        let steps = (-720 * 64..=720 * 64).map(|i| i as f32 / 64.0);
        let around = |at: f32| {
            (1..100_000u32).flat_map(move |i| {
                [
                    f32::from_bits(at.to_bits() - i * 7),
                    f32::from_bits(at.to_bits() + i * 7),
                ]
            })
        };
        let ((es, xs), (ec, xc)) = worst(steps.chain(around(90.0)).chain(around(180.0)));
        assert!(es <= MAX_ULPS, "sin: {es} ulps at {xs}");
        assert!(ec <= MAX_ULPS, "cos: {ec} ulps at {xc}");
    }

    #[test]
    fn both_sides_of_the_reduction_limit_agree_with_the_reference() {
        // The last floats below 2²⁴ take the float path, 2²⁴ and above the integer one.
        let limit = FLOAT_REDUCTION_LIMIT.to_bits();
        let xs = (limit - 2_000..limit + 2_000)
            .chain(f32::MAX.to_bits() - 2_000..=f32::MAX.to_bits())
            .map(f32::from_bits)
            .flat_map(|x| [x, -x]);
        let ((es, xs), (ec, xc)) = worst(xs);
        assert!(es <= MAX_ULPS, "sin: {es} ulps at {xs}");
        assert!(ec <= MAX_ULPS, "cos: {ec} ulps at {xc}");
    }

    #[test]
    fn multiples_of_ninety_are_exact() {
        for k in -40_i32..=40 {
            let x = k as f32 * 90.0;
            let (s, c) = sin_cos_deg(x);
            let want = match k.rem_euclid(4) {
                0 => (0.0, 1.0),
                1 => (1.0, 0.0),
                2 => (0.0, -1.0),
                _ => (-1.0, 0.0),
            };
            assert_eq!((s, c), want, "{x}");
        }
        // Large multiples too: 2²⁴ + 224 = 46,604 · 360; and 2¹⁰⁰, whose remainder by 360
        // u128 arithmetic gives.
        assert_eq!(sin_cos_deg(16_777_440.0), (0.0, 1.0));
        assert_eq!(sin_cos_deg(-16_777_440.0), (0.0, 1.0));
        let rem = ((1u128 << 100) % 360) as f64;
        let (s, c) = sin_cos_deg(f32::from_bits((127 + 100) << 23));
        let (rs, rc) = (rem.to_radians().sin(), rem.to_radians().cos());
        assert!((f64::from(s) - rs).abs() < 1e-7, "{s} against {rs}");
        assert!((f64::from(c) - rc).abs() < 1e-7, "{c} against {rc}");
    }

    #[test]
    fn odd_in_the_sine_even_in_the_cosine() {
        for i in 0..100_000u32 {
            let x = f32::from_bits(i.wrapping_mul(2_654_435_761) & 0x7fff_ffff);
            if !x.is_finite() {
                continue;
            }
            let (s, c) = sin_cos_deg(x);
            let (sn, cn) = sin_cos_deg(-x);
            assert_eq!(sn, -s, "{x}");
            assert_eq!(cn.to_bits(), c.to_bits(), "{x}");
        }
    }

    #[test]
    fn not_finite_gives_nan() {
        for x in [f32::INFINITY, f32::NEG_INFINITY, f32::NAN] {
            let (s, c) = sin_cos_deg(x);
            assert!(s.is_nan() && c.is_nan(), "{x}");
        }
    }
}
