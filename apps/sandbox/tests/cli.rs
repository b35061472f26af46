//! The `sandbox` command line, run as a user would.

// The helpers below unwrap like the tests they serve: a failure is a test failure.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::Command;

fn wall(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/walls")
        .join(name)
}

fn sandbox(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_sandbox"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("stick-solo-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn run_prints_a_json_summary_and_exits_0_when_all_finish() {
    let w = wall("race.ron");
    let (code, out, _) = sandbox(&["run", w.to_str().unwrap(), "--seed", "2", "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["scenario"], "race");
    assert_eq!(v["seed"], 2);
    assert_eq!(v["finished"], true);
    assert!(v["sim_seconds"].as_f64().unwrap() > 0.0);
    assert!(v["winner"].is_string());
    let agents = v["agents"].as_array().unwrap();
    assert_eq!(agents.len(), 2);
    for a in agents {
        for field in [
            "name",
            "body",
            "solver",
            "reached_finish",
            "finish_seconds",
            "moves",
            "slips",
            "replans",
            "rests",
            "stalls",
            "min_energy",
            "path_length",
            "relaxed_hops",
            "cross_throughs",
            "climbed_back",
        ] {
            assert!(!a[field].is_null(), "missing {field}");
        }
        assert_eq!(a["body"], "four_limb");
        // How human the climb looked: fractions of ticks, the largest step of a joint.
        let pose = &a["pose"];
        assert!(pose["ticks"].as_u64().unwrap() > 100, "{pose}");
        for field in [
            "crossing",
            "cross_through",
            "bent_inwards",
            "hands_together",
            "foot_above_hips",
        ] {
            let f = pose[field].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&f), "{field}: {f}");
        }
        assert!(pose["bent_inwards"].as_f64().unwrap() <= 0.05, "{pose}");
        assert!(pose["max_joint_step"].as_f64().unwrap() <= 3.0, "{pose}");
        assert_eq!(pose["jumps"], 0, "{pose}");
        assert!(pose["rms_jerk"].as_f64().unwrap() > 0.0, "{pose}");
    }
}

#[test]
fn serial_bodies_have_no_pose_figures() {
    let w = wall("worm.ron");
    let (code, out, err) = sandbox(&["run", w.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert!(v["agents"][0]["pose"].is_null(), "{v}");
}

#[test]
fn run_exits_1_when_time_runs_out_and_prints_a_table() {
    let w = wall("four-limb.ron");
    let (code, out, _) = sandbox(&["run", w.to_str().unwrap(), "--max-seconds", "2"]);
    assert_eq!(code, 1);
    assert!(
        out.contains("climber") && out.contains("four_limb") && out.contains("jacobian_transpose")
    );
}

#[test]
fn traces_of_two_runs_are_identical() {
    let w = wall("slippery.ron");
    let (a, b) = (scratch("a.trace"), scratch("b.trace"));
    for t in [&a, &b] {
        let (code, _, _) = sandbox(&[
            "run",
            w.to_str().unwrap(),
            "--max-seconds",
            "10",
            "--trace",
            t.to_str().unwrap(),
        ]);
        assert_eq!(code, 1);
    }
    let (ta, tb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert!(ta.len() > 1000);
    assert_eq!(ta, tb);
}

#[test]
fn bad_input_exits_2_with_a_message() {
    let broken = scratch("broken.ron");
    std::fs::write(&broken, "(version: 1, name: \"x\",\n  bounds: oops)").unwrap();
    let (code, out, err) = sandbox(&["run", broken.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(out.is_empty());
    assert!(err.contains("broken.ron:2:"), "{err}");
    let (code, _, err) = sandbox(&["validate", broken.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("broken.ron:2:"), "{err}");
    assert_eq!(
        err.matches("broken.ron").count(),
        1,
        "the file named once: {err}"
    );
    let (code, _, err) = sandbox(&["validate", "/no/such/wall.ron"]);
    assert_eq!(code, 2);
    assert_eq!(err.matches("/no/such/wall.ron").count(), 1, "{err}");
    let (code, _, err) = sandbox(&["run", "/no/such/wall.ron"]);
    assert_eq!(code, 2);
    assert!(err.contains("/no/such/wall.ron"), "{err}");
    let (code, _, err) = sandbox(&["run"]);
    assert_eq!(code, 2);
    assert!(err.contains("usage"));
    let (code, _, err) = sandbox(&["run", "x.ron", "--seed", "many"]);
    assert_eq!(code, 2);
    assert!(err.contains("--seed"));
    let (code, _, err) = sandbox(&["fly"]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown command `fly`"));
}

#[test]
fn validate_accepts_every_shipped_wall() {
    for entry in std::fs::read_dir(wall("")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "ron") {
            let (code, out, err) = sandbox(&["validate", path.to_str().unwrap()]);
            assert_eq!(code, 0, "{}: {err}", path.display());
            assert!(out.contains(": ok ("));
        }
    }
}

fn decode_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let image = render::Image::load_png(path).unwrap();
    (image.width, image.height, image.rgba)
}

#[test]
fn render_writes_a_png_of_the_scene() {
    let w = wall("four-limb.ron");
    let out = scratch("four-limb.png");
    let (code, stdout, stderr) = sandbox(&[
        "render",
        w.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--at",
        "3",
        "--size",
        "320x200",
        "--roadmap",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("1 image of 320x200"), "{stdout}");
    let (width, height, rgba) = decode_png(&out);
    assert_eq!((width, height), (320, 200));
    // Not blank: many distinct colours.
    let mut colours: Vec<&[u8]> = rgba.chunks_exact(4).collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(colours.len() > 1000, "only {} colours", colours.len());
}

#[test]
fn render_writes_frames_and_a_gif() {
    let w = wall("cartwheel-1link.ron");
    let dir = scratch("frames");
    let (code, _, stderr) = sandbox(&[
        "render",
        w.to_str().unwrap(),
        "--frames",
        dir.to_str().unwrap(),
        "--fps",
        "10",
        "--seconds",
        "0.45",
        "--size",
        "160x100",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "frame-00000.png",
            "frame-00001.png",
            "frame-00002.png",
            "frame-00003.png",
            "frame-00004.png"
        ]
    );
    assert_ne!(
        decode_png(&dir.join(&names[0])).2,
        decode_png(&dir.join(&names[4])).2,
        "the climb moves"
    );

    let gif = scratch("climb.gif");
    let (code, stdout, stderr) = sandbox(&[
        "render",
        w.to_str().unwrap(),
        "--gif",
        gif.to_str().unwrap(),
        "--fps",
        "10",
        "--seconds",
        "0.25",
        "--size",
        "160x100",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("3 images"), "{stdout}");
    let bytes = std::fs::read(&gif).unwrap();
    assert_eq!(&bytes[..6], b"GIF89a");
}

#[test]
fn render_refuses_bad_options_with_a_message() {
    let w = wall("default.ron");
    let w = w.to_str().unwrap();
    for (args, says) in [
        (vec!["render", w], "needs `--out FILE.png`"),
        (
            vec!["render", w, "--out", "a.png", "--size", "0x10"],
            "each side must be 1 to",
        ),
        (
            vec!["render", w, "--out", "a.png", "--size", "big"],
            "WIDTHxHEIGHT",
        ),
        (
            vec!["render", w, "--out", "a.png", "--gif", "b.gif"],
            "give one of",
        ),
        (
            vec!["render", w, "--out", "a.png", "--at", "NaN"],
            "`--at` must be",
        ),
        (
            vec!["render", w, "--out", "a.png", "--fps", "0"],
            "`--fps` must be",
        ),
    ] {
        let (code, _, stderr) = sandbox(&args);
        assert_eq!(code, 2, "{args:?}");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
    }
    let missing = scratch("no-such-wall.ron");
    let (code, _, stderr) = sandbox(&["render", missing.to_str().unwrap(), "--out", "a.png"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("no-such-wall.ron"), "{stderr}");
    let models = scratch("empty-models");
    std::fs::create_dir_all(&models).unwrap();
    let (code, _, stderr) = sandbox(&[
        "render",
        w,
        "--out",
        scratch("x.png").to_str().unwrap(),
        "--models",
        models.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(stderr.contains("hold.glb"), "{stderr}");
}

#[test]
fn generate_writes_a_wall_that_validates_and_climbs() {
    let out = scratch("generated-maze-left.ron");
    let (code, _, err) = sandbox(&[
        "generate",
        "--kind",
        "maze",
        "--direction",
        "left",
        "--seed",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("//"), "the file names how it was made");
    assert!(text.contains("maze"), "{text}");
    let (code, _, err) = sandbox(&["validate", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let (code, json, err) = sandbox(&["run", out.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(json.trim()).unwrap();
    assert_eq!(v["finished"], true);
    let (code, _, err) = sandbox(&["generate", "--kind", "cave", "--direction", "up"]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown wall kind `cave`"), "{err}");
}

#[test]
fn suite_climbs_walls_from_the_first_one_asked_for() {
    let (code, out, err) = sandbox(&[
        "suite", "--walls", "2", "--first", "200", "--seeds", "1", "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let bodies = v["bodies"].as_object().unwrap();
    assert_eq!(bodies.len(), 6, "{v}");
    for (name, b) in bodies {
        assert_eq!(b["all"]["climbs"], 2, "{name}");
        // Bodies with arms carry their pose figures; serial bodies none.
        let pose = &b["pose"];
        if name == "two-arm" || name == "four-limb" {
            assert_eq!(pose["climbs"], 2, "{name}: {pose}");
            let worst = pose["crossing"]["worst"].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&worst), "{name}: {pose}");
            assert!(pose["max_joint_step"]["worst"].as_f64().unwrap() <= 3.0);
        } else {
            assert!(pose.is_null(), "{name}: {pose}");
        }
    }
    let (code, _, err) = sandbox(&["suite", "--first", "x"]);
    assert_eq!(code, 2);
    assert!(err.contains("--first"), "{err}");
}

#[test]
fn render_at_the_latest_time_stops_a_second_after_the_climb_is_over() {
    let w = wall("closed-form-2link.ron");
    let out = scratch("far.png");
    let (code, stdout, stderr) = sandbox(&[
        "render",
        w.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--at",
        "86400",
        "--size",
        "64x40",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let up_to: f32 = stdout
        .split("up to ")
        .nth(1)
        .and_then(|s| s.split(" s").next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("{stdout}"));
    let (_, json, _) = sandbox(&["run", w.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_str(json.trim()).unwrap();
    let over = v["sim_seconds"].as_f64().unwrap() as f32;
    assert!(
        (up_to - over - 1.0).abs() < 0.05,
        "rendered up to {up_to} s, the climb was over at {over} s"
    );
}

#[test]
fn a_trace_that_cannot_be_created_fails_before_the_first_tick() {
    let options = sandbox::cli::RunOptions {
        wall: wall("slippery.ron"),
        seed: 1,
        max_seconds: 600.0,
        json: false,
        trace: Some(PathBuf::from("/nonexistent/dir/x.trace")),
    };
    let mut ticked = false;
    let err = sandbox::cli::simulate(&options, |_| ticked = true).unwrap_err();
    assert!(!ticked, "it simulated before failing");
    assert!(
        err.to_string().contains("/nonexistent/dir/x.trace"),
        "{err}"
    );
    let (code, _, err) = sandbox(&[
        "run",
        wall("slippery.ron").to_str().unwrap(),
        "--trace",
        "/nonexistent/dir/x.trace",
    ]);
    assert_eq!(code, 2);
    assert_eq!(err.matches("/nonexistent/dir/x.trace").count(), 1, "{err}");
}

#[test]
fn time_limits_hold_at_their_edges() {
    use sandbox::cli::parse;
    let args = |a: &[&str]| a.iter().map(|s| (*s).to_owned()).collect::<Vec<_>>();
    let run = |t: &str| parse(&args(&["run", "w.ron", "--max-seconds", t]));
    assert!(run("86400").is_ok());
    let e = run("86400.1").unwrap_err();
    assert!(e.contains("at most 86400"), "{e}");
    assert!(run("0").is_err());
    let render =
        |flag: &str, t: &str| parse(&args(&["render", "w.ron", "--out", "x.png", flag, t]));
    assert!(render("--at", "86400").is_ok());
    let e = render("--at", "1e30").unwrap_err();
    assert!(
        e.contains("`--at` must be at most 86400 seconds, not 1e30"),
        "{e}"
    );
    assert!(render("--seconds", "3600").is_ok());
    assert!(render("--seconds", "3600.5").is_err());
    assert!(render("--fps", "120").is_ok());
    assert!(render("--fps", "121").is_err());
    let crowd = |n: &str| parse(&args(&["--crowd", n]));
    assert!(crowd("100000").is_ok());
    assert!(crowd("100001").is_err());
}

#[test]
fn validate_reports_each_stage_of_the_build_on_stderr() {
    // A long build prints a line a second; `SANDBOX_PROGRESS=all` prints every stage at
    // once, so the test does not depend on the machine's speed.
    let w = wall("race.ron");
    let out = Command::new(env!("CARGO_BIN_EXE_sandbox"))
        .args(["validate", w.to_str().unwrap()])
        .env("SANDBOX_PROGRESS", "all")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let err = String::from_utf8(out.stderr).unwrap();
    for stage in [
        "race.ron: roadmap: sampling milestones (",
        "race.ron: roadmap: triangulating (",
        "race.ron: roadmap: connecting edges (",
        "race.ron: checking climber 2 of 2 can reach the finish (",
    ] {
        assert!(err.contains(stage), "no `{stage}` in:\n{err}");
    }
    // Without it, a quick build says nothing.
    let (code, _, err) = sandbox(&["validate", w.to_str().unwrap()]);
    assert_eq!(code, 0);
    assert!(err.is_empty(), "{err}");
}

/// The frames of a GIF as the viewer shows them: each frame drawn over the last, its
/// transparent pixels letting the last show through.
fn decode_gif(path: &Path) -> Vec<Vec<u8>> {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options
        .read_info(std::io::BufReader::new(std::fs::File::open(path).unwrap()))
        .unwrap();
    let (w, h) = (usize::from(decoder.width()), usize::from(decoder.height()));
    let mut canvas = vec![0u8; w * h * 4];
    let mut shown = Vec::new();
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        let (fw, fl, ft) = (
            usize::from(frame.width),
            usize::from(frame.left),
            usize::from(frame.top),
        );
        for (k, px) in frame.buffer.chunks_exact(4).enumerate() {
            if px[3] > 0 {
                let at = ((ft + k / fw) * w + fl + k % fw) * 4;
                canvas[at..at + 4].copy_from_slice(px);
            }
        }
        shown.push(canvas.clone());
    }
    shown
}

#[test]
fn a_gif_stores_what_moves_and_looks_like_the_frames() {
    let w = wall("worm.ron");
    let dir = scratch("worm-frames");
    let gif = scratch("worm.gif");
    let common = ["--seconds", "2", "--size", "320x200", "--fps", "10"];
    let mut args = vec![
        "render",
        w.to_str().unwrap(),
        "--frames",
        dir.to_str().unwrap(),
    ];
    args.extend(common);
    let (code, _, stderr) = sandbox(&args);
    assert_eq!(code, 0, "{stderr}");
    let mut args = vec![
        "render",
        w.to_str().unwrap(),
        "--gif",
        gif.to_str().unwrap(),
    ];
    args.extend(common);
    let (code, _, stderr) = sandbox(&args);
    assert_eq!(code, 0, "{stderr}");
    let shown = decode_gif(&gif);
    assert_eq!(shown.len(), 21);
    for (k, frame) in shown.iter().enumerate() {
        let (_, _, png) = decode_png(&dir.join(format!("frame-{k:05}.png")));
        let diff: u64 = frame
            .chunks_exact(4)
            .zip(png.chunks_exact(4))
            .map(|(a, b)| (0..3).map(|c| u64::from(a[c].abs_diff(b[c]))).sum::<u64>())
            .sum();
        let mean = diff as f64 / (320.0 * 200.0 * 3.0);
        assert!(
            mean < 4.0,
            "frame {k} differs by {mean:.2} a channel on average"
        );
    }
    // Far smaller than a frame's pixels: the still rock is stored once.
    let bytes = std::fs::metadata(&gif).unwrap().len();
    let per_pixel = bytes as f64 / (320.0 * 200.0 * 21.0);
    assert!(
        per_pixel < 0.15,
        "{per_pixel:.3} bytes a pixel ({bytes} bytes)"
    );
}

#[test]
fn render_follows_a_climber_by_name() {
    let w = wall("race.ron");
    let whole = scratch("race-whole.png");
    let near = scratch("race-left.png");
    let (code, stdout, _) = sandbox(&[
        "render",
        w.to_str().unwrap(),
        "--out",
        whole.to_str().unwrap(),
        "--size",
        "160x100",
    ]);
    assert_eq!(code, 0);
    assert!(
        stdout.contains("--follow"),
        "a PNG of a wall says how to frame a climber: {stdout}"
    );
    let (code, _, stderr) = sandbox(&[
        "render",
        w.to_str().unwrap(),
        "--out",
        near.to_str().unwrap(),
        "--size",
        "160x100",
        "--follow",
        "left",
        "--zoom",
        "4",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert_ne!(decode_png(&whole).2, decode_png(&near).2);
    let (code, _, stderr) = sandbox(&[
        "render",
        w.to_str().unwrap(),
        "--out",
        near.to_str().unwrap(),
        "--follow",
        "nobody",
    ]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("no climber named 'nobody' (there are: left, right)"),
        "{stderr}"
    );
    let (code, _, stderr) = sandbox(&[
        "render",
        w.to_str().unwrap(),
        "--out",
        near.to_str().unwrap(),
        "--zoom",
        "0.5",
    ]);
    assert_eq!(code, 2, "{stderr}");
}
