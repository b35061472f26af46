//! The block solvers: the scalar solvers' algorithms, written once over lanes and generic
//! over the instruction set (see [`super::simd`]).
//!
//! Each function mirrors its scalar counterpart in [`crate::solvers`] line by line, with
//! angles replaced by unit complex numbers and branches by masks; the comments name the
//! scalar step each part mirrors. A function kept out of line (a kernel of its own) runs
//! its body in [`Simd::vectorize`], so that it compiles for the token's instruction set;
//! the others are `#[inline(always)]`, so that they compile into such a kernel.

// Lane helpers must inline into the kernels, which carry the target features; the line
// search mirrors the scalar `apply_step` argument for argument.
// The kernels index several arrays by joint, as the scalar solvers do.
#![allow(
    clippy::inline_always,
    clippy::too_many_arguments,
    clippy::needless_range_loop
)]

mod posture;

use super::Layout;
use super::lanes::{C, F, M, WIDTH, atan2, cos_sin, cos_sin_small};
#[cfg(target_arch = "x86_64")]
use super::simd::{Avx2, Avx512};
use super::simd::{Portable, Simd};
use crate::maths::{AIM_AHEAD, Gram, HALVINGS, ON_LIMIT, PATTERN_REACH, ratio_or_zero};
use crate::solvers::{Links, drive};
use crate::{JointLimit, SolveParams, Solver};

/// An instruction set the kernels can run on here, holding its token: a value other than
/// `Portable` exists only once the CPU was found to have that set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Isa {
    Portable(Portable),
    #[cfg(target_arch = "x86_64")]
    Avx2(Avx2),
    #[cfg(target_arch = "x86_64")]
    Avx512(Avx512),
}

impl Isa {
    /// The sets this CPU has, narrowest first: always `Portable`, then AVX2 and AVX-512
    /// (each with FMA, AVX-512 with its VL extension) where present.
    pub(crate) fn available() -> impl Iterator<Item = Self> {
        #[cfg(target_arch = "x86_64")]
        let wider = [Avx2::new().map(Self::Avx2), Avx512::new().map(Self::Avx512)];
        #[cfg(not(target_arch = "x86_64"))]
        let wider: [Option<Self>; 0] = [];
        std::iter::once(Self::Portable(Portable)).chain(wider.into_iter().flatten())
    }

    /// The widest set this CPU has.
    pub(crate) fn widest() -> Self {
        Self::available().last().unwrap_or(Self::Portable(Portable))
    }

    /// Solves every block of `slab` (whole blocks only) on this set.
    pub(crate) fn solve_slab(
        self,
        slab: &mut [F],
        layout: Layout,
        solver: Solver,
        params: &SolveParams,
    ) {
        match self {
            Self::Portable(s) => solve(s, slab, layout, solver, params),
            #[cfg(target_arch = "x86_64")]
            Self::Avx2(s) => solve(s, slab, layout, solver, params),
            #[cfg(target_arch = "x86_64")]
            Self::Avx512(s) => solve(s, slab, layout, solver, params),
        }
    }

    /// Runs `iterations` plain iterations (see [`Solver::iterate`](crate::Solver::iterate))
    /// on every block of `slab`, on this set. Not for the closed form (the caller solves it
    /// instead). `prefetch` asks for each block's fields while earlier blocks work (see
    /// [`Ahead`]): for a batch of more than [`Ahead::SMALL_BATCH`] fields, whether `slab` is
    /// all of it or a part.
    pub(crate) fn iterate_slab(
        self,
        slab: &mut [F],
        layout: Layout,
        solver: Solver,
        iterations: u32,
        params: &SolveParams,
        prefetch: bool,
    ) {
        let (s, lay, it) = (slab, layout, iterations);
        match self {
            Self::Portable(simd) => iterate(simd, s, lay, solver, it, params, prefetch),
            #[cfg(target_arch = "x86_64")]
            Self::Avx2(simd) => iterate(simd, s, lay, solver, it, params, prefetch),
            #[cfg(target_arch = "x86_64")]
            Self::Avx512(simd) => iterate(simd, s, lay, solver, it, params, prefetch),
        }
    }

    /// The comfortable branch and the settle steps (see [`crate::posture`]) on every block
    /// of `slab` with postures in `postures`, on this set.
    pub(crate) fn settle_slab(
        self,
        slab: &mut [F],
        postures: &[F],
        layout: Layout,
        solver: Solver,
        params: &SolveParams,
    ) {
        let (s, p, lay) = (slab, postures, layout);
        match self {
            Self::Portable(simd) => posture::settle(simd, s, p, lay, solver, params),
            #[cfg(target_arch = "x86_64")]
            Self::Avx2(simd) => posture::settle(simd, s, p, lay, solver, params),
            #[cfg(target_arch = "x86_64")]
            Self::Avx512(simd) => posture::settle(simd, s, p, lay, solver, params),
        }
    }

    /// Solves every compact two-link block of `slab` (see [`super::TwoLinkBatch`]) in closed
    /// form, on this set.
    pub(crate) fn two_link_slab(self, slab: &mut [F], positive: bool) {
        match self {
            Self::Portable(s) => two_link(s, slab, positive),
            #[cfg(target_arch = "x86_64")]
            Self::Avx2(s) => two_link(s, slab, positive),
            #[cfg(target_arch = "x86_64")]
            Self::Avx512(s) => two_link(s, slab, positive),
        }
    }
}

/// Solves every block of `slab` (whole blocks only) with the widest instruction set the
/// CPU has; the sets agree to rounding (their reciprocal square roots differ).
pub(crate) fn solve_slab(slab: &mut [F], layout: Layout, solver: Solver, params: &SolveParams) {
    Isa::widest().solve_slab(slab, layout, solver, params);
}

/// [`Isa::iterate_slab`] with the instruction set [`solve_slab`] picks.
pub(crate) fn iterate_slab(
    slab: &mut [F],
    layout: Layout,
    solver: Solver,
    iterations: u32,
    params: &SolveParams,
    prefetch: bool,
) {
    Isa::widest().iterate_slab(slab, layout, solver, iterations, params, prefetch);
}

/// [`Isa::settle_slab`] with the instruction set [`solve_slab`] picks.
pub(crate) fn settle_slab(
    slab: &mut [F],
    postures: &[F],
    layout: Layout,
    solver: Solver,
    params: &SolveParams,
) {
    Isa::widest().settle_slab(slab, postures, layout, solver, params);
}

/// [`Isa::two_link_slab`] with the instruction set [`solve_slab`] picks.
pub(crate) fn two_link_slab(slab: &mut [F], positive: bool) {
    Isa::widest().two_link_slab(slab, positive);
}

/// Solves every block of `slab` (whole blocks only) on `simd`.
fn solve<S: Simd>(simd: S, slab: &mut [F], layout: Layout, solver: Solver, params: &SolveParams) {
    simd.vectorize(
        #[inline(always)]
        || {
            align_frame();
            for block in slab.chunks_exact_mut(layout.stride()) {
                // Small link counts get their own copy with the count known at compile time, so
                // the loops over joints unroll and the pose stays in registers.
                match layout.n {
                    1 => solve_block::<S, 1>(simd, 1, block, solver, params),
                    2 => solve_block::<S, 2>(simd, 2, block, solver, params),
                    3 => solve_block::<S, 3>(simd, 3, block, solver, params),
                    4 => solve_block::<S, 4>(simd, 4, block, solver, params),
                    5 => solve_block::<S, 5>(simd, 5, block, solver, params),
                    6 => solve_block::<S, 6>(simd, 6, block, solver, params),
                    n => solve_block::<S, 32>(simd, n, block, solver, params),
                }
            }
        },
    );
}

/// The closed form on compact two-link blocks (see `TwoLinkBatch`), with `simd`'s own
/// kernel for it.
fn two_link<S: Simd>(simd: S, slab: &mut [F], positive: bool) {
    simd.vectorize(
        #[inline(always)]
        || {
            align_frame();
            simd.two_link(slab, positive);
        },
    );
}

/// The closed form on compact two-link blocks: positions from two reciprocal square
/// roots, no divide and no trigonometry (see `TwoLinkBatch`).
#[cfg_attr(target_arch = "x86_64", allow(dead_code, reason = "AVX has its own"))]
#[inline(always)]
pub(super) fn two_link_lanes<S: Simd>(simd: S, slab: &mut [F], positive: bool) {
    use crate::batch::two_link::field;
    for b in slab.chunks_exact_mut(field::STRIDE) {
        // Every point is an offset from the limb's base.
        let (l1, l2) = (b[field::UPPER], b[field::LOWER]);
        let to = C::new(b[field::TO_X], b[field::TO_Y]);
        let d2 = to.norm_sq();
        let (outer, inner) = (l1 + l2, (l1 - l2).abs());
        // The scalar test `|to| <= 1e-6 (l1 + l2)`, squared.
        let tiny = F::splat(1e-6) * outer;
        let degenerate = simd.le(d2, tiny * tiny);
        // A target on the base is rare: a block without one skips its blends.
        let any_degenerate = degenerate.any();
        let inv_d = simd.rsqrt(if any_degenerate {
            simd.select(degenerate, F::ONE, d2)
        } else {
            d2
        });
        let d = d2 * inv_d;
        // In reach, with q = d² + l1² - l2² (the law of cosines), the elbow lies
        // q / 2d along the line to the target and h = √(4d²l1² - q²) / 2d across it
        // (Heron's formula for the triangle's height): as multiples of `to`, q / 2d²
        // and √(4d²l1² - q²) / 2d². The root's argument comes from the inputs, not
        // from 1/d, so the two reciprocal roots run side by side. Rounding can take it
        // below zero at the edges of reach, where the height is zero.
        let l1_sq = l1 * l1;
        let q = d2 + l1.mul_add(l1, -(l2 * l2));
        let x = (F::splat(4.0) * d2).mul_add(l1_sq, -(q * q));
        let root_x = x.max(F::ZERO) * simd.rsqrt(x.max(F::splat(ROOT_FLOOR)));
        let half_inv_d2 = F::splat(0.5) * (inv_d * inv_d);
        // Out of reach the pose is straight (stretched, or folded with the longer
        // link first or second): the elbow a link length along the line, none across.
        let too_far = simd.gt(d, outer);
        let too_near = simd.lt(d, inner);
        let clamped = too_far.or(too_near);
        let l1_inv_d = l1 * inv_d;
        let folded = simd.select(simd.lt(l1, l2), -l1_inv_d, l1_inv_d);
        let along = simd.select(
            too_far,
            l1_inv_d,
            simd.select(too_near, folded, q * half_inv_d2),
        );
        let across = simd.select(clamped, F::ZERO, root_x * half_inv_d2);
        // Positive turns clockwise from the line to the target.
        let across = if positive { -across } else { across };
        let mut elbow = C::new(
            (-to.im).mul_add(across, to.re * along),
            to.re.mul_add(across, to.im * along),
        );
        // The end: the target in reach, else the nearest point of the annulus.
        let reached = d.max(inner).min(outer) * inv_d;
        let mut end = simd.select_c(clamped, to.scale(reached), to);
        // On the base the direction is undefined: keep the first link, fold the
        // second back.
        if any_degenerate {
            let first = C::new(b[field::ELBOW_X], b[field::ELBOW_Y]);
            let heading = first.scale(simd.rsqrt(l1_sq));
            elbow = simd.select_c(degenerate, heading.scale(l1), elbow);
            end = simd.select_c(degenerate, heading.scale(l1 - l2), end);
        }
        b[field::ELBOW_X] = elbow.re;
        b[field::ELBOW_Y] = elbow.im;
        b[field::END_X] = end.re;
        b[field::END_Y] = end.im;
    }
}
/// Runs `iterations` plain iterations on every block of `slab` on `simd` (see
/// [`Isa::iterate_slab`]).
fn iterate<S: Simd>(
    simd: S,
    slab: &mut [F],
    layout: Layout,
    solver: Solver,
    iterations: u32,
    params: &SolveParams,
    prefetch: bool,
) {
    simd.vectorize(
        #[inline(always)]
        || {
            align_frame();
            let stride = layout.stride();
            let (start, len) = (slab.as_ptr(), slab.len());
            let per_iteration = Ahead::per_iteration(layout, iterations);
            for (k, block) in slab.chunks_exact_mut(stride).enumerate() {
                // Two blocks ahead: the last part is asked for a whole block before it is
                // needed.
                let from = (k + 2) * stride;
                let ahead = &mut Ahead::new(start, len, from, layout, per_iteration, prefetch);
                match layout.n {
                    1 => iterate_block::<S, 1>(simd, 1, block, solver, iterations, params, ahead),
                    2 => iterate_block::<S, 2>(simd, 2, block, solver, iterations, params, ahead),
                    3 => iterate_block::<S, 3>(simd, 3, block, solver, iterations, params, ahead),
                    4 => iterate_block::<S, 4>(simd, 4, block, solver, iterations, params, ahead),
                    5 => iterate_block::<S, 5>(simd, 5, block, solver, iterations, params, ahead),
                    6 => iterate_block::<S, 6>(simd, 6, block, solver, iterations, params, ahead),
                    n => iterate_block::<S, 32>(simd, n, block, solver, iterations, params, ahead),
                }
            }
        },
    );
}

