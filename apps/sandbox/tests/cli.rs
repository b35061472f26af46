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
        ] {
            assert!(!a[field].is_null(), "missing {field}");
        }
        assert_eq!(a["body"], "four_limb");
    }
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
            "20",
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
