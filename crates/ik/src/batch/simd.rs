//! The instruction sets the batch kernels compile for, each one a token type.
//!
//! A token is a zero-sized value that only a check of the CPU makes ([`Avx2::new`],
//! [`Avx512::new`]; [`Portable`] runs anywhere). The kernels of [`super::kernel`] are
//! generic over a token type `S: Simd`, so which instruction set runs is a type parameter,
//! picked once per call by [`Isa::widest`]. Holding a token is what makes its methods,
//! which run the set's instructions, safe to call: every `unsafe` block below rests on it.
//!
//! A token's methods are the lane operations whose best instructions differ between the
//! sets (comparisons, blends, the reciprocal square root) and the steps a set has a kernel
//! of its own for (see [`super::groups`]); everything else is the generic kernels,
//! compiled for the set inside [`Simd::vectorize`].

// Lane operations must inline into the kernels, which carry the target features; the
// specialised steps take the generic kernels' arguments one for one.
#![allow(clippy::inline_always, clippy::too_many_arguments)]

use std::fmt::Debug;

use super::kernel::{self, Ahead, Block};
use super::lanes::{C, F, M, generic};
use crate::SolveParams;
use crate::maths::Masks;

/// An instruction set the batch kernels run on, as a token (see the module).
pub(crate) trait Simd: Copy + Debug + Eq + Send + Sync + 'static {
    /// Runs `f` as a function of its own, compiled with the set's features: the lane
    /// operations that `f` inlines use them. Each kernel kept out of line is one call of it.
    ///
    /// Mark `f` `#[inline(always)]`: a closure that the compiler keeps out of line is
    /// compiled without the set's features, and the kernels with it run tens of times
    /// slower (each lane operation a call).
    fn vectorize<R>(self, f: impl FnOnce() -> R) -> R;

    /// `1/√x`, to within a few units in the last place.
    fn rsqrt(self, x: F) -> F;

    /// Lanes where `a < b` (never for NaN).
    #[inline(always)]
    fn lt(self, a: F, b: F) -> M {
        generic::lt(a, b)
    }

    /// Lanes where `a <= b` (never for NaN).
    #[inline(always)]
    fn le(self, a: F, b: F) -> M {
        generic::le(a, b)
    }

    /// Lanes where `a > b` (never for NaN).
    #[inline(always)]
    fn gt(self, a: F, b: F) -> M {
        generic::gt(a, b)
    }

    /// Lanes where `a >= b` (never for NaN).
    #[inline(always)]
    fn ge(self, a: F, b: F) -> M {
        generic::ge(a, b)
    }

    /// Lanes where `a == b` (never for NaN).
    #[inline(always)]
    fn eq(self, a: F, b: F) -> M {
        generic::eq(a, b)
    }

    /// `a` where `m` is set, else `b`.
    #[inline(always)]
    fn select(self, m: M, a: F, b: F) -> F {
        generic::select(m, a, b)
    }

    /// [`select`](Self::select) for complex numbers.
    #[inline(always)]
    fn select_c(self, m: M, a: C, b: C) -> C {
        C::new(self.select(m, a.re, b.re), self.select(m, a.im, b.im))
    }

    /// One plain FABRIK pass ([`kernel::fabrik_pass`]).
    #[inline(always)]
    fn fabrik_pass<const CAP: usize>(
        self,
        b: &Block<'_, Self, CAP>,
        r: &mut [C; CAP],
        p: &mut [C; CAP],
        u: &mut [C; CAP],
        aim: C,
    ) -> C {
        kernel::fabrik_pass(b, r, p, u, aim)
    }

    /// One plain CCD sweep ([`kernel::ccd_sweep`]).
    #[inline(always)]
    fn ccd_sweep<const CAP: usize>(
        self,
        b: &Block<'_, Self, CAP>,
        r: &mut [C; CAP],
        aim: C,
        renormalize: bool,
    ) {
        kernel::ccd_sweep(b, r, aim, renormalize);
    }

    /// `iterations` plain Jacobian steps ([`kernel::jacobian_steps`]).
    #[inline(always)]
    fn jacobian_steps<const CAP: usize>(
        self,
        b: &Block<'_, Self, CAP>,
        r: &mut [C; CAP],
        aim: C,
        lambda_sq: Option<F>,
        max_step: f32,
        iterations: u32,
        ahead: &mut Ahead,
    ) {
        // Out of line, as the grouped sets' own kernels are: inlined into the driver for
        // every link count, it made one function of over a megabyte that took the
        // optimiser minutes.
        self.vectorize(
            #[inline(always)]
            || kernel::jacobian_steps(b, r, aim, lambda_sq, max_step, iterations, ahead),
        );
    }

    /// The closed form on compact two-link blocks ([`kernel::two_link_lanes`]).
    #[inline(always)]
    fn two_link(self, slab: &mut [F], positive: bool) {
        kernel::two_link_lanes(self, slab, positive);
    }

    /// The results of `iterations` plain iterations back into the slab
    /// ([`kernel::store_plain`]).
    #[inline(always)]
    fn store_plain<const CAP: usize>(
        self,
        n: usize,
        s: &mut [F],
        r: &[C; CAP],
        target: C,
        params: &SolveParams,
        iterations: u32,
    ) {
        kernel::store_plain(self, n, s, r, target, params, iterations);
    }

    /// Joint positions and link directions ([`Block::fk`], the free end dropped).
    #[inline(always)]
    fn fk<const CAP: usize>(
        self,
        b: &Block<'_, Self, CAP>,
        r: &[C; CAP],
        p: &mut [C; CAP],
        u: &mut [C; CAP],
    ) {
        b.fk(r, p, u);
    }
}