/// The per-lane parameters of the iterative driver.
struct Driver {
    aim: C,
    /// The scalar driver's `floor`: the least distance to `aim` without joint limits.
    floor: F,
    tolerance: F,
    reach: F,
}

impl Driver {
    /// How much farther than `floor` the free end `end` is from the aim. (A method, not a
    /// closure: a closure in a kernel does not inherit its token's target features.)
    #[inline(always)]
    fn excess(&self, end: C) -> F {
        end.sub(self.aim).norm_sq().sqrt() - self.floor
    }
}

/// A block's fixed data, read from the slab.
pub(crate) struct Block<'a, S, const CAP: usize> {
    /// The instruction set the block is solved on.
    pub(crate) simd: S,
    n: usize,
    slab: &'a [F],
    /// How the block's lanes limit each joint: the limit tests are skipped where no
    /// lane limits it, and shortened where every lane's arc has the same shape.
    pub(crate) arcs: [Arcs; CAP],
    /// The squared gap under which the AVX2 FABRIK pass and CCD sweep count two points
    /// as one (see `coincident_sq`).
    #[cfg_attr(
        not(target_arch = "x86_64"),
        allow(dead_code, reason = "AVX2 reads it")
    )]
    pub(crate) coincident: F,
}

impl<'a, S: Simd, const CAP: usize> Block<'a, S, CAP> {
    /// The block of `n` links in `slab`, whose arcs are `arcs`.
    #[inline(always)]
    fn new(simd: S, n: usize, slab: &'a [F], arcs: [Arcs; CAP]) -> Self {
        let mut block = Self {
            simd,
            n,
            slab,
            arcs,
            coincident: F::ZERO,
        };
        block.coincident = coincident_sq(block.reach());
        block
    }

    /// The layout: a constant for the small counts that get their own copy of the
    /// kernels, so that every field's place is known when they compile.
    #[inline(always)]
    pub(crate) fn lay(&self) -> Layout {
        shape::<CAP>(self.n).1
    }

    /// The block's slab, cut to its stride: with a constant layout, every index
    /// into it is checked when the kernels compile, not as they run.
    #[inline(always)]
    pub(crate) fn s(&self) -> &[F] {
        &self.slab[..self.lay().stride()]
    }

    #[inline(always)]
    fn length(&self, j: usize) -> F {
        self.s()[self.lay().length(j)]
    }

    /// The link count: `CAP` itself for the small counts that get their own copy of the
    /// kernels, so their loops over joints unroll completely.
    #[inline(always)]
    pub(crate) fn links(&self) -> usize {
        shape::<CAP>(self.n).0
    }

    /// The sum of the link lengths.
    #[inline(always)]
    pub(crate) fn reach(&self) -> F {
        let mut reach = F::ZERO;
        for j in 0..self.links() {
            reach += self.length(j);
        }
        reach
    }

    /// The scalar `constrain`: a limited joint's rotation moved to the nearer end of its arc
    /// when outside it; a free joint's left as it is.
    #[inline(always)]
    fn clamp(&self, j: usize, r: C) -> C {
        self.clamp_inside(j, r).0
    }

    /// [`clamp`](Self::clamp), and the lanes whose rotation was inside the arc (left
    /// exactly as it was).
    #[inline(always)]
    fn clamp_inside(&self, j: usize, r: C) -> (C, M) {
        let simd = self.simd;
        if !self.arcs[j].limited {
            return (r, M::TRUE);
        }
        let (lo, hi) = self.ends(j);
        let inside = self.in_arc(j, r, F::ZERO);
        // Outside: the nearer end (the scalar clamp splits the excluded arc in its middle).
        let to_hi = simd.ge(r.dot(hi), r.dot(lo));
        (
            simd.select_c(inside, r, simd.select_c(to_hi, hi, lo)),
            inside,
        )
    }

    /// Whether the rotation lies in the joint's arc, within `1e-5` (the scalar `contains`).
    #[inline(always)]
    fn contains(&self, j: usize, r: C) -> M {
        if !self.arcs[j].limited {
            return M::TRUE;
        }
        self.in_arc(j, r, F::splat(-1e-5))
    }

    /// The rotations of joint `j`'s lower and upper limits.
    #[inline(always)]
    fn ends(&self, j: usize) -> (C, C) {
        let lay = self.lay();
        (
            C::new(self.s()[lay.lo_re(j)], self.s()[lay.lo_im(j)]),
            C::new(self.s()[lay.hi_re(j)], self.s()[lay.hi_im(j)]),
        )
    }

    /// Whether `r` lies in joint `j`'s arc, with crosses down to `slack` (<= 0) let in:
    /// after the lower end and before the upper one, both for an arc of at most π,
    /// either for a wider one; always for a free joint.
    #[inline(always)]
    fn in_arc(&self, j: usize, r: C, slack: F) -> M {
        let simd = self.simd;
        let (lo, hi) = self.ends(j);
        let after_lo = simd.ge(lo.cross(r), slack);
        let before_hi = simd.ge(r.cross(hi), slack);
        let arcs = self.arcs[j];
        if arcs.narrow {
            // Every lane's arc is at most π: after the lower end and before the upper.
            return after_lo.and(before_hi);
        }
        if arcs.wide {
            // Every lane's arc is wider than π: after the lower end or before the upper.
            return after_lo.or(before_hi);
        }
        let mode = self.s()[self.lay().mode(j)];
        simd.eq(mode, F::ZERO)
            .or(after_lo.and(before_hi))
            .or(simd.eq(mode, F::splat(2.0)).and(after_lo.or(before_hi)))
    }

    /// The free end (forward kinematics with rotations: no trigonometry).
    #[inline(always)]
    fn end(&self, r: &[C; CAP]) -> C {
        self.walk(r, |_, _, _| {})
    }

    /// Forward kinematics with rotations: calls `visit(j, start of link j, its direction)`
    /// for each link and returns the free end.
    #[inline(always)]
    fn walk(&self, r: &[C; CAP], mut visit: impl FnMut(usize, C, C)) -> C {
        // The first link's direction is its rotation (1 · r₀ = r₀ exactly).
        let mut dir = r[0];
        visit(0, C::new(F::ZERO, F::ZERO), dir);
        let mut pos = dir.scale(self.length(0));
        for (j, &rj) in r.iter().enumerate().take(self.links()).skip(1) {
            dir = dir.mul(rj);
            visit(j, pos, dir);
            pos = dir.scale_add(self.length(j), pos);
        }
        pos
    }

    /// Joint positions `p[0..n]` (the base is the origin), each link's absolute direction,
    /// and the free end.
    #[inline(always)]
    pub(crate) fn fk(&self, r: &[C; CAP], p: &mut [C; CAP], u: &mut [C; CAP]) -> C {
        self.walk(r, |j, start, dir| {
            p[j] = start;
            u[j] = dir;
        })
    }

    /// The scalar `jacobian`: columns `ẑ × (end - pᵢ)`, zeroed for joints on a limit that
    /// the error pushes outwards, their products with the error (`dots`), and the error
    /// `aim - end`.
    #[inline(always)]
    fn jacobian(&self, r: &[C; CAP], aim: C, cols: &mut [C; CAP], dots: &mut [F; CAP]) -> (C, C) {
        let simd = self.simd;
        let mut p = [C::new(F::ZERO, F::ZERO); CAP];
        let mut u = p;
        let end = self.fk(r, &mut p, &mut u);
        let e = aim.sub(end);
        let lay = self.lay();
        for j in 0..self.links() {
            let col = end.sub(p[j]).perp();
            let g = col.dot(e);
            dots[j] = g;
            cols[j] = if self.arcs[j].limited {
                let (lo, hi) = self.ends(j);
                let near = F::splat(ON_LIMIT);
                // |sin(max - a)| <= ε with cos(max - a) > 0: a >= max - ε (a is in the arc).
                let at_max = simd
                    .le(r[j].cross(hi).abs(), near)
                    .and(simd.gt(r[j].dot(hi), F::ZERO));
                let at_min = simd
                    .le(lo.cross(r[j]).abs(), near)
                    .and(simd.gt(lo.dot(r[j]), F::ZERO));
                let limited = simd.gt(self.s()[lay.mode(j)], F::ZERO);
                let blocked = limited.and(
                    simd.gt(g, F::ZERO)
                        .and(at_max)
                        .or(simd.lt(g, F::ZERO).and(at_min)),
                );
                // A zeroed column's product with the error is zero.
                dots[j] = simd.select(blocked, F::ZERO, g);
                simd.select_c(blocked, C::new(F::ZERO, F::ZERO), col)
            } else {
                col
            };
        }
        (e, end)
    }

    /// The scalar `apply_step`: turns every joint by `step[j]` (scaled so none turns more
    /// than `max_step`), halving the step until the free end comes closer to `aim` than
    /// `error`, at most [`HALVINGS`] times. Lanes not in `pending` are left alone. Returns the lanes
    /// that moved, the new pose and its free end (the old `end` where nothing moved).
    fn apply_step(
        &self,
        r: &[C; CAP],
        end: C,
        step: &[F; CAP],
        aim: C,
        error: F,
        max_step: F,
        mut pending: M,
    ) -> (M, [C; CAP], C) {
        self.simd.vectorize(
            #[inline(always)]
            || {
                let simd = self.simd;
                align_frame();
                let mut scale = step_scale(simd, step, self.links(), max_step);
                let error_sq = error * error;
                let mut out = *r;
                let mut out_end = end;
                let mut moved = M::FALSE;
                for _ in 0..HALVINGS {
                    if !pending.any() {
                        break;
                    }
                    let mut trial = *r;
                    for j in 0..self.links() {
                        let turn = cos_sin(step[j] * scale);
                        trial[j] = self.clamp(j, r[j].mul(turn).renormalize());
                    }
                    let trial_end = self.end(&trial);
                    let better = pending.and(simd.lt(trial_end.sub(aim).norm_sq(), error_sq));
                    for j in 0..self.links() {
                        out[j] = simd.select_c(better, trial[j], out[j]);
                    }
                    out_end = simd.select_c(better, trial_end, out_end);
                    moved = moved.or(better);
                    pending = pending.and(better.not());
                    scale = scale * F::splat(0.5);
                }
                (moved, out, out_end)
            },
        )
    }
}

