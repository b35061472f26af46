//! The formulas the scalar solvers and the batch kernels share, each written once.
//!
//! The scalar solvers compute with `f32`, the batch kernels with lane vectors (one chain per
//! lane, see [`crate::batch`]). What a formula needs of its numbers is [`Real`] (arithmetic)
//! and [`Masks`] (comparisons and selects, which on the batch paths are the instruction
//! set's own); each formula below is generic over both, so the scalar and every SIMD path run
//! the same operations in the same order. Products that feed a sum go through
//! [`Real::madd`]: fused on the lanes (one rounding fewer, one instruction with FMA), a
//! plain product and sum on `f32`, whose solvers are compiled without FMA (where
//! `f32::mul_add` is a library call).
//!
//! The named constants are the tuning the scalar and batch solvers must agree on.

// The helpers must inline into the kernels, which carry the target features.
#![allow(clippy::inline_always)]

use std::ops::{Add, Mul};

/// A Jacobian step aims at most this fraction of the chain's reach ahead (Buss and Kim's
/// target clamping): the linearisation only holds near the current pose.
pub(crate) const AIM_AHEAD: f32 = 0.25;

/// `JJᵀ + λ²I` counts as singular where its determinant is at most this fraction of its
/// trace squared (`det / trace²` is scale-free, between 0 and 1/4).
pub(crate) const SINGULAR: f32 = 1e-7;

/// A step that does not bring the free end closer is halved at most this many times
/// (backtracking line search) before the pose is left as it was.
pub(crate) const HALVINGS: u32 = 8;

/// CCD's pattern move extrapolates the net change of two sweeps by at most this factor:
/// slow zigzags shrink the error by a ratio near 1 per sweep, so the best extrapolation can
/// be many times the last change (it is halved until it helps).
pub(crate) const PATTERN_REACH: f32 = 100.0;

/// A joint within this angle of a limit counts as on it, for the active set of the
/// Jacobian methods (its column drops out where the error pushes it outwards).
pub(crate) const ON_LIMIT: f32 = 1e-6;

/// Arithmetic on one number per chain: `f32` for the scalar solvers, lane vectors for the
/// batch.
pub(crate) trait Real: Copy + Add<Output = Self> + Mul<Output = Self> {
    /// `self / o`.
    fn div(self, o: Self) -> Self;
    /// `self · a + b`, fused on the lanes (see the module).
    fn madd(self, a: Self, b: Self) -> Self;
    /// `self · a - b`, fused on the lanes.
    fn msub(self, a: Self, b: Self) -> Self;
}

/// Constants, comparisons and selects for numbers of type `T`: a zero-sized token (the
/// batch's instruction set, or [`Scalar`]).
pub(crate) trait Masks<T: Real>: Copy {
    /// Per-lane truth values.
    type M: Copy;
    /// `x` in every lane.
    fn splat(self, x: f32) -> T;
    /// Lanes where `a > b` (never for NaN).
    fn gt(self, a: T, b: T) -> Self::M;
    /// `x` where `m` is set, else zero.
    fn zero_unless(self, m: Self::M, x: T) -> T;
}

/// The scalar solvers' token: `f32` and `bool`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Scalar;

impl Real for f32 {
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        self / o
    }
    #[inline(always)]
    fn madd(self, a: Self, b: Self) -> Self {
        self * a + b
    }
    #[inline(always)]
    fn msub(self, a: Self, b: Self) -> Self {
        self * a - b
    }
}

impl Masks<f32> for Scalar {
    type M = bool;
    #[inline(always)]
    fn splat(self, x: f32) -> f32 {
        x
    }
    #[inline(always)]
    fn gt(self, a: f32, b: f32) -> bool {
        a > b
    }
    #[inline(always)]
    fn zero_unless(self, m: bool, x: f32) -> f32 {
        if m { x } else { 0.0 }
    }
}

/// The symmetric 2x2 matrix `JJᵀ + λ²I = [[a, b], [b, c]]` of a planar chain's Jacobian,
/// summed column by column: what the pseudo-inverse and damped least squares invert.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Gram<T> {
    pub(crate) a: T,
    pub(crate) b: T,
    pub(crate) c: T,
}

impl<T: Real> Gram<T> {
    /// `λ²I`, before any column.
    #[inline(always)]
    pub(crate) fn damped(lambda_sq: T, zero: T) -> Self {
        Self {
            a: lambda_sq,
            b: zero,
            c: lambda_sq,
        }
    }

    /// Adds the column `(x, y)`'s outer product.
    #[inline(always)]
    pub(crate) fn add_column(&mut self, x: T, y: T) {
        self.a = x.madd(x, self.a);
        self.b = x.madd(y, self.b);
        self.c = y.madd(y, self.c);
    }

