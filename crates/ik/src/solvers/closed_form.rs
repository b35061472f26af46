//! The closed-form solution of a two-link chain (report section 5.1).
//!
//! With `l² = x² + y²`,
//!
//! ```text
//! θ₁ = atan2(y, x) ∓ acos((l² + l₁² - l₂²) / (2 l₁ l))
//! θ₂ = atan2(y - l₁ sin θ₁, x - l₁ cos θ₁) - θ₁
//! ```
//!
//! where `-` gives the [`Elbow::Positive`] bend and `+` the negative one. The report's
//! version returned NaN whenever the target was out of reach (the acos argument leaves
//! `[-1, 1]`) and froze its agent; here the argument is clamped, which gives the pose
//! closest to the target: stretched towards it when too far, folded when too near. When
//! the target sits on the base (`l = 0`, reachable only with `l₁ = l₂`) the direction is
//! undefined; the first link keeps its current direction instead of a random jerk.
//!
//! With joint limits the preferred bend is used when it fits, else the other; when neither
//! fits, damped least squares refines from the clamped pose. The preferred bend is
//! [`SolveParams::elbow`], or for a chain with a [`Posture`](crate::Posture) its own bend,
//! or the bend nearer its rest pose.
//!
//! ```
//! use ik::{Chain, Elbow, Solver, SolveParams};
//! use glam::Vec2;
//! let target = Vec2::new(10.0, 8.0);
//! for elbow in [Elbow::Positive, Elbow::Negative] {
//!     let mut chain = Chain::straight(Vec2::ZERO, &[15.0, 5.0]).unwrap();
//!     let params = SolveParams { elbow, ..Default::default() };
//!     let report = Solver::ClosedForm.solve(&mut chain, target, &params).unwrap();
//!     assert!(report.reached && report.distance < 1e-5);
//!     assert_eq!(chain.angles()[1] > 0.0, elbow == Elbow::Positive);
//! }
//! ```

use glam::Vec2;

use super::{Elbow, Links, SolveParams, SolveReport, drive};
use crate::IkError;
use crate::chain::{end_local, wrap_angle};

/// The two-link pose for `target` (relative to the base) with the given bend, or the pose
/// closest to it when out of reach. `current_first` is the first link's current angle,
/// used when the target sits on the base.
#[must_use]
pub fn two_link_angles(
    l1: f32,
    l2: f32,
    target: Vec2,
    elbow: Elbow,
    current_first: f32,
) -> [f32; 2] {
    let l = target.length();
    if l <= 1e-6 * (l1 + l2) {
        // Direction undefined: keep the first link, fold the second back.
        let bend = if elbow == Elbow::Positive {
            std::f32::consts::PI
        } else {
            -std::f32::consts::PI
        };
        return [wrap_angle(current_first), wrap_angle(bend)];
    }
    let cos_inner = ((l * l + l1 * l1 - l2 * l2) / (2.0 * l1 * l)).clamp(-1.0, 1.0);
    let inner = cos_inner.acos();
    let heading = target.y.atan2(target.x);
    let theta1 = match elbow {
        Elbow::Positive => heading - inner,
        Elbow::Negative => heading + inner,
    };
    let elbow_point = l1 * Vec2::from_angle(theta1);
    let d = target - elbow_point;
    let mut theta2 = wrap_angle(d.y.atan2(d.x) - theta1);
    // Folded exactly back: pick the sign that matches the requested bend.
    if (theta2.abs() - std::f32::consts::PI).abs() < 1e-6 {
        theta2 = if elbow == Elbow::Positive {
            theta2.abs()
        } else {
            -theta2.abs()
        };
    }
    [wrap_angle(theta1), theta2]
}

/// The bend to try first: the posture's preferred bend, or without one the bend whose pose
/// (inside the limits) costs it less, or without a posture `elbow`.
pub(crate) fn preferred_elbow(links: Links<'_>, target: Vec2, elbow: Elbow, first: f32) -> Elbow {
    let Some(posture) = links.posture else {
        return elbow;
    };
    if let Some(bend) = posture.bend() {
        return bend;
    }
    let (l1, l2) = (links.lengths[0], links.lengths[1]);
    let cost = |e: Elbow| {
        let pose = two_link_angles(l1, l2, target, e, first);
        let limited = [0, 1].map(|j| crate::chain::constrain(links.limits[j], pose[j]));
        posture.cost(&limited)
    };
    if cost(Elbow::Negative) < cost(Elbow::Positive) {
        Elbow::Negative
    } else {
        Elbow::Positive
    }
}

pub(crate) fn solve(
    links: Links<'_>,
    angles: &mut [f32],
    target: Vec2,
    params: &SolveParams,
) -> Result<SolveReport, IkError> {
    if links.lengths.len() != 2 {
        return Err(IkError::ClosedFormNeedsTwoLinks {
            links: links.lengths.len(),
        });
    }
    let (l1, l2) = (links.lengths[0], links.lengths[1]);
    let fits = |pose: &[f32; 2]| {
        pose.iter()
            .zip(links.limits)
            .all(|(&a, l)| l.is_none_or(|limit| limit.contains(a)))
    };
    let elbow = preferred_elbow(links, target, params.elbow, angles[0]);
    let preferred = two_link_angles(l1, l2, target, elbow, angles[0]);
    let other = two_link_angles(l1, l2, target, elbow.flipped(), angles[0]);
    let tolerance = params.tolerance * (l1 + l2);
    if let Some(pose) = [preferred, other].into_iter().find(fits) {
        for ((a, p), &l) in angles.iter_mut().zip(pose).zip(links.limits) {
            *a = crate::chain::constrain(l, p);
        }
        let end = end_local(links.lengths, angles);
        let distance = end.distance(target);
        return Ok(SolveReport {
            iterations: 1,
            restarts: 0,
            stalls: 0,
            distance,
            reached: distance <= tolerance,
            end,
        });
    }
    // Neither bend fits the limits: refine from the clamped preferred pose.
    for ((a, p), &l) in angles.iter_mut().zip(preferred).zip(links.limits) {
        *a = crate::chain::constrain(l, p);
    }
    let mut report = drive(
        super::Solver::DampedLeastSquares,
        links,
        angles,
        target,
        params,
    );
    report.iterations += 1;
    Ok(report)
}