/// What each solver carries from one iteration to the next (the scalar `Scratch` history).
struct History<const CAP: usize> {
    /// Jacobian transpose: the previous gradient and the conjugate direction.
    gradient: [F; CAP],
    direction: [F; CAP],
    /// Whether `gradient` (JT) or `anchor` (CCD) holds anything yet.
    has: M,
    /// The scalar `history_steps`.
    steps: F,
    /// CCD: the pose two sweeps ago.
    anchor: [C; CAP],
}

impl<const CAP: usize> History<CAP> {
    fn new() -> Self {
        Self {
            gradient: [F::ZERO; CAP],
            direction: [F::ZERO; CAP],
            has: M::FALSE,
            steps: F::ZERO,
            anchor: [C::new(F::ONE, F::ZERO); CAP],
        }
    }

    /// Forgets the lanes in `m` (a restart).
    #[inline(always)]
    fn clear(&mut self, simd: impl Simd, m: M) {
        self.has = self.has.and(m.not());
        self.steps = simd.select(m, F::ZERO, self.steps);
    }
}
#[inline(always)]
fn solve_block<S: Simd, const CAP: usize>(
    simd: S,
    n: usize,
    s: &mut [F],
    solver: Solver,
    params: &SolveParams,
) {
    let (mut r, target, arcs) = load::<CAP>(n, s);
    let block = Block::<S, CAP>::new(simd, n, &*s, arcs);
    let mut counters = Counters::default();
    if solver == Solver::ClosedForm {
        closed_form(&block, &mut r, target, params, &mut counters);
    } else {
        drive_block(&block, solver, &mut r, target, params, &mut counters);
    }
    store(simd, n, s, &r, target, params, &counters);
}

/// `iterations` plain iterations of `solver` on one block (see `Solver::iterate`).
#[inline(always)]
fn iterate_block<S: Simd, const CAP: usize>(
    simd: S,
    n: usize,
    s: &mut [F],
    solver: Solver,
    iterations: u32,
    params: &SolveParams,
    ahead: &mut Ahead,
) {
    if iterations == 0 {
        ahead.next();
    }
    let (mut r, target, arcs) = load::<CAP>(n, s);
    let block = Block::<S, CAP>::new(simd, n, &*s, arcs);
    // FABRIK and CCD aim at the target itself (`aim_of` projects it only for the
    // Jacobian solvers); they skip its roots and divide.
    match solver {
        Solver::Fabrik => plain_fabrik(&block, &mut r, target, iterations, ahead),
        Solver::Ccd => plain_ccd(&block, &mut r, target, iterations, ahead),
        _ => {
            let (aim, _) = aim_of(&block, solver, target);
            let lambda_sq = match solver {
                Solver::JacobianTranspose => None,
                Solver::PseudoInverse => Some(F::ZERO),
                _ => {
                    let lambda = F::splat(params.damping) * block.reach();
                    Some(lambda * lambda)
                }
            };
            simd.jacobian_steps(
                &block,
                &mut r,
                aim,
                lambda_sq,
                params.max_step,
                iterations,
                ahead,
            );
        }
    }
    simd.store_plain(n, s, &r, target, params, iterations);
}

/// [`store`] with the counters of `iterations` plain iterations.
#[cfg_attr(target_arch = "x86_64", allow(dead_code, reason = "AVX has its own"))]
#[inline(always)]
pub(crate) fn store_plain<S: Simd, const CAP: usize>(
    simd: S,
    n: usize,
    s: &mut [F],
    r: &[C; CAP],
    target: C,
    params: &SolveParams,
    iterations: u32,
) {
    let counters = Counters {
        iterations: [iterations; WIDTH],
        ..Counters::default()
    };
    store(simd, n, s, r, target, params, &counters);
}

/// The link count and layout of a block of `n` links: constants for the counts that
/// get their own copy of the kernels (`CAP` up to 6), so that their loops over joints
/// unroll and every field's place is known when they compile.
#[inline(always)]
pub(crate) fn shape<const CAP: usize>(n: usize) -> (usize, Layout) {
    if CAP <= 6 {
        (CAP, Layout { n: CAP })
    } else {
        (n, Layout { n })
    }
}

/// A block's pose, its target relative to the base, which joints some lane limits, and
/// which every lane limits to an arc of at most π.
#[inline(always)]
fn load<const CAP: usize>(n: usize, s: &[F]) -> ([C; CAP], C, [Arcs; CAP]) {
    let (n, lay) = shape::<CAP>(n);
    let s = &s[..lay.stride()];
    let mut arcs = [Arcs::default(); CAP];
    for (j, arcs) in arcs.iter_mut().enumerate().take(n) {
        *arcs = Arcs::of(&s[lay.mode(j)]);
    }
    let mut r = [C::new(F::ONE, F::ZERO); CAP];
    for (j, rj) in r.iter_mut().enumerate().take(n) {
        *rj = C::new(s[lay.rot_re(j)], s[lay.rot_im(j)]);
    }
    let base = C::new(s[lay.base_x()], s[lay.base_y()]);
    let target = C::new(s[lay.target_x()], s[lay.target_y()]).sub(base);
    (r, target, arcs)
}

/// The results back into the slab: the pose, the distance to the target, and the report.
#[inline(always)]
fn store<S: Simd, const CAP: usize>(
    simd: S,
    n: usize,
    s: &mut [F],
    r: &[C; CAP],
    target: C,
    params: &SolveParams,
    counters: &Counters,
) {
    let (n, lay) = shape::<CAP>(n);
    let s = &mut s[..lay.stride()];
    let mut u = C::new(F::ONE, F::ZERO);
    let mut end = C::new(F::ZERO, F::ZERO);
    let mut reach = F::ZERO;
    for (j, &rj) in r.iter().enumerate().take(n) {
        u = u.mul(rj);
        end = u.scale_add(s[lay.length(j)], end);
        reach += s[lay.length(j)];
    }
    let distance = end.sub(target).norm_sq().sqrt();
    let reached = simd.le(distance, F::splat(params.tolerance) * reach);
    for (j, rj) in r.iter().enumerate().take(n) {
        s[lay.rot_re(j)] = rj.re;
        s[lay.rot_im(j)] = rj.im;
    }
    s[lay.distance()] = distance;
    s[lay.reached()] = reached.to_f();
    for (field, values) in [
        (lay.iterations(), &counters.iterations),
        (lay.restarts(), &counters.restarts),
        (lay.stalls(), &counters.stalls),
    ] {
        // A copy of the bits, which compiles to vector moves (an array `map` here
        // was a call per counter and block).
        for (out, &value) in s[field].0.iter_mut().zip(values) {
            *out = f32::from_bits(value);
        }
    }
}

/// The scalar `aim_of`: where the solver aims, and the least distance to it without
/// limits.
#[inline(always)]
fn aim_of<S: Simd, const CAP: usize>(b: &Block<'_, S, CAP>, solver: Solver, target: C) -> (C, F) {
    let simd = b.simd;
    let mut reach = F::ZERO;
    let mut longest = F::ZERO;
    for j in 0..b.links() {
        reach += b.length(j);
        longest = longest.max(b.length(j));
    }
    let inner = (F::splat(2.0) * longest - reach).max(F::ZERO);
    let dist = target.norm_sq().sqrt();
    let jacobian_based = matches!(
        solver,
        Solver::JacobianTranspose | Solver::PseudoInverse | Solver::DampedLeastSquares
    );
    let inside = simd.le(dist, reach).and(simd.ge(dist, inner));
    let project = if jacobian_based {
        inside.not().and(simd.eq(dist, F::ZERO).not())
    } else {
        M::FALSE
    };
    let aim = simd.select_c(
        project,
        target.scale(reach.min(dist.max(inner)).div(dist)),
        target,
    );
    let floor = simd.select(
        project,
        F::ZERO,
        (dist - reach).max(inner - dist).max(F::ZERO),
    );
    (aim, floor)
}

#[derive(Default)]
struct Counters {
    iterations: [u32; WIDTH],
    restarts: [u32; WIDTH],
    stalls: [u32; WIDTH],
}

/// The scalar `drive`: iterations, convergence, stall detection, restarts and the best pose.
fn drive_block<S: Simd, const CAP: usize>(
    b: &Block<'_, S, CAP>,
    solver: Solver,
    r: &mut [C; CAP],
    target: C,
    params: &SolveParams,
    counters: &mut Counters,
) {
    b.simd.vectorize(
        #[inline(always)]
        || {
            let simd = b.simd;
            align_frame();
            let n = b.links();
            let reach = b.reach();
            let tolerance = F::splat(params.tolerance) * reach;
            let (aim, floor) = aim_of(b, solver, target);
            let d = Driver {
                aim,
                floor,
                tolerance,
                reach,
            };

            let mut best = *r;
            let mut best_excess = d.excess(b.end(r));
            let mut current = best_excess;
            let mut window_start = current;
            // Counters as floats (exact below 2²⁴), so the bookkeeping stays in vectors.
            let mut in_attempt = F::ZERO;
            let mut iterations = F::ZERO;
            let window = F::splat(params.stall_window as f32);
            let mut next_check = window;
            let max_iterations = F::splat(params.max_iterations as f32);
            let mut finished = M::FALSE;
            let mut stalled = M::FALSE;
            let mut history = History::<CAP>::new();
            loop {
                // Attempts that end here: converged, out of iterations, or stalled.
                let exhausted = simd.ge(in_attempt, max_iterations);
                let ends = finished
                    .not()
                    .and(simd.le(current, d.tolerance).or(exhausted).or(stalled));
                if ends.any() {
                    let mut restart = M::FALSE;
                    for lane in 0..WIDTH {
                        if !ends.get(lane) {
                            continue;
                        }
                        if best_excess.0[lane] <= d.tolerance.0[lane] {
                            finished.0[lane] = u32::MAX;
                            continue;
                        }
                        if stalled.get(lane) {
                            counters.stalls[lane] += 1;
                        }
                        if counters.restarts[lane] >= params.max_restarts {
                            finished.0[lane] = u32::MAX;
                        } else {
                            restart.0[lane] = u32::MAX;
                        }
                    }
                    if restart.any() {
                        restart_pose(b, r, d.aim, restart, &counters.restarts);
                        history.clear(simd, restart);
                        let fresh = d.excess(b.end(r));
                        current = simd.select(restart, fresh, current);
                        window_start = simd.select(restart, fresh, window_start);
                        for lane in 0..WIDTH {
                            if restart.get(lane) {
                                counters.restarts[lane] += 1;
                            }
                        }
                        in_attempt = simd.select(restart, F::ZERO, in_attempt);
                        next_check = simd.select(restart, window, next_check);
                    }
                }
                if !finished.not().any() {
                    break;
                }
                let active = finished.not();
                let end = match solver {
                    Solver::Fabrik => fabrik(b, r, d.aim, active),
                    Solver::Ccd => ccd(b, r, d.aim, active, &mut history),
                    Solver::JacobianTranspose => {
                        jacobian_transpose(b, r, &d, params, active, &mut history)
                    }
                    // The closed form never gets here.
                    Solver::DampedLeastSquares | Solver::PseudoInverse | Solver::ClosedForm => {
                        dls(b, r, &d, params, solver, active)
                    }
                };
                let now = d.excess(end);
                current = simd.select(active, now, current);
                let improved = active.and(simd.lt(current, best_excess));
                best_excess = simd.select(improved, current, best_excess);
                for j in 0..n {
                    best[j] = simd.select_c(improved, r[j], best[j]);
                }
                let one = active.to_f();
                iterations += one;
                in_attempt += one;
                // Less than 1% progress over a window is a stall.
                let check = active.and(simd.ge(in_attempt, next_check));
                next_check = simd.select(check, next_check + window, next_check);
                stalled = check.and(simd.gt(current, F::splat(0.99) * window_start));
                window_start = simd.select(check.and(stalled.not()), current, window_start);
            }
            *r = best;
            for (c, &i) in counters.iterations.iter_mut().zip(&iterations.0) {
                *c = i as u32;
            }
        },
    );
}

