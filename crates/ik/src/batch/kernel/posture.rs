//! The block form of a posture's work (see [`crate::posture`]): the comfortable branch and
//! the settle steps of `solvers::settle`, line by line over lanes, for the lanes whose
//! chain has a posture.

use super::{
    Block, Counters, Simd, aim_of, align_frame, gram_solve, load, shape, step_scale, store,
};
use crate::batch::lanes::{C, F, M, cos_sin};
use crate::batch::{Layout, PostureLayout};
use crate::maths::{AIM_AHEAD, HALVINGS};
use crate::solvers::{SETTLE_CORRECTIONS, SETTLE_DAMPING};
use crate::{SolveParams, Solver};

/// A block's postures: each joint's rest rotation and weight, each lane's preferred bend
/// (+1, -1, or 0 for none) and whether it has a posture at all.
struct Rest<const CAP: usize> {
    pose: [C; CAP],
    weight: [F; CAP],
    bend: F,
    on: M,
}

impl<const CAP: usize> Rest<CAP> {
    #[inline(always)]
    fn load<S: Simd>(simd: S, n: usize, p: &[F]) -> Self {
        let lay = PostureLayout { n };
        let mut rest = [C::new(F::ONE, F::ZERO); CAP];
        let mut weight = [F::ZERO; CAP];
        for j in 0..n.min(CAP) {
            rest[j] = C::new(p[lay.rest_re(j)], p[lay.rest_im(j)]);
            weight[j] = p[lay.weight(j)];
        }
        Self {
            pose: rest,
            weight,
            bend: p[lay.bend()],
            on: simd.gt(p[lay.on()], F::ZERO),
        }
    }

    /// The scalar `Posture::cost`: `Σ wᵢ (1 - cos(θᵢ - ρᵢ))`.
    #[inline(always)]
    fn cost(&self, n: usize, r: &[C; CAP]) -> F {
        let mut cost = F::ZERO;
        for j in 0..n {
            cost += self.weight[j] * (F::ONE - r[j].dot(self.pose[j]));
        }
        cost
    }

    /// The scalar `Posture::bends_as_preferred`: the sines of the joints after the first
    /// sum to the bend's sign.
    #[inline(always)]
    fn bends_as_preferred<S: Simd>(&self, simd: S, n: usize, r: &[C; CAP]) -> M {
        let mut folded = F::ZERO;
        for rj in r.iter().take(n).skip(1) {
            folded += rj.im;
        }
        let none = simd.eq(self.bend, F::ZERO);
        let short = if n < 2 { M::TRUE } else { M::FALSE };
        none.or(short)
            .or(simd.gt(self.bend, F::ZERO).and(simd.ge(folded, F::ZERO)))
            .or(simd.lt(self.bend, F::ZERO).and(simd.le(folded, F::ZERO)))
    }
}

/// The comfortable branch and (for an iterative `solver`) the settle steps on every block
/// of `slab` whose postures in `postures` say so, on `simd`.
pub(crate) fn settle<S: Simd>(
    simd: S,
    slab: &mut [F],
    postures: &[F],
    layout: Layout,
    solver: Solver,
    params: &SolveParams,
) {
    simd.vectorize(
        #[inline(always)]
        || {
            align_frame();
            let pstride = PostureLayout { n: layout.n }.stride();
            for (block, p) in slab
                .chunks_exact_mut(layout.stride())
                .zip(postures.chunks_exact(pstride))
            {
                // Limbs' counts get their own copy, the others share one (each copy
                // costs build time; a posture's steps are not the fast path).
                match layout.n {
                    2 => settle_block::<S, 2>(simd, 2, block, p, solver, params),
                    3 => settle_block::<S, 3>(simd, 3, block, p, solver, params),
                    n => settle_block::<S, 32>(simd, n, block, p, solver, params),
                }
            }
        },
    );
}

