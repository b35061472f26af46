//! The stick-solo sandbox: an eframe/egui app whose UI lives in this library so tests can
//! drive it, with a thin `main.rs` and a headless command line.
//!
//! Not yet written.