// The shared formulas of `crate::maths` take a token for their comparisons and selects.
impl<S: Simd> Masks<F> for S {
    type M = M;
    #[inline(always)]
    fn splat(self, x: f32) -> F {
        F::splat(x)
    }
    #[inline(always)]
    fn gt(self, a: F, b: F) -> M {
        Simd::gt(self, a, b)
    }
    #[inline(always)]
    fn zero_unless(self, m: M, x: F) -> F {
        self.select(m, x, F::ZERO)
    }
}

/// Any CPU: the lanes as loops, which the compiler vectorises for the build's target
/// (SSE2 on x86-64).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct Portable;

impl Simd for Portable {
    #[inline(always)]
    fn vectorize<R>(self, f: impl FnOnce() -> R) -> R {
        #[inline(never)]
        fn out_of_line<R>(f: impl FnOnce() -> R) -> R {
            f()
        }
        out_of_line(f)
    }

    /// Correctly rounded.
    #[inline(always)]
    fn rsqrt(self, x: F) -> F {
        F::ONE.div(x.sqrt())
    }
}

/// A CPU with AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Avx2(());

#[cfg(target_arch = "x86_64")]
impl Avx2 {
    /// The token, where this CPU has AVX2 and FMA.
    pub(crate) fn new() -> Option<Self> {
        use std::arch::is_x86_feature_detected as has;
        (has!("avx2") && has!("fma")).then_some(Self(()))
    }
}

/// A CPU with AVX-512F, AVX-512VL and FMA.
#[cfg(target_arch = "x86_64")]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Avx512(());

