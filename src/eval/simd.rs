//! Eight-lane vectors (and [`Pair`]s of them, 16 lanes) for the CPU fast
//! path (`eval::fast`): the [`Simd`]
//! trait (f32 lanes, u32 lanes, lane masks, gathers) with two
//! implementations: [`Avx2`] (`std::arch` AVX2 intrinsics; x86-64 only,
//! picked at run time) and [`Portable`] (plain `[f32; 8]` loops, for every
//! other CPU and as a reference in tests).
//!
//! Every operation is the IEEE operation the scalar code performs (no FMA,
//! no reassociation, no approximate reciprocal), and comparisons, selects,
//! `clamp`, `min`/`max` follow Rust's scalar semantics for the non-NaN values
//! the robot step produces, so the fast path gives the same bits as the
//! CPU twin `robot::Lanes::robots_step` (tested).

// Each method is a single instruction or a lane loop; they are inlined into
// `#[target_feature]` callers, where the intrinsics become plain instructions.
#![allow(clippy::missing_safety_doc)]

use std::ops::{Add, Div, Mul, Sub};

pub use crate::fastmath::Real;

/// Lanes of the 8-wide types ([`Portable`], `Avx2`); [`Pair`] doubles them.
pub const L: usize = 8;
/// The most lanes any type here has.
pub const MAX_L: usize = 16;

/// An `L`-lane f32 vector with its u32 and mask companions.
pub trait Simd: Real {
    /// Lanes.
    const L: usize;
    /// `L` u32 lanes.
    type I: Copy;

    /// The first `L` values of `a`.
    fn load(a: &[f32]) -> Self;
    fn store(self, a: &mut [f32]);
    fn floor(self) -> Self;
    fn le(self, o: Self) -> Self::M;
    fn ge(self, o: Self) -> Self::M;
    fn and(a: Self::M, b: Self::M) -> Self::M;
    fn or(a: Self::M, b: Self::M) -> Self::M;
    fn not(a: Self::M) -> Self::M;
    fn any(m: Self::M) -> bool;

    fn isplat(x: u32) -> Self::I;
    fn iload(a: &[u32]) -> Self::I;
    fn istore(v: Self::I, a: &mut [u32]);
    fn iadd(a: Self::I, b: Self::I) -> Self::I;
    /// `a - b`, 0 where `b > a`.
    fn isub_sat(a: Self::I, b: Self::I) -> Self::I;
    /// Low 32 bits of the product (`wrapping_mul`).
    fn imul(a: Self::I, b: Self::I) -> Self::I;
    /// Unsigned min.
    fn imin(a: Self::I, b: Self::I) -> Self::I;
    /// `a >= b` for values below 2^31.
    fn ige(a: Self::I, b: Self::I) -> Self::M;
    fn iselect(m: Self::M, a: Self::I, b: Self::I) -> Self::I;
    /// `a + 1` where `m`, else `a`.
    fn iinc(a: Self::I, m: Self::M) -> Self::I;
    /// `a | 1` where `m`, else `a`.
    fn ior1(a: Self::I, m: Self::M) -> Self::I;
    /// `x as u32` for lanes in [0, 2^31) (truncation toward zero).
    fn to_u32(self) -> Self::I;
    /// `i as f32` for lanes below 2^31.
    fn from_u32(i: Self::I) -> Self;
    /// `base[idx[l]] as u32` per lane (indices in bounds: checked).
    fn gather_u8(base: &[u8], idx: Self::I) -> Self::I;
    /// `base[idx[l]] as u32` per lane, reading the 4-byte word of `base`
    /// that holds it (the word at `idx & !3`: in a line-aligned buffer it
    /// never straddles two cache lines, as 4 bytes at `idx` would when
    /// `idx` is one of the last 3 of a line).
    ///
    /// # Safety
    /// `idx[l] + 4 <= base.len()` for every lane (not checked on AVX2).
    unsafe fn gather_u8_word(base: &[u8], idx: Self::I) -> Self::I;
    /// `base[idx[l]]` per lane.
    ///
    /// # Safety
    /// Every lane of `idx` must be below `base.len()` (not checked on AVX2).
    unsafe fn gather_f32(base: &[f32], idx: Self::I) -> Self;
    /// The four values at `base[off[l]..]` and the four at
    /// `base[off[l] + row..]` of every lane `l`, by position:
    /// `(q, r)` with `q[i][l] = base[off[l] + i]`, `r[i][l] = base[off[l] +
    /// row + i]` (two 16-byte loads per lane and a transpose, no gather).
    ///
    /// # Safety
    /// `off[l] + row + 4 <= base.len()` for every lane (not checked on AVX2).
    unsafe fn load_quads(base: &[f32], off: Self::I, row: usize) -> ([Self; 4], [Self; 4]);
}

