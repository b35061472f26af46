//! The AVX2 and AVX-512 kernels' plain FABRIK pass, plain CCD sweep, plain
//! Jacobian-transpose and damped-least-squares step and two-link closed form, worked
//! through a block one register of chains (a group) at a time inside each step: eight
//! chains on [`Avx2`], sixteen on [`Avx512`].
//!
//! The generic kernels compute every operation for all of a block's lanes before the next,
//! so a 32-lane float is four of AVX2's sixteen registers and a step's values do not fit:
//! about half of the generic pass's instructions move spilled values to and from the
//! stack. Here each step runs to its end for one group before the next group starts. A
//! group's values fit the registers, and the groups, which do not depend on each other,
//! still overlap in the core. The Jacobian step runs in phases (the columns joint by
//! joint, the step's scale group by group, the turns joint by joint), each a short chain
//! per group. The operations are the generic kernels' but where a step's chain of
//! dependent operations could be shortened or its multiplications and comparisons (which
//! share the multipliers' ports) thinned: the joint-limit tests read the sign of the
//! unnormalised rotation, which they can start before the square root is done, and take
//! their answers from sign bits instead of comparisons; CCD moves the free end straight
//! onto the line to the target instead of turning it by the new rotation; the Jacobian
//! step folds its cap into one factor per chain, tests "at a limit" as a chord, and turns
//! by a polynomial a degree shorter where the turns are at most 0.5 rad. Those agree with
//! the generic kernels but for rounding (a lane whose rotation sits on an arc's end may
//! round the other way); the unit tests `instruction_sets_agree_on_blocks_with_one_shape_of_arc`,
//! `every_instruction_set_agrees_with_the_portable_kernels`,
//! `every_instruction_set_agrees_on_jacobian_steps_of_every_size` and
//! `every_instruction_set_agrees_on_two_link_limbs` check both widths against the portable
//! kernels.
//!
//! The kernels are written once, generic over a token of the [`Wide`] trait, whose
//! register operations each width implements with its own intrinsics. AVX-512's masks
//! are registers of their own; here a comparison's answer is a vector register with every
//! bit of a lane set or none, as on AVX2, so that the two widths share every kernel. On
//! the AVX-512 Xeon measured the sixteen-chain groups took 0.68 to 0.82 of the time of the
//! eight-chain ones compiled for AVX-512.
//!
//! The tokens ([`Avx2`], [`Avx512`]) exist only where the CPU has their features (see
//! [`super::simd`]): that is the safety argument of every `unsafe` below.

#![allow(unsafe_code, clippy::inline_always, clippy::too_many_arguments)]

use crate::batch::Layout;
use crate::batch::kernel::Arcs;
use crate::batch::lanes::{C, F, WIDTH};
use crate::batch::simd::{Avx2, Avx512, Simd};
use crate::maths::{AIM_AHEAD, Gram, Masks, Real, ratio_or_zero, rotate};

/// A token whose instruction set has registers of [`LANES`](Self::LANES) floats, and the
/// register operations the grouped kernels are built on, each one instruction or a few.
/// Comparisons give masks with every bit of a lane set or none; the blends and the mask
/// tests read each lane's sign bit only.
pub(crate) trait Wide: Simd {
    /// One register of `f32`.
    type R: Copy;
    /// Chains per group: floats per register.
    const LANES: usize;
    /// Groups per block.
    const GROUPS: usize = WIDTH / Self::LANES;

    /// Lane-wise `a + b`.
    fn add(self, a: Self::R, b: Self::R) -> Self::R;
    /// Lane-wise `a - b`.
    fn sub(self, a: Self::R, b: Self::R) -> Self::R;
    /// Lane-wise `a · b`.
    fn mul(self, a: Self::R, b: Self::R) -> Self::R;
    /// Lane-wise `a / b`, correctly rounded.
    fn div(self, a: Self::R, b: Self::R) -> Self::R;
    /// The smaller of each pair, the second where either is NaN.
    fn min(self, a: Self::R, b: Self::R) -> Self::R;
    /// The larger of each pair, the second where either is NaN.
    fn max(self, a: Self::R, b: Self::R) -> Self::R;
    /// `a · b + c`, fused.
    fn mul_add(self, a: Self::R, b: Self::R, c: Self::R) -> Self::R;
    /// `a · b - c`, fused.
    fn mul_sub(self, a: Self::R, b: Self::R, c: Self::R) -> Self::R;
    /// Bitwise and.
    fn and(self, a: Self::R, b: Self::R) -> Self::R;
    /// Bitwise or.
    fn or(self, a: Self::R, b: Self::R) -> Self::R;
    /// Bitwise exclusive or.
    fn xor(self, a: Self::R, b: Self::R) -> Self::R;
    /// `b` with the bits of `a` cleared.
    fn and_not(self, a: Self::R, b: Self::R) -> Self::R;
    /// `√a`, correctly rounded.
    fn sqrt(self, a: Self::R) -> Self::R;
    /// `1/√x` from the hardware's estimate (12 bits on AVX, 14 on AVX-512) and one Newton
    /// step, `y (1.5 - 0.5 x y²)` with the last two steps fused: relative error below 3e-7.
    /// Not for zero or infinite `x`.
    fn rsqrt_ps(self, x: Self::R) -> Self::R;
    /// Every lane `x`.
    fn splat(self, x: f32) -> Self::R;
    /// The register at `p`.
    ///
    /// # Safety
    /// `p` points at `LANES` readable `f32`s aligned to the register's width.
    unsafe fn load(self, p: *const f32) -> Self::R;
    /// Writes `x` to `p`.
    ///
    /// # Safety
    /// `p` points at `LANES` writable `f32`s aligned to the register's width.
    unsafe fn store(self, p: *mut f32, x: Self::R);
    /// Every bit of a lane set where its sign bit is, none where it is clear.
    fn spread_sign(self, x: Self::R) -> Self::R;
    /// The comparison `P` (one of the ordered, quiet `_CMP_*` predicates) as a mask.
    fn compare<const P: i32>(self, a: Self::R, b: Self::R) -> Self::R;
    /// `a` where the sign bit of `m` is set, else `b`.
    fn blend(self, m: Self::R, a: Self::R, b: Self::R) -> Self::R;
    /// The lanes' sign bits, lane 0 in bit 0.
    fn signs(self, m: Self::R) -> u32;
}

/// [`Wide::rsqrt_ps`] on every lane of a block, a register at a time: the generic kernels'
/// reciprocal square root on the grouped widths, several times cheaper than a square root
/// and a divide. Not for zero or infinite lanes (the callers mask them).
#[inline(always)]
pub(crate) fn rsqrt_lanes<W: Wide>(simd: W, x: F) -> F {
    let mut out = F::ZERO;
    for (x, out) in
        x.0.chunks_exact(W::LANES)
            .zip(out.0.chunks_exact_mut(W::LANES))
    {
        // SAFETY: each chunk is a register's `LANES` floats, at a multiple of the register's
        // width into a 64-byte-aligned `F`.
        unsafe { simd.store(out.as_mut_ptr(), simd.rsqrt_ps(simd.load(x.as_ptr()))) }
    }
    out
}

/// One group's lanes of a float.
#[derive(Clone, Copy)]
struct V<W: Wide> {
    r: W::R,
    simd: W,
}

/// One group's lanes of a complex number.
#[derive(Clone, Copy)]
struct Vc<W: Wide> {
    re: V<W>,
    im: V<W>,
}