/// The scalar `restart_pose` for the lanes in `m`: the first restart mirrors the pose across
/// the line from the base to the target; later ones sample every joint (SplitMix64 seeded
/// by the attempt number).
fn restart_pose<S: Simd, const CAP: usize>(
    b: &Block<'_, S, CAP>,
    r: &mut [C; CAP],
    aim: C,
    m: M,
    attempts: &[u32; WIDTH],
) {
    b.simd.vectorize(
        #[inline(always)]
        || {
            let simd = b.simd;
            align_frame();
            let lay = b.lay();
            // Mirrored: θ₀ → 2·axis - θ₀, θᵢ → -θᵢ.
            let len = aim.norm_sq().sqrt();
            let has_axis = simd.gt(len, F::ZERO);
            let axis = simd.select_c(
                has_axis,
                C::new(aim.re.div(len), aim.im.div(len)),
                C::new(F::ONE, F::ZERO),
            );
            let axis2 = axis.mul(axis);
            // Sampled angles, lane by lane.
            let mut sampled = [F::ZERO; CAP];
            for lane in 0..WIDTH {
                if !m.get(lane) || attempts[lane] == 0 {
                    continue;
                }
                let mut state =
                    0x9E37_79B9_7F4A_7C15_u64.wrapping_mul(u64::from(attempts[lane]) + 1);
                for (j, sj) in sampled.iter_mut().enumerate().take(b.links()) {
                    let u = crate::solvers::split_mix(&mut state);
                    sj.0[lane] = if b.s()[lay.mode(j)].0[lane] == 0.0 {
                        std::f32::consts::PI * (2.0 * u - 1.0)
                    } else {
                        let (min, max) = (b.s()[lay.min(j)].0[lane], b.s()[lay.max(j)].0[lane]);
                        min + (max - min) * u
                    };
                }
            }
            let mut first = [0_u32; WIDTH];
            for (f, &a) in first.iter_mut().zip(attempts) {
                *f = if a == 0 { u32::MAX } else { 0 };
            }
            let first = M(first);
            for j in 0..b.links() {
                let mirrored = if j == 0 {
                    axis2.mul_conj(r[0])
                } else {
                    r[j].conj()
                };
                let mirrored = b.clamp(j, mirrored);
                let fresh = simd.select_c(first, mirrored, cos_sin(sampled[j]));
                r[j] = simd.select_c(m, fresh, r[j]);
            }
        },
    );
}

/// FABRIK: one backward and forward pass (see `solvers::fabrik`) for the lanes in
/// `active`. Returns the free end.
fn fabrik<S: Simd, const CAP: usize>(
    b: &Block<'_, S, CAP>,
    r: &mut [C; CAP],
    aim: C,
    active: M,
) -> C {
    b.simd.vectorize(
        #[inline(always)]
        || {
            let simd = b.simd;
            align_frame();
            let mut p = [C::new(F::ZERO, F::ZERO); CAP];
            let mut u = p;
            let end = b.fk(r, &mut p, &mut u);
            let mut moved = *r;
            let new_end = fabrik_pass(b, &mut moved, &mut p, &mut u, aim);
            for j in 0..b.links() {
                r[j] = simd.select_c(active, moved[j], r[j]);
            }
            simd.select_c(active, new_end, end)
        },
    )
}

/// `iterations` plain CCD sweeps.
fn plain_ccd<S: Simd, const CAP: usize>(
    b: &Block<'_, S, CAP>,
    r: &mut [C; CAP],
    aim: C,
    iterations: u32,
    ahead: &mut Ahead,
) {
    b.simd.vectorize(
        #[inline(always)]
        || {
            align_frame();
            for i in 0..iterations {
                ahead.next();
                b.simd.ccd_sweep(b, r, aim, renormalizes(i, iterations));
            }
        },
    );
}

/// `iterations` plain FABRIK passes. The joint positions and link directions that one
/// forward pass lays out are the next backward pass's input, so forward kinematics
/// runs once, and no lane is masked: every lane iterates.
fn plain_fabrik<S: Simd, const CAP: usize>(
    b: &Block<'_, S, CAP>,
    r: &mut [C; CAP],
    aim: C,
    iterations: u32,
    ahead: &mut Ahead,
) {
    b.simd.vectorize(
        #[inline(always)]
        || {
            align_frame();
            let mut p = [C::new(F::ZERO, F::ZERO); CAP];
            let mut u = p;
            b.simd.fk(b, r, &mut p, &mut u);
            for _ in 0..iterations {
                ahead.next();
                b.simd.fabrik_pass(b, r, &mut p, &mut u, aim);
            }
        },
    );
}

/// One FABRIK pass (see `solvers::fabrik`) from the pose `r` whose joint positions are
/// `p` and link directions `u`; leaves the new pose, positions and directions there and
/// returns the free end.
#[inline(always)]
pub(crate) fn fabrik_pass<S: Simd, const CAP: usize>(
    b: &Block<'_, S, CAP>,
    r: &mut [C; CAP],
    p: &mut [C; CAP],
    u: &mut [C; CAP],
    aim: C,
) -> C {
    let simd = b.simd;
    align_frame();
    let n = b.links();
    let tiny = F::splat(f32::MIN_POSITIVE);
    // Backward, from the target; the base's dragged position is never used. Each
    // dragged position replaces the joint's old one in `p`, which the forward pass
    // overwrites in turn after reading it.
    let mut next = aim;
    for j in (1..n).rev() {
        let dv = p[j].sub(next);
        let len_sq = dv.norm_sq();
        let mut dir = dv.scale(simd.rsqrt(len_sq));
        // Coincident points keep the link's current direction. They are rare, and a
        // block without one skips the blend.
        let ok = simd.gt(len_sq, tiny);
        if !ok.all() {
            dir = simd.select_c(ok, dir, C::new(-u[j].re, -u[j].im));
        }
        next = dir.scale_add(b.length(j), next);
        p[j] = next;
    }
    // Forward, from the base, in rotations.
    let mut pos = C::new(F::ZERO, F::ZERO);
    let mut dir = C::new(F::ONE, F::ZERO);
    for j in 0..n {
        let towards = if j + 1 < n { p[j + 1] } else { aim };
        let dv = towards.sub(pos);
        let len_sq = dv.norm_sq();
        let ok = simd.gt(len_sq, tiny);
        let unit = dv.scale(simd.rsqrt(len_sq));
        let relative = simd.select_c(ok, unit.mul_conj(dir), r[j]);
        let (clamped, inside) = b.clamp_inside(j, relative);
        // Unclamped, the link points along `unit` exactly; no rounding builds up.
        dir = simd.select_c(inside.and(ok), unit, dir.mul(clamped));
        r[j] = clamped;
        p[j] = pos;
        u[j] = dir;
        pos = dir.scale_add(b.length(j), pos);
    }
    pos
}

/// One plain CCD sweep from the free end to the base (no pattern move).
#[cfg_attr(target_arch = "x86_64", allow(dead_code, reason = "AVX has its own"))]
#[inline(always)]
pub(crate) fn ccd_sweep<S: Simd, const CAP: usize>(
    b: &Block<'_, S, CAP>,
    r: &mut [C; CAP],
    aim: C,
    renormalize: bool,
) {
    let simd = b.simd;
    align_frame();
    let mut p = [C::new(F::ZERO, F::ZERO); CAP];
    let mut u = p;
    let mut end = b.fk(r, &mut p, &mut u);
    let tiny = F::splat(f32::MIN_POSITIVE);
    for j in (0..b.links()).rev() {
        let pivot = p[j];
        let to_end = end.sub(pivot);
        let to_target = aim.sub(pivot);
        let ok = simd
            .gt(to_end.norm_sq(), tiny)
            .and(simd.gt(to_target.norm_sq(), tiny));
        // The turn that points the free end at the target: (dot, cross) normalised.
        let w = C::new(to_end.dot(to_target), to_end.cross(to_target));
        let w = w.scale(simd.rsqrt(w.norm_sq()));
        let old = r[j];
        let unit = if renormalize {
            old.mul(w).renormalize()
        } else {
            old.mul(w)
        };
        let turned = simd.select_c(ok, b.clamp(j, unit), old);
        r[j] = turned;
        end = simd.select_c(ok, pivot.add(turned.mul_conj(old).mul(to_end)), end);
    }
}

/// The Jacobian-transpose step `α Jᵀe` over the first `n` columns, with Buss's
/// `α = ⟨e, JJᵀe⟩ / |JJᵀe|²` (zero where `JJᵀe` vanishes); `dots` are the columns'
/// products with `e` (`Jᵀe`).
#[inline(always)]
fn transpose_step<S: Simd, const CAP: usize>(
    simd: S,
    cols: &[C; CAP],
    dots: &[F; CAP],
    e: C,
    n: usize,
) -> [F; CAP] {
    let mut step = *dots;
    let mut jjte = C::new(F::ZERO, F::ZERO);
    for j in 0..n {
        jjte = cols[j].scale_add(step[j], jjte);
    }
    let alpha = ratio_or_zero(simd, e.dot(jjte), jjte.norm_sq());
    for s in step.iter_mut().take(n) {
        *s = alpha * *s;
    }
    step
}

/// The factor that brings the largest of the first `n` joint steps down to
/// `max_step` (one where none is over it); the divide only for a block that needs it.
#[inline(always)]
fn step_scale<S: Simd, const CAP: usize>(simd: S, step: &[F; CAP], n: usize, max_step: F) -> F {
    let mut largest = F::ZERO;
    for s in step.iter().take(n) {
        largest = largest.max(s.abs());
    }
    let over = simd.gt(largest, max_step);
    if over.any() {
        simd.select(over, max_step.div(largest), F::ONE)
    } else {
        F::ONE
    }
}