#[inline(always)]
fn settle_block<S: Simd, const CAP: usize>(
    simd: S,
    n: usize,
    s: &mut [F],
    p: &[F],
    solver: Solver,
    params: &SolveParams,
) {
    let rest = Rest::<CAP>::load(simd, n, p);
    if !rest.on.any() {
        return;
    }
    let (mut r, target, arcs) = load::<CAP>(n, s);
    let b = Block::<S, CAP>::new(simd, n, &*s, arcs);
    let n = b.links();
    branch(&b, &rest, &mut r);
    let settles = solver != Solver::ClosedForm;
    if settles {
        steps(&b, &rest, &mut r, target, params);
    }
    // The counters as the solve left them, the settle steps added.
    let (_, lay) = shape::<CAP>(n);
    let mut counters = Counters::default();
    for (field, out) in [
        (lay.iterations(), &mut counters.iterations),
        (lay.restarts(), &mut counters.restarts),
        (lay.stalls(), &mut counters.stalls),
    ] {
        for (o, v) in out.iter_mut().zip(s[field].0) {
            *o = v.to_bits();
        }
    }
    if settles {
        for (lane, it) in counters.iterations.iter_mut().enumerate() {
            if rest.on.get(lane) {
                *it += params.settle_iterations;
            }
        }
    }
    // Lanes without a posture are stored as they were.
    store(simd, n, s, &r, target, params, &counters);
}

/// The scalar `take_comfortable_branch`: the mirror of the pose across the line from the
/// base to the free end, where it lies inside the limits and the posture prefers it.
#[inline(always)]
fn branch<S: Simd, const CAP: usize>(b: &Block<'_, S, CAP>, rest: &Rest<CAP>, r: &mut [C; CAP]) {
    let simd = b.simd;
    let n = b.links();
    if n < 2 {
        return;
    }
    let end = b.end(r);
    let len_sq = end.norm_sq();
    let len = len_sq.sqrt();
    let away = simd.gt(len, F::splat(1e-6) * b.reach());
    // The mirror: the first joint reflected across the end's heading h (h² r̄₀), the
    // others turned the other way.
    let h = C::new(end.re.div(len), end.im.div(len));
    let mut mirrored = *r;
    mirrored[0] = h.mul(h).mul(r[0].conj());
    for j in 1..n {
        mirrored[j] = r[j].conj();
    }
    let mut inside = rest.on.and(away);
    for j in 0..n {
        inside = inside.and(b.contains(j, mirrored[j]));
    }
    if !inside.any() {
        return;
    }
    let bend_now = rest.bends_as_preferred(simd, n, r);
    let bend_mirror = rest.bends_as_preferred(simd, n, &mirrored);
    let cheaper = simd.lt(rest.cost(n, &mirrored), rest.cost(n, r));
    let better = bend_mirror.and(bend_now.not()).or(bend_mirror
        .and(bend_now)
        .or(bend_mirror.or(bend_now).not())
        .and(cheaper));
    let take = inside.and(better);
    for j in 0..n {
        r[j] = simd.select_c(take, b.clamp(j, mirrored[j]), r[j]);
    }
}

