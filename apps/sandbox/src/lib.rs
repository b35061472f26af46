//! The stick-solo sandbox: headless climbs (`sandbox run`), wall checks
//! (`sandbox validate`) and offscreen pictures of a climb (`sandbox render`); the egui
//! inspector will live in this library too, so tests can drive it without a window.

pub mod cli;
pub mod shots;
