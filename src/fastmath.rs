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
//! * `sincos_approx`: Cephes `sinf`/`cosf` polynomials after a three-part
//!   (Cody-Waite) reduction by the nearest multiple of pi/2, for
//!   |a| <= 5 pi / 4 (the moth's turn of a step: up to a half turn),
//!   within 2.4e-7 of libm. CPU only (the moth and its SIMD lanes,
//!   `strategies::moth_lanes`): no WGSL twin, as no kernel runs the moth.

#![allow(clippy::excessive_precision)] // literals are kept identical to the WGSL twin

pub const PI: f32 = std::f32::consts::PI;
pub const FRAC_PI_2: f32 = std::f32::consts::FRAC_PI_2;
pub const FRAC_PI_4: f32 = std::f32::consts::FRAC_PI_4;

/// The arithmetic the approximations need, so one definition serves the
/// scalar code (`f32`, with Rust's own semantics) and the CPU fast path's
/// vectors (`eval::simd`: 8 lanes, or 16 as a `Pair`), which must give the
/// same bits; the robot step's arithmetic (`robot::step`) is generic over it.
pub trait Real:
    Copy
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Div<Output = Self>
{
    /// Lane flags.
    type M: Copy;
    /// The constant `x` in every lane.
    fn splat(x: f32) -> Self;
    /// `-x` (sign flip).
    fn neg(self) -> Self;
    fn abs(self) -> Self;
    fn max(self, o: Self) -> Self;
    fn min(self, o: Self) -> Self;
    /// `f32::clamp`: `lo` if below, `hi` if above, else the value.
    #[inline(always)]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        let x = Self::select(self.lt(lo), lo, self);
        Self::select(x.gt(hi), hi, x)
    }
    fn gt(self, o: Self) -> Self::M;
    fn lt(self, o: Self) -> Self::M;
    /// `m ? a : b`.
    fn select(m: Self::M, a: Self, b: Self) -> Self;
    /// `self * b + c` as the type computes it: two roundings (a product,
    /// then a sum) for every type but the fused lanes (`eval::simd::Fused`),
    /// whose multiply-add rounds once. The CTRNN's sums and tanh are written
    /// with it, so the exact types keep their bits and the fused ones fuse.
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        self * b + c
    }
    /// `self * b + c` rounded once (IEEE 754 fusedMultiplyAdd: one exact
    /// result on every CPU, in hardware or in software).
    fn fused_mul_add(self, b: Self, c: Self) -> Self;
}

