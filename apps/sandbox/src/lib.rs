//! The stick-solo sandbox: the egui inspector over a live climbing world
//! (`cargo run --release -p sandbox`), headless climbs (`sandbox run`), wall checks
//! (`sandbox validate`) and offscreen pictures (`sandbox render`). The UI lives in this
//! library ([`app`]) so tests drive it without a window.

pub mod app;
pub mod cli;
pub mod shots;