/// One plain Jacobian step: `α Jᵀe` with Buss's `α` when `lambda_sq` is `None`, else
/// `Jᵀ(JJᵀ + λ²I)⁻¹e` towards at most a quarter of the reach ahead, falling back on the
/// transpose step where the matrix is singular; capped at `max_step` per joint, limits
/// applied, no line search.
#[inline(always)]
fn plain_jacobian<S: Simd, const CAP: usize>(
    b: &Block<'_, S, CAP>,
    r: &mut [C; CAP],
    aim: C,
    lambda_sq: Option<F>,
    max_step: F,
) {
    let simd = b.simd;
    align_frame();
    let n = b.links();
    let mut cols = [C::new(F::ZERO, F::ZERO); CAP];
    let mut dots = [F::ZERO; CAP];
    let (e, _) = b.jacobian(r, aim, &mut cols, &mut dots);
    let step = if let Some(lambda_sq) = lambda_sq {
        let cap = F::splat(AIM_AHEAD) * b.reach();
        let len_sq = e.norm_sq();
        let e_aim = simd.select_c(
            simd.gt(len_sq, cap * cap),
            e.scale(cap * simd.rsqrt(len_sq)),
            e,
        );
        let mut gram = Gram::damped(lambda_sq, F::ZERO);
        for col in cols.iter().take(n) {
            gram.add_column(col.re, col.im);
        }
        let det = gram.det();
        let regular = gram.regular(simd, det);
        // One divide, two products: (JJᵀ + λ²I)⁻¹ e.
        let inv_det = F::ONE.div(det);
        let (wx, wy) = gram.adjugate_times(e_aim.re, e_aim.im);
        let w = C::new(wx * inv_det, wy * inv_det);
        let mut step = [F::ZERO; CAP];
        for j in 0..n {
            step[j] = cols[j].dot(w);
        }
        // Damped, the matrix is regular in every lane but in degenerate poses: the
        // fallback is computed only for a block that needs it.
        if regular.not().any() {
            let fallback = transpose_step(simd, &cols, &dots, e, n);
            for j in 0..n {
                step[j] = simd.select(regular, step[j], fallback[j]);
            }
        }
        step
    } else {
        transpose_step(simd, &cols, &dots, e, n)
    };
    let scale = step_scale(simd, &step, n, max_step);
    // Every turn is within ±max_step: the short polynomial does for up to π/4.
    let small = max_step.0[0] <= std::f32::consts::FRAC_PI_4;
    for j in 0..n {
        let x = step[j] * scale;
        let turn = if small { cos_sin_small(x) } else { cos_sin(x) };
        r[j] = b.clamp(j, r[j].mul(turn).renormalize());
    }
}

/// `iterations` steps of [`plain_jacobian`] (on AVX2 and AVX-512, for steps capped above
/// π/4).
#[inline(always)]
pub(crate) fn jacobian_steps<S: Simd, const CAP: usize>(
    b: &Block<'_, S, CAP>,
    r: &mut [C; CAP],
    aim: C,
    lambda_sq: Option<F>,
    max_step: f32,
    iterations: u32,
    ahead: &mut Ahead,
) {
    for _ in 0..iterations {
        ahead.next();
        plain_jacobian(b, r, aim, lambda_sq, F::splat(max_step));
    }
}

/// CCD: one sweep from the free end to the base, and after every second sweep a pattern
/// move (see `solvers::ccd`). Returns the free end.
fn ccd<S: Simd, const CAP: usize>(
    b: &Block<'_, S, CAP>,
    r: &mut [C; CAP],
    aim: C,
    active: M,
    h: &mut History<CAP>,
) -> C {
    b.simd.vectorize(
        #[inline(always)]
        || {
            let simd = b.simd;
            align_frame();
            let n = b.links();
            let mut p = [C::new(F::ZERO, F::ZERO); CAP];
            let mut u = p;
            let mut end = b.fk(r, &mut p, &mut u);
            let tiny = F::splat(f32::MIN_POSITIVE);
            let mut new = *r;
            for j in (0..n).rev() {
                let pivot = p[j];
                let to_end = end.sub(pivot);
                let to_target = aim.sub(pivot);
                let ok = simd
                    .gt(to_end.norm_sq(), tiny)
                    .and(simd.gt(to_target.norm_sq(), tiny));
                // The turn that points the free end at the target: (dot, cross) normalised.
                let w = C::new(to_end.dot(to_target), to_end.cross(to_target));
                let w = w.scale(simd.rsqrt(w.norm_sq()));
                let old = new[j];
                let turned = b.clamp(j, old.mul(w).renormalize());
                let turned = simd.select_c(ok, turned, old);
                new[j] = turned;
                let turn = turned.mul_conj(old);
                end = simd.select_c(ok, pivot.add(turn.mul(to_end)), end);
            }
            for j in 0..n {
                r[j] = simd.select_c(active, new[j], r[j]);
            }
            // The pattern move's bookkeeping (scalar `history_steps` and `anchor`).
            let first = active.and(h.has.not());
            let counted = active.and(h.has);
            let steps = h.steps + F::ONE;
            let due = counted.and(simd.ge(steps, F::splat(2.0)));
            h.steps = simd.select(first.or(due), F::ZERO, simd.select(counted, steps, h.steps));
            for j in 0..n {
                h.anchor[j] = simd.select_c(first, r[j], h.anchor[j]);
            }
            h.has = h.has.or(first);
            if due.any() {
                pattern_move(b, r, aim, due, h);
                for j in 0..n {
                    h.anchor[j] = simd.select_c(due, r[j], h.anchor[j]);
                }
            }
            b.end(r)
        },
    )
}

/// Hooke and Jeeves' pattern move for the lanes in `due` (see `solvers::ccd`).
fn pattern_move<S: Simd, const CAP: usize>(
    b: &Block<'_, S, CAP>,
    r: &mut [C; CAP],
    aim: C,
    due: M,
    h: &History<CAP>,
) {
    b.simd.vectorize(
        #[inline(always)]
        || {
            let simd = b.simd;
            align_frame();
            let n = b.links();
            let lay = b.lay();
            let mut cols = [C::new(F::ZERO, F::ZERO); CAP];
            let mut dots = [F::ZERO; CAP];
            let (e, _) = b.jacobian(r, aim, &mut cols, &mut dots);
            let before_sq = e.norm_sq();
            // d = net change over two sweeps: the short way round for a free joint, inside the
            // arc for a limited one (both angles measured from the arc's middle).
            let mut delta = [F::ZERO; CAP];
            let mut jd = C::new(F::ZERO, F::ZERO);
            for j in 0..n {
                let free = simd.eq(b.s()[lay.mode(j)], F::ZERO);
                let from = h.anchor[j];
                let mid = simd.select_c(
                    free,
                    from,
                    C::new(b.s()[lay.mid_re(j)], b.s()[lay.mid_im(j)]),
                );
                let to_angle = atan2(mid.cross(r[j]), mid.dot(r[j]));
                let from_angle = atan2(mid.cross(from), mid.dot(from));
                delta[j] = to_angle - from_angle;
                jd = cols[j].scale_add(delta[j], jd);
            }
            let denom = jd.norm_sq();
            let ok = due.and(simd.gt(denom, F::splat(f32::MIN_POSITIVE)));
            if !ok.any() {
                return;
            }
            let mut alpha = e
                .dot(jd)
                .div(denom)
                .max(F::ZERO)
                .min(F::splat(PATTERN_REACH));
            let mut pending = ok;
            let saved = *r;
            for _ in 0..HALVINGS {
                pending = pending.and(simd.gt(alpha, F::ZERO));
                if !pending.any() {
                    break;
                }
                let mut trial = saved;
                for j in 0..n {
                    trial[j] = b.clamp(j, saved[j].mul(cos_sin(alpha * delta[j])).renormalize());
                }
                let better = pending.and(simd.lt(b.end(&trial).sub(aim).norm_sq(), before_sq));
                for j in 0..n {
                    r[j] = simd.select_c(better, trial[j], r[j]);
                }
                pending = pending.and(better.not());
                alpha = alpha * F::splat(0.5);
            }
        },
    );
}

/// Jacobian transpose along Polak-Ribière conjugate directions with Buss's step length
/// (see `solvers::jacobian_transpose`). Returns the free end.
fn jacobian_transpose<S: Simd, const CAP: usize>(
    b: &Block<'_, S, CAP>,
    r: &mut [C; CAP],
    d: &Driver,
    params: &SolveParams,
    active: M,
    h: &mut History<CAP>,
) -> C {
    b.simd.vectorize(
        #[inline(always)]
        || {
            let simd = b.simd;
            align_frame();
            let n = b.links();
            let mut cols = [C::new(F::ZERO, F::ZERO); CAP];
            let mut dots = [F::ZERO; CAP];
            let (e, end) = b.jacobian(r, d.aim, &mut cols, &mut dots);
            let g = dots;
            let fresh = h.has.not().or(simd.ge(h.steps, F::splat(n.max(2) as f32)));
            let (mut num, mut den) = (F::ZERO, F::ZERO);
            for j in 0..n {
                num += g[j] * (g[j] - h.gradient[j]);
                den += h.gradient[j] * h.gradient[j];
            }
            let beta = ratio_or_zero(simd, num, den).max(F::ZERO);
            let beta = simd.select(fresh, F::ZERO, beta);
            let restart = simd.eq(beta, F::ZERO);
            let mut direction = [F::ZERO; CAP];
            let mut jd = C::new(F::ZERO, F::ZERO);
            for j in 0..n {
                direction[j] = simd.select(restart, g[j], g[j] + beta * h.direction[j]);
                jd = cols[j].scale_add(direction[j], jd);
            }
            let steps = simd.select(restart, F::ZERO, h.steps) + F::ONE;
            let alpha = ratio_or_zero(simd, e.dot(jd), jd.norm_sq());
            let mut step = [F::ZERO; CAP];
            for j in 0..n {
                step[j] = alpha * direction[j];
            }
            let error = e.norm_sq().sqrt();
            let (moved, new, new_end) = b.apply_step(
                r,
                end,
                &step,
                d.aim,
                error,
                F::splat(params.max_step),
                active,
            );
            // No progress along the conjugate direction: start over along the gradient.
            let steps = simd.select(moved, steps, F::splat(2.0));
            for j in 0..n {
                h.gradient[j] = simd.select(active, g[j], h.gradient[j]);
                h.direction[j] = simd.select(active, direction[j], h.direction[j]);
                r[j] = simd.select_c(active, new[j], r[j]);
            }
            h.steps = simd.select(active, steps, h.steps);
            h.has = h.has.or(active);
            simd.select_c(active, new_end, end)
        },
    )
}

/// Damped least squares (see `solvers::dls`), or the pseudo-inverse when `solver` says so
/// (see `solvers::pseudo_inverse`). Returns the free end.
fn dls<S: Simd, const CAP: usize>(
    b: &Block<'_, S, CAP>,
    r: &mut [C; CAP],
    d: &Driver,
    params: &SolveParams,
    solver: Solver,
    active: M,
) -> C {
    b.simd.vectorize(
        #[inline(always)]
        || {
            let simd = b.simd;
            align_frame();
            let n = b.links();
            let mut cols = [C::new(F::ZERO, F::ZERO); CAP];
            let mut dots = [F::ZERO; CAP];
            let (e, end) = b.jacobian(r, d.aim, &mut cols, &mut dots);
            let error = e.norm_sq().sqrt();
            let max_step = F::splat(params.max_step);
            let pseudo = solver == Solver::PseudoInverse;
            let cap = F::splat(AIM_AHEAD) * d.reach;
            let len_sq = e.norm_sq();
            let e_aim = simd.select_c(
                simd.gt(len_sq, cap * cap),
                e.scale(cap.div(len_sq.sqrt())),
                e,
            );
            let lambda_sq = if pseudo {
                F::ZERO
            } else {
                let lambda = F::splat(params.damping) * d.reach;
                lambda * lambda
            };
            // Jᵀ (JJᵀ + λ²I)⁻¹ e, with the 2x2 inverse in closed form.
            let (w, regular) = gram_solve(simd, &cols, n, lambda_sq, e_aim);
            let mut step = [F::ZERO; CAP];
            for j in 0..n {
                step[j] = cols[j].dot(w);
            }
            let (moved, mut new, mut new_end) =
                b.apply_step(r, end, &step, d.aim, error, max_step, active.and(regular));
            // The transpose step: the pseudo-inverse always tries it and keeps the better pose;
            // damped least squares falls back on it when its own step fails.
            let transpose = if pseudo {
                active
            } else {
                active.and(moved.not())
            };
            if transpose.any() {
                let step = transpose_step(simd, &cols, &dots, e, n);
                let (moved2, new2, end2) =
                    b.apply_step(r, end, &step, d.aim, error, max_step, transpose);
                let take = if pseudo {
                    // Keep the pseudo-inverse pose when it moved and is no worse.
                    let pi_sq = new_end.sub(d.aim).norm_sq();
                    let jt_sq = end2.sub(d.aim).norm_sq();
                    let keep_pi = moved.and(moved2.not().or(simd.le(pi_sq, jt_sq)));
                    transpose.and(keep_pi.not())
                } else {
                    moved2
                };
                for j in 0..n {
                    new[j] = simd.select_c(take, new2[j], new[j]);
                }
                new_end = simd.select_c(take, end2, new_end);
            }
            for j in 0..n {
                r[j] = simd.select_c(active, new[j], r[j]);
            }
            simd.select_c(active, new_end, end)
        },
    )
}

