//! A chain's preferred pose: where the solvers settle when the target leaves a choice.
//!
//! A chain of more than two links reaches most targets in infinitely many poses, and a
//! two-link chain in two (its elbow bent either way). Without a preference a solver
//! returns whichever pose it happens to converge to from where it starts, which for a limb
//! means an elbow that flips through the body or a knee that points inwards. A
//! [`Posture`] carried by the [`Chain`](crate::Chain) says what a comfortable pose is:
//!
//! - a **rest pose**, one angle per joint, and how strongly each joint is drawn to it
//!   (its weight, from 0 for "any angle" to 1);
//! - optionally a **preferred bend** ([`Elbow`]): the way the joints after the first
//!   should fold.
//!
//! Its [cost](Posture::cost) is `Σ wᵢ (1 - cos(θᵢ - ρᵢ))`: zero at the rest pose, growing
//! with each joint's turn away from it, and the same for a joint a whole turn round.
//!
//! How each solver honours it ([`Solver::solve`](crate::Solver::solve)):
//!
//! - the **closed form** picks its elbow by the preferred bend, or, without one, the bend
//!   of lower cost (instead of [`SolveParams::elbow`](crate::SolveParams::elbow));
//! - every **iterative** solver starts from the rest pose instead of the chain's current
//!   pose (so the answer depends on the target alone, not on the way there), and after it
//!   converges, settles for [`SolveParams::settle_iterations`](crate::SolveParams) steps:
//!   each step `Δθ = J⁺e + (I - J⁺J) z`, with `zᵢ = wᵢ sin(ρᵢ - θᵢ)` and `J⁺` the damped
//!   pseudo-inverse, draws the joints towards the rest pose in the null space of the free
//!   end's Jacobian while it holds the free end on the target (a step that would take the
//!   end farther away than it was, or than half the tolerance, is halved or dropped).
//!
//! [`Solver::iterate`](crate::Solver::iterate) runs its plain iterations from the current
//! pose (a per-frame budget carries on from the last frame) and then the settle steps.
//! [`ChainBatch`](crate::batch::ChainBatch) does all of this for many chains at once.
//!
//! ```
//! use ik::{Chain, Elbow, Posture, SolveParams, Solver};
//! use glam::Vec2;
//!
//! // An arm whose elbow should point down and out to the right.
//! let rest = Posture::new(&[0.6, -1.2, 0.4])?.with_bend(Elbow::Negative);
//! let mut arm = Chain::straight(Vec2::ZERO, &[1.0, 1.0, 0.5])?.with_posture(rest)?;
//! let target = Vec2::new(1.5, 0.5);
//! let report = Solver::DampedLeastSquares.solve(&mut arm, target, &SolveParams::default())?;
//! assert!(report.reached);
//! assert!(arm.angles()[1] < 0.0, "bent the preferred way");
//!
//! // The closed form takes the preferred bend too.
//! let mut two = Chain::straight(Vec2::ZERO, &[1.0, 1.0])?
//!     .with_posture(Posture::new(&[0.0, 0.0])?.with_bend(Elbow::Negative))?;
//! Solver::ClosedForm.solve(&mut two, Vec2::new(1.0, 1.0), &SolveParams::default())?;
//! assert!(two.angles()[1] < 0.0);
//! # Ok::<(), ik::IkError>(())
//! ```

use std::f32::consts::PI;

use crate::{Elbow, IkError};

/// A chain's rest pose, the weight of each joint's pull towards it, and an optional
/// preferred bend (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Posture {
    rest: Vec<f32>,
    weights: Vec<f32>,
    bend: Option<Elbow>,
}

impl Posture {
    /// A posture whose rest pose is `rest` (relative joint angles, as
    /// [`Chain::angles`](crate::Chain::angles)), every joint of weight 1, with no
    /// preferred bend.
    ///
    /// # Errors
    /// [`IkError::EmptyChain`] for no angles, [`IkError::NonFiniteAngle`] for a NaN or
    /// infinite one.
    ///
    /// ```
    /// use ik::{IkError, Posture};
    /// let p = Posture::new(&[0.5, -1.0])?;
    /// assert_eq!(p.rest(), &[0.5, -1.0]);
    /// assert_eq!(p.weights(), &[1.0, 1.0]);
    /// assert!(matches!(
    ///     Posture::new(&[0.0, f32::NAN]),
    ///     Err(IkError::NonFiniteAngle { index: 1, .. })
    /// ));
    /// # Ok::<(), IkError>(())
    /// ```
    pub fn new(rest: &[f32]) -> Result<Self, IkError> {
        if rest.is_empty() {
            return Err(IkError::EmptyChain);
        }
        if let Some((index, &angle)) = rest.iter().enumerate().find(|(_, a)| !a.is_finite()) {
            return Err(IkError::NonFiniteAngle { index, angle });
        }
        Ok(Self {
            rest: rest
                .iter()
                .map(|&a| {
                    // Angles already in range are kept bit for bit.
                    if a > -PI && a <= PI {
                        a
                    } else {
                        crate::wrap_angle(a)
                    }
                })
                .collect(),
            weights: vec![1.0; rest.len()],
            bend: None,
        })
    }