    /// The determinant `ac - b²`.
    #[inline(always)]
    pub(crate) fn det(&self) -> T {
        self.a.msub(self.c, self.b * self.b)
    }

    /// Whether the matrix is regular enough to invert: `det > SINGULAR · trace²`. This also
    /// rules out a determinant that is NaN or infinite (it is at most `trace² / 4`, and an
    /// infinite trace fails the test), so no separate finiteness test is needed.
    #[inline(always)]
    pub(crate) fn regular<K: Masks<T>>(&self, k: K, det: T) -> K::M {
        let trace = self.a + self.c;
        k.gt(det, k.splat(SINGULAR) * trace * trace)
    }

    /// `adj(M) e = det · M⁻¹ e`: the inverse's direction, to be divided by [`Gram::det`]
    /// (the callers fold that divide into a scale of their own).
    #[inline(always)]
    pub(crate) fn adjugate_times(&self, ex: T, ey: T) -> (T, T) {
        (self.c.msub(ex, self.b * ey), self.a.msub(ey, self.b * ex))
    }
}

/// `num / den`, zero where `den` is not above the least normal float: Buss's step length
/// `α = ⟨e, v⟩ / |v|²` along a direction `v` (the `α` that minimises the linearised error;
/// `v = JJᵀe` for the transpose step, `Jd` for a conjugate direction), and Polak-Ribière's
/// `β`, both zero where the direction vanishes.
#[inline(always)]
pub(crate) fn ratio_or_zero<T: Real, K: Masks<T>>(k: K, num: T, den: T) -> T {
    k.zero_unless(k.gt(den, k.splat(f32::MIN_POSITIVE)), num.div(den))
}

/// The complex product `(a_re + i a_im)(b_re + i b_im)`: rotation by both, as forward
/// kinematics composes the joints' rotations.
#[inline(always)]
pub(crate) fn rotate<T: Real>(a: (T, T), b: (T, T)) -> (T, T) {
    (a.0.msub(b.0, a.1 * b.1), a.0.madd(b.1, a.1 * b.0))
}

#[cfg(test)]
#[allow(clippy::float_cmp, reason = "small integers and halves: exact in f32")]
mod tests {
    use super::*;

    #[test]
    fn a_regular_gram_matrix_inverts_to_the_solution() {
        let mut g = Gram::damped(0.0_f32, 0.0);
        for (x, y) in [(1.0, 0.0), (0.0, 2.0), (1.0, 1.0)] {
            g.add_column(x, y);
        }
        // [[2, 1], [1, 5]]
        assert_eq!((g.a, g.b, g.c), (2.0, 1.0, 5.0));
        let det = g.det();
        assert_eq!(det, 9.0);
        assert!(g.regular(Scalar, det));
        let (wx, wy) = g.adjugate_times(3.0, 6.0);
        // M (wx, wy) / det = e.
        assert_eq!(((2.0 * wx + wy) / det, (wx + 5.0 * wy) / det), (3.0, 6.0));
    }

    #[test]
    fn a_rank_one_or_non_finite_matrix_is_singular() {
        let mut g = Gram::damped(0.0_f32, 0.0);
        g.add_column(1.0, 2.0);
        g.add_column(2.0, 4.0);
        assert!(!g.regular(Scalar, g.det()));
        let mut g = Gram::damped(0.0_f32, 0.0);
        g.add_column(f32::INFINITY, 1.0);
        assert!(!g.regular(Scalar, g.det()));
        let g = Gram {
            a: f32::NAN,
            b: 0.0,
            c: 1.0,
        };
        assert!(!g.regular(Scalar, g.det()));
    }

    #[test]
    fn a_ratio_over_a_vanishing_denominator_is_zero() {
        assert_eq!(ratio_or_zero(Scalar, 2.0, 4.0), 0.5);
        assert_eq!(ratio_or_zero(Scalar, 2.0, 0.0), 0.0);
        assert_eq!(ratio_or_zero(Scalar, 2.0, f32::MIN_POSITIVE / 2.0), 0.0);
        assert_eq!(ratio_or_zero(Scalar, 2.0, f32::NAN), 0.0);
    }

    #[test]
    fn rotations_compose_as_complex_products() {
        let (s, c) = 0.3_f32.sin_cos();
        let (re, im) = rotate((c, s), (c, s));
        let (s2, c2) = 0.6_f32.sin_cos();
        assert!((re - c2).abs() < 1e-6 && (im - s2).abs() < 1e-6);
    }
}
