//! Lanes: one `f32` per chain of a block, and the few vector functions the kernels need.
//!
//! [`F`] is a plain array of [`WIDTH`] floats whose operators are written as loops over the
//! lanes, so that the compiler turns each into one (AVX-512) or a few (AVX2, SSE2) vector
//! instructions. Masks are [`M`], all-ones or all-zero bit patterns per lane, so that a
//! select compiles to a blend; comparisons and blends are the loops of [`generic`] or, on
//! the AVX2 token, the instructions of [`avx`] (see there why). Products that feed a sum are fused
//! ([`F::mul_add`]): one rounding fewer, and one instruction on the FMA paths; every path
//! computes the same values, though the portable one does it more slowly.

// The lane operations must inline into the kernels, which carry the target features; a
// call per operation would undo the vectorisation.
#![allow(clippy::inline_always)]
// Cephes' constants, written as published.
#![allow(clippy::excessive_precision)]

use std::ops::{Add, AddAssign, Mul, Neg, Sub};

use crate::maths::{Real, rotate};

/// Comparisons and blends as loops over the lanes: any target compiles them. The kernels
/// reach them through their token's methods (see `batch::simd`), whose AVX2 token has
/// its own (see [`avx`]).
pub mod generic {
    use super::{F, M, WIDTH};

    macro_rules! compare {
        ($($name:ident $op:tt $what:literal),*) => {
            $(
                #[doc = concat!("Lanes where `a ", $what, " b` (never for NaN).")]
                #[inline(always)]
                pub fn $name(a: F, b: F) -> M {
                    let mut out = [0_u32; WIDTH];
                    for ((o, &x), &y) in out.iter_mut().zip(&a.0).zip(&b.0) {
                        *o = if x $op y { u32::MAX } else { 0 };
                    }
                    M(out)
                }
            )*
        };
    }
    compare!(lt < "<", le <= "<=", gt > ">", ge >= ">=", eq == "==");

    /// Lane `i` is `a` where the mask is set, else `b`.
    #[inline(always)]
    pub fn select(m: M, a: F, b: F) -> F {
        let mut out = [0.0_f32; WIDTH];
        for (((o, &m), &x), &y) in out.iter_mut().zip(&m.0).zip(&a.0).zip(&b.0) {
            *o = f32::from_bits((x.to_bits() & m) | (y.to_bits() & !m));
        }
        F(out)
    }
}

/// Comparisons and blends with AVX's `vcmpps` and `vblendvps`, for the kernels compiled
/// with AVX2. From the generic loops LLVM keeps a mask as one bit per lane, and where a mask
/// lives across a branch (a joint with or without limits) it packs those bits into bytes
/// and widens them back lane by lane, dozens of scalar instructions per use; AVX2 has no
/// mask registers to hold them. The instructions' own results stay full-width masks.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
pub mod avx {
    use std::arch::x86_64::{_mm256_blendv_ps, _mm256_cmp_ps, _mm256_loadu_ps, _mm256_storeu_ps};

    use super::{F, M, WIDTH};

    // The loops below take the lanes eight at a time.
    const _: () = assert!(WIDTH.is_multiple_of(8));

    /// The comparison `PREDICATE` (one of the `_CMP_*` predicates) lane by lane.
    #[target_feature(enable = "avx")]
    #[inline]
    pub fn compare<const PREDICATE: i32>(a: F, b: F) -> M {
        let mut out = M::FALSE;
        for i in (0..WIDTH).step_by(8) {
            // SAFETY: lanes `i..i + 8` lie within each array (WIDTH is a multiple of 8),
            // loaded and stored unaligned (a mask's `u32`s as the compare's `f32` bits).
            unsafe {
                let x = _mm256_loadu_ps(a.0.as_ptr().add(i));
                let y = _mm256_loadu_ps(b.0.as_ptr().add(i));
                let m = _mm256_cmp_ps::<PREDICATE>(x, y);
                _mm256_storeu_ps(out.0.as_mut_ptr().add(i).cast(), m);
            }
        }
        out
    }

