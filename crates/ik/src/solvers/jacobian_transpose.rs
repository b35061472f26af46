//! Jacobian transpose: gradient descent on `½‖target - f(θ)‖²`.
//!
//! The step is `Δθ = α Jᵀ e` (report section 5.2, after Wolovich and Elliott 1984), with
//! the step length chosen by Buss's rule (S. R. Buss, "Introduction to Inverse Kinematics
//! with Jacobian Transpose, Pseudoinverse and Damped Least Squares methods", 2004):
//! `α = ⟨e, JJᵀe⟩ / ‖JJᵀe‖²`, the `α` that minimises the linearised error. No tuned `dt`.
//! Joints on a limit that the gradient pushes outwards drop out of the step.
//!
//! Plain steepest descent zigzags when `JJᵀ` is ill-conditioned (a nearly straight or
//! tightly folded chain, tiny links beside long ones) and then needs thousands of
//! iterations. So after the first step of a cycle the step goes along the Polak-Ribière
//! conjugate direction `d = Jᵀe + β d_prev` (β clipped at zero, the cycle restarted every
//! N steps or when a step fails), with the same optimal length `α = ⟨e, Jd⟩ / ‖Jd‖²`. Each
//! step still needs only `Jᵀ`, never a matrix inverse. Steps are capped and backtracked
//! (see the driver) so the error never grows.
//!
//! ```
//! use ik::{Chain, Solver, SolveParams};
//! use glam::Vec2;
//! let mut chain = Chain::new(Vec2::ZERO, &[5.0, 10.0, 5.0, 10.0], &[0.5, 0.3, 0.2, 0.1]).unwrap();
//! let report = Solver::JacobianTranspose.solve(&mut chain, Vec2::new(10.0, 15.0), &SolveParams::default()).unwrap();
//! assert!(report.reached);
//! assert!(chain.end_effector().distance(Vec2::new(10.0, 15.0)) <= 1e-4 * chain.reach());
//! ```

use glam::Vec2;

use crate::maths::{Scalar, ratio_or_zero};

use super::{Links, Scratch, SolveParams, apply_step, jacobian};

/// One Jacobian-transpose update.
pub(crate) fn iterate(
    links: Links<'_>,
    angles: &mut [f32],
    target: Vec2,
    params: &SolveParams,
    scratch: &mut Scratch,
) {
    let e = jacobian(links, angles, target, scratch);
    // The gradient g = Jᵀe goes to `step`; the previous one is in `gradient`.
    scratch.step.clear();
    scratch
        .step
        .extend(scratch.columns.iter().map(|c| c.dot(e)));
    let fresh = scratch.gradient.len() != scratch.step.len()
        || scratch.history_steps as usize >= scratch.step.len().max(2);
    // Polak-Ribière's β, clipped at zero (which restarts along the plain gradient).
    let beta = if fresh {
        0.0
    } else {
        let (mut num, mut den) = (0.0_f32, 0.0_f32);
        for (g, old) in scratch.step.iter().zip(&scratch.gradient) {
            num += g * (g - old);
            den += old * old;
        }
        ratio_or_zero(Scalar, num, den).max(0.0)
    };
    if beta == 0.0 {
        scratch.direction.clone_from(&scratch.step);
        scratch.history_steps = 0;
    } else {
        for (d, g) in scratch.direction.iter_mut().zip(&scratch.step) {
            *d = g + beta * *d;
        }
    }
    scratch.history_steps += 1;
    std::mem::swap(&mut scratch.gradient, &mut scratch.step);
    // Buss's step length along the direction d: α = ⟨e, Jd⟩ / ‖Jd‖².
    let jd: Vec2 = scratch
        .columns
        .iter()
        .zip(&scratch.direction)
        .map(|(c, d)| *c * *d)
        .sum();
    let alpha = ratio_or_zero(Scalar, e.dot(jd), jd.length_squared());
    scratch.step.clear();
    scratch
        .step
        .extend(scratch.direction.iter().map(|d| alpha * d));
    if !apply_step(links, angles, target, e.length(), params.max_step, scratch) {
        // No progress along the conjugate direction: start over along the gradient.
        scratch.history_steps = 2;
    }
}
