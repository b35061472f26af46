//! Climbers for stick-solo: bodies (1-link cartwheelers, N-link worms, two-arm and
//! four-limb climbers), their climb cycles, energy, slips, wind and races, and the wall
//! file format.
//!
//! Not yet written: this crate will depend on `ik` and `planner` only, and be
//! deterministic (same scenario and seed, same motion).