/// `(JJᵀ + λ²I)⁻¹ v` for the first `n` of the columns `cols` of `J`, and the lanes where
/// that matrix is regular enough to invert: the solve of the scalar `damped_step`.
#[inline(always)]
fn gram_solve<S: Simd, const CAP: usize>(
    simd: S,
    cols: &[C; CAP],
    n: usize,
    lambda_sq: F,
    v: C,
) -> (C, M) {
    let mut gram = Gram::damped(lambda_sq, F::ZERO);
    for col in cols.iter().take(n) {
        gram.add_column(col.re, col.im);
    }
    let det = gram.det();
    let regular = gram.regular(simd, det);
    let (wx, wy) = gram.adjugate_times(v.re, v.im);
    (C::new(wx.div(det), wy.div(det)), regular)
}

/// The two-link closed form's pieces for either bend (see [`closed_form`]).
struct Bend {
    /// The direction to the target.
    heading: C,
    /// The angle between the first link and the target's direction.
    cos_inner: F,
    sin_inner: F,
    /// The target, relative to the base.
    target: C,
    /// The first link's length.
    l1: F,
    /// The lanes whose target sits on the base.
    degenerate: M,
    /// The first joint's rotation now, which a degenerate lane keeps.
    first: C,
}

impl Bend {
    /// Both rotations of the bend `positive`. (A method, not a closure: a closure in a
    /// kernel does not inherit its token's target features.)
    #[inline(always)]
    fn pose<S: Simd>(&self, simd: S, positive: bool) -> [C; 2] {
        // θ₁ = heading ∓ inner: Positive turns clockwise from the heading.
        let sign = if positive {
            -self.sin_inner
        } else {
            self.sin_inner
        };
        let r0 = self.heading.mul(C::new(self.cos_inner, sign));
        let to_end = self.target.sub(r0.scale(self.l1));
        let len = to_end.norm_sq().sqrt();
        let ok = simd.gt(len, F::ZERO);
        let u1 = simd.select_c(ok, to_end.scale(F::ONE.div(len)), r0);
        let r1 = u1.mul_conj(r0);
        // On the base: keep the first link, fold the second back.
        let folded = C::new(F::splat(-1.0), F::ZERO);
        [
            simd.select_c(self.degenerate, self.first, r0),
            simd.select_c(self.degenerate, folded, r1),
        ]
    }
}

/// The closed form for two links (see `solvers::closed_form`): positions from square roots
/// only; lanes whose limits exclude both bends are refined by the scalar driver.
fn closed_form<S: Simd, const CAP: usize>(
    b: &Block<'_, S, CAP>,
    r: &mut [C; CAP],
    target: C,
    params: &SolveParams,
    counters: &mut Counters,
) {
    b.simd.vectorize(
        #[inline(always)]
        || {
            let simd = b.simd;
            align_frame();
            let (l1, l2) = (b.length(0), b.length(1));
            let reach = l1 + l2;
            let dist_sq = target.norm_sq();
            let dist = dist_sq.sqrt();
            let degenerate = simd.le(dist, F::splat(1e-6) * reach);
            let cos_inner = (dist_sq + l1 * l1 - l2 * l2)
                .div(F::splat(2.0) * l1 * dist)
                .max(F::splat(-1.0))
                .min(F::ONE);
            let sin_inner = (F::ONE - cos_inner * cos_inner).max(F::ZERO).sqrt();
            let heading = C::new(target.re.div(dist), target.im.div(dist));
            let bend = Bend {
                heading,
                cos_inner,
                sin_inner,
                target,
                l1,
                degenerate,
                first: r[0],
            };
            let positive = params.elbow == crate::Elbow::Positive;
            let preferred = bend.pose(simd, positive);
            let other = bend.pose(simd, !positive);
            let fits_preferred = b.contains(0, preferred[0]).and(b.contains(1, preferred[1]));
            let fits_other = b.contains(0, other[0]).and(b.contains(1, other[1]));
            let take_other = fits_preferred.not().and(fits_other);
            for j in 0..2 {
                r[j] = b.clamp(j, simd.select_c(take_other, other[j], preferred[j]));
            }
            counters.iterations = [1; WIDTH];
            let neither = fits_preferred.or(fits_other).not();
            if !neither.any() {
                return;
            }
            // Neither bend fits: refine from the clamped preferred pose, lane by lane.
            let lay = b.lay();
            for lane in 0..WIDTH {
                if !neither.get(lane) {
                    continue;
                }
                let lengths = [l1.0[lane], l2.0[lane]];
                let mut limits = [None; 2];
                let mut angles = [0.0_f32; 2];
                for j in 0..2 {
                    let (min, max) = (b.s()[lay.min(j)].0[lane], b.s()[lay.max(j)].0[lane]);
                    if b.s()[lay.mode(j)].0[lane] != 0.0 {
                        limits[j] = Some(JointLimit { min, max });
                    }
                    let (re, im) = (r[j].re.0[lane], r[j].im.0[lane]);
                    angles[j] = match limits[j] {
                        Some(limit) => limit.clamp(im.atan2(re)),
                        None => im.atan2(re),
                    };
                }
                let links = Links {
                    lengths: &lengths,
                    limits: &limits,
                    posture: None,
                };
                let local = glam::Vec2::new(target.re.0[lane], target.im.0[lane]);
                let report = drive(
                    Solver::DampedLeastSquares,
                    links,
                    &mut angles,
                    local,
                    params,
                );
                counters.iterations[lane] = report.iterations + 1;
                counters.restarts[lane] = report.restarts;
                counters.stalls[lane] = report.stalls;
                for j in 0..2 {
                    let (sin, cos) = angles[j].sin_cos();
                    r[j].re.0[lane] = cos;
                    r[j].im.0[lane] = sin;
                }
            }
        },
    );
}
/// How a block's lanes limit one joint, read once per block so that the kernels test only
/// what the block needs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct Arcs {
    /// Some lane limits the joint.
    pub(super) limited: bool,
    /// Every lane limits it to an arc of at most π (mode 1): inside is after the lower end
    /// and before the upper one.
    pub(super) narrow: bool,
    /// Every lane limits it to an arc wider than π (mode 2): inside is after the lower end
    /// or before the upper one.
    pub(super) wide: bool,
}

impl Arcs {
    /// The flags of one joint's `mode` field (the exact values 0, 1 and 2).
    ///
    /// One pass of bit folds over the lanes, which compiles to a few vector instructions;
    /// tests that stop at the first lane that decides them were a loop of scalar
    /// comparisons per joint and block, a sixth of a plain solve's fixed cost per block.
    #[inline(always)]
    fn of(mode: &F) -> Self {
        let (one, two) = (1.0_f32.to_bits(), 2.0_f32.to_bits());
        let (mut set, mut not_one, mut not_two) = (0_u32, 0_u32, 0_u32);
        for &m in &mode.0 {
            let bits = m.to_bits();
            set |= bits;
            not_one |= bits ^ one;
            not_two |= bits ^ two;
        }
        Self {
            // Any bit but the sign's: some lane is not ±0.
            limited: set & !(1 << 31) != 0,
            narrow: not_one == 0,
            wide: not_two == 0,
        }
    }
}

/// A block's fields that plain iterations read or write, asked of the second-level cache a
/// few lines at a time while an earlier block works: [`next`](Self::next) before each of
/// its iterations. Nothing is read and nothing can fault.
///
/// The fields are the lengths, the pose and the arcs' ends; the modes; the per-chain
/// fields. Not the arcs' middles or the angles of their ends, which only the full driver
/// reads.
///
/// Without any prefetch, once a batch outgrows the caches (100,000 3-link chains are
/// 18 MB), a block's first iteration waited on the memory, one joint's arcs after another.
/// Asked all at once before each block, a 3-link block's 66 lines would outnumber the
/// core's line-fill buffers, and the requests that found none would hold up the work
/// behind them; spreading them over the iterations is what benches/HISTORY.md measured as
/// faster ("Batched IK", the prefetch).
pub(crate) struct Ahead {
    /// The block's first field, as bytes; dangling where nothing is to be asked for (then
    /// `fields` is zero).
    first: *const u8,
    /// The block's layout, which says where the used fields lie.
    layout: Layout,
    /// The used fields, and the next one to ask for.
    fields: usize,
    next: usize,
    /// Fields asked for by each [`next`](Self::next).
    per_call: usize,
}

impl Ahead {
    /// Batches of at most this many fields (256 KiB: 1,450 3-link chains) are left to the
    /// caches: the second-level cache of every core measured holds them, and asking for
    /// lines already there cost FABRIK 6% at 1,000 chains.
    pub(crate) const SMALL_BATCH: usize = (256 << 10) / size_of::<F>();

    /// The fields a block of `layout` uses.
    const fn fields(layout: Layout) -> usize {
        // Lengths, pose and arcs' ends (7n), the modes (n), the per-chain fields.
        layout.mid_re(0) + layout.min(0) - layout.mode(0) + layout.stride() - layout.base_x()
    }

    /// How many fields each of `iterations` calls of [`next`](Self::next) asks for, so
    /// that the last call asks for the last field; all of them for no iterations (the one
    /// call is then made before the block loads).
    fn per_iteration(layout: Layout, iterations: u32) -> usize {
        Self::fields(layout).div_ceil(iterations.max(1) as usize)
    }

    /// The block whose first field is field `from` of the slab at `start`, `len` fields
    /// long, asked for `per_call` fields at a time; nothing where the block does not lie
    /// whole in the slab or `prefetch` is off.
    fn new(
        start: *const F,
        len: usize,
        from: usize,
        layout: Layout,
        per_call: usize,
        prefetch: bool,
    ) -> Self {
        let wanted = prefetch && from + layout.stride() <= len;
        Self {
            first: start.wrapping_add(from).cast::<u8>(),
            layout,
            fields: if wanted { Self::fields(layout) } else { 0 },
            next: 0,
            per_call,
        }
    }

    /// Asks for the next fields' lines, if any are left.
    #[inline(always)]
    pub(crate) fn next(&mut self) {
        self.next_with(prefetch_line);
    }

    /// [`next`](Self::next), each line's address given to `ask`.
    #[inline(always)]
    fn next_with(&mut self, mut ask: impl FnMut(*const u8)) {
        const LINE: usize = 64;
        let lay = self.layout;
        // The used fields are three runs (see `fields`): after the first, skip the arcs'
        // middles; after the modes, the ends' angles.
        let (first_run, modes_end) = (lay.mid_re(0), lay.mid_re(0) + lay.min(0) - lay.mode(0));
        let end = self.fields.min(self.next + self.per_call);
        for used in self.next..end {
            let skip = usize::from(used >= first_run) * (lay.mode(0) - lay.mid_re(0))
                + usize::from(used >= modes_end) * (lay.base_x() - lay.min(0));
            let field = self.first.wrapping_add((used + skip) * size_of::<F>());
            for line in (0..size_of::<F>()).step_by(LINE) {
                ask(field.wrapping_add(line));
            }
        }
        self.next = end;
    }
}

