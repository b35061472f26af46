//! FABRIK: forward and backward reaching inverse kinematics.
//!
//! Aristidou and Lasenby, "FABRIK: A fast, iterative solver for the Inverse Kinematics
//! problem", Graphical Models 73 (2011). Each iteration drags the chain from the target
//! back to the base (backward pass), then re-lays it from the base outwards (forward
//! pass). Here the forward pass works in angles: each link's relative angle is read off
//! the dragged positions, clamped to its limits, and the next joint placed by forward
//! kinematics, so the result is always an exact, limit-respecting pose.
//!
//! ```
//! use ik::{Chain, Solver, SolveParams};
//! use glam::Vec2;
//! let mut chain = Chain::straight(Vec2::ZERO, &[1.0, 1.0, 1.0]).unwrap();
//! // Out of reach: the chain stretches towards the target and says so.
//! let report = Solver::Fabrik.solve(&mut chain, Vec2::new(0.0, 5.0), &SolveParams::default()).unwrap();
//! assert!(!report.reached);
//! assert!((report.distance - 2.0).abs() < 1e-4);
//! ```

use glam::Vec2;

use super::{Links, Scratch};
use crate::chain::{constrain, fk_local};

/// One backward and forward pass.
pub(crate) fn iterate(links: Links<'_>, angles: &mut [f32], target: Vec2, scratch: &mut Scratch) {
    let n = links.lengths.len();
    fk_local(links.lengths, angles, &mut scratch.positions);
    let p = &mut scratch.positions;
    // Backward: from the target to the base.
    p[n] = target;
    for i in (0..n).rev() {
        let d = p[i] - p[i + 1];
        let dir = d.try_normalize().unwrap_or_else(|| {
            // Coincident points: keep the link's current direction.
            let phi: f32 = angles[..=i].iter().sum();
            -Vec2::from_angle(phi)
        });
        p[i] = p[i + 1] + dir * links.lengths[i];
    }
    // Forward: from the base outwards, in angles.
    let mut pos = Vec2::ZERO;
    let mut phi = 0.0_f32;
    for i in 0..n {
        let d = p[i + 1] - pos;
        let relative = if d.length_squared() > f32::MIN_POSITIVE {
            d.y.atan2(d.x) - phi
        } else {
            angles[i]
        };
        angles[i] = constrain(links.limits[i], relative);
        phi += angles[i];
        pos += Vec2::from_angle(phi) * links.lengths[i];
    }
}