/// Lane-wise operations of `V` that are one register operation of the same name each.
macro_rules! lanewise {
    ($($(#[$doc:meta])* $name:ident),* ; $($compare:ident $predicate:ident),*) => {
        impl<W: Wide> V<W> {
            $(
                $(#[$doc])*
                #[inline(always)]
                fn $name(self, o: Self) -> Self {
                    self.with(self.simd.$name(self.r, o.r))
                }
            )*
            $(
                #[inline(always)]
                fn $compare(self, o: Self) -> Self {
                    self.with(self.simd.compare::<{ std::arch::x86_64::$predicate }>(self.r, o.r))
                }
            )*
        }
    };
}

lanewise! {
    sub,
    mul,
    div,
    add,
    /// The smaller of each pair, the second where either is NaN (as the generic `min`).
    min,
    /// The larger of each pair, the second where either is NaN (as the generic `max`).
    max,
    and,
    or,
    xor;
    gt _CMP_GT_OQ, ge _CMP_GE_OQ, eq _CMP_EQ_OQ, lt _CMP_LT_OQ, le _CMP_LE_OQ
}

impl<W: Wide> V<W> {
    /// A register of the same set.
    #[inline(always)]
    fn with(self, r: W::R) -> Self {
        Self { r, simd: self.simd }
    }

    /// Group `g` of `x`.
    #[inline(always)]
    fn get(simd: W, x: &F, g: usize) -> Self {
        let lanes = &x.0[g * W::LANES..][..W::LANES];
        // SAFETY: `LANES` `f32`s from `lanes`; `F` is 64-byte aligned and a group starts at a
        // multiple of the register's width, as the aligned load needs.
        let r = unsafe { simd.load(lanes.as_ptr()) };
        Self { r, simd }
    }

    /// Writes the group into group `g` of `x`.
    #[inline(always)]
    fn put(self, x: &mut F, g: usize) {
        let lanes = &mut x.0[g * W::LANES..][..W::LANES];
        // SAFETY: as in `get`, into `lanes`.
        unsafe { self.simd.store(lanes.as_mut_ptr(), self.r) }
    }

    #[inline(always)]
    fn splat(simd: W, x: f32) -> Self {
        Self {
            r: simd.splat(x),
            simd,
        }
    }

    /// `self · a + b`, fused.
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        self.with(self.simd.mul_add(self.r, a.r, b.r))
    }

    /// `self · a - b`, fused (the generic `self.mul_add(a, -b)`).
    #[inline(always)]
    fn mul_sub(self, a: Self, b: Self) -> Self {
        self.with(self.simd.mul_sub(self.r, a.r, b.r))
    }

    #[inline(always)]
    fn neg(self) -> Self {
        self.with(self.simd.xor(self.r, self.simd.splat(-0.0)))
    }

    /// The absolute value (the sign bit cleared, as the generic `abs`).
    #[inline(always)]
    fn abs(self) -> Self {
        let magnitude = self.simd.splat(f32::from_bits(0x7FFF_FFFF));
        self.with(self.simd.and(self.r, magnitude))
    }

    /// With `self` a mask: whether any lane is set.
    #[inline(always)]
    fn any(self) -> bool {
        self.simd.signs(self.r) != 0
    }

    /// With `self` a mask: whether every lane is set.
    #[inline(always)]
    fn all(self) -> bool {
        self.simd.signs(self.r) == (1 << W::LANES) - 1
    }

    /// With `self` a mask: `a` where set, else `b` (a lane's sign bit decides).
    #[inline(always)]
    fn select(self, a: Self, b: Self) -> Self {
        self.with(self.simd.blend(self.r, a.r, b.r))
    }

    /// With `self` a comparison's mask (every bit of a lane set or none): `x` where clear,
    /// zero where set.
    #[inline(always)]
    fn and_not(self, x: Self) -> Self {
        self.with(self.simd.and_not(self.r, x.r))
    }

    /// A comparison's mask (every bit of a lane set or none) from each lane's sign bit.
    #[inline(always)]
    fn spread_sign(self) -> Self {
        self.with(self.simd.spread_sign(self.r))
    }

    /// `√x`, correctly rounded (as the generic `sqrt`).
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.with(self.simd.sqrt(self.r))
    }

    /// `1/√x`: the estimate and one Newton step ([`Wide::rsqrt_ps`]).
    #[inline(always)]
    fn rsqrt(self) -> Self {
        self.with(self.simd.rsqrt_ps(self.r))
    }
}

// The shared formulas of `crate::maths` on one group's lanes.
impl<W: Wide> std::ops::Add for V<W> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        V::add(self, o)
    }
}

impl<W: Wide> std::ops::Mul for V<W> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        V::mul(self, o)
    }
}

impl<W: Wide> Real for V<W> {
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        V::div(self, o)
    }
    #[inline(always)]
    fn madd(self, a: Self, b: Self) -> Self {
        self.mul_add(a, b)
    }
    #[inline(always)]
    fn msub(self, a: Self, b: Self) -> Self {
        self.mul_sub(a, b)
    }
}

impl<W: Wide> Masks<V<W>> for W {
    type M = V<W>;
    #[inline(always)]
    fn splat(self, x: f32) -> V<W> {
        V::splat(self, x)
    }
    #[inline(always)]
    fn gt(self, a: V<W>, b: V<W>) -> V<W> {
        a.gt(b)
    }
    /// A comparison's mask clears every bit of the lanes it does not hold.
    #[inline(always)]
    fn zero_unless(self, m: V<W>, x: V<W>) -> V<W> {
        m.and(x)
    }
}

impl<W: Wide> Vc<W> {
    #[inline(always)]
    fn get(simd: W, c: &C, g: usize) -> Self {
        Self {
            re: V::get(simd, &c.re, g),
            im: V::get(simd, &c.im, g),
        }
    }

    #[inline(always)]
    fn put(self, c: &mut C, g: usize) {
        self.re.put(&mut c.re, g);
        self.im.put(&mut c.im, g);
    }

    #[inline(always)]
    fn of(simd: W, s: &[F], re: usize, im: usize, g: usize) -> Self {
        Self {
            re: V::get(simd, &s[re], g),
            im: V::get(simd, &s[im], g),
        }
    }

    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self {
            re: self.re.sub(o.re),
            im: self.im.sub(o.im),
        }
    }

    #[inline(always)]
    fn scale(self, s: V<W>) -> Self {
        Self {
            re: self.re.mul(s),
            im: self.im.mul(s),
        }
    }

    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self {
            re: self.re.add(o.re),
            im: self.im.add(o.im),
        }
    }

    /// One Newton step towards unit length, `1.5 - 0.5 |z|²` fused (the generic
    /// `renormalize`, but for its rounding).
    #[inline(always)]
    fn renormalize(self) -> Self {
        let simd = self.re.simd;
        let k = V::splat(simd, -0.5).mul_add(self.norm_sq(), V::splat(simd, 1.5));
        self.scale(k)
    }

    /// `self · s + o`, fused.
    #[inline(always)]
    fn scale_add(self, s: V<W>, o: Self) -> Self {
        Self {
            re: self.re.mul_add(s, o.re),
            im: self.im.mul_add(s, o.im),
        }
    }

    /// `self · o`, as the generic `C::mul`.
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        let (re, im) = rotate((self.re, self.im), (o.re, o.im));
        Self { re, im }
    }

    /// `self · conj(o)`, as the generic `C::mul_conj`.
    #[inline(always)]
    fn mul_conj(self, o: Self) -> Self {
        Self {
            re: self.re.mul_add(o.re, self.im.mul(o.im)),
            im: self.im.mul_sub(o.re, self.re.mul(o.im)),
        }
    }

    #[inline(always)]
    fn dot(self, o: Self) -> V<W> {
        self.re.mul_add(o.re, self.im.mul(o.im))
    }

    #[inline(always)]
    fn cross(self, o: Self) -> V<W> {
        self.re.mul_sub(o.im, self.im.mul(o.re))
    }

    #[inline(always)]
    fn norm_sq(self) -> V<W> {
        self.dot(self)
    }

    #[inline(always)]
    fn select(m: V<W>, a: Self, b: Self) -> Self {
        Self {
            re: m.select(a.re, b.re),
            im: m.select(a.im, b.im),
        }
    }
}