    /// The same posture with these joint weights, one per joint, each in `[0, 1]`: how
    /// strongly a settle step draws the joint back to its rest angle (0: not at all).
    ///
    /// # Errors
    /// [`IkError::CountMismatch`] for a wrong count, [`IkError::InvalidParameter`] for a
    /// weight outside `[0, 1]` or NaN.
    ///
    /// ```
    /// use ik::Posture;
    /// let p = Posture::new(&[0.0, 1.0])?.with_weights(&[0.0, 0.5])?;
    /// assert_eq!(p.weights(), &[0.0, 0.5]);
    /// assert!(Posture::new(&[0.0])?.with_weights(&[2.0]).is_err());
    /// # Ok::<(), ik::IkError>(())
    /// ```
    pub fn with_weights(mut self, weights: &[f32]) -> Result<Self, IkError> {
        if weights.len() != self.rest.len() {
            return Err(IkError::CountMismatch {
                what: "posture weights",
                expected: self.rest.len(),
                found: weights.len(),
            });
        }
        if let Some(&value) = weights.iter().find(|w| !(0.0..=1.0).contains(*w)) {
            return Err(IkError::InvalidParameter {
                name: "posture weight",
                value,
                expected: "in [0, 1]",
            });
        }
        self.weights = weights.to_vec();
        Ok(self)
    }

    /// The same posture preferring the joints after the first to fold `bend` (see the
    /// [module docs](self)).
    #[must_use]
    pub fn with_bend(mut self, bend: Elbow) -> Self {
        self.bend = Some(bend);
        self
    }

    /// The rest pose, wrapped into `(-π, π]`.
    #[must_use]
    pub fn rest(&self) -> &[f32] {
        &self.rest
    }

    /// Each joint's weight.
    #[must_use]
    pub fn weights(&self) -> &[f32] {
        &self.weights
    }

    /// The preferred bend, if any.
    #[must_use]
    pub fn bend(&self) -> Option<Elbow> {
        self.bend
    }

    /// Joints, one per link of the chain it fits.
    #[must_use]
    pub fn len(&self) -> usize {
        self.rest.len()
    }

    /// Never true: a posture has at least one joint (for clippy's `len` rule).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.rest.is_empty()
    }

    /// How far `angles` are from the rest pose: `Σ wᵢ (1 - cos(θᵢ - ρᵢ))`, zero at rest.
    ///
    /// ```
    /// use ik::Posture;
    /// let p = Posture::new(&[0.0, 1.0])?;
    /// assert_eq!(p.cost(&[0.0, 1.0]), 0.0);
    /// assert!(p.cost(&[0.0, -1.0]) > p.cost(&[0.0, 0.5]));
    /// # Ok::<(), ik::IkError>(())
    /// ```
    #[must_use]
    pub fn cost(&self, angles: &[f32]) -> f32 {
        self.rest
            .iter()
            .zip(&self.weights)
            .zip(angles)
            .map(|((&r, &w), &a)| w * (1.0 - (a - r).cos()))
            .sum()
    }

    /// Whether `angles` fold the preferred way: the sines of the joints after the first
    /// sum to the bend's sign, or zero (always true without a preferred bend, or for one
    /// link).
    ///
    /// ```
    /// use ik::{Elbow, Posture};
    /// let p = Posture::new(&[0.0; 3])?.with_bend(Elbow::Negative);
    /// assert!(p.bends_as_preferred(&[2.0, -0.5, -0.2]));
    /// assert!(!p.bends_as_preferred(&[2.0, 0.5, -0.2]));
    /// # Ok::<(), ik::IkError>(())
    /// ```
    #[must_use]
    pub fn bends_as_preferred(&self, angles: &[f32]) -> bool {
        let folded: f32 = angles.iter().skip(1).map(|a| a.sin()).sum();
        match self.bend {
            None => true,
            Some(_) if angles.len() < 2 => true,
            Some(Elbow::Positive) => folded >= 0.0,
            Some(Elbow::Negative) => folded <= 0.0,
        }
    }
}