impl Real for f32 {
    type M = bool;
    #[inline(always)]
    fn splat(x: f32) -> f32 {
        x
    }
    #[inline(always)]
    fn neg(self) -> f32 {
        -self
    }
    #[inline(always)]
    fn abs(self) -> f32 {
        f32::abs(self)
    }
    #[inline(always)]
    fn max(self, o: f32) -> f32 {
        f32::max(self, o)
    }
    #[inline(always)]
    fn min(self, o: f32) -> f32 {
        f32::min(self, o)
    }
    #[inline(always)]
    fn clamp(self, lo: f32, hi: f32) -> f32 {
        f32::clamp(self, lo, hi)
    }
    #[inline(always)]
    fn gt(self, o: f32) -> bool {
        self > o
    }
    #[inline(always)]
    fn lt(self, o: f32) -> bool {
        self < o
    }
    #[inline(always)]
    fn select(m: bool, a: f32, b: f32) -> f32 {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn fused_mul_add(self, b: f32, c: f32) -> f32 {
        f32::mul_add(self, b, c)
    }
}

#[inline(always)]
pub fn tanh_approx<R: Real>(x: R) -> R {
    let c = R::splat;
    let x = x.clamp(c(-7.905_311), c(7.905_311));
    let x2 = x * x;
    let mut p = x2.mul_add(c(-2.760_768_5e-16), c(2.000_187_9e-13));
    p = x2.mul_add(p, c(-8.604_671_5e-11));
    p = x2.mul_add(p, c(5.122_297e-8));
    p = x2.mul_add(p, c(1.485_722_4e-5));
    p = x2.mul_add(p, c(6.372_619_3e-4));
    p = x2.mul_add(p, c(4.893_524_6e-3));
    p = p * x;
    let mut q = x2.mul_add(c(1.198_258_4e-6), c(1.185_347e-4));
    q = x2.mul_add(q, c(2.268_434_6e-3));
    q = x2.mul_add(q, c(4.893_525e-3));
    p / q
}

/// atan of t in [0, 1] (both branches evaluated, then selected: the same
/// value as the branchy form, and branch-free over lanes).
#[inline(always)]
fn atan_01<R: Real>(t: R) -> R {
    let c = R::splat;
    let mid = t.gt(c(0.414_213_57));
    let one = c(1.0);
    let xr = R::select(mid, (t - one) / (t + one), t);
    let y0 = R::select(mid, c(FRAC_PI_4), c(0.0));
    let z = xr * xr;
    let p = (((c(8.053_744_5e-2) * z - c(1.387_768_6e-1)) * z + c(1.997_771_1e-1)) * z
        - c(3.333_295e-1))
        * z
        * xr
        + xr;
    y0 + p
}

/// atan2(y, x) in [-pi, pi]; atan2(0, 0) = 0.
#[inline(always)]
pub fn atan2_approx<R: Real>(y: R, x: R) -> R {
    let c = R::splat;
    let zero = c(0.0);
    let ax = x.abs();
    let ay = y.abs();
    let mx = ax.max(ay);
    let mn = ax.min(ay);
    let t = mn / mx.max(c(1e-30));
    let mut a = atan_01(t);
    a = R::select(ay.gt(ax), c(FRAC_PI_2) - a, a);
    a = R::select(x.lt(zero), c(PI) - a, a);
    R::select(y.lt(zero), a.neg(), a)
}

/// (cos a, sin a) for small |a| (<= 0.5).
#[inline(always)]
pub fn sincos_small<R: Real>(a: R) -> (R, R) {
    let c = R::splat;
    let a2 = a * a;
    let s = a * (c(1.0) + a2 * (c(-1.0 / 6.0) + a2 * (c(1.0 / 120.0) + a2 * c(-1.0 / 5040.0))));
    let co = c(1.0)
        + a2 * (c(-0.5) + a2 * (c(1.0 / 24.0) + a2 * (c(-1.0 / 720.0) + a2 * c(1.0 / 40320.0))));
    (co, s)
}

/// (cos a, sin a) for |a| <= 5 pi / 4 (see the module docs): the quadrant
/// j (nearest multiple of pi/2, by comparisons), r = a - j pi/2 in three
/// parts, the polynomials on |r| <= pi/4, then the quadrant's signs and
/// swap. Branch-free over lanes.
#[inline(always)]
pub fn sincos_approx<R: Real>(a: R) -> (R, R) {
    let c = R::splat;
    let (q1, q3) = (c(FRAC_PI_4), c(3.0 * FRAC_PI_4));
    let (up1, up2) = (a.gt(q1), a.gt(q3));
    let (dn1, dn2) = (a.lt(q1.neg()), a.lt(q3.neg()));
    let j = R::select(
        up2,
        c(2.0),
        R::select(
            up1,
            c(1.0),
            R::select(dn2, c(-2.0), R::select(dn1, c(-1.0), c(0.0))),
        ),
    );
    let r = ((a - j * c(1.570_312_5)) - j * c(4.837_512_969_970_703e-4))
        - j * c(7.549_789_954_891_882e-8);
    let z = r * r;
    let sr = ((c(-1.951_529_6e-4) * z + c(8.332_160_9e-3)) * z - c(1.666_665_5e-1)) * z * r + r;
    let cr = ((c(2.443_315_7e-5) * z - c(1.388_731_6e-3)) * z + c(4.166_664_6e-2)) * z * z
        - c(0.5) * z
        + c(1.0);
    // j = 1: (-sin r, cos r); j = -1: (sin r, -cos r); j = +-2 (where
    // |a| > 3 pi / 4, flagged also as +-1 before): (-cos r, -sin r)
    let (mut co, mut si) = (cr, sr);
    co = R::select(up1, sr.neg(), co);
    si = R::select(up1, cr, si);
    co = R::select(dn1, sr, co);
    si = R::select(dn1, cr.neg(), si);
    co = R::select(up2, cr.neg(), co);
    si = R::select(up2, sr.neg(), si);
    co = R::select(dn2, cr.neg(), co);
    si = R::select(dn2, sr.neg(), si);
    (co, si)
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
    fn sincos_approx_close_to_libm() {
        let lim = 1.25 * PI;
        let mut worst = 0f32;
        for i in -400_000..=400_000 {
            let a = i as f32 / 400_000.0 * lim;
            let (c, s) = sincos_approx(a);
            let (sl, cl) = a.sin_cos();
            worst = worst.max((c - cl).abs()).max((s - sl).abs());
        }
        assert!(worst < 2.4e-7, "max error {worst}");
        // the quadrant boundaries and the exact points
        for a in [
            0.0f32,
            FRAC_PI_4,
            -FRAC_PI_4,
            3.0 * FRAC_PI_4,
            PI,
            -PI,
            FRAC_PI_2,
        ] {
            let (c, s) = sincos_approx(a);
            assert!(
                (c - a.cos()).abs() < 2.4e-7 && (s - a.sin()).abs() < 2.4e-7,
                "a = {a}"
            );
        }
        assert_eq!(sincos_approx(0.0f32), (1.0, 0.0));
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