    /// Lane `i` is `a` where the mask is set, else `b`.
    #[target_feature(enable = "avx")]
    #[inline]
    pub fn blend(m: M, a: F, b: F) -> F {
        let mut out = [0.0_f32; WIDTH];
        for i in (0..WIDTH).step_by(8) {
            // SAFETY: as in `compare`.
            unsafe {
                let k = _mm256_loadu_ps(m.0.as_ptr().add(i).cast());
                let x = _mm256_loadu_ps(a.0.as_ptr().add(i));
                let y = _mm256_loadu_ps(b.0.as_ptr().add(i));
                _mm256_storeu_ps(out.as_mut_ptr().add(i), _mm256_blendv_ps(y, x, k));
            }
        }
        F(out)
    }
}

/// Chains per block: one per lane. 32 is two AVX-512 registers (four AVX2 ones): two
/// independent chains of dependent operations, which hides the latency of each (one block
/// of 16 leaves the FABRIK and CCD kernels waiting on their own results).
pub const WIDTH: usize = 32;

/// One float per lane.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
pub struct F(pub [f32; WIDTH]);

/// One condition per lane (all bits set for true).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(C, align(64))]
pub struct M(pub [u32; WIDTH]);

macro_rules! lanewise {
    ($a:expr, |$x:ident| $body:expr) => {{
        let a = $a;
        let mut out = [0.0_f32; WIDTH];
        for (o, &$x) in out.iter_mut().zip(&a.0) {
            *o = $body;
        }
        F(out)
    }};
    ($a:expr, $b:expr, |$x:ident, $y:ident| $body:expr) => {{
        let (a, b) = ($a, $b);
        let mut out = [0.0_f32; WIDTH];
        for ((o, &$x), &$y) in out.iter_mut().zip(&a.0).zip(&b.0) {
            *o = $body;
        }
        F(out)
    }};
}

impl F {
    pub const ZERO: Self = Self([0.0; WIDTH]);
    pub const ONE: Self = Self([1.0; WIDTH]);

    #[inline(always)]
    pub fn splat(x: f32) -> Self {
        Self([x; WIDTH])
    }

    #[inline(always)]
    pub fn sqrt(self) -> Self {
        lanewise!(self, |x| x.sqrt())
    }

    #[inline(always)]
    pub fn abs(self) -> Self {
        lanewise!(self, |x| f32::from_bits(x.to_bits() & 0x7FFF_FFFF))
    }

    #[inline(always)]
    pub fn div(self, other: Self) -> Self {
        lanewise!(self, other, |x, y| x / y)
    }

    /// `self * a + b` with one rounding. The kernels that carry FMA in their target
    /// features (the AVX2 and AVX-512 paths) get one instruction; elsewhere it is the
    /// library's `fmaf`, slower but the same value.
    #[inline(always)]
    pub fn mul_add(self, a: Self, b: Self) -> Self {
        let mut out = [0.0; WIDTH];
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.0[i].mul_add(a.0[i], b.0[i]);
        }
        Self(out)
    }

    /// The smaller of each pair (the second when either is NaN).
    #[inline(always)]
    pub fn min(self, other: Self) -> Self {
        lanewise!(self, other, |x, y| if x < y { x } else { y })
    }

    /// The larger of each pair (the second when either is NaN).
    #[inline(always)]
    pub fn max(self, other: Self) -> Self {
        lanewise!(self, other, |x, y| if x > y { x } else { y })
    }
}

impl Real for F {
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        F::div(self, o)
    }
    #[inline(always)]
    fn madd(self, a: Self, b: Self) -> Self {
        self.mul_add(a, b)
    }
    #[inline(always)]
    fn msub(self, a: Self, b: Self) -> Self {
        self.mul_add(a, -b)
    }
}

impl Add for F {
    type Output = Self;
    #[inline(always)]
    fn add(self, other: Self) -> Self {
        lanewise!(self, other, |x, y| x + y)
    }
}

impl AddAssign for F {
    #[inline(always)]
    fn add_assign(&mut self, other: Self) {
        *self = *self + other;
    }
}