/// The generic `fabrik_pass` on one block: the pose `r`, its joint positions `p` and link
/// directions `u` (relative to the base) become the next pose's, and the new free end is
/// returned. `lay` is the block's layout, `limits[j]` joint `j`'s flags.
#[inline(always)]
pub(crate) fn fabrik_pass<W: Wide, const CAP: usize, const G: usize>(
    simd: W,
    s: &[F],
    lay: Layout,
    n: usize,
    limits: &[Arcs; CAP],
    r: &mut [C; CAP],
    p: &mut [C; CAP],
    u: &mut [C; CAP],
    aim: C,
    // The squared gap under which two points count as one (`kernel::coincident_sq`).
    coincident: &F,
) -> C {
    let zero = V::splat(simd, 0.0);
    // Backward, from the target.
    // Filled by a loop, not `from_fn`: a closure here would not inherit the token's target
    // features.
    let zero_c = Vc { re: zero, im: zero };
    let mut next = [zero_c; G];
    for (g, next) in next.iter_mut().enumerate() {
        *next = Vc::get(simd, &aim, g);
    }
    for j in (1..n).rev() {
        for (g, next) in next.iter_mut().enumerate() {
            let len = V::get(simd, &s[lay.length(j)], g);
            let dv = Vc::get(simd, &p[j], g).sub(*next);
            let len_sq = dv.norm_sq();
            let ok = len_sq.gt(V::get(simd, coincident, g));
            let mut dir = dv.scale(len_sq.rsqrt());
            // Coincident points keep the link's current direction. They are rare, and a
            // group without one skips the blend.
            if !ok.all() {
                let back = Vc::get(simd, &u[j], g);
                let back = Vc {
                    re: back.re.neg(),
                    im: back.im.neg(),
                };
                dir = Vc::select(ok, dir, back);
            }
            *next = dir.scale_add(len, *next);
            next.put(&mut p[j], g);
        }
    }
    // Forward, from the base, in rotations.
    let mut pos = [Vc { re: zero, im: zero }; G];
    let mut dir = [Vc {
        re: V::splat(simd, 1.0),
        im: zero,
    }; G];
    for j in 0..n {
        let limit = limits[j];
        for g in 0..G {
            let len = V::get(simd, &s[lay.length(j)], g);
            let towards = if j + 1 < n {
                Vc::get(simd, &p[j + 1], g)
            } else {
                Vc::get(simd, &aim, g)
            };
            let dv = towards.sub(pos[g]);
            let len_sq = dv.norm_sq();
            let ok = len_sq.gt(V::get(simd, coincident, g));
            let (clamped, d) = if ok.all() {
                forward_turn(simd, s, lay, j, limit, dv, len_sq, dir[g], g)
            } else {
                forward_turn_coincident(
                    simd,
                    s,
                    lay,
                    j,
                    limit,
                    dv,
                    len_sq,
                    ok,
                    dir[g],
                    Vc::get(simd, &r[j], g),
                    g,
                )
            };
            clamped.put(&mut r[j], g);
            pos[g].put(&mut p[j], g);
            d.put(&mut u[j], g);
            dir[g] = d;
            pos[g] = d.scale_add(len, pos[g]);
        }
    }
    let mut end = aim;
    for (g, pos) in pos.iter().enumerate() {
        pos.put(&mut end, g);
    }
    end
}

/// The tests of the generic `clamp_inside` for joint `j`'s arc, on `r` or on any positive
/// multiple of it: whether it is inside, and the end it is nearer.
///
/// "Inside" is a mask for [`V::select`] and the mask operations, which read each lane's
/// sign bit only. Where every lane's arc has one shape, it is built from the signs of the
/// two crosses themselves, without comparisons (which take the multipliers' ports on the
/// cores measured): "after the lower end" is a cross whose sign bit is clear. The
/// comparisons' `>= 0` and the sign bit differ only for `-0.0`, a cross that rounds to
/// zero, where the rotation lies on the arc's end to rounding either way.
#[inline(always)]
fn arc_tests<W: Wide>(
    simd: W,
    s: &[F],
    lay: Layout,
    j: usize,
    limit: Arcs,
    g: usize,
    r: Vc<W>,
) -> (V<W>, Vc<W>) {
    let zero = V::splat(simd, 0.0);
    let sign = V::splat(simd, -0.0);
    let lo = Vc::of(simd, s, lay.lo_re(j), lay.lo_im(j), g);
    let hi = Vc::of(simd, s, lay.hi_re(j), lay.hi_im(j), g);
    let from_lo = lo.cross(r);
    let to_hi = r.cross(hi);
    let inside = if limit.narrow {
        // Neither cross negative.
        from_lo.or(to_hi).xor(sign)
    } else if limit.wide {
        // Not both negative.
        from_lo.and(to_hi).xor(sign)
    } else {
        let (after_lo, before_hi) = (from_lo.ge(zero), to_hi.ge(zero));
        let mode = V::get(simd, &s[lay.mode(j)], g);
        mode.eq(zero)
            .or(after_lo.and(before_hi))
            .or(mode.eq(V::splat(simd, 2.0)).and(after_lo.or(before_hi)))
    };
    // The generic `r·hi >= r·lo` in one product (the two subtractions take the adder, which
    // the kernels leave idle more than the multipliers), its sign the mask: the lower end
    // where it is negative.
    (inside, Vc::select(r.dot(hi.sub(lo)), lo, hi))
}

/// The forward pass's turn at joint `j` for a group whose lanes all point somewhere
/// (`dv`, towards the next joint, is longer than the least normal float): the joint's
/// rotation and the link's direction, given the previous link's direction `dir`.
///
/// The arc tests take the rotation before its normalisation, `dv · conj(dir)`, a positive
/// multiple of it, so they run while the reciprocal square root is computed, and so does
/// the direction a clamped link takes, `dir · end`. What is left after the root is a
/// product and two blends: the step's chain of dependent operations is about a third
/// shorter than the generic one's. The signs the tests read are the same but for
/// rounding, so a rotation within rounding of an end of its arc may count as inside.
#[inline(always)]
fn forward_turn<W: Wide>(
    simd: W,
    s: &[F],
    lay: Layout,
    j: usize,
    limit: Arcs,
    dv: Vc<W>,
    len_sq: V<W>,
    dir: Vc<W>,
    g: usize,
) -> (Vc<W>, Vc<W>) {
    let unit = dv.scale(len_sq.rsqrt());
    let relative = unit.mul_conj(dir);
    if !limit.limited {
        // Unclamped, the link points along `unit` exactly; no rounding builds up.
        return (relative, unit);
    }
    let (inside, end) = arc_tests(simd, s, lay, j, limit, g, dv.mul_conj(dir));
    (
        Vc::select(inside, relative, end),
        Vc::select(inside, unit, dir.mul(end)),
    )
}

/// [`forward_turn`] for a group with a lane whose next joint sits on the joint (the lanes
/// not in `ok`): those keep their rotation `rj`, clamped, as in the generic pass.
/// Kept out of line (the case is rare), compiled for the token's set.
#[inline(always)]
fn forward_turn_coincident<W: Wide>(
    simd: W,
    s: &[F],
    lay: Layout,
    j: usize,
    limit: Arcs,
    dv: Vc<W>,
    len_sq: V<W>,
    ok: V<W>,
    dir: Vc<W>,
    rj: Vc<W>,
    g: usize,
) -> (Vc<W>, Vc<W>) {
    simd.vectorize(
        #[inline(always)]
        || {
            let unit = dv.scale(len_sq.rsqrt());
            let relative = Vc::select(ok, unit.mul_conj(dir), rj);
            let (clamped, keep) = if limit.limited {
                let (inside, end) = arc_tests(simd, s, lay, j, limit, g, relative);
                (Vc::select(inside, relative, end), inside.and(ok))
            } else {
                (relative, ok)
            };
            (clamped, Vc::select(keep, unit, dir.mul(clamped)))
        },
    )
}