/// Hints the cache to fetch `base[i]` (x86-64 only; nothing elsewhere or
/// when `i` is past the end).
#[inline(always)]
pub fn prefetch_t0<T>(base: &[T], i: u32) {
    #[cfg(target_arch = "x86_64")]
    if let Some(p) = base.get(i as usize) {
        // SAFETY: a prefetch of a valid address (SSE is part of x86-64).
        unsafe {
            std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(
                p as *const T as *const i8,
            )
        };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (base, i);
}

/// `[f32; 8]` lanes in plain loops: any CPU.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Portable(pub [f32; L]);

/// Lane flags of [`Portable`].
#[derive(Clone, Copy, Debug)]
pub struct PMask(pub [bool; L]);

macro_rules! lanes {
    (|$l:ident| $e:expr) => {
        std::array::from_fn(|$l| $e)
    };
}

macro_rules! portable_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for Portable {
            type Output = Portable;
            #[inline(always)]
            fn $f(self, o: Portable) -> Portable {
                Portable(lanes!(|l| self.0[l] $op o.0[l]))
            }
        }
    };
}
portable_op!(Add, add, +);
portable_op!(Sub, sub, -);
portable_op!(Mul, mul, *);
portable_op!(Div, div, /);

impl Real for Portable {
    type M = PMask;
    #[inline(always)]
    fn splat(x: f32) -> Self {
        Portable([x; L])
    }
    #[inline(always)]
    fn neg(self) -> Self {
        Portable(lanes!(|l| -self.0[l]))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Portable(lanes!(|l| self.0[l].abs()))
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        Portable(lanes!(|l| if self.0[l] > o.0[l] {
            self.0[l]
        } else {
            o.0[l]
        }))
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        Portable(lanes!(|l| if self.0[l] < o.0[l] {
            self.0[l]
        } else {
            o.0[l]
        }))
    }
    /// `max` then `min` (as WGSL's `clamp`): the scalar `f32::clamp`'s
    /// value for every non-NaN lane, in two operations instead of four.
    #[inline(always)]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        self.max(lo).min(hi)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> PMask {
        PMask(lanes!(|l| self.0[l] < o.0[l]))
    }
    #[inline(always)]
    fn gt(self, o: Self) -> PMask {
        PMask(lanes!(|l| self.0[l] > o.0[l]))
    }
    #[inline(always)]
    fn select(m: PMask, a: Self, b: Self) -> Self {
        Portable(lanes!(|l| if m.0[l] { a.0[l] } else { b.0[l] }))
    }
    #[inline(always)]
    fn fused_mul_add(self, b: Self, c: Self) -> Self {
        Portable(lanes!(|l| self.0[l].mul_add(b.0[l], c.0[l])))
    }
}

impl Simd for Portable {
    const L: usize = L;
    type I = [u32; L];

