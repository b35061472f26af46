//! Cyclic coordinate descent.
//!
//! Wang and Chen (1991): sweep the joints from the free end to the base, turning each so
//! that the free end points at the target as seen from that joint, clamped to its limits.
//! One iteration is one sweep; every second sweep is followed by a pattern move (below)
//! that cures CCD's slow zigzag near stretched or folded poses. Cheap, stable, and free of singularities, though it tends
//! to curl the links nearest the free end.
//!
//! ```
//! use ik::{Chain, Solver, SolveParams};
//! use glam::Vec2;
//! let mut chain = Chain::straight(Vec2::ZERO, &[2.0; 10]).unwrap();
//! let report = Solver::Ccd.solve(&mut chain, Vec2::new(3.0, 8.0), &SolveParams::default()).unwrap();
//! assert!(report.reached);
//! ```

use glam::Vec2;

use super::{Links, Scratch, jacobian};
use crate::chain::{constrain, end_local, fk_local, joint_delta};
use crate::maths::{HALVINGS, PATTERN_REACH};

/// One CCD sweep, and after every second sweep a pattern move.
pub(crate) fn iterate(links: Links<'_>, angles: &mut [f32], target: Vec2, scratch: &mut Scratch) {
    sweep(links, angles, target, scratch);
    pattern_move(links, angles, target, scratch);
}

pub(crate) fn sweep(links: Links<'_>, angles: &mut [f32], target: Vec2, scratch: &mut Scratch) {
    fk_local(links.lengths, angles, &mut scratch.positions);
    let n = links.lengths.len();
    let mut end = scratch.positions[n];
    // Turning joint i moves only what lies beyond it, so the positions of joints < i stay valid.
    for i in (0..n).rev() {
        let pivot = scratch.positions[i];
        let to_end = end - pivot;
        let to_target = target - pivot;
        if to_end.length_squared() <= f32::MIN_POSITIVE
            || to_target.length_squared() <= f32::MIN_POSITIVE
        {
            continue;
        }
        let wanted = to_end.perp_dot(to_target).atan2(to_end.dot(to_target));
        let old = angles[i];
        let new = constrain(links.limits[i], old + wanted);
        angles[i] = new;
        let turn = Vec2::from_angle(new - old);
        end = pivot + turn.rotate(to_end);
    }
}

/// Hooke and Jeeves' pattern move (1961): coordinate sweeps zigzag along narrow valleys
/// (a nearly stretched or folded chain), so every second sweep also tries a step along
/// the net change of the last two sweeps, sized by the linearised optimum (up to 100x the
/// change, halved until it helps), and keeps it
/// only if it brings the free end closer.
fn pattern_move(links: Links<'_>, angles: &mut [f32], target: Vec2, scratch: &mut Scratch) {
    let n = angles.len();
    if scratch.anchor.len() != n {
        scratch.anchor.clear();
        scratch.anchor.extend_from_slice(angles);
        scratch.history_steps = 0;
        return;
    }
    scratch.history_steps += 1;
    if scratch.history_steps < 2 {
        return;
    }
    scratch.history_steps = 0;
    let e = jacobian(links, angles, target, scratch);
    let before = e.length();
    // d = net change over two sweeps (the short way round for free joints).
    scratch.step.clear();
    for ((&a, &old), &l) in angles.iter().zip(&scratch.anchor).zip(links.limits) {
        scratch.step.push(joint_delta(l, old, a));
    }
    let jd: Vec2 = scratch
        .columns
        .iter()
        .zip(&scratch.step)
        .map(|(c, d)| *c * *d)
        .sum();
    let denom = jd.length_squared();
    if denom > f32::MIN_POSITIVE {
        let mut alpha = (e.dot(jd) / denom).clamp(0.0, PATTERN_REACH);
        scratch.saved.clear();
        scratch.saved.extend_from_slice(angles);
        let mut improved = false;
        for _ in 0..HALVINGS {
            if alpha <= 0.0 {
                break;
            }
            for ((a, (&old, &d)), &l) in angles
                .iter_mut()
                .zip(scratch.saved.iter().zip(&scratch.step))
                .zip(links.limits)
            {
                *a = constrain(l, old + alpha * d);
            }
            if end_local(links.lengths, angles).distance(target) < before {
                improved = true;
                break;
            }
            alpha *= 0.5;
        }
        if !improved {
            angles.copy_from_slice(&scratch.saved);
        }
    }
    scratch.anchor.clear();
    scratch.anchor.extend_from_slice(angles);
}