/// The generic `ccd_sweep` on one block: one sweep from the free end to the base, each
/// joint turned to point the free end at `aim` and clamped to its arc, the turned rotations
/// brought back to unit length where `renormalize` is set. The joint positions go through
/// `p`; each group's free end stays in registers between the joint steps.
#[inline(always)]
pub(crate) fn ccd_sweep<W: Wide, const CAP: usize, const G: usize>(
    simd: W,
    s: &[F],
    lay: Layout,
    n: usize,
    limits: &[Arcs; CAP],
    r: &mut [C; CAP],
    p: &mut [C; CAP],
    aim: C,
    renormalize: bool,
    // As in `fabrik_pass`.
    coincident: &F,
) {
    let zero = V::splat(simd, 0.0);
    // Forward kinematics: the joint positions (the base is the origin) and the free end.
    let mut end = [Vc { re: zero, im: zero }; G];
    let mut dir = [Vc {
        re: V::splat(simd, 1.0),
        im: zero,
    }; G];
    for j in 0..n {
        for (g, (end, dir)) in end.iter_mut().zip(&mut dir).enumerate() {
            let len = V::get(simd, &s[lay.length(j)], g);
            end.put(&mut p[j], g);
            // The first link's direction is its rotation (1 · r₀ = r₀ exactly).
            *dir = if j == 0 {
                Vc::get(simd, &r[0], g)
            } else {
                dir.mul(Vc::get(simd, &r[j], g))
            };
            *end = dir.scale_add(len, *end);
        }
    }
    for j in (0..n).rev() {
        let limit = limits[j];
        for (g, end) in end.iter_mut().enumerate() {
            let pivot = Vc::get(simd, &p[j], g);
            let to_end = end.sub(pivot);
            let to_target = Vc::get(simd, &aim, g).sub(pivot);
            let (end_sq, target_sq) = (to_end.norm_sq(), to_target.norm_sq());
            let tiny = V::get(simd, coincident, g);
            let ok = end_sq.gt(tiny).and(target_sq.gt(tiny));
            // The turn that points the free end at the target: (dot, cross) over
            // |to_end| |to_target|, the length of (dot, cross).
            let raw = Vc {
                re: to_end.dot(to_target),
                im: to_end.cross(to_target),
            };
            let k = end_sq.mul(target_sq).rsqrt();
            let old = Vc::get(simd, &r[j], g);
            // The new rotation before its normalisation: a positive multiple of it, which
            // the arc tests read.
            let turned_raw = old.mul(raw);
            let free = if renormalize {
                turned_raw.scale(k).renormalize()
            } else {
                turned_raw.scale(k)
            };
            // Where the turn stays in the arc, the end lands on the line to the target, as
            // far from the pivot as it was: `pivot + to_target |to_end| / |to_target|`.
            // Where it is clamped, the end turns with the joint from `old` to the arc's
            // end. Neither waits for the new rotation's normalisation, and the arc tests
            // read `old · raw`, a positive multiple of it, so they run while the root is
            // computed: the step's chain of dependent operations is less than half the
            // generic one's. Both agree with the generic step but for rounding.
            let reached = to_target.scale_add(end_sq.mul(k), pivot);
            let (turned, moved) = if limit.limited {
                let (inside, nearer) = arc_tests(simd, s, lay, j, limit, g, turned_raw);
                // A group with no lane clamped skips the clamped end and the blends.
                if inside.all() {
                    (free, reached)
                } else {
                    let clamped = nearer.mul(to_end.mul_conj(old)).add(pivot);
                    (
                        Vc::select(inside, free, nearer),
                        Vc::select(inside, reached, clamped),
                    )
                }
            } else {
                (free, reached)
            };
            // A lane whose end or target sits on the pivot keeps its joint as it is: rare,
            // and a group without one skips the blends.
            if ok.all() {
                turned.put(&mut r[j], g);
                *end = moved;
            } else {
                Vc::select(ok, turned, old).put(&mut r[j], g);
                *end = Vc::select(ok, moved, *end);
            }
        }
    }
}

/// The generic `Block::fk` on one block: joint positions `p` (the base is the origin) and
/// link directions `u` of the pose `r`, group by group in registers.
#[inline(always)]
pub(crate) fn fk<W: Wide, const CAP: usize>(
    simd: W,
    s: &[F],
    lay: Layout,
    n: usize,
    r: &[C; CAP],
    p: &mut [C; CAP],
    u: &mut [C; CAP],
) {
    let zero = V::splat(simd, 0.0);
    for g in 0..W::GROUPS {
        // The first link's direction is its rotation (1 · r₀ = r₀ exactly).
        let mut dir = Vc::get(simd, &r[0], g);
        let mut pos = Vc { re: zero, im: zero };
        for j in 0..n {
            if j > 0 {
                dir = dir.mul(Vc::get(simd, &r[j], g));
            }
            pos.put(&mut p[j], g);
            dir.put(&mut u[j], g);
            pos = dir.scale_add(V::get(simd, &s[lay.length(j)], g), pos);
        }
    }
}

/// The end of `iterations` plain iterations on one block (the generic `store` with a
/// plain solve's counters): the pose `r` back into the slab, the distance from the free end
/// to `target` (relative to the base), whether it is within `tolerance` of the reach, and
/// the counters (`iterations`, no restarts, no stalls). Group by group, the forward
/// kinematics stays in registers; the generic store spilled its 32-lane values.
#[inline(always)]
pub(crate) fn store_plain<W: Wide, const CAP: usize>(
    simd: W,
    s: &mut [F],
    lay: Layout,
    n: usize,
    r: &[C; CAP],
    target: C,
    tolerance: f32,
    iterations: u32,
) {
    let zero = V::splat(simd, 0.0);
    let one = V::splat(simd, 1.0);
    let counted = V::splat(simd, f32::from_bits(iterations));
    let tolerance = V::splat(simd, tolerance);
    for g in 0..W::GROUPS {
        let mut u = Vc { re: one, im: zero };
        let mut end = Vc { re: zero, im: zero };
        let mut reach = zero;
        for (j, rj) in r.iter().enumerate().take(n) {
            let rj = Vc::get(simd, rj, g);
            let len = V::get(simd, &s[lay.length(j)], g);
            u = u.mul(rj);
            end = u.scale_add(len, end);
            reach = reach.add(len);
            rj.re.put(&mut s[lay.rot_re(j)], g);
            rj.im.put(&mut s[lay.rot_im(j)], g);
        }
        let distance = end.sub(Vc::get(simd, &target, g)).norm_sq().sqrt();
        // A comparison's mask is every bit or none: with 1.0, the generic `to_f`.
        let reached = distance.le(tolerance.mul(reach)).and(one);
        distance.put(&mut s[lay.distance()], g);
        reached.put(&mut s[lay.reached()], g);
        counted.put(&mut s[lay.iterations()], g);
        zero.put(&mut s[lay.restarts()], g);
        zero.put(&mut s[lay.stalls()], g);
    }
}

/// `(cos x, sin x)` for `|x| <= π/4`: the generic `cos_sin_small`'s polynomials, each
/// Horner step fused.
#[inline(always)]
fn cos_sin_small<W: Wide>(simd: W, x: V<W>) -> Vc<W> {
    let z = x.mul(x);
    let odd = z.mul_add(
        z.mul_add(
            V::splat(simd, -1.951_529_6e-4),
            V::splat(simd, 8.332_161e-3),
        ),
        V::splat(simd, -1.666_665_5e-1),
    );
    let even = z.mul_add(
        z.mul_add(
            V::splat(simd, 2.443_315_7e-5),
            V::splat(simd, -1.388_731_6e-3),
        ),
        V::splat(simd, 4.166_664_6e-2),
    );
    Vc {
        re: z
            .mul(z)
            .mul_add(even, V::splat(simd, -0.5).mul_add(z, V::splat(simd, 1.0))),
        im: x.mul(z).mul_add(odd, x),
    }
}

/// `(cos x, sin x)` for `|x| <= 0.5` (the default `max_step`): polynomials a degree
/// shorter than [`cos_sin_small`]'s, fitted to within 4e-8 (sine) and 2e-9 (cosine) on that
/// range, under a unit in the last place.
#[inline(always)]
fn cos_sin_half<W: Wide>(simd: W, x: V<W>) -> Vc<W> {
    let z = x.mul(x);
    let odd = z.mul_add(
        V::splat(simd, 8.259_796e-3),
        V::splat(simd, -1.666_603_2e-1),
    );
    let even = z.mul_add(
        V::splat(simd, -1.379_258_1e-3),
        V::splat(simd, 4.166_577_6e-2),
    );
    Vc {
        re: z.mul_add(z.mul_add(even, V::splat(simd, -0.5)), V::splat(simd, 1.0)),
        im: x.mul(z).mul_add(odd, x),
    }
}

/// What the grouped Jacobian step keeps between its phases, for a whole block.
pub(crate) struct JacobianScratch<const CAP: usize> {
    /// Joint positions relative to the base, then the joint steps.
    p: [C; CAP],
    /// The Jacobian's columns, zeroed for a joint its limit blocks.
    cols: [C; CAP],
    /// The columns' products with the error (`Jᵀe`).
    dots: [F; CAP],
    /// The free end and the error `aim - end`.
    end: C,
    e: C,
    /// The lanes that limit each joint, as sign bits.
    limited: [F; CAP],
}