    #[inline(always)]
    fn load(a: &[f32]) -> Self {
        Portable(a[..L].try_into().unwrap())
    }
    #[inline(always)]
    fn store(self, a: &mut [f32]) {
        a[..L].copy_from_slice(&self.0);
    }
    #[inline(always)]
    fn floor(self) -> Self {
        Portable(lanes!(|l| self.0[l].floor()))
    }
    #[inline(always)]
    fn le(self, o: Self) -> PMask {
        PMask(lanes!(|l| self.0[l] <= o.0[l]))
    }
    #[inline(always)]
    fn ge(self, o: Self) -> PMask {
        PMask(lanes!(|l| self.0[l] >= o.0[l]))
    }
    #[inline(always)]
    fn and(a: PMask, b: PMask) -> PMask {
        PMask(lanes!(|l| a.0[l] & b.0[l]))
    }
    #[inline(always)]
    fn or(a: PMask, b: PMask) -> PMask {
        PMask(lanes!(|l| a.0[l] | b.0[l]))
    }
    #[inline(always)]
    fn not(a: PMask) -> PMask {
        PMask(lanes!(|l| !a.0[l]))
    }
    #[inline(always)]
    fn any(m: PMask) -> bool {
        m.0.iter().any(|&b| b)
    }
    #[inline(always)]
    fn isplat(x: u32) -> [u32; L] {
        [x; L]
    }
    #[inline(always)]
    fn iload(a: &[u32]) -> [u32; L] {
        a[..L].try_into().unwrap()
    }
    #[inline(always)]
    fn istore(v: [u32; L], a: &mut [u32]) {
        a[..L].copy_from_slice(&v);
    }
    #[inline(always)]
    fn iadd(a: [u32; L], b: [u32; L]) -> [u32; L] {
        lanes!(|l| a[l].wrapping_add(b[l]))
    }
    #[inline(always)]
    fn isub_sat(a: [u32; L], b: [u32; L]) -> [u32; L] {
        lanes!(|l| a[l].saturating_sub(b[l]))
    }
    #[inline(always)]
    fn imul(a: [u32; L], b: [u32; L]) -> [u32; L] {
        lanes!(|l| a[l].wrapping_mul(b[l]))
    }
    #[inline(always)]
    fn imin(a: [u32; L], b: [u32; L]) -> [u32; L] {
        lanes!(|l| a[l].min(b[l]))
    }
    #[inline(always)]
    fn ige(a: [u32; L], b: [u32; L]) -> PMask {
        PMask(lanes!(|l| a[l] >= b[l]))
    }
    #[inline(always)]
    fn iselect(m: PMask, a: [u32; L], b: [u32; L]) -> [u32; L] {
        lanes!(|l| if m.0[l] { a[l] } else { b[l] })
    }
    #[inline(always)]
    fn iinc(a: [u32; L], m: PMask) -> [u32; L] {
        lanes!(|l| a[l] + m.0[l] as u32)
    }
    #[inline(always)]
    fn ior1(a: [u32; L], m: PMask) -> [u32; L] {
        lanes!(|l| a[l] | m.0[l] as u32)
    }
    #[inline(always)]
    fn to_u32(self) -> [u32; L] {
        lanes!(|l| self.0[l] as u32)
    }
    #[inline(always)]
    fn from_u32(i: [u32; L]) -> Self {
        Portable(lanes!(|l| i[l] as f32))
    }
    #[inline(always)]
    fn gather_u8(base: &[u8], idx: [u32; L]) -> [u32; L] {
        lanes!(|l| base[idx[l] as usize] as u32)
    }
    #[inline(always)]
    unsafe fn gather_u8_word(base: &[u8], idx: [u32; L]) -> [u32; L] {
        Self::gather_u8(base, idx)
    }
    #[inline(always)]
    unsafe fn gather_f32(base: &[f32], idx: [u32; L]) -> Self {
        Portable(lanes!(|l| base[idx[l] as usize]))
    }
    #[inline(always)]
    unsafe fn load_quads(base: &[f32], off: [u32; L], row: usize) -> ([Self; 4], [Self; 4]) {
        let at = |i: usize, r: usize| Portable(lanes!(|l| base[off[l] as usize + r + i]));
        (
            [at(0, 0), at(1, 0), at(2, 0), at(3, 0)],
            [at(0, row), at(1, row), at(2, row), at(3, row)],
        )
    }
}

