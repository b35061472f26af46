//! The stick-solo sandbox. For now its command line: headless climbs (`sandbox run`) and
//! wall checks (`sandbox validate`); the egui inspector will live in this library too, so
//! tests can drive it without a window.

pub mod cli;