/// The scalar settle steps (see `solvers::settle`), for the lanes with a posture: a kernel
/// of its own, whose halvings each call [`trial`] out of line (inlined, the nested loops
/// over iterations, halvings and corrections made one function too large to compile in
/// reasonable time).
fn steps<S: Simd, const CAP: usize>(
    b: &Block<'_, S, CAP>,
    rest: &Rest<CAP>,
    r: &mut [C; CAP],
    target: C,
    params: &SolveParams,
) {
    b.simd.vectorize(
        #[inline(always)]
        || {
            let simd = b.simd;
            align_frame();
            let n = b.links();
            let reach = b.reach();
            let (aim, _) = aim_of(b, Solver::DampedLeastSquares, target);
            let mu = F::splat(SETTLE_DAMPING) * reach;
            let k = Settle {
                aim,
                mu_sq: mu * mu,
                cap: F::splat(AIM_AHEAD) * reach,
                max_step: F::splat(params.max_step),
            };
            let floor = F::splat(0.5 * params.tolerance) * reach;
            let mut active = rest.on;
            for _ in 0..params.settle_iterations {
                if !active.any() {
                    break;
                }
                let mut cols = [C::new(F::ZERO, F::ZERO); CAP];
                let mut dots = [F::ZERO; CAP];
                let (e, _) = b.jacobian(r, aim, &mut cols, &mut dots);
                let error = e.norm_sq().sqrt();
                // The null-space move z - J⁺(Jz).
                let mut jz = C::new(F::ZERO, F::ZERO);
                let mut dir = [F::ZERO; CAP];
                for j in 0..n {
                    // sin(ρ - θ) = r × ρ.
                    dir[j] = rest.weight[j] * r[j].cross(rest.pose[j]);
                    jz = cols[j].scale_add(dir[j], jz);
                }
                let (w, regular) = gram_solve(simd, &cols, n, k.mu_sq, jz);
                active = active.and(regular);
                let mut largest = F::ZERO;
                for j in 0..n {
                    dir[j] = dir[j] - cols[j].dot(w);
                    largest = largest.max(dir[j].abs());
                }
                active = active.and(simd.ge(largest, F::splat(1e-6)));
                if !active.any() {
                    break;
                }
                let mut scale = step_scale(simd, &dir, n, k.max_step);
                let bound = error.max(floor);
                let bound_sq = bound * bound;
                let mut pending = active;
                let mut kept = M::FALSE;
                for _ in 0..HALVINGS {
                    if !pending.any() {
                        break;
                    }
                    let (trial, end) = trial(b, &k, r, &dir, scale, pending);
                    let near = pending.and(simd.lt(end.sub(aim).norm_sq(), bound_sq));
                    for j in 0..n {
                        r[j] = simd.select_c(near, trial[j], r[j]);
                    }
                    kept = kept.or(near);
                    pending = pending.and(near.not());
                    scale = scale * F::splat(0.5);
                }
                active = active.and(kept);
            }
        },
    );
}

/// What every settle step of a block shares.
struct Settle {
    aim: C,
    mu_sq: F,
    /// How far ahead a correction aims, at most ([`AIM_AHEAD`] of the reach).
    cap: F,
    max_step: F,
}

/// One try of a settle step: the null-space move `dir` scaled by `scale`, then
/// [`SETTLE_CORRECTIONS`] Gauss-Newton steps back towards the aim, for the lanes in
/// `pending`. Returns the pose and its free end.
fn trial<S: Simd, const CAP: usize>(
    b: &Block<'_, S, CAP>,
    k: &Settle,
    r: &[C; CAP],
    dir: &[F; CAP],
    scale: F,
    pending: M,
) -> ([C; CAP], C) {
    b.simd.vectorize(
        #[inline(always)]
        || {
            let simd = b.simd;
            align_frame();
            let n = b.links();
            let mut trial = *r;
            for j in 0..n {
                trial[j] = b.clamp(j, r[j].mul(cos_sin(dir[j] * scale)).renormalize());
            }
            let mut cols = [C::new(F::ZERO, F::ZERO); CAP];
            let mut dots = [F::ZERO; CAP];
            let mut correcting = pending;
            for _ in 0..SETTLE_CORRECTIONS {
                let (e, _) = b.jacobian(&trial, k.aim, &mut cols, &mut dots);
                let len_sq = e.norm_sq();
                let e_aim = simd.select_c(
                    simd.gt(len_sq, k.cap * k.cap),
                    e.scale(k.cap.div(len_sq.sqrt())),
                    e,
                );
                let (w, regular) = gram_solve(simd, &cols, n, k.mu_sq, e_aim);
                correcting = correcting.and(regular);
                let mut step = [F::ZERO; CAP];
                for j in 0..n {
                    step[j] = cols[j].dot(w);
                }
                let scale = step_scale(simd, &step, n, k.max_step);
                for j in 0..n {
                    let turned = b.clamp(j, trial[j].mul(cos_sin(step[j] * scale)).renormalize());
                    trial[j] = simd.select_c(correcting, turned, trial[j]);
                }
            }
            let end = b.end(&trial);
            (trial, end)
        },
    )
}