/// Two vectors as one of twice the lanes: every operation is two independent
/// instructions, so the out-of-order core overlaps two lane groups (one
/// robot step is a ~600-cycle dependency chain of ~800 instructions, more
/// than the reorder window holds: a single group leaves the core idle).
///
/// `F` (false by default) picks how [`Real::mul_add`] rounds: twice (the
/// exact path, the bits of the CPU twin and the WGSL kernel) or once, fused
/// ([`Fused`], the opt-in `--backend cpu-fma`).
#[derive(Clone, Copy, Debug)]
pub struct Pair<V, const F: bool = false>(pub V, pub V);

/// A [`Pair`] whose [`Real::mul_add`] is fused (one rounding): the lanes of
/// the opt-in `cpu-fma` backend. Everything else is the exact Pair's.
pub type Fused<V> = Pair<V, true>;

macro_rules! pair_op {
    ($tr:ident, $f:ident) => {
        impl<V: Simd, const F: bool> $tr for Pair<V, F> {
            type Output = Pair<V, F>;
            #[inline(always)]
            fn $f(self, o: Pair<V, F>) -> Pair<V, F> {
                Pair(self.0.$f(o.0), self.1.$f(o.1))
            }
        }
    };
}
pair_op!(Add, add);
pair_op!(Sub, sub);
pair_op!(Mul, mul);
pair_op!(Div, div);

impl<V: Simd, const F: bool> Real for Pair<V, F> {
    type M = (V::M, V::M);
    #[inline(always)]
    fn splat(x: f32) -> Self {
        Pair(V::splat(x), V::splat(x))
    }
    #[inline(always)]
    fn neg(self) -> Self {
        Pair(self.0.neg(), self.1.neg())
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Pair(self.0.abs(), self.1.abs())
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        Pair(self.0.max(o.0), self.1.max(o.1))
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        Pair(self.0.min(o.0), self.1.min(o.1))
    }
    #[inline(always)]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        Pair(self.0.clamp(lo.0, hi.0), self.1.clamp(lo.1, hi.1))
    }
    #[inline(always)]
    fn gt(self, o: Self) -> Self::M {
        (self.0.gt(o.0), self.1.gt(o.1))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> Self::M {
        (self.0.lt(o.0), self.1.lt(o.1))
    }
    #[inline(always)]
    fn select(m: Self::M, a: Self, b: Self) -> Self {
        Pair(V::select(m.0, a.0, b.0), V::select(m.1, a.1, b.1))
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        if F {
            self.fused_mul_add(b, c)
        } else {
            self * b + c
        }
    }
    #[inline(always)]
    fn fused_mul_add(self, b: Self, c: Self) -> Self {
        Pair(
            self.0.fused_mul_add(b.0, c.0),
            self.1.fused_mul_add(b.1, c.1),
        )
    }
}