impl Sub for F {
    type Output = Self;
    #[inline(always)]
    fn sub(self, other: Self) -> Self {
        lanewise!(self, other, |x, y| x - y)
    }
}

impl Mul for F {
    type Output = Self;
    #[inline(always)]
    fn mul(self, other: Self) -> Self {
        lanewise!(self, other, |x, y| x * y)
    }
}

impl Neg for F {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        lanewise!(self, |x| -x)
    }
}

impl M {
    pub const FALSE: Self = Self([0; WIDTH]);
    pub const TRUE: Self = Self([u32::MAX; WIDTH]);

    #[inline(always)]
    pub fn and(self, other: Self) -> Self {
        let mut out = self.0;
        for (o, &y) in out.iter_mut().zip(&other.0) {
            *o &= y;
        }
        Self(out)
    }

    #[inline(always)]
    pub fn or(self, other: Self) -> Self {
        let mut out = self.0;
        for (o, &y) in out.iter_mut().zip(&other.0) {
            *o |= y;
        }
        Self(out)
    }

    #[inline(always)]
    pub fn not(self) -> Self {
        let mut out = self.0;
        for o in &mut out {
            *o = !*o;
        }
        Self(out)
    }

    #[inline(always)]
    pub fn any(self) -> bool {
        self.0.iter().fold(0, |acc, &m| acc | m) != 0
    }

    /// Whether every lane is set.
    #[inline(always)]
    pub fn all(self) -> bool {
        self.0.iter().fold(u32::MAX, |acc, &m| acc & m) == u32::MAX
    }

    #[inline(always)]
    pub fn get(self, lane: usize) -> bool {
        self.0[lane] != 0
    }

    /// 1.0 where set, 0.0 elsewhere.
    #[inline(always)]
    pub fn to_f(self) -> F {
        generic::select(self, F::ONE, F::ZERO)
    }
}

/// A complex number (a rotation when of unit length), one per lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct C {
    pub re: F,
    pub im: F,
}

impl C {
    #[inline(always)]
    pub fn new(re: F, im: F) -> Self {
        Self { re, im }
    }

    /// `self · other`: rotation by both.
    #[inline(always)]
    pub fn mul(self, o: Self) -> Self {
        let (re, im) = rotate((self.re, self.im), (o.re, o.im));
        Self { re, im }
    }

    /// `self · conj(other)`: the rotation from `other` to `self`.
    #[inline(always)]
    pub fn mul_conj(self, o: Self) -> Self {
        Self {
            re: self.re.mul_add(o.re, self.im * o.im),
            im: self.im.mul_add(o.re, -(self.re * o.im)),
        }
    }

    #[inline(always)]
    pub fn conj(self) -> Self {
        Self {
            re: self.re,
            im: -self.im,
        }
    }

    #[inline(always)]
    pub fn scale(self, s: F) -> Self {
        Self {
            re: self.re * s,
            im: self.im * s,
        }
    }

    /// `self * s + o`, fused.
    #[inline(always)]
    pub fn scale_add(self, s: F, o: Self) -> Self {
        Self {
            re: self.re.mul_add(s, o.re),
            im: self.im.mul_add(s, o.im),
        }
    }

    #[inline(always)]
    pub fn add(self, o: Self) -> Self {
        Self {
            re: self.re + o.re,
            im: self.im + o.im,
        }
    }

    #[inline(always)]
    pub fn sub(self, o: Self) -> Self {
        Self {
            re: self.re - o.re,
            im: self.im - o.im,
        }
    }

    #[inline(always)]
    pub fn dot(self, o: Self) -> F {
        self.re.mul_add(o.re, self.im * o.im)
    }

    /// `self × other` (the z of the 3D cross product).
    #[inline(always)]
    pub fn cross(self, o: Self) -> F {
        self.re.mul_add(o.im, -(self.im * o.re))
    }

    /// The vector turned a quarter turn counter-clockwise.
    #[inline(always)]
    pub fn perp(self) -> Self {
        Self {
            re: -self.im,
            im: self.re,
        }
    }