#[cfg(target_arch = "x86_64")]
impl Avx512 {
    /// The token, where this CPU has AVX-512F, AVX-512VL and FMA.
    pub(crate) fn new() -> Option<Self> {
        use std::arch::is_x86_feature_detected as has;
        (has!("avx512f") && has!("avx512vl") && has!("fma")).then_some(Self(()))
    }
}

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod x86 {
    use super::{Ahead, Avx2, Avx512, Block, C, F, M, Simd, SolveParams};
    use crate::batch::groups::{self, Damping, JacobianScratch, Wide};
    use crate::batch::kernel::{self, align_frame, renormalizes, shape};
    use crate::batch::lanes::avx;

    /// The steps the grouped kernels of [`groups`] take over on a width `$set` (AVX2,
    /// AVX-512): a block worked through one register of chains at a time.
    macro_rules! grouped_steps {
        ($set:ty) => {
            #[inline(always)]
            fn fabrik_pass<const CAP: usize>(
                self,
                b: &Block<'_, Self, CAP>,
                r: &mut [C; CAP],
                p: &mut [C; CAP],
                u: &mut [C; CAP],
                aim: C,
            ) -> C {
                let (s, lay, n, arcs) = (b.s(), b.lay(), b.links(), &b.arcs);
                groups::fabrik_pass::<Self, CAP, { <$set as Wide>::GROUPS }>(
                    self,
                    s,
                    lay,
                    n,
                    arcs,
                    r,
                    p,
                    u,
                    aim,
                    &b.coincident,
                )
            }

            #[inline(always)]
            fn ccd_sweep<const CAP: usize>(
                self,
                b: &Block<'_, Self, CAP>,
                r: &mut [C; CAP],
                aim: C,
                renormalize: bool,
            ) {
                self.vectorize(
                    #[inline(always)]
                    || {
                        align_frame();
                        let (s, lay, n, arcs) = (b.s(), b.lay(), b.links(), &b.arcs);
                        let mut p = [C::new(F::ZERO, F::ZERO); CAP];
                        groups::ccd_sweep::<Self, CAP, { <$set as Wide>::GROUPS }>(
                            self,
                            s,
                            lay,
                            n,
                            arcs,
                            r,
                            &mut p,
                            aim,
                            renormalize,
                            &b.coincident,
                        );
                    },
                );
            }

            /// For steps of at most π/4; the generic steps for larger ones.
            #[inline(always)]
            fn jacobian_steps<const CAP: usize>(
                self,
                b: &Block<'_, Self, CAP>,
                r: &mut [C; CAP],
                aim: C,
                lambda_sq: Option<F>,
                max_step: f32,
                iterations: u32,
                ahead: &mut Ahead,
            ) {
                self.vectorize(
                    #[inline(always)]
                    || {
                        align_frame();
                        if max_step > std::f32::consts::FRAC_PI_4 {
                            kernel::jacobian_steps(
                                b, r, aim, lambda_sq, max_step, iterations, ahead,
                            );
                            return;
                        }
                        let (s, lay, n, arcs) = (b.s(), b.lay(), b.links(), &b.arcs);
                        // A `match`, not `map`: a closure would not inherit the target features.
                        let damped = match lambda_sq {
                            Some(l) => Some(Damping::new(self, l, b.reach(), n)),
                            None => None,
                        };
                        let mut scratch = JacobianScratch::new(self, s, lay, n);
                        for i in 0..iterations {
                            ahead.next();
                            groups::jacobian_step::<Self, CAP, { <$set as Wide>::GROUPS }>(
                                self,
                                s,
                                lay,
                                n,
                                arcs,
                                r,
                                aim,
                                damped.as_ref(),
                                max_step,
                                renormalizes(i, iterations),
                                &mut scratch,
                            );
                        }
                    },
                );
            }

            #[inline(always)]
            fn two_link(self, slab: &mut [F], positive: bool) {
                groups::two_link_slab(self, slab, positive);
            }

            #[inline(always)]
            fn store_plain<const CAP: usize>(
                self,
                n: usize,
                s: &mut [F],
                r: &[C; CAP],
                target: C,
                params: &SolveParams,
                iterations: u32,
            ) {
                let (n, lay) = shape::<CAP>(n);
                let s = &mut s[..lay.stride()];
                groups::store_plain(self, s, lay, n, r, target, params.tolerance, iterations);
            }

            #[inline(always)]
            fn fk<const CAP: usize>(
                self,
                b: &Block<'_, Self, CAP>,
                r: &[C; CAP],
                p: &mut [C; CAP],
                u: &mut [C; CAP],
            ) {
                groups::fk(self, b.s(), b.lay(), b.links(), r, p, u);
            }
        };
    }

    /// The comparisons of the AVX2 token, one `vcmpps` predicate each.
    macro_rules! avx_compares {
        ($($name:ident $predicate:ident,)*) => {$(
            #[inline(always)]
            fn $name(self, a: F, b: F) -> M {
                // SAFETY: as in `vectorize` (AVX2 implies AVX).
                unsafe { avx::compare::<{ std::arch::x86_64::$predicate }>(a, b) }
            }
        )*};
    }

    impl Simd for Avx2 {
        #[inline(always)]
        fn vectorize<R>(self, f: impl FnOnce() -> R) -> R {
            #[target_feature(enable = "avx2,fma")]
            #[inline(never)]
            fn out_of_line<R>(f: impl FnOnce() -> R) -> R {
                f()
            }
            // SAFETY: an `Avx2` exists only where the CPU has AVX2 and FMA.
            unsafe { out_of_line(f) }
        }

        /// The hardware's estimate and one Newton step.
        #[inline(always)]
        fn rsqrt(self, x: F) -> F {
            groups::rsqrt_lanes(self, x)
        }

        // AVX's `vcmpps` and `vblendvps`, whose masks stay full-width (see `lanes::avx`).
        avx_compares! {
            lt _CMP_LT_OQ,
            le _CMP_LE_OQ,
            gt _CMP_GT_OQ,
            ge _CMP_GE_OQ,
            eq _CMP_EQ_OQ,
        }

        #[inline(always)]
        fn select(self, m: M, a: F, b: F) -> F {
            // SAFETY: as in `vectorize` (AVX2 implies AVX).
            unsafe { avx::blend(m, a, b) }
        }

        grouped_steps!(Avx2);
    }

    impl Simd for Avx512 {
        #[inline(always)]
        fn vectorize<R>(self, f: impl FnOnce() -> R) -> R {
            #[target_feature(enable = "avx512f,avx512vl,fma")]
            #[inline(never)]
            fn out_of_line<R>(f: impl FnOnce() -> R) -> R {
                f()
            }
            // SAFETY: an `Avx512` exists only where the CPU has AVX-512F, AVX-512VL and FMA.
            unsafe { out_of_line(f) }
        }

        /// The hardware's estimate and one Newton step.
        #[inline(always)]
        fn rsqrt(self, x: F) -> F {
            groups::rsqrt_lanes(self, x)
        }

        grouped_steps!(Avx512);
    }
}