impl<const CAP: usize> JacobianScratch<CAP> {
    /// Scratch for a block with `n` links, laid out as `lay`, in the slab `s`.
    #[inline(always)]
    pub(crate) fn new<W: Wide>(simd: W, s: &[F], lay: Layout, n: usize) -> Self {
        let zero = C::new(F::ZERO, F::ZERO);
        let mut limited = [F::ZERO; CAP];
        for (j, limited) in limited.iter_mut().enumerate().take(n) {
            for g in 0..W::GROUPS {
                V::get(simd, &s[lay.mode(j)], g)
                    .gt(V::splat(simd, 0.0))
                    .put(limited, g);
            }
        }
        Self {
            p: [zero; CAP],
            cols: [zero; CAP],
            dots: [F::ZERO; CAP],
            end: zero,
            e: zero,
            limited,
        }
    }
}

/// What a damped-least-squares (or pseudo-inverse) step needs besides the Jacobian.
pub(crate) struct Damping {
    /// `λ²`, zero for the pseudo-inverse.
    pub(crate) lambda_sq: F,
    /// A quarter of the reach: how far ahead the step aims at most.
    pub(crate) reach_cap: F,
    /// Whether `JJᵀ + λ²I` is regular in every pose of every lane of the block (see
    /// [`Damping::new`]): the step then skips the test.
    pub(crate) always_regular: bool,
}

impl Damping {
    /// The damping of a block whose lanes have reach `reach` and `n` links.
    ///
    /// With the columns' squares summing to `T`, `det / trace²` of `JJᵀ + λ²I` is at least
    /// `(1 + u) / (2 + u)²` for `u = T / λ²`, which falls as `u` grows; each column is at
    /// most the reach long, so `u <= n reach² / λ²`. Where `λ² >= 1e-5 n reach²` (a damping
    /// of at least `√(1e-5 n)` of the reach: 0.0055 for three links, the default is 0.05)
    /// the ratio stays above 1e-5, a hundred times the test's 1e-7 and far above the
    /// determinant's rounding; and where the trace cannot overflow, it is finite. The
    /// generic test then always passes, so skipping it changes nothing.
    ///
    /// The test runs on whole registers and folds the lanes' answers at the end (lane by
    /// lane it was a tenth of a plain solve's fixed cost per block).
    #[inline(always)]
    pub(crate) fn new<W: Wide>(simd: W, lambda_sq: F, reach: F, n: usize) -> Self {
        let links = n as f32;
        let mut regular = V::splat(simd, -0.0);
        for g in 0..W::GROUPS {
            let (lambda_sq, reach) = (V::get(simd, &lambda_sq, g), V::get(simd, &reach, g));
            let reach_sq = reach.mul(reach);
            let damped = lambda_sq.ge(V::splat(simd, 1e-5 * links).mul(reach_sq));
            let finite = V::splat(simd, 2.0)
                .mul(lambda_sq)
                .add(V::splat(simd, links).mul(reach_sq))
                .lt(V::splat(simd, 1e37));
            regular = regular.and(damped).and(finite);
        }
        let always_regular = regular.all();
        Self {
            lambda_sq,
            reach_cap: F::splat(AIM_AHEAD) * reach,
            always_regular,
        }
    }
}

/// The generic `plain_jacobian` on one block, for steps capped at `max_step <= π/4`: one
/// step of the Jacobian transpose (`damped` is `None`) or of damped least squares,
/// capped at `max_step` per joint, clamped to the arcs. The turned rotations are brought
/// back to unit length only where `renormalize` is set (see
/// [`RENORMALIZE_EVERY`](crate::batch::kernel::RENORMALIZE_EVERY)).
///
/// The generic step runs as one long chain of dependent operations per block, and its
/// 32-lane values do not fit the registers. Here it runs in four phases, each a short chain
/// per group, and the groups of a phase, which do not depend on each other,
/// overlap in the core: forward kinematics joint by joint; the columns and the limit tests
/// joint by joint; the step's scale group by group; the turns joint by joint. The turn's
/// arc tests read the rotation before its normalisation (a positive multiple of it), as
/// in [`fabrik_pass`].
#[inline(always)]
pub(crate) fn jacobian_step<W: Wide, const CAP: usize, const G: usize>(
    simd: W,
    s: &[F],
    lay: Layout,
    n: usize,
    limits: &[Arcs; CAP],
    r: &mut [C; CAP],
    aim: C,
    damped: Option<&Damping>,
    max_step: f32,
    renormalize: bool,
    w: &mut JacobianScratch<CAP>,
) {
    let zero = V::splat(simd, 0.0);
    // Forward kinematics: the joint positions (the base is the origin) and the free end.
    let mut end = [Vc { re: zero, im: zero }; G];
    let mut dir = end;
    for j in 0..n {
        for (g, (end, dir)) in end.iter_mut().zip(&mut dir).enumerate() {
            let len = V::get(simd, &s[lay.length(j)], g);
            end.put(&mut w.p[j], g);
            *dir = if j == 0 {
                Vc::get(simd, &r[0], g)
            } else {
                dir.mul(Vc::get(simd, &r[j], g))
            };
            *end = dir.scale_add(len, *end);
        }
    }
    for (g, end) in end.iter().enumerate() {
        end.put(&mut w.end, g);
        Vc::get(simd, &aim, g).sub(*end).put(&mut w.e, g);
    }
    // The columns `ẑ × (end - pⱼ)` and their products with the error, zeroed where the
    // joint sits on a limit (within 1e-6 rad) that the error pushes it past.
    //
    // The generic test, `|sin(max - a)| <= 1e-6` with `cos(max - a) > 0`, is here the chord
    // from the rotation to the limit's, `|r - hi|² - 1e-12`, negative at the limit: the
    // same but for rounding (the chord of 1e-6 rad is 1e-6 to twelve digits). The tests are
    // sign bits combined with bitwise operations, no comparisons (which take the
    // multipliers' ports): pushed past the upper limit is a product with its sign bit
    // clear, past the lower one set. A product of exactly zero counts as a push here (not
    // in the generic test). For the transpose that changes nothing (the joint's share of
    // the step is zero either way); damped least squares, whose matrix the column enters,
    // differs only where the error is exactly perpendicular to a column at its limit.
    let near_sq = V::splat(simd, 1e-12);
    for j in 0..n {
        let limit = limits[j];
        for g in 0..G {
            let arm = Vc::get(simd, &w.end, g).sub(Vc::get(simd, &w.p[j], g));
            let e = Vc::get(simd, &w.e, g);
            let col = Vc {
                re: arm.im.neg(),
                im: arm.re,
            };
            let dot = col.dot(e);
            let (col, dot) = if limit.limited {
                let rj = Vc::get(simd, &r[j], g);
                let to_max = rj.sub(Vc::of(simd, s, lay.hi_re(j), lay.hi_im(j), g));
                let to_min = rj.sub(Vc::of(simd, s, lay.lo_re(j), lay.lo_im(j), g));
                let at_max = to_max
                    .re
                    .mul_add(to_max.re, to_max.im.mul_sub(to_max.im, near_sq));
                let at_min = to_min
                    .re
                    .mul_add(to_min.re, to_min.im.mul_sub(to_min.im, near_sq));
                let blocked = dot
                    .and_not(at_max)
                    .or(at_min.and(dot))
                    .and(V::get(simd, &w.limited[j], g))
                    .spread_sign();
                // Zeroed by clearing every bit: no blend.
                (
                    Vc {
                        re: blocked.and_not(col.re),
                        im: blocked.and_not(col.im),
                    },
                    blocked.and_not(dot),
                )
            } else {
                (col, dot)
            };
            col.put(&mut w.cols[j], g);
            dot.put(&mut w.dots[j], g);
        }
    }
    // The step, group by group, capped at `max_step`, into `p`. Each step is a direction
    // `d` times a factor per chain, `coef`, which is never negative: Buss's `α` for the
    // transpose is `|Jᵀe|² / |JJᵀe|²`, and damped least squares divides by the determinant
    // only where the matrix is regular, which makes it positive. The cap, `min(max_step /
    // max|dⱼ·coef|, 1)`, is folded into the factor as `min(max_step / max|dⱼ|, coef)`: the
    // two divides run side by side instead of one after the other, and a zero or NaN step
    // gives what the generic cap does.
    let cap = V::splat(simd, max_step);
    for g in 0..G {
        let e = Vc::get(simd, &w.e, g);
        let mut d = [zero; CAP];
        let coef = match damped {
            None => transpose_group(simd, w, e, n, g, &mut d),
            Some(damping) => {
                let lambda_sq = V::get(simd, &damping.lambda_sq, g);
                // The error, at most a quarter of the reach ahead: the system is linear in
                // it, so its scale joins the factor and its root runs beside the matrix.
                // `min` takes 1 where the error is shorter, and where the root is NaN (a
                // zero error). Every group takes the root: skipping it for a group whose
                // errors were all short saved a few operations once a solve had got near,
                // but the branch mispredicted while errors shrank past the cap: without it
                // a 10-iteration solve from random poses is no slower at 1,000 and 10,000
                // chains and 9% faster at 100,000 (paired runs, benches/HISTORY.md).
                let e_sq = e.norm_sq();
                let shorten = V::get(simd, &damping.reach_cap, g)
                    .mul(e_sq.rsqrt())
                    .min(V::splat(simd, 1.0));
                let mut gram = Gram::damped(lambda_sq, zero);
                for col in &w.cols[..n] {
                    let col = Vc::get(simd, col, g);
                    gram.add_column(col.re, col.im);
                }
                let det = gram.det();
                // (JJᵀ + λ²I)⁻¹ e is `towards / det`.
                let (re, im) = gram.adjugate_times(e.re, e.im);
                let towards = Vc { re, im };
                for (d, col) in d.iter_mut().zip(&w.cols[..n]) {
                    *d = Vc::get(simd, col, g).dot(towards);
                }
                let coef = shorten.div(det);
                if damping.always_regular {
                    coef
                } else {
                    let regular = gram.regular(simd, det);
                    if regular.all() {
                        coef
                    } else {
                        // The matrix is singular only in degenerate poses: a group with one
                        // falls back on the transpose step there, and caps the blend.
                        let mut fallback = [zero; CAP];
                        let alpha = transpose_group(simd, w, e, n, g, &mut fallback);
                        for (d, fallback) in d.iter_mut().zip(&fallback).take(n) {
                            *d = regular.select(d.mul(coef), fallback.mul(alpha));
                        }
                        V::splat(simd, 1.0)
                    }
                }
            }
        };
        let mut largest = zero;
        for d in &d[..n] {
            largest = largest.max(d.abs());
        }
        let factor = cap.div(largest).min(coef);
        for (j, d) in d.iter().enumerate().take(n) {
            d.mul(factor).put(&mut w.p[j].re, g);
        }
    }
    // The turns, each clamped to its joint's arc.
    let half = max_step <= 0.5;
    for j in 0..n {
        let limit = limits[j];
        for g in 0..G {
            let x = V::get(simd, &w.p[j].re, g);
            let turn = if half {
                cos_sin_half(simd, x)
            } else {
                cos_sin_small(simd, x)
            };
            let raw = Vc::get(simd, &r[j], g).mul(turn);
            let unit = if renormalize { raw.renormalize() } else { raw };
            let turned = if limit.limited {
                let (inside, nearer) = arc_tests(simd, s, lay, j, limit, g, raw);
                Vc::select(inside, unit, nearer)
            } else {
                unit
            };
            turned.put(&mut r[j], g);
        }
    }
}