impl<V: Simd, const F: bool> Simd for Pair<V, F> {
    const L: usize = 2 * V::L;
    type I = (V::I, V::I);
    #[inline(always)]
    fn load(a: &[f32]) -> Self {
        Pair(V::load(&a[..V::L]), V::load(&a[V::L..2 * V::L]))
    }
    #[inline(always)]
    fn store(self, a: &mut [f32]) {
        let (lo, hi) = a[..2 * V::L].split_at_mut(V::L);
        self.0.store(lo);
        self.1.store(hi);
    }
    #[inline(always)]
    fn floor(self) -> Self {
        Pair(self.0.floor(), self.1.floor())
    }
    #[inline(always)]
    fn le(self, o: Self) -> Self::M {
        (self.0.le(o.0), self.1.le(o.1))
    }
    #[inline(always)]
    fn ge(self, o: Self) -> Self::M {
        (self.0.ge(o.0), self.1.ge(o.1))
    }
    #[inline(always)]
    fn and(a: Self::M, b: Self::M) -> Self::M {
        (V::and(a.0, b.0), V::and(a.1, b.1))
    }
    #[inline(always)]
    fn or(a: Self::M, b: Self::M) -> Self::M {
        (V::or(a.0, b.0), V::or(a.1, b.1))
    }
    #[inline(always)]
    fn not(a: Self::M) -> Self::M {
        (V::not(a.0), V::not(a.1))
    }
    #[inline(always)]
    fn any(m: Self::M) -> bool {
        V::any(V::or(m.0, m.1))
    }
    #[inline(always)]
    fn isplat(x: u32) -> Self::I {
        (V::isplat(x), V::isplat(x))
    }
    #[inline(always)]
    fn iload(a: &[u32]) -> Self::I {
        (V::iload(&a[..V::L]), V::iload(&a[V::L..2 * V::L]))
    }
    #[inline(always)]
    fn istore(v: Self::I, a: &mut [u32]) {
        let (lo, hi) = a[..2 * V::L].split_at_mut(V::L);
        V::istore(v.0, lo);
        V::istore(v.1, hi);
    }
    #[inline(always)]
    fn iadd(a: Self::I, b: Self::I) -> Self::I {
        (V::iadd(a.0, b.0), V::iadd(a.1, b.1))
    }
    #[inline(always)]
    fn isub_sat(a: Self::I, b: Self::I) -> Self::I {
        (V::isub_sat(a.0, b.0), V::isub_sat(a.1, b.1))
    }
    #[inline(always)]
    fn imul(a: Self::I, b: Self::I) -> Self::I {
        (V::imul(a.0, b.0), V::imul(a.1, b.1))
    }
    #[inline(always)]
    fn imin(a: Self::I, b: Self::I) -> Self::I {
        (V::imin(a.0, b.0), V::imin(a.1, b.1))
    }
    #[inline(always)]
    fn ige(a: Self::I, b: Self::I) -> Self::M {
        (V::ige(a.0, b.0), V::ige(a.1, b.1))
    }
    #[inline(always)]
    fn iselect(m: Self::M, a: Self::I, b: Self::I) -> Self::I {
        (V::iselect(m.0, a.0, b.0), V::iselect(m.1, a.1, b.1))
    }
    #[inline(always)]
    fn iinc(a: Self::I, m: Self::M) -> Self::I {
        (V::iinc(a.0, m.0), V::iinc(a.1, m.1))
    }
    #[inline(always)]
    fn ior1(a: Self::I, m: Self::M) -> Self::I {
        (V::ior1(a.0, m.0), V::ior1(a.1, m.1))
    }
    #[inline(always)]
    fn to_u32(self) -> Self::I {
        (self.0.to_u32(), self.1.to_u32())
    }
    #[inline(always)]
    fn from_u32(i: Self::I) -> Self {
        Pair(V::from_u32(i.0), V::from_u32(i.1))
    }
    #[inline(always)]
    fn gather_u8(base: &[u8], idx: Self::I) -> Self::I {
        (V::gather_u8(base, idx.0), V::gather_u8(base, idx.1))
    }
    #[inline(always)]
    unsafe fn gather_u8_word(base: &[u8], idx: Self::I) -> Self::I {
        // SAFETY: the caller's guarantee covers both halves.
        unsafe {
            (
                V::gather_u8_word(base, idx.0),
                V::gather_u8_word(base, idx.1),
            )
        }
    }
    #[inline(always)]
    unsafe fn gather_f32(base: &[f32], idx: Self::I) -> Self {
        // SAFETY: the caller's guarantee covers both halves.
        unsafe { Pair(V::gather_f32(base, idx.0), V::gather_f32(base, idx.1)) }
    }
    #[inline(always)]
    unsafe fn load_quads(base: &[f32], off: Self::I, row: usize) -> ([Self; 4], [Self; 4]) {
        // SAFETY: the caller's guarantee covers both halves.
        let (a, b) = unsafe {
            (
                V::load_quads(base, off.0, row),
                V::load_quads(base, off.1, row),
            )
        };
        (
            [
                Pair(a.0[0], b.0[0]),
                Pair(a.0[1], b.0[1]),
                Pair(a.0[2], b.0[2]),
                Pair(a.0[3], b.0[3]),
            ],
            [
                Pair(a.1[0], b.1[0]),
                Pair(a.1[1], b.1[1]),
                Pair(a.1[2], b.1[2]),
                Pair(a.1[3], b.1[3]),
            ],
        )
    }
}