/// Asks the second-level cache for the line at `at`. Nothing is read and nothing can fault.
#[inline(always)]
fn prefetch_line(at: *const u8) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T1, _mm_prefetch};
        // SAFETY: a prefetch reads nothing and cannot fault, whatever the address.
        #[allow(unsafe_code)]
        unsafe {
            _mm_prefetch::<_MM_HINT_T1>(at.cast::<i8>());
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = at;
}

/// The least argument the two-link kernels take the height's reciprocal square root of,
/// where the height's square is zero or below (a target out of reach or too near).
///
/// The estimate's Newton step halves its argument, and half the least normal float (an
/// earlier floor) is subnormal: an Intel core computes with subnormals in
/// microcode, so every limb out of reach cost a hundred cycles or more, and a batch of
/// them ran four times slower than one in reach. A height whose square lies under this
/// floor comes out as its square times 10¹⁵, under 10⁻¹⁵ where the exact root is under
/// 10⁻¹⁵ too.
pub(super) const ROOT_FLOOR: f32 = 1e-30;

/// The squared gap under which the AVX2 FABRIK pass and CCD sweep count two points as one,
/// for each lane of a block whose chains reach `reach`: 2⁻¹⁶ of the reach (the least
/// normal float where that is smaller).
///
/// The generic kernels count only points that coincide exactly. The AVX2 kernels normalise
/// a direction to 3e-7, not to rounding, so points that exact arithmetic puts on each other
/// (a straight chain whose target is one of its joints) land a few times 1e-7 of the reach
/// apart there, and the direction between them is the rounding's. Counting such gaps as
/// none takes the generic kernels' way for them (keep the link's direction, leave the joint
/// as it is). On an Intel core, whose estimate of the root differs from AMD's, the pass and
/// the sweep otherwise sent about a twentieth of the chains of
/// `instruction_sets_agree_on_blocks_with_one_shape_of_arc` elsewhere.
#[inline(always)]
fn coincident_sq(reach: F) -> F {
    let gap = reach * F::splat(1.0 / 65_536.0);
    (gap * gap).max(F::splat(f32::MIN_POSITIVE))
}

/// How often plain CCD sweeps and the AVX2 Jacobian steps bring their turned rotations back
/// to unit length: every this many iterations, and after the last of a call, so that the
/// slab always holds unit rotations.
///
/// A turn is of unit length to within 3e-7 (a CCD turn by its reciprocal square root, a
/// Jacobian turn by its polynomial; unit tests check both), and the product rounds once
/// more. Between renormalisations a rotation's length drifts by at most about 1.5e-6, and
/// the one Newton step that follows brings it back to within rounding. The iterations in
/// between see joint positions off by that much of the reach, far inside what the kernels
/// are tested to. A clamped joint takes its arc's end, which is of unit length.
/// Renormalising every step was a fifth of the Jacobian turns' multiplies.
pub(super) const RENORMALIZE_EVERY: u32 = 4;

/// Whether iteration `i` (from 0) of a call with `iterations` renormalises its rotations
/// (see [`RENORMALIZE_EVERY`]).
#[inline(always)]
pub(super) fn renormalizes(i: u32, iterations: u32) -> bool {
    (i + 1).is_multiple_of(RENORMALIZE_EVERY) || i + 1 == iterations
}

