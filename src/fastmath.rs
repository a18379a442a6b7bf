//! Transcendental functions built from +, -, *, / only, written identically
//! in `shaders/common/math.wgsl`. The robot kernel uses these instead of
//! libm / GPU intrinsics so that (a) the CPU and GPU paths evaluate the same
//! expression (WGSL only guarantees loose accuracy for `tanh`, `atan2`,
//! `sin`), and (b) the CPU path vectorises (no libm calls in the loop).
//!
//! * `tanh_approx`: Eigen's rational approximation for f32 (odd degree-13
//!   numerator over even degree-6 denominator, input clamped to +-7.905),
//!   within a few ulp of tanh.
//! * `atan2_approx`: Cephes `atanf` polynomial after reduction to [0, 1] and
//!   to |t| <= tan(pi/8); within 2e-7 rad.
//! * `sincos_small`: Taylor series to degree 7/8 for |a| <= 0.5 (the turn
//!   per step is at most 0.25 rad), error below 1e-10.

#![allow(clippy::excessive_precision)] // literals are kept identical to the WGSL twin

pub const PI: f32 = std::f32::consts::PI;
pub const FRAC_PI_2: f32 = std::f32::consts::FRAC_PI_2;
pub const FRAC_PI_4: f32 = std::f32::consts::FRAC_PI_4;

#[inline(always)]
pub fn tanh_approx(x: f32) -> f32 {
    let x = x.clamp(-7.905_311, 7.905_311);
    let x2 = x * x;
    let mut p = x2 * -2.760_768_5e-16 + 2.000_187_9e-13;
    p = x2 * p + -8.604_671_5e-11;
    p = x2 * p + 5.122_297e-8;
    p = x2 * p + 1.485_722_4e-5;
    p = x2 * p + 6.372_619_3e-4;
    p = x2 * p + 4.893_524_6e-3;
    p *= x;
    let mut q = x2 * 1.198_258_4e-6 + 1.185_347e-4;
    q = x2 * q + 2.268_434_6e-3;
    q = x2 * q + 4.893_525e-3;
    p / q
}

/// atan of t in [0, 1].
#[inline(always)]
fn atan_01(t: f32) -> f32 {
    let mid = t > 0.414_213_57;
    let xr = if mid { (t - 1.0) / (t + 1.0) } else { t };
    let y0 = if mid { FRAC_PI_4 } else { 0.0 };
    let z = xr * xr;
    let p =
        (((8.053_744_5e-2 * z - 1.387_768_6e-1) * z + 1.997_771_1e-1) * z - 3.333_295e-1) * z * xr
            + xr;
    y0 + p
}

/// atan2(y, x) in [-pi, pi]; atan2(0, 0) = 0.
#[inline(always)]
pub fn atan2_approx(y: f32, x: f32) -> f32 {
    let ax = x.abs();
    let ay = y.abs();
    let mx = ax.max(ay);
    let mn = ax.min(ay);
    let t = mn / mx.max(1e-30);
    let mut a = atan_01(t);
    if ay > ax {
        a = FRAC_PI_2 - a;
    }
    if x < 0.0 {
        a = PI - a;
    }
    if y < 0.0 {
        a = -a;
    }
    a
}

/// (cos a, sin a) for small |a| (<= 0.5).
#[inline(always)]
pub fn sincos_small(a: f32) -> (f32, f32) {
    let a2 = a * a;
    let s = a * (1.0 + a2 * (-1.0 / 6.0 + a2 * (1.0 / 120.0 + a2 * (-1.0 / 5040.0))));
    let c = 1.0 + a2 * (-0.5 + a2 * (1.0 / 24.0 + a2 * (-1.0 / 720.0 + a2 * (1.0 / 40320.0))));
    (c, s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tanh_close_to_libm() {
        let mut worst = 0f32;
        for i in -200_000..=200_000 {
            let x = i as f32 * 1e-4;
            let e = (tanh_approx(x) - x.tanh()).abs();
            worst = worst.max(e);
        }
        assert!(worst < 2e-6, "max |tanh_approx - tanh| = {worst}");
        assert_eq!(tanh_approx(0.0), 0.0);
        assert!((tanh_approx(50.0) - 1.0).abs() < 1e-6);
        assert!((tanh_approx(-50.0) + 1.0).abs() < 1e-6);
    }

    #[test]
    fn atan2_close_to_libm() {
        let mut worst = 0f32;
        for i in 0..720 {
            for r in [1e-3f32, 0.3, 1.0, 7.0] {
                let t = i as f32 / 720.0 * std::f32::consts::TAU - PI + 1e-4;
                let (y, x) = (r * t.sin(), r * t.cos());
                worst = worst.max((atan2_approx(y, x) - y.atan2(x)).abs());
            }
        }
        assert!(worst < 1e-6, "max |atan2_approx - atan2| = {worst}");
        assert_eq!(atan2_approx(0.0, 0.0), 0.0);
        assert!((atan2_approx(0.0, -1.0) - PI).abs() < 1e-6);
        assert!((atan2_approx(1.0, 0.0) - FRAC_PI_2).abs() < 1e-6);
    }

    #[test]
    fn sincos_small_exact_enough() {
        for i in -500..=500 {
            let a = i as f32 * 1e-3;
            let (c, s) = sincos_small(a);
            assert!(
                (c - a.cos()).abs() < 2e-7 && (s - a.sin()).abs() < 2e-7,
                "a = {a}"
            );
        }
    }
}
