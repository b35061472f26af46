//! Pseudo-inverse: the minimum-norm Gauss-Newton step `Δθ = Jᵀ (JJᵀ)⁻¹ e`.
//!
//! Report section 5.2. For a planar chain `JJᵀ` is 2x2, so its inverse is written in
//! closed form and a step costs O(N). Where `JJᵀ` is singular (a straight chain, a single
//! link) the step falls back to the Jacobian transpose with Buss's step for that
//! iteration, and so it does where the Gauss-Newton step fails to reduce the error: finite
//! and deterministic, with no random jerk. Joints on a limit that the
//! error pushes outwards drop out of the step.
//!
//! ```
//! use ik::{Chain, Solver, SolveParams};
//! use glam::Vec2;
//! let mut chain = Chain::new(Vec2::ZERO, &[5.0, 10.0, 5.0, 10.0], &[0.5, 0.3, 0.2, 0.1]).unwrap();
//! let report = Solver::PseudoInverse.solve(&mut chain, Vec2::new(-10.0, 15.0), &SolveParams::default()).unwrap();
//! assert!(report.reached);
//! ```

use glam::Vec2;

use super::{Links, Scratch, SolveParams, aimed_error, apply_step, damped_step, transpose_step};
use crate::chain::end_local;

/// One pseudo-inverse update.
pub(crate) fn iterate(
    links: Links<'_>,
    angles: &mut [f32],
    target: Vec2,
    params: &SolveParams,
    scratch: &mut Scratch,
) {
    let (e, e_aim) = aimed_error(links, angles, target, scratch);
    // Near a singularity the Gauss-Newton step asks for motion the chain can hardly make
    // and, scaled down, barely helps; the transpose step always can. Both are tried and
    // the better one kept (a safeguard in the spirit of trust-region dogleg methods).
    scratch.anchor.clear();
    scratch.anchor.extend_from_slice(angles);
    let pi_ok = damped_step(e_aim, 0.0, scratch)
        && apply_step(links, angles, target, e.length(), params.max_step, scratch);
    let pi_distance = end_local(links.lengths, angles).distance(target);
    // `anchor` ends up holding the pseudo-inverse pose, `angles` the start pose again.
    for (a, p) in angles.iter_mut().zip(scratch.anchor.iter_mut()) {
        std::mem::swap(a, p);
    }
    transpose_step(e, scratch);
    let jt_ok = apply_step(links, angles, target, e.length(), params.max_step, scratch);
    let jt_distance = end_local(links.lengths, angles).distance(target);
    if pi_ok && (!jt_ok || pi_distance <= jt_distance) {
        angles.copy_from_slice(&scratch.anchor);
    }
}