/// Makes the calling kernel realign its stack frame to 64 bytes, by keeping a 64-byte
/// aligned value in it.
///
/// The AVX2 kernels spill 256-bit registers to the stack. The System V ABI aligns the
/// stack to 16 bytes only, and LLVM does not realign a frame for its spill slots, so they
/// land 32-byte aligned or not depending on where the caller's stack happened to be: with
/// half of them split across cache lines, the same binary ran 40% slower from one process
/// to the next (the environment's size moves the stack). A realigned frame puts every slot
/// on its natural alignment, every run.
#[inline(always)]
pub(crate) fn align_frame() {
    #[repr(C, align(64))]
    struct Line([u8; 64]);
    let mut line = Line([0; 64]);
    std::hint::black_box(&mut line);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::batch::ChainBatch;
    use crate::batch::lanes::WIDTH;
    use crate::{Chain, JointLimit};
    use glam::Vec2;
    use rand::{RngExt, SeedableRng};
    use rand_pcg::Pcg64;

    /// Seeded chains of `links` links, most joints limited, a few targets out of reach.
    fn seeded_batch(links: usize, count: usize, seed: u64) -> ChainBatch {
        let mut rng = Pcg64::seed_from_u64(seed);
        let mut batch = ChainBatch::new(links).expect("valid link count");
        for _ in 0..count {
            let lengths: Vec<f32> = (0..links).map(|_| rng.random_range(0.5..2.0)).collect();
            let limits: Vec<Option<JointLimit>> = (0..links)
                .map(|_| {
                    rng.random_bool(0.6).then(|| {
                        let (min, max) = (rng.random_range(-3.0..0.0), rng.random_range(0.0..3.0));
                        JointLimit::new(min, max).expect("valid limit")
                    })
                })
                .collect();
            let start: Vec<f32> = (0..links).map(|_| rng.random_range(-3.0..3.0)).collect();
            let base = Vec2::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
            let reach: f32 = lengths.iter().sum();
            let target = base
                + Vec2::from_angle(rng.random_range(-3.0..3.0))
                    * reach
                    * rng.random_range(0.1..1.2);
            let chain = Chain::new(base, &lengths, &start)
                .and_then(|c| c.with_limits(&limits))
                .expect("valid chain");
            batch.push(&chain, target).expect("valid chain");
        }
        batch
    }

    /// Seeded chains of `links` links whose joints after the first all have the limit
    /// `arc` (`None`: free), so that every block takes the kernels' shortcut for one shape
    /// of arc; one chain in eight is straight along x with its target on a joint or on the
    /// base, so that some of a pass's points coincide.
    fn uniform_batch(links: usize, count: usize, seed: u64, arc: Option<(f32, f32)>) -> ChainBatch {
        let mut rng = Pcg64::seed_from_u64(seed);
        let mut batch = ChainBatch::new(links).expect("valid link count");
        let limits: Vec<Option<JointLimit>> = (0..links)
            .map(|j| {
                arc.filter(|_| j > 0)
                    .map(|(min, max)| JointLimit::new(min, max).expect("valid limit"))
            })
            .collect();
        for i in 0..count {
            let chain = if i % 8 == 7 {
                let joint = rng.random_range(0..links);
                let chain = Chain::new(Vec2::ZERO, &vec![1.0; links], &vec![0.0; links]);
                (chain, Vec2::new(joint as f32, 0.0))
            } else {
                let lengths: Vec<f32> = (0..links).map(|_| rng.random_range(0.5..2.0)).collect();
                let start: Vec<f32> = (0..links).map(|_| rng.random_range(-1.0..1.0)).collect();
                let reach: f32 = lengths.iter().sum();
                let target = Vec2::from_angle(rng.random_range(-3.0..3.0))
                    * reach
                    * rng.random_range(0.1..1.2);
                (Chain::new(Vec2::ZERO, &lengths, &start), target)
            };
            let (chain, target) = chain;
            let chain = chain
                .and_then(|c| c.with_limits(&limits))
                .expect("valid chain");
            batch.push(&chain, target).expect("valid chain");
        }
        batch
    }

    /// Runs every kernel set this CPU has on copies of `batch` (`Some(n)`: `n` plain
    /// iterations, `None`: the full driver) and counts, for each set beside the portable
    /// one, the chains whose free end differs from the portable kernels' by more than
    /// `1e-3` of the reach (for a full solve, unless the two ends are as far from the
    /// target, to that much).
    fn paths_differ(batch: &ChainBatch, solver: Solver, plain: Option<u32>) -> Vec<(Isa, usize)> {
        paths_differ_with(batch, solver, plain, &SolveParams::default())
    }

    /// [`paths_differ`] with `params`.
    fn paths_differ_with(
        batch: &ChainBatch,
        solver: Solver,
        plain: Option<u32>,
        params: &SolveParams,
    ) -> Vec<(Isa, usize)> {
        let params = *params;
        let run = |isa: Isa| {
            let mut b = batch.clone();
            match plain {
                Some(n) => isa.iterate_slab(&mut b.slab, b.layout, solver, n, &params, true),
                None => isa.solve_slab(&mut b.slab, b.layout, solver, &params),
            }
            b
        };
        let want = run(Isa::Portable(Portable));
        let reach = |i: usize| {
            let (s, lane) = batch.lane(i).expect("chain in batch");
            (0..batch.layout.n)
                .map(|j| s[batch.layout.length(j)].0[lane])
                .sum::<f32>()
        };
        Isa::available()
            .filter(|isa| !matches!(isa, Isa::Portable(_)))
            .map(|isa| {
                let got = run(isa);
                let differ = (0..batch.len())
                    .filter(|&i| {
                        let (a, b) = (want.end_effector(i).unwrap(), got.end_effector(i).unwrap());
                        let gap = a.distance(b) / reach(i);
                        // A full solve may end in another pose as good as the portable one
                        // (a mirror image, when the target lies on the base).
                        let tie = plain.is_none() && {
                            let distance = |b: &ChainBatch| b.report(i).map(|r| r.distance);
                            let (a, b) = (distance(&want).unwrap(), distance(&got).unwrap());
                            (a - b).abs() <= 1e-3 * reach(i)
                        };
                        !tie && (gap.is_nan() || gap > 1e-3)
                    })
                    .count();
                (isa, differ)
            })
            .collect()
    }

    /// Each instruction set's kernels (AVX2, AVX-512, whichever this CPU has) give the
    /// portable kernels' poses to rounding: within `1e-3` of the reach for all but 1% of the
    /// chains (2% for full solves, where rounding can steer a stalled solve's restart), so
    /// that a path this machine does not pick by default is still tested.
    /// Eight compact two-link blocks (see `TwoLinkBatch`) of seeded limbs: a quarter of them
    /// out of reach, a quarter too near, some with the target on the base, the rest in reach.
    #[allow(clippy::needless_range_loop)] // A lane writes one value into every field.
    fn two_link_blocks() -> Vec<F> {
        use crate::batch::two_link::field;
        let mut rng = Pcg64::seed_from_u64(41);
        let mut slab = Vec::new();
        for block in 0..8 {
            let mut lanes = [[0.0_f32; WIDTH]; field::STRIDE];
            for lane in 0..WIDTH {
                let (l1, l2) = (rng.random_range(0.5..2.0), rng.random_range(0.5..2.0));
                let base = Vec2::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
                let elbow = base + Vec2::from_angle(rng.random_range(-3.0..3.0)) * l1;
                let (inner, outer) = ((l1 - l2).abs(), l1 + l2);
                let distance = match (lane % 4, block % 2) {
                    (0, _) => outer * rng.random_range(1.01..2.0),
                    (1, _) => inner * rng.random_range(0.0..0.99),
                    (2, 1) if lane % 8 == 2 => 0.0,
                    _ => rng.random_range(inner + 0.01..outer - 0.01),
                };
                let target = base + Vec2::from_angle(rng.random_range(-3.0..3.0)) * distance;
                let (to, elbow) = (target - base, elbow - base);
                let values = [to.x, to.y, l1, l2, elbow.x, elbow.y, 0.0, 0.0];
                for (f, v) in values.into_iter().enumerate() {
                    lanes[f][lane] = v;
                }
            }
            slab.extend(lanes.map(F));
        }
        slab
    }

    /// The two-link kernel of every instruction set (AVX2's and AVX-512's work a register of limbs at a time)
    /// against the portable one, on seeded limbs in reach, out of reach, too near and on
    /// the base, in blocks with and without a target on the base.
    #[test]
    fn every_instruction_set_agrees_on_two_link_limbs() {
        use crate::batch::two_link::field;
        let slab = two_link_blocks();
        for positive in [true, false] {
            let mut expected = slab.clone();
            Isa::Portable(Portable).two_link_slab(&mut expected, positive);
            for isa in Isa::available() {
                let mut got = slab.clone();
                isa.two_link_slab(&mut got, positive);
                for (b, (got, expected)) in got
                    .chunks_exact(field::STRIDE)
                    .zip(expected.chunks_exact(field::STRIDE))
                    .enumerate()
                {
                    for f in [field::ELBOW_X, field::ELBOW_Y, field::END_X, field::END_Y] {
                        for lane in 0..WIDTH {
                            let (x, y) = (got[f].0[lane], expected[f].0[lane]);
                            assert!(
                                (x - y).abs() <= 1e-5 * (1.0 + y.abs()),
                                "{isa:?}, block {b} lane {lane} field {f}: {x} against {y}"
                            );
                        }
                    }
                }
            }
        }
    }

    /// No two-link kernel computes with a subnormal float, whose arithmetic an Intel core
    /// does in microcode (a hundred cycles or more an operation): a limb out of reach or too
    /// near takes the height's root of [`ROOT_FLOOR`], which stays normal through the Newton
    /// step.
    #[test]
    #[cfg(target_arch = "x86_64")]
    fn two_link_kernels_compute_no_subnormals() {
        let slab = two_link_blocks();
        for isa in Isa::available() {
            for positive in [true, false] {
                let mut got = slab.clone();
                let ((), flags) = crate::batch::lanes::subnormal_flags(|| {
                    isa.two_link_slab(std::hint::black_box(&mut got), positive);
                });
                assert_eq!(flags, 0, "{isa:?}, positive {positive}: MXCSR {flags:#x}");
            }
        }
    }

    #[test]
    fn every_instruction_set_agrees_with_the_portable_kernels() {
        for links in [1, 2, 3, 7] {
            let batch = seeded_batch(links, 3 * WIDTH + 5, 90 + links as u64);
            for solver in Solver::ALL {
                if !solver.fits(links) {
                    continue;
                }
                let runs: &[Option<u32>] = if solver.is_iterative() {
                    &[Some(10), None]
                } else {
                    &[None]
                };
                for &plain in runs {
                    let allowed = if plain.is_some() { 1 } else { 2 };
                    for (isa, differ) in paths_differ(&batch, solver, plain) {
                        assert!(
                            differ <= (batch.len() * allowed).div_ceil(100),
                            "{isa:?} {solver}, {links} links, {plain:?}: {differ} of {} chains differ",
                            batch.len()
                        );
                    }
                }
            }
        }
    }

    /// As above, on blocks whose arcs all have one shape (at most π, wider, none), with
    /// points that coincide: the shortcuts the kernels take for such blocks (the AVX2
    /// FABRIK pass's among them) give the portable kernels' poses too.
    #[test]
    fn instruction_sets_agree_on_blocks_with_one_shape_of_arc() {
        for links in [2, 3, 5] {
            for (k, arc) in [Some((-1.2, 1.4)), Some((-2.6, 2.6)), None]
                .into_iter()
                .enumerate()
            {
                let batch =
                    uniform_batch(links, 3 * WIDTH + 5, 40 + 3 * links as u64 + k as u64, arc);
                for solver in Solver::ALL {
                    if !solver.fits(links) || !solver.is_iterative() {
                        continue;
                    }
                    for plain in [Some(1), Some(10), Some(60), None] {
                        let allowed = if plain.is_some() { 1 } else { 2 };
                        for (isa, differ) in paths_differ(&batch, solver, plain) {
                            assert!(
                                differ <= (batch.len() * allowed).div_ceil(100),
                                "{isa:?} {solver}, {links} links, arc {arc:?}, {plain:?}: {differ} of {} chains differ",
                                batch.len()
                            );
                        }
                    }
                }
            }
        }
    }

    /// The plain Jacobian steps (transpose, pseudo-inverse, damped least squares) of every
    /// instruction set against the portable ones, with every size of step cap the kernels
    /// treat apart: up to 0.5 rad (AVX2's shorter polynomial), up to π/4, and larger (AVX2
    /// falls back on the generic step); on blocks of mixed, narrow and wide arcs, the
    /// pseudo-inverse's singular matrices among them.
    #[test]
    fn every_instruction_set_agrees_on_jacobian_steps_of_every_size() {
        let batches = [
            seeded_batch(3, 3 * WIDTH + 5, 7),
            uniform_batch(3, 3 * WIDTH + 5, 8, Some((-1.2, 1.4))),
            uniform_batch(4, 2 * WIDTH + 3, 9, Some((-2.6, 2.6))),
        ];
        for max_step in [0.2, 0.5, 0.7, 1.5] {
            let params = SolveParams {
                max_step,
                ..SolveParams::default()
            };
            for batch in &batches {
                for solver in [
                    Solver::JacobianTranspose,
                    Solver::PseudoInverse,
                    Solver::DampedLeastSquares,
                ] {
                    for plain in [1, 10, 40] {
                        for (isa, differ) in paths_differ_with(batch, solver, Some(plain), &params)
                        {
                            assert!(
                                differ <= batch.len().div_ceil(100),
                                "{isa:?} {solver}, max_step {max_step}, {plain} steps: {differ} of {} chains differ",
                                batch.len()
                            );
                        }
                    }
                }
            }
        }
    }

    /// After any number of plain CCD sweeps or Jacobian steps the slab holds rotations of
    /// unit length to rounding, though the kernels renormalise only every few iterations
    /// (and after the last), on every instruction set.
    #[test]
    fn plain_iterations_leave_unit_rotations() {
        let batch = seeded_batch(3, 2 * WIDTH + 3, 21);
        for (isa, solver) in Isa::available().flat_map(|isa| {
            [
                Solver::Ccd,
                Solver::JacobianTranspose,
                Solver::DampedLeastSquares,
            ]
            .map(|solver| (isa, solver))
        }) {
            for iterations in 1..=9 {
                let mut b = batch.clone();
                isa.iterate_slab(
                    &mut b.slab,
                    b.layout,
                    solver,
                    iterations,
                    &SolveParams::default(),
                    true,
                );
                let lay = b.layout;
                let worst = b
                    .slab
                    .chunks_exact(lay.stride())
                    .flat_map(|s| {
                        (0..lay.n).flat_map(move |j| {
                            (0..WIDTH).map(move |l| {
                                let (re, im) = (s[lay.rot_re(j)].0[l], s[lay.rot_im(j)].0[l]);
                                (f64::from(re).hypot(f64::from(im)) - 1.0).abs()
                            })
                        })
                    })
                    .fold(0.0_f64, f64::max);
                // Rounding a unit vector's two floats left up to 1.0e-7 here; three CCD
                // sweeps without a renormalisation left 1.9e-7.
                assert!(
                    worst < 1.5e-7,
                    "{isa:?} {solver}, {iterations} steps: a rotation off unit length by {worst:e}"
                );
            }
        }
    }

    /// Seeded positive floats over many binades, and the worst relative error of `f` on
    /// them against the correctly rounded `1/√x`.
    fn worst_error(f: impl Fn(F) -> F) -> f64 {
        let mut state = 0x2545_F491_4F6C_DD1D_u64;
        let mut worst = 0.0_f64;
        for _ in 0..4096 {
            let mut x = F::ZERO;
            for lane in &mut x.0 {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                // Mantissa and exponent from the state: 2⁻³⁰ to 2³⁰.
                let bits = (state >> 41) as u32 | ((97 + (state % 60) as u32) << 23);
                *lane = f32::from_bits(bits);
            }
            let got = f(x);
            for (&x, &y) in x.0.iter().zip(&got.0) {
                let want = 1.0 / f64::from(x).sqrt();
                worst = worst.max(((f64::from(y) - want) / want).abs());
            }
        }
        worst
    }

    #[test]
    fn reciprocal_square_roots_are_within_rounding() {
        assert!(worst_error(|x| Portable.rsqrt(x)) < 1.2e-7);
        #[cfg(target_arch = "x86_64")]
        {
            if let Some(simd) = Avx2::new() {
                let worst = worst_error(|x| {
                    simd.vectorize(
                        #[inline(always)]
                        || simd.rsqrt(x),
                    )
                });
                assert!(worst < 3e-7, "AVX2 estimate: worst relative error {worst}");
            }
            if let Some(simd) = Avx512::new() {
                let worst = worst_error(|x| {
                    simd.vectorize(
                        #[inline(always)]
                        || simd.rsqrt(x),
                    )
                });
                assert!(
                    worst < 3e-7,
                    "AVX-512 estimate: worst relative error {worst}"
                );
            }
        }
    }

    /// The fields a plain iteration of a block of `n` links reads or writes, in slab order.
    fn used_fields(n: usize) -> Vec<usize> {
        let lay = Layout { n };
        (0..lay.stride())
            .filter(|&f| {
                f < lay.mid_re(0) || (lay.mode(0)..lay.min(0)).contains(&f) || f >= lay.base_x()
            })
            .collect()
    }

    #[test]
    fn ahead_asks_for_each_used_line_once_spread_over_the_iterations() {
        for n in [1, 3, 6, 32] {
            let lay = Layout { n };
            let stride = lay.stride();
            // A slab of 1,000 blocks, never read: only addresses are computed.
            let start = std::ptr::null::<F>();
            let len = 1000 * stride;
            let used = used_fields(n);
            let lines: Vec<usize> = used
                .iter()
                .flat_map(|&f| (0..size_of::<F>() / 64).map(move |l| f * size_of::<F>() + 64 * l))
                .collect();
            for iterations in [0, 1, 3, 10, 100] {
                let per = Ahead::per_iteration(lay, iterations);
                let from = 7 * stride;
                let mut ahead = Ahead::new(start, len, from, lay, per, true);
                let mut asked = Vec::new();
                let calls = iterations.max(1);
                let mut per_call = Vec::new();
                for _ in 0..calls {
                    let before = asked.len();
                    ahead.next_with(|p| asked.push(p as usize - from * size_of::<F>()));
                    per_call.push(asked.len() - before);
                }
                assert_eq!(asked, lines, "n {n}, {iterations} iterations");
                // No call asks for more than its share, so none holds up its iteration.
                let share = 2 * used.len().div_ceil(calls as usize);
                assert!(per_call.iter().all(|&c| c <= share), "n {n}: {per_call:?}");
                // Nothing is left for later calls.
                ahead.next_with(|_| panic!("asked twice"));
            }
        }
    }

    #[test]
    fn ahead_asks_for_nothing_past_the_slab_or_when_off() {
        let lay = Layout { n: 3 };
        let stride = lay.stride();
        let start = std::ptr::null::<F>();
        let per = Ahead::per_iteration(lay, 1);
        let none = |mut ahead: Ahead| ahead.next_with(|_| panic!("nothing to ask for"));
        // The last block whole in the slab, and the one after it.
        let len = 1000 * stride;
        let mut asked = 0;
        Ahead::new(start, len, 999 * stride, lay, per, true).next_with(|_| asked += 1);
        assert_eq!(asked, 2 * used_fields(3).len());
        none(Ahead::new(start, len, 1000 * stride, lay, per, true));
        none(Ahead::new(start, len, 1001 * stride, lay, per, true));
        none(Ahead::new(start, len, 0, lay, per, false));
    }
}
