//! The real window under a virtual X server: `sandbox --screenshot FILE --frames N`.
//!
//! Ignored by plain `cargo test` (it needs `xvfb-run` and a Vulkan or GL driver, such as
//! Mesa's); `.ci/run` runs it with `cargo test -p sandbox --test window -- --ignored`.

#![allow(clippy::unwrap_used)]

use std::path::Path;
use std::process::Command;

#[test]
#[ignore = "needs xvfb-run and Mesa; .ci/run runs it"]
fn the_window_runs_under_xvfb_and_its_screenshot_is_not_blank() {
    let wall = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/walls/four-limb.ron");
    let out = std::env::temp_dir().join(format!("stick-solo-window-{}.png", std::process::id()));
    let status = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x800x24"])
        .arg(env!("CARGO_BIN_EXE_sandbox"))
        .arg(&wall)
        .args(["--screenshot", out.to_str().unwrap(), "--frames", "30"])
        .output()
        .expect("xvfb-run is installed (apt install xvfb xauth)");
    let log = format!(
        "{}{}",
        String::from_utf8_lossy(&status.stdout),
        String::from_utf8_lossy(&status.stderr)
    );
    assert!(status.status.success(), "sandbox failed:\n{log}");
    assert!(log.contains("screenshot after"), "{log}");
    // On a software adapter the window picks its fast mode by itself.
    if log.contains("(Cpu)") {
        assert!(log.contains("fast mode"), "{log}");
    }
    let info = render::Image::load_png(&out).unwrap();
    let buf = &info.rgba;
    assert!(
        info.width >= 640 && info.height >= 400,
        "{}x{}",
        info.width,
        info.height
    );
    let px = 4;
    let mut colours: Vec<&[u8]> = buf.chunks_exact(px).collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(
        colours.len() > 2000,
        "the screenshot looks blank: {} colours",
        colours.len()
    );
    // The climber's wall is drawn (rock, not the window's clear colour) in the middle
    // of the view, left of the inspector.
    let at = |x: u32, y: u32| &buf[((y * info.width + x) as usize) * px..][..3];
    let mid = at(info.width / 3, info.height / 2);
    assert!(
        mid.iter().map(|&c| u32::from(c)).sum::<u32>() > 120,
        "the wall is dark: {mid:?}"
    );
}