/// Buss's `α` for group `g`'s transpose step `α Jᵀe` (the generic `transpose_step`), with
/// `Jᵀe` into `step`.
#[inline(always)]
fn transpose_group<W: Wide, const CAP: usize>(
    simd: W,
    w: &JacobianScratch<CAP>,
    e: Vc<W>,
    n: usize,
    g: usize,
    step: &mut [V<W>; CAP],
) -> V<W> {
    let zero = V::splat(simd, 0.0);
    let mut jjte = Vc { re: zero, im: zero };
    for ((step, dots), col) in step.iter_mut().zip(&w.dots).zip(&w.cols).take(n) {
        *step = V::get(simd, dots, g);
        jjte = Vc::get(simd, col, g).scale_add(*step, jjte);
    }
    ratio_or_zero(simd, e.dot(jjte), jjte.norm_sq())
}

/// The generic `two_link_lanes` (the closed form on compact two-link blocks, see
/// `TwoLinkBatch`), a group of limbs at a time: on AVX2 the generic kernel's 32-lane values
/// do not fit the registers, and its spills made it bound by the core's one 256-bit store
/// a cycle.
/// The formulas are the generic kernel's, in the same order.
#[inline(always)]
pub(crate) fn two_link_slab<W: Wide>(simd: W, slab: &mut [F], positive: bool) {
    use crate::batch::two_link::field;
    let one = V::splat(simd, 1.0);
    let zero = V::splat(simd, 0.0);
    for b in slab.chunks_exact_mut(field::STRIDE) {
        for g in 0..W::GROUPS {
            // Every point is an offset from the limb's base.
            let (l1, l2) = (
                V::get(simd, &b[field::UPPER], g),
                V::get(simd, &b[field::LOWER], g),
            );
            let to = Vc::of(simd, b, field::TO_X, field::TO_Y, g);
            let d2 = to.norm_sq();
            let (outer, inner) = (l1.add(l2), l1.sub(l2).abs());
            let tiny = V::splat(simd, 1e-6).mul(outer);
            let degenerate = d2.le(tiny.mul(tiny));
            // A target on the base is rare: a group without one skips its blends.
            let any_degenerate = degenerate.any();
            let inv_d = if any_degenerate {
                degenerate.select(one, d2)
            } else {
                d2
            }
            .rsqrt();
            let d = d2.mul(inv_d);
            let l1_sq = l1.mul(l1);
            let q = d2.add(l1.mul_sub(l1, l2.mul(l2)));
            let x = V::splat(simd, 4.0).mul(d2).mul_sub(l1_sq, q.mul(q));
            let root_x = x.max(zero).mul(
                x.max(V::splat(simd, crate::batch::kernel::ROOT_FLOOR))
                    .rsqrt(),
            );
            let half_inv_d2 = V::splat(simd, 0.5).mul(inv_d.mul(inv_d));
            let too_far = d.gt(outer);
            let too_near = d.lt(inner);
            let clamped = too_far.or(too_near);
            let l1_inv_d = l1.mul(inv_d);
            let folded = l1.lt(l2).select(l1_inv_d.neg(), l1_inv_d);
            let along = too_far.select(l1_inv_d, too_near.select(folded, q.mul(half_inv_d2)));
            let across = clamped.select(zero, root_x.mul(half_inv_d2));
            let across = if positive { across.neg() } else { across };
            let mut elbow = Vc {
                re: to.im.neg().mul_add(across, to.re.mul(along)),
                im: to.re.mul_add(across, to.im.mul(along)),
            };
            let mut end = Vc::select(clamped, to.scale(d.max(inner).min(outer).mul(inv_d)), to);
            if any_degenerate {
                let first = Vc::of(simd, b, field::ELBOW_X, field::ELBOW_Y, g);
                let heading = first.scale(l1_sq.rsqrt());
                elbow = Vc::select(degenerate, heading.scale(l1), elbow);
                end = Vc::select(degenerate, heading.scale(l1.sub(l2)), end);
            }
            elbow.re.put(&mut b[field::ELBOW_X], g);
            elbow.im.put(&mut b[field::ELBOW_Y], g);
            end.re.put(&mut b[field::END_X], g);
            end.im.put(&mut b[field::END_Y], g);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Avx2, Avx512, Damping, F, Simd, V, Vc, Wide, cos_sin_half, cos_sin_small};
    use rand::{RngExt, SeedableRng};
    use rand_pcg::Pcg64;

    /// The grouped widths this CPU has.
    fn widths() -> impl Iterator<Item = Width> {
        let avx2 = Avx2::new().map(Width::Avx2);
        avx2.into_iter().chain(Avx512::new().map(Width::Avx512))
    }

    /// A grouped width this CPU has.
    #[derive(Debug, Clone, Copy)]
    enum Width {
        Avx2(Avx2),
        Avx512(Avx512),
    }

    /// `Damping::new`'s verdict.
    fn always_regular(width: Width, lambda_sq: F, reach: F, n: usize) -> bool {
        match width {
            Width::Avx2(s) => s.vectorize(|| Damping::new(s, lambda_sq, reach, n)),
            Width::Avx512(s) => s.vectorize(|| Damping::new(s, lambda_sq, reach, n)),
        }
        .always_regular
    }

    /// `Damping::new` vouches for a regular matrix only where the damping is large enough
    /// against the reach and nothing can overflow.
    #[test]
    fn damping_vouches_only_for_what_it_can_prove() {
        for width in widths() {
            {
                let vouches = |damping: f32, reach: f32, n: usize| {
                    let lambda = damping * reach;
                    always_regular(width, F::splat(lambda * lambda), F::splat(reach), n)
                };
                assert!(vouches(0.05, 3.0, 3), "the default damping");
                assert!(vouches(0.05, 1e6, 32));
                assert!(!vouches(0.0, 3.0, 3), "the pseudo-inverse");
                assert!(!vouches(1e-3, 3.0, 3), "too little damping");
                assert!(!vouches(0.05, 1e19, 3), "a trace that may overflow");
                // One lane that cannot be vouched for spoils the block.
                let mut lambda_sq = F::splat(0.01);
                lambda_sq.0[5] = 0.0;
                assert!(!always_regular(width, lambda_sq, F::splat(2.0), 3));
            }
        }
    }

    /// Where `Damping::new` vouches, the generic test `det > 1e-7 trace²` holds in every
    /// pose, singular ones (straight, folded) included: seeded chains at the least damping
    /// it vouches for, the matrix built in `f32` as the generic step builds it.
    #[test]
    fn vouched_matrices_pass_the_generic_test() {
        for width in widths() {
            {
                let mut rng = Pcg64::seed_from_u64(3);
                for n in [1, 2, 3, 6, 32] {
                    for case in 0..2000 {
                        let lengths: Vec<f32> =
                            (0..n).map(|_| rng.random_range(0.01..3.0)).collect();
                        let angles: Vec<f32> = (0..n)
                            .map(|_| match case % 4 {
                                0 => 0.0,
                                1 => std::f32::consts::PI,
                                _ => rng.random_range(-3.2..3.2),
                            })
                            .collect();
                        let reach: f32 = lengths.iter().sum();
                        // The least λ² that `Damping::new` vouches for, rounded up.
                        let lambda_sq = 1e-5 * n as f32 * reach * reach * (1.0 + 1e-6);
                        assert!(always_regular(
                            width,
                            F::splat(lambda_sq),
                            F::splat(reach),
                            n
                        ));
                        let (mut points, mut at, mut heading) =
                            (Vec::new(), (0.0_f32, 0.0_f32), 0.0);
                        for (&length, &angle) in lengths.iter().zip(&angles) {
                            points.push(at);
                            heading += angle;
                            at = (at.0 + length * heading.cos(), at.1 + length * heading.sin());
                        }
                        let (mut a, mut b, mut c) = (lambda_sq, 0.0_f32, lambda_sq);
                        for p in &points {
                            let col = (p.1 - at.1, at.0 - p.0);
                            a += col.0 * col.0;
                            b += col.0 * col.1;
                            c += col.1 * col.1;
                        }
                        let (det, trace) = (a * c - b * b, a + c);
                        assert!(
                            det.is_finite() && det > crate::maths::SINGULAR * trace * trace,
                            "{n} links, case {case}: det {det}, trace {trace}"
                        );
                    }
                }
            }
        }
    }

    /// A turn polynomial on one width.
    type Turn<W> = fn(W, V<W>) -> Vc<W>;

    /// The first lane of `c`.
    fn first_lane<W: Wide>(c: Vc<W>) -> (f64, f64) {
        let (mut re, mut im) = (F::ZERO, F::ZERO);
        c.re.put(&mut re, 0);
        c.im.put(&mut im, 0);
        (f64::from(re.0[0]), f64::from(im.0[0]))
    }

    /// The worst error of `f`'s angle (against `x`) and of its length (against 1) on
    /// `x ∈ [-limit, limit]`, every lane the same.
    fn worst<W: Wide>(simd: W, f: Turn<W>, limit: f64) -> (f64, f64) {
        let (mut angle, mut length) = (0.0_f64, 0.0_f64);
        for k in -4000..=4000 {
            let x = (limit * f64::from(k) / 4000.0) as f32;
            let (re, im) = simd.vectorize(|| first_lane(f(simd, V::splat(simd, x))));
            angle = angle.max((im.atan2(re) - f64::from(x)).abs());
            length = length.max((re.hypot(im) - 1.0).abs());
        }
        (angle, length)
    }

    /// Between renormalisations (see `kernel::RENORMALIZE_EVERY`) a rotation turned by
    /// either polynomial stays within 1.5e-6 of unit length, and the Newton step after
    /// brings it back to within rounding.
    fn renormalisations<W: Wide>(simd: W) {
        let mut rng = Pcg64::seed_from_u64(5);
        let every = crate::batch::kernel::RENORMALIZE_EVERY;
        for (f, limit) in [
            (cos_sin_half as Turn<W>, 0.5_f32),
            (cos_sin_small, std::f32::consts::FRAC_PI_4),
        ] {
            for _ in 0..2000 {
                let start = rng.random_range(-3.2_f32..3.2);
                let lanes = |x: f32| V::splat(simd, x);
                let mut r = Vc {
                    re: lanes(start.cos()),
                    im: lanes(start.sin()),
                };
                for step in 1..=every {
                    let x = rng.random_range(-limit..limit);
                    r = simd.vectorize(|| {
                        let turned = r.mul(f(simd, lanes(x)));
                        if step == every {
                            turned.renormalize()
                        } else {
                            turned
                        }
                    });
                    let (re, im) = first_lane(r);
                    let off = (re.hypot(im) - 1.0).abs();
                    let bound = if step == every { 2.5e-7 } else { 1.5e-6 };
                    assert!(off < bound, "step {step}: length off by {off:e}");
                }
            }
        }
    }

    #[test]
    fn rotations_between_renormalisations_stay_near_unit_length() {
        for width in widths() {
            match width {
                Width::Avx2(s) => renormalisations(s),
                Width::Avx512(s) => renormalisations(s),
            }
        }
    }

    /// The turn polynomials keep the angle to within a few units in the last place and
    /// the length well inside what one Newton step brings back to 1, each on its range.
    fn polynomials<W: Wide>(simd: W) {
        for (name, f, limit) in [
            ("half", cos_sin_half as Turn<W>, 0.5),
            ("small", cos_sin_small, std::f64::consts::FRAC_PI_4),
        ] {
            let (angle, length) = worst(simd, f, limit);
            assert!(angle < 1.5e-7, "{name}: angle off by {angle:e}");
            assert!(length < 3e-7, "{name}: length off by {length:e}");
        }
    }

    #[test]
    fn turn_polynomials_are_within_rounding_on_their_ranges() {
        for width in widths() {
            match width {
                Width::Avx2(s) => polynomials(s),
                Width::Avx512(s) => polynomials(s),
            }
        }
    }
}
/// `Wide` methods that are one intrinsic each, on the token's registers `R`.
macro_rules! one_intrinsic {
    ($($name:ident $op:ident($($arg:ident),*)),* $(,)?) => {
        $(
            #[inline(always)]
            fn $name(self, $($arg: Self::R),*) -> Self::R {
                // SAFETY: the token exists only where the CPU has its set (see the module).
                unsafe { $op($($arg),*) }
            }
        )*
    };
}

/// AVX2 and FMA: groups of eight chains, one 256-bit register each.
#[allow(unsafe_code)]
mod ymm {
    use std::arch::x86_64::{
        __m256, _mm256_add_ps, _mm256_and_ps, _mm256_andnot_ps, _mm256_blendv_ps,
        _mm256_castps_si256, _mm256_castsi256_ps, _mm256_cmp_ps, _mm256_div_ps, _mm256_fmadd_ps,
        _mm256_fmsub_ps, _mm256_fnmadd_ps, _mm256_load_ps, _mm256_max_ps, _mm256_min_ps,
        _mm256_movemask_ps, _mm256_mul_ps, _mm256_or_ps, _mm256_rsqrt_ps, _mm256_set1_ps,
        _mm256_sqrt_ps, _mm256_srai_epi32, _mm256_store_ps, _mm256_sub_ps, _mm256_xor_ps,
    };

    use super::{Avx2, Wide};

    impl Wide for Avx2 {
        type R = __m256;
        const LANES: usize = 8;

        one_intrinsic! {
            add _mm256_add_ps(a, b),
            sub _mm256_sub_ps(a, b),
            mul _mm256_mul_ps(a, b),
            div _mm256_div_ps(a, b),
            min _mm256_min_ps(a, b),
            max _mm256_max_ps(a, b),
            mul_add _mm256_fmadd_ps(a, b, c),
            mul_sub _mm256_fmsub_ps(a, b, c),
            and _mm256_and_ps(a, b),
            or _mm256_or_ps(a, b),
            xor _mm256_xor_ps(a, b),
            and_not _mm256_andnot_ps(a, b),
            sqrt _mm256_sqrt_ps(a),
        }

        #[inline(always)]
        fn splat(self, x: f32) -> __m256 {
            // SAFETY: as in `one_intrinsic`.
            unsafe { _mm256_set1_ps(x) }
        }

        #[inline(always)]
        fn rsqrt_ps(self, x: __m256) -> __m256 {
            // SAFETY: as in `one_intrinsic`.
            unsafe {
                let y = _mm256_rsqrt_ps(x);
                let half_x_y = _mm256_mul_ps(_mm256_mul_ps(x, _mm256_set1_ps(0.5)), y);
                _mm256_mul_ps(y, _mm256_fnmadd_ps(half_x_y, y, _mm256_set1_ps(1.5)))
            }
        }

        #[inline(always)]
        unsafe fn load(self, p: *const f32) -> __m256 {
            // SAFETY: as the caller promises, and as in `one_intrinsic`.
            unsafe { _mm256_load_ps(p) }
        }

        #[inline(always)]
        unsafe fn store(self, p: *mut f32, x: __m256) {
            // SAFETY: as the caller promises, and as in `one_intrinsic`.
            unsafe { _mm256_store_ps(p, x) }
        }

        #[inline(always)]
        fn spread_sign(self, x: __m256) -> __m256 {
            // SAFETY: as in `one_intrinsic`.
            unsafe { _mm256_castsi256_ps(_mm256_srai_epi32::<31>(_mm256_castps_si256(x))) }
        }

        #[inline(always)]
        fn compare<const P: i32>(self, a: __m256, b: __m256) -> __m256 {
            // SAFETY: as in `one_intrinsic`.
            unsafe { _mm256_cmp_ps::<P>(a, b) }
        }

        #[inline(always)]
        fn blend(self, m: __m256, a: __m256, b: __m256) -> __m256 {
            // SAFETY: as in `one_intrinsic`.
            unsafe { _mm256_blendv_ps(b, a, m) }
        }

        #[inline(always)]
        fn signs(self, m: __m256) -> u32 {
            // SAFETY: as in `one_intrinsic`.
            unsafe { _mm256_movemask_ps(m) as u32 }
        }
    }
}

/// AVX-512F, AVX-512VL and FMA: groups of sixteen chains, one 512-bit register each. The
/// bitwise operations go through AVX-512F's integer instructions (the float ones need
/// AVX-512DQ); a comparison's mask is spread into a register, every bit of a lane set or
/// none, as AVX2's, so that the two widths share every kernel. On the AVX-512 Xeon
/// measured the sixteen-chain groups took 0.68 to 0.82 of the time of the eight-chain
/// ones compiled for AVX-512.
#[allow(unsafe_code)]
mod zmm {
    use std::arch::x86_64::{
        __m512, _mm512_add_ps, _mm512_and_si512, _mm512_andnot_si512, _mm512_castps_si512,
        _mm512_castsi512_ps, _mm512_cmp_ps_mask, _mm512_cmplt_epi32_mask, _mm512_div_ps,
        _mm512_fmadd_ps, _mm512_fmsub_ps, _mm512_fnmadd_ps, _mm512_load_ps, _mm512_mask_blend_ps,
        _mm512_maskz_set1_epi32, _mm512_max_ps, _mm512_min_ps, _mm512_mul_ps, _mm512_or_si512,
        _mm512_rsqrt14_ps, _mm512_set1_ps, _mm512_setzero_si512, _mm512_sqrt_ps, _mm512_srai_epi32,
        _mm512_store_ps, _mm512_sub_ps, _mm512_xor_si512,
    };

    use super::{Avx512, Wide};

    /// Bitwise operations on registers of `f32`, through AVX-512F's integer instructions.
    macro_rules! bitwise {
        ($($name:ident $op:ident),*) => {
            $(
                #[inline(always)]
                fn $name(self, a: __m512, b: __m512) -> __m512 {
                    // SAFETY: an `Avx512` exists only where the CPU has AVX-512F (see the
                    // module); the casts reinterpret bits.
                    unsafe { _mm512_castsi512_ps($op(_mm512_castps_si512(a), _mm512_castps_si512(b))) }
                }
            )*
        };
    }

    /// The lanes whose sign bit is set, as an AVX-512 mask (lane 0 in bit 0).
    #[inline(always)]
    fn sign_mask(_: Avx512, m: __m512) -> u16 {
        // SAFETY: the token exists only where the CPU has AVX-512F.
        unsafe { _mm512_cmplt_epi32_mask(_mm512_castps_si512(m), _mm512_setzero_si512()) }
    }

    impl Wide for Avx512 {
        type R = __m512;
        const LANES: usize = 16;

        one_intrinsic! {
            add _mm512_add_ps(a, b),
            sub _mm512_sub_ps(a, b),
            mul _mm512_mul_ps(a, b),
            div _mm512_div_ps(a, b),
            min _mm512_min_ps(a, b),
            max _mm512_max_ps(a, b),
            mul_add _mm512_fmadd_ps(a, b, c),
            mul_sub _mm512_fmsub_ps(a, b, c),
            sqrt _mm512_sqrt_ps(a),
        }

        bitwise! {
            and _mm512_and_si512,
            or _mm512_or_si512,
            xor _mm512_xor_si512,
            and_not _mm512_andnot_si512
        }

        #[inline(always)]
        fn splat(self, x: f32) -> __m512 {
            // SAFETY: as in `one_intrinsic`.
            unsafe { _mm512_set1_ps(x) }
        }

        #[inline(always)]
        fn rsqrt_ps(self, x: __m512) -> __m512 {
            // SAFETY: as in `one_intrinsic`.
            unsafe {
                let y = _mm512_rsqrt14_ps(x);
                let half_x_y = _mm512_mul_ps(_mm512_mul_ps(x, _mm512_set1_ps(0.5)), y);
                _mm512_mul_ps(y, _mm512_fnmadd_ps(half_x_y, y, _mm512_set1_ps(1.5)))
            }
        }

        #[inline(always)]
        unsafe fn load(self, p: *const f32) -> __m512 {
            // SAFETY: as the caller promises, and as in `one_intrinsic`.
            unsafe { _mm512_load_ps(p) }
        }

        #[inline(always)]
        unsafe fn store(self, p: *mut f32, x: __m512) {
            // SAFETY: as the caller promises, and as in `one_intrinsic`.
            unsafe { _mm512_store_ps(p, x) }
        }

        #[inline(always)]
        fn spread_sign(self, x: __m512) -> __m512 {
            // SAFETY: as in `one_intrinsic`.
            unsafe { _mm512_castsi512_ps(_mm512_srai_epi32::<31>(_mm512_castps_si512(x))) }
        }

        #[inline(always)]
        fn compare<const P: i32>(self, a: __m512, b: __m512) -> __m512 {
            // SAFETY: as in `one_intrinsic`.
            unsafe {
                _mm512_castsi512_ps(_mm512_maskz_set1_epi32(_mm512_cmp_ps_mask::<P>(a, b), -1))
            }
        }

        #[inline(always)]
        fn blend(self, m: __m512, a: __m512, b: __m512) -> __m512 {
            // SAFETY: as in `one_intrinsic`.
            unsafe { _mm512_mask_blend_ps(sign_mask(self, m), b, a) }
        }

        #[inline(always)]
        fn signs(self, m: __m512) -> u32 {
            u32::from(sign_mask(self, m))
        }
    }
}