    #[inline(always)]
    pub fn norm_sq(self) -> F {
        self.dot(self)
    }

    /// One Newton step towards unit length, for rotations that picked up rounding.
    #[inline(always)]
    pub fn renormalize(self) -> Self {
        let k = F::splat(1.5) - F::splat(0.5) * self.norm_sq();
        self.scale(k)
    }
}

/// Rounds to the nearest integer (ties to even) for `|x| < 2²²`, without SSE4.1.
#[inline(always)]
fn round(x: F) -> F {
    const MAGIC: f32 = 12_582_912.0; // 1.5 * 2^23
    (x + F::splat(MAGIC)) - F::splat(MAGIC)
}

/// Below this, `cos x` rounds to 1 and `sin x` to `x` in `f32` (`x²/2` is under half an
/// ulp of 1, `x³/6` under half an ulp of `x`).
const TINY_ANGLE: f32 = 1.0 / 8192.0;

/// `r²` for the polynomials of [`cos_sin`] and [`cos_sin_small`], zero where `|r|` is
/// under [`TINY_ANGLE`]: the polynomials then give `sin r = r` and `cos r = 1`,
/// the rounded values, and never compute with a subnormal float. Their higher powers of a
/// turn under 3e-10 rad were subnormal, and an Intel core takes a hundred cycles or more in
/// microcode for each operation on one: a converged chain's tiny steps made the Jacobian
/// transpose's driver 25% slower.
#[inline(always)]
fn square_unless_tiny(r: F) -> F {
    let tiny = generic::lt(r.abs(), F::splat(TINY_ANGLE));
    let part = generic::select(tiny, F::ZERO, r);
    part * part
}

/// Runs `f` and returns what it gave, with the MXCSR register's sticky flags for a
/// subnormal operand (DE) or result (UE) of any SSE or AVX instruction on this thread while
/// it ran: zero where `f` computed with no subnormal float.
#[cfg(all(test, target_arch = "x86_64"))]
#[allow(unsafe_code, deprecated)] // `_mm_getcsr` is deprecated only as a way to change modes.
pub(crate) fn subnormal_flags<R>(f: impl FnOnce() -> R) -> (R, u32) {
    use std::arch::x86_64::{_mm_getcsr, _mm_setcsr};
    const DENORMAL_OPERAND: u32 = 1 << 1;
    const UNDERFLOW: u32 = 1 << 4;
    // SAFETY: clearing the six sticky exception flags changes no mode (rounding, masks,
    // flush-to-zero); reading the register has no effect.
    unsafe { _mm_setcsr(_mm_getcsr() & !0x3f) };
    let out = f();
    // SAFETY: as above.
    let flags = unsafe { _mm_getcsr() };
    (out, flags & (DENORMAL_OPERAND | UNDERFLOW))
}

/// `(cos x, sin x)` for `|x| < 10⁵`, to within a few ulp (Cody-Waite reduction to
/// `[-π/4, π/4]` and Cephes' minimax polynomials).
#[inline(always)]
pub fn cos_sin(x: F) -> C {
    // π/2 in three parts whose products with small integers are exact.
    const P1: f32 = 1.570_312_5;
    const P2: f32 = 4.837_512_969_970_703e-4;
    const P3: f32 = 7.549_789_948_768_648e-8;
    let q = round(x * F::splat(std::f32::consts::FRAC_2_PI));
    let r = ((x - q * F::splat(P1)) - q * F::splat(P2)) - q * F::splat(P3);
    let z = square_unless_tiny(r);
    let s = r + r
        * z
        * (F::splat(-1.666_665_5e-1)
            + z * (F::splat(8.332_161e-3) + z * F::splat(-1.951_529_6e-4)));
    let c = F::ONE - F::splat(0.5) * z
        + z * z
            * (F::splat(4.166_664_6e-2)
                + z * (F::splat(-1.388_731_6e-3) + z * F::splat(2.443_315_7e-5)));
    // Quadrant q: sin = (q odd ? c : s) with its sign flipped for q = 2, 3; cos = (q odd ? s : c)
    // flipped for q = 1, 2.
    let mut re = [0.0_f32; WIDTH];
    let mut im = [0.0_f32; WIDTH];
    for i in 0..WIDTH {
        let quadrant = q.0[i] as i32 as u32;
        let odd = quadrant & 1 != 0;
        let (sv, cv) = if odd {
            (c.0[i], s.0[i])
        } else {
            (s.0[i], c.0[i])
        };
        let sin_sign = (quadrant & 2) << 30;
        let cos_sign = (quadrant.wrapping_add(1) & 2) << 30;
        im[i] = f32::from_bits(sv.to_bits() ^ sin_sign);
        re[i] = f32::from_bits(cv.to_bits() ^ cos_sign);
    }
    C::new(F(re), F(im))
}