#[cfg(target_arch = "x86_64")]
pub use avx2::Avx2;

#[cfg(target_arch = "x86_64")]
mod avx2 {
    //! AVX2 lanes. Only call these from code compiled with
    //! `#[target_feature(enable = "avx2")]` on a CPU that has it
    //! (`eval::fast` checks `is_x86_feature_detected!("avx2")`).

    use super::{Real, Simd, L};
    use std::arch::x86_64::*;
    use std::ops::{Add, Div, Mul, Sub};

    #[derive(Clone, Copy, Debug)]
    pub struct Avx2(pub __m256);

    macro_rules! avx_op {
        ($tr:ident, $f:ident, $intr:ident) => {
            impl $tr for Avx2 {
                type Output = Avx2;
                #[inline(always)]
                fn $f(self, o: Avx2) -> Avx2 {
                    // SAFETY: used only inside AVX2 code on an AVX2 CPU.
                    Avx2(unsafe { $intr(self.0, o.0) })
                }
            }
        };
    }
    avx_op!(Add, add, _mm256_add_ps);
    avx_op!(Sub, sub, _mm256_sub_ps);
    avx_op!(Mul, mul, _mm256_mul_ps);
    avx_op!(Div, div, _mm256_div_ps);

    // SAFETY (every `unsafe` block below): these methods run only inside
    // `#[target_feature(enable = "avx2")]` code on a CPU with AVX2, and every
    // pointer access stays inside the slice it comes from (gathers check
    // their indices first).
    impl Real for Avx2 {
        type M = __m256;
        #[inline(always)]
        fn splat(x: f32) -> Self {
            Avx2(unsafe { _mm256_set1_ps(x) })
        }
        #[inline(always)]
        fn neg(self) -> Self {
            Avx2(unsafe { _mm256_xor_ps(self.0, _mm256_set1_ps(-0.0)) })
        }
        #[inline(always)]
        fn abs(self) -> Self {
            Avx2(unsafe { _mm256_andnot_ps(_mm256_set1_ps(-0.0), self.0) })
        }
        #[inline(always)]
        fn max(self, o: Self) -> Self {
            // maxps(a, b) = a > b ? a : b
            Avx2(unsafe { _mm256_max_ps(self.0, o.0) })
        }
        #[inline(always)]
        fn min(self, o: Self) -> Self {
            Avx2(unsafe { _mm256_min_ps(self.0, o.0) })
        }
        /// `max` then `min` (as WGSL's `clamp`): the scalar `f32::clamp`'s
        /// value for every non-NaN lane, in two instructions instead of
        /// four (two compares, two blends).
        #[inline(always)]
        fn clamp(self, lo: Self, hi: Self) -> Self {
            self.max(lo).min(hi)
        }
        #[inline(always)]
        fn lt(self, o: Self) -> __m256 {
            unsafe { _mm256_cmp_ps::<_CMP_LT_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn gt(self, o: Self) -> __m256 {
            unsafe { _mm256_cmp_ps::<_CMP_GT_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn select(m: __m256, a: Self, b: Self) -> Self {
            Avx2(unsafe { _mm256_blendv_ps(b.0, a.0, m) })
        }
        /// `vfmadd`: call it only from code compiled with
        /// `#[target_feature(enable = "avx2,fma")]` on a CPU with FMA
        /// (only the fused lanes do, `eval::cpu::run_block`).
        #[inline(always)]
        fn fused_mul_add(self, b: Self, c: Self) -> Self {
            Avx2(unsafe { _mm256_fmadd_ps(self.0, b.0, c.0) })
        }
    }

    impl Simd for Avx2 {
        const L: usize = L;
        type I = __m256i;

        #[inline(always)]
        fn load(a: &[f32]) -> Self {
            assert!(a.len() >= L);
            Avx2(unsafe { _mm256_loadu_ps(a.as_ptr()) })
        }
        #[inline(always)]
        fn store(self, a: &mut [f32]) {
            assert!(a.len() >= L);
            unsafe { _mm256_storeu_ps(a.as_mut_ptr(), self.0) }
        }
        #[inline(always)]
        fn floor(self) -> Self {
            Avx2(unsafe { _mm256_floor_ps(self.0) })
        }
        #[inline(always)]
        fn le(self, o: Self) -> __m256 {
            unsafe { _mm256_cmp_ps::<_CMP_LE_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn ge(self, o: Self) -> __m256 {
            unsafe { _mm256_cmp_ps::<_CMP_GE_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn and(a: __m256, b: __m256) -> __m256 {
            unsafe { _mm256_and_ps(a, b) }
        }
        #[inline(always)]
        fn or(a: __m256, b: __m256) -> __m256 {
            unsafe { _mm256_or_ps(a, b) }
        }
        #[inline(always)]
        fn not(a: __m256) -> __m256 {
            unsafe { _mm256_xor_ps(a, _mm256_castsi256_ps(_mm256_set1_epi32(-1))) }
        }
        #[inline(always)]
        fn any(m: __m256) -> bool {
            unsafe { _mm256_movemask_ps(m) != 0 }
        }
        #[inline(always)]
        fn isplat(x: u32) -> __m256i {
            unsafe { _mm256_set1_epi32(x as i32) }
        }
        #[inline(always)]
        fn iload(a: &[u32]) -> __m256i {
            assert!(a.len() >= L);
            unsafe { _mm256_loadu_si256(a.as_ptr() as *const __m256i) }
        }
        #[inline(always)]
        fn istore(v: __m256i, a: &mut [u32]) {
            assert!(a.len() >= L);
            unsafe { _mm256_storeu_si256(a.as_mut_ptr() as *mut __m256i, v) }
        }
        #[inline(always)]
        fn iadd(a: __m256i, b: __m256i) -> __m256i {
            unsafe { _mm256_add_epi32(a, b) }
        }
        #[inline(always)]
        fn isub_sat(a: __m256i, b: __m256i) -> __m256i {
            // max(a, b) - b
            unsafe { _mm256_sub_epi32(_mm256_max_epu32(a, b), b) }
        }
        #[inline(always)]
        fn imul(a: __m256i, b: __m256i) -> __m256i {
            unsafe { _mm256_mullo_epi32(a, b) }
        }
        #[inline(always)]
        fn imin(a: __m256i, b: __m256i) -> __m256i {
            unsafe { _mm256_min_epu32(a, b) }
        }
        #[inline(always)]
        fn ige(a: __m256i, b: __m256i) -> __m256 {
            // a >= b  <=>  !(b > a), signed (values below 2^31)
            unsafe {
                let gt = _mm256_cmpgt_epi32(b, a);
                _mm256_castsi256_ps(_mm256_xor_si256(gt, _mm256_set1_epi32(-1)))
            }
        }
        #[inline(always)]
        fn iselect(m: __m256, a: __m256i, b: __m256i) -> __m256i {
            unsafe {
                _mm256_castps_si256(_mm256_blendv_ps(
                    _mm256_castsi256_ps(b),
                    _mm256_castsi256_ps(a),
                    m,
                ))
            }
        }
        #[inline(always)]
        fn iinc(a: __m256i, m: __m256) -> __m256i {
            // a - (-1) where m
            unsafe { _mm256_sub_epi32(a, _mm256_castps_si256(m)) }
        }
        #[inline(always)]
        fn ior1(a: __m256i, m: __m256) -> __m256i {
            unsafe {
                _mm256_or_si256(
                    a,
                    _mm256_and_si256(_mm256_castps_si256(m), _mm256_set1_epi32(1)),
                )
            }
        }
        #[inline(always)]
        fn to_u32(self) -> __m256i {
            unsafe { _mm256_cvttps_epi32(self.0) }
        }
        #[inline(always)]
        fn from_u32(i: __m256i) -> Self {
            Avx2(unsafe { _mm256_cvtepi32_ps(i) })
        }
        #[inline(always)]
        fn gather_u8(base: &[u8], idx: __m256i) -> __m256i {
            let mut ix = [0u32; L];
            Self::istore(idx, &mut ix);
            let v: [u32; L] = std::array::from_fn(|l| base[ix[l] as usize] as u32);
            Self::iload(&v)
        }
        #[inline(always)]
        unsafe fn gather_u8_word(base: &[u8], idx: __m256i) -> __m256i {
            // SAFETY: the caller guarantees 4 bytes at every index, so the
            // word at idx & !3 (at or before it) is inside `base` too.
            unsafe {
                let word = _mm256_and_si256(idx, _mm256_set1_epi32(!3));
                // the byte's bit offset in the (little-endian) word
                let shift = _mm256_slli_epi32::<3>(_mm256_and_si256(idx, _mm256_set1_epi32(3)));
                let w = _mm256_i32gather_epi32::<1>(base.as_ptr() as *const i32, word);
                _mm256_and_si256(_mm256_srlv_epi32(w, shift), _mm256_set1_epi32(0xff))
            }
        }
        #[inline(always)]
        unsafe fn gather_f32(base: &[f32], idx: __m256i) -> Self {
            // SAFETY: the caller guarantees every index is inside `base`.
            Avx2(unsafe { _mm256_i32gather_ps::<4>(base.as_ptr(), idx) })
        }
        #[inline(always)]
        unsafe fn load_quads(base: &[f32], off: __m256i, row: usize) -> ([Self; 4], [Self; 4]) {
            let mut ix = [0u32; L];
            Self::istore(off, &mut ix);
            // SAFETY: the caller guarantees off[l] + row + 4 <= base.len().
            unsafe {
                let p = base.as_ptr();
                (transpose4x8(p, &ix, 0), transpose4x8(p, &ix, row))
            }
        }
    }

    /// The four values at `p + ix[l] + r` of each of the 8 lanes, as four
    /// vectors by position (8 loads of 16 bytes, then a 4 x 8 transpose).
    #[inline(always)]
    unsafe fn transpose4x8(p: *const f32, ix: &[u32; L], r: usize) -> [Avx2; 4] {
        // SAFETY: the caller guarantees the 16 bytes at each address.
        unsafe {
            let q = |l: usize| _mm_loadu_ps(p.add(ix[l] as usize + r));
            // lanes l and l + 4 in the two halves
            let y0 = _mm256_set_m128(q(4), q(0));
            let y1 = _mm256_set_m128(q(5), q(1));
            let y2 = _mm256_set_m128(q(6), q(2));
            let y3 = _mm256_set_m128(q(7), q(3));
            // per half: [a.0 b.0 a.1 b.1] and [a.2 b.2 a.3 b.3]
            let t0 = _mm256_unpacklo_ps(y0, y1);
            let t1 = _mm256_unpackhi_ps(y0, y1);
            let t2 = _mm256_unpacklo_ps(y2, y3);
            let t3 = _mm256_unpackhi_ps(y2, y3);
            [
                Avx2(_mm256_shuffle_ps::<0x44>(t0, t2)),
                Avx2(_mm256_shuffle_ps::<0xEE>(t0, t2)),
                Avx2(_mm256_shuffle_ps::<0x44>(t1, t3)),
                Avx2(_mm256_shuffle_ps::<0xEE>(t1, t3)),
            ]
        }
    }
}