/// `(cos x, sin x)` for `|x| <= π/4` only: [`cos_sin`]'s polynomials without the range
/// reduction, for turns that are known to be small (a Jacobian step capped at `max_step`).
#[inline(always)]
pub fn cos_sin_small(r: F) -> C {
    let z = square_unless_tiny(r);
    let s = (r * z).mul_add(
        F::splat(-1.666_665_5e-1) + z * (F::splat(8.332_161e-3) + z * F::splat(-1.951_529_6e-4)),
        r,
    );
    let c = (z * z).mul_add(
        F::splat(4.166_664_6e-2) + z * (F::splat(-1.388_731_6e-3) + z * F::splat(2.443_315_7e-5)),
        F::ONE - F::splat(0.5) * z,
    );
    C::new(c, s)
}

/// `atan2(y, x)` in `(-π, π]`, to within about 2e-7 rad; `atan2(0, 0) = 0`.
#[inline(always)]
pub fn atan2(y: F, x: F) -> F {
    use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    const TAN_PI_8: f32 = 0.414_213_57;
    let ax = x.abs();
    let ay = y.abs();
    let big = ax.max(ay);
    let small = ax.min(ay);
    let safe = generic::gt(big, F::ZERO);
    let a = generic::select(safe, small.div(big), F::ZERO); // in [0, 1]
    // Reduce [tan(π/8), 1] to [-tan(π/8), tan(π/8)]: atan a = π/4 + atan((a - 1)/(a + 1)).
    let upper = generic::gt(a, F::splat(TAN_PI_8));
    let t = generic::select(upper, (a - F::ONE).div(a + F::ONE), a);
    let z = t * t;
    let p = t + t
        * z
        * (F::splat(-3.333_294_9e-1)
            + z * (F::splat(1.997_771_1e-1)
                + z * (F::splat(-1.387_768_6e-1) + z * F::splat(8.053_744_5e-2))));
    let mut r = generic::select(upper, p + F::splat(FRAC_PI_4), p);
    r = generic::select(generic::gt(ay, ax), F::splat(FRAC_PI_2) - r, r);
    r = generic::select(generic::lt(x, F::ZERO), F::splat(PI) - r, r);
    // The sign of y, with atan2(±0, negative) = π (the scalar convention of (-π, π]).
    let negative = generic::lt(y, F::ZERO);
    generic::select(negative, -r, r)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// AVX's compare and blend give the generic loops' masks and values, NaN included.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx_masks_match_the_generic_ones() {
        use std::arch::x86_64::{_CMP_EQ_OQ, _CMP_GE_OQ, _CMP_GT_OQ, _CMP_LE_OQ, _CMP_LT_OQ};
        if !std::arch::is_x86_feature_detected!("avx") {
            return;
        }
        let specials = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.5,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ];
        let mut a = F::ZERO;
        let mut b = F::ZERO;
        for i in 0..WIDTH {
            a.0[i] = specials[i % specials.len()];
            b.0[i] = specials[(i / specials.len() + i) % specials.len()];
        }
        #[allow(unsafe_code)]
        // SAFETY: the CPU has AVX, checked above.
        let pairs: [(M, M); 5] = unsafe {
            [
                (generic::lt(a, b), avx::compare::<_CMP_LT_OQ>(a, b)),
                (generic::le(a, b), avx::compare::<_CMP_LE_OQ>(a, b)),
                (generic::gt(a, b), avx::compare::<_CMP_GT_OQ>(a, b)),
                (generic::ge(a, b), avx::compare::<_CMP_GE_OQ>(a, b)),
                (generic::eq(a, b), avx::compare::<_CMP_EQ_OQ>(a, b)),
            ]
        };
        for (want, got) in pairs {
            assert_eq!(want, got);
            #[allow(unsafe_code)]
            // SAFETY: as above.
            let blended = unsafe { avx::blend(got, a, b) };
            let expected = generic::select(want, a, b);
            for (x, y) in blended.0.iter().zip(&expected.0) {
                assert_eq!(x.to_bits(), y.to_bits());
            }
        }
        // Each special meets itself and the next three in the list (NaN among them), so the
        // masks are neither all set nor all clear.
        assert!(generic::lt(a, b).any() && generic::eq(a, b).any());
    }

    #[test]
    fn cos_sin_matches_libm() {
        let mut worst = 0.0_f32;
        for k in -20_000..20_000 {
            let x = k as f32 * 0.005_123;
            let cs = cos_sin(F::splat(x));
            let (s, c) = x.sin_cos();
            worst = worst
                .max((cs.re.0[0] - c).abs())
                .max((cs.im.0[0] - s).abs());
        }
        assert!(worst < 4e-7, "worst error {worst}");
    }

    /// Turns from 1e-37 rad to a few times [`TINY_ANGLE`], either sign: the rounded cosine
    /// and sine (exactly `1` and `x` below `TINY_ANGLE`, within an ulp or two of f64's above),
    /// from both polynomials, and on x86-64 without a subnormal operand (MXCSR's DE flag) or
    /// result (UE) on the way.
    #[test]
    fn tiny_turns_round_exactly_and_compute_no_subnormals() {
        let mut x = F::ZERO;
        for (i, x) in x.0.iter_mut().enumerate() {
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            *x = sign * 10_f32.powf(-37.0 + 34.0 * i as f32 / (WIDTH - 1) as f32);
        }
        let turn = || {
            [
                cos_sin(std::hint::black_box(x)),
                cos_sin_small(std::hint::black_box(x)),
            ]
        };
        #[cfg(target_arch = "x86_64")]
        let both = {
            let (both, flags) = subnormal_flags(turn);
            assert_eq!(flags, 0, "MXCSR {flags:#x}");
            both
        };
        #[cfg(not(target_arch = "x86_64"))]
        let both = turn();
        for cs in both {
            for i in 0..WIDTH {
                let (xi, c, s) = (x.0[i], cs.re.0[i], cs.im.0[i]);
                if xi.abs() < TINY_ANGLE {
                    assert_eq!((c, s), (1.0, xi), "at {xi}");
                } else {
                    let (ws, wc) = f64::from(xi).sin_cos();
                    assert!(
                        (f64::from(c) - wc).abs() <= 1.2e-7,
                        "cos {xi}: {c} against {wc}"
                    );
                    assert!(
                        (f64::from(s) - ws).abs() <= 2.5e-7 * ws.abs(),
                        "sin {xi}: {s} against {ws}"
                    );
                }
            }
        }
    }

    #[test]
    fn atan2_matches_libm() {
        let mut worst = 0.0_f32;
        for i in 0..400 {
            for j in 0..400 {
                let y = (i as f32 - 200.0) * 0.37;
                let x = (j as f32 - 200.0) * 0.41;
                let got = atan2(F::splat(y), F::splat(x)).0[0];
                let want = y.atan2(x);
                let mut d = (got - want).abs();
                if d > std::f32::consts::PI {
                    d = 2.0 * std::f32::consts::PI - d;
                }
                worst = worst.max(d);
            }
        }
        assert!(worst < 5e-7, "worst error {worst}");
        assert!(atan2(F::ZERO, F::ZERO).0[0].abs() < f32::MIN_POSITIVE);
        assert!((atan2(F::ZERO, F::splat(-1.0)).0[0] - std::f32::consts::PI).abs() < 1e-6);
    }
}
