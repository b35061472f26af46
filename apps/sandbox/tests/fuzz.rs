//! Mutation fuzzing over the shipped walls, on the stable toolchain: each case takes one
//! wall file, mutates it with a seeded generator (bit flips, deleted tokens, extreme
//! numbers, repeated or dropped lines, stray tokens) and goes through what a user's file
//! goes through: parse and validate, build the world, a short run, a frame of the
//! renderer, and a save that reads back the same. No case may panic, hang or produce a
//! NaN; a watchdog fails the run naming the case if one takes too long.
//!
//! CI runs the short form (the first 3,000 cases). The long form is ignored:
//!
//! ```text
//! cargo test --release -p sandbox --test fuzz -- --ignored --nocapture
//! FUZZ_FIRST=500000 FUZZ_CASES=500000 cargo test --release -p sandbox --test fuzz -- --ignored --nocapture
//! ```
//!
//! A failing case is written to `target/fuzz-failures/case-N.ron`; once fixed it belongs
//! in the workspace's `tests/fuzz/` beside the regressions found before, which every run
//! replays.

#![allow(clippy::unwrap_used)]

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use agents::{Scenario, World};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

/// Ticks of the short run (1.5 s).
const TICKS: u32 = 90;
/// The longest one case may take before the watchdog calls it a hang.
const HANG: Duration = Duration::from_mins(1);

/// The workspace's root (the harness lives with the sandbox, which depends on every crate).
fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The shipped walls, by name, in a fixed order.
fn corpus() -> Vec<(String, String)> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join("assets/walls"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read_to_string(&p).unwrap())
        })
        .collect()
}

/// Numbers a hostile or careless file might hold.
const EXTREMES: &[&str] = &[
    "0",
    "-0",
    "-1",
    "1e30",
    "-1e30",
    "3e38",
    "-3e38",
    "1e-44",
    "NaN",
    "inf",
    "-inf",
    "1e6",
    "1000001",
    "4294967296",
    "1e13",
    "0.000001",
    "99999999999999999999",
    "2e38",
    "-2e38",
];

/// Stray tokens to insert.
const TOKENS: &[&str] = &[
    "(",
    ")",
    "[",
    "]",
    ",",
    ":",
    "\"",
    "Some(",
    "None",
    "true",
    "false",
    "NaN",
    "-",
    "//",
    "/*",
    "*/",
    "\u{feff}",
    "samples: 1000000,",
    "extra_edges: true,",
    "max_edge: 1e30,",
    "kind: Finish",
    "kind: Slippery",
    "Circle(center: (0, 0), radius: 1e30)",
    "Segment(a: (0, 0), b: (0, 0))",
    "links: [],",
    "links: [0],",
    "energy: 0,",
    "exclusive_holds: false,",
    "color: Some((2, 0, 0)),",
    "tuning: (limb_speed: 1e30),",
];

/// One seeded mutation of `text`: one to three edits.
fn mutate(text: &str, rng: &mut Pcg64) -> Vec<u8> {
    let mut bytes = text.as_bytes().to_vec();
    for _ in 0..rng.random_range(1..=2) {
        if bytes.is_empty() {
            break;
        }
        let at = rng.random_range(0..bytes.len());
        match rng.random_range(0..8) {
            // A flipped bit.
            0 => bytes[at] ^= 1 << rng.random_range(0..8),
            // A deleted token: a run of word characters, or one other byte.
            1 => {
                let word = |b: u8| b.is_ascii_alphanumeric() || b"._+-".contains(&b);
                let mut end = at + 1;
                if word(bytes[at]) {
                    while end < bytes.len() && word(bytes[end]) {
                        end += 1;
                    }
                }
                bytes.drain(at..end);
            }
            // A number replaced by an extreme one.
            2..=4 => {
                let digit = |b: u8| b.is_ascii_digit() || b"-.e".contains(&b);
                let Some(start) = (at..bytes.len()).find(|&i| bytes[i].is_ascii_digit()) else {
                    continue;
                };
                let mut s = start;
                while s > 0 && digit(bytes[s - 1]) {
                    s -= 1;
                }
                let mut end = start;
                while end < bytes.len() && digit(bytes[end]) {
                    end += 1;
                }
                let x = EXTREMES[rng.random_range(0..EXTREMES.len())];
                bytes.splice(s..end, x.bytes());
            }
            // A line repeated or dropped.
            5 => {
                let start = bytes[..at]
                    .iter()
                    .rposition(|&b| b == b'\n')
                    .map_or(0, |i| i + 1);
                let end = bytes[at..]
                    .iter()
                    .position(|&b| b == b'\n')
                    .map_or(bytes.len(), |i| at + i + 1);
                if rng.random_bool(0.5) {
                    let line = bytes[start..end].to_vec();
                    bytes.splice(end..end, line);
                } else {
                    bytes.drain(start..end);
                }
            }
            // A stray token.
            6 => {
                let t = TOKENS[rng.random_range(0..TOKENS.len())];
                bytes.splice(at..at, t.bytes());
            }
            // Cut short.
            _ => bytes.truncate(at),
        }
    }
    bytes
}

/// How far a case went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Reached {
    /// Refused as text or by `Scenario::validate`, with a message.
    Refused,
    /// Valid, but `World::new` refused it (no route, no start pose...).
    Unbuilt,
    /// Built, ran and drawn.
    Ran,
}

/// Everything one case checks; `Err` says what went wrong.
fn check(bytes: &[u8], seed: u64) -> Result<Reached, String> {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return Ok(Reached::Refused); // `Scenario::load` refuses it as not UTF-8.
    };
    let scenario = match Scenario::from_ron(text, "case.ron") {
        Ok(s) => s,
        Err(e) => {
            let m = e.to_string();
            return if m.trim().is_empty() {
                Err("an empty error message".into())
            } else {
                Ok(Reached::Refused)
            };
        }
    };
    // What the inspector's Save writes reads back as the same scenario.
    let saved = scenario.to_ron().map_err(|e| format!("to_ron: {e}"))?;
    let again = Scenario::from_ron(&saved, "saved.ron")
        .map_err(|e| format!("the saved file does not read back: {e}\n{saved}"))?;
    if format!("{again:?}") != format!("{scenario:?}") {
        return Err(format!("the saved file reads back different:\n{saved}"));
    }
    let mut world = match World::new(scenario, seed) {
        Ok(w) => w,
        Err(e) if e.to_string().trim().is_empty() => return Err("an empty error message".into()),
        Err(_) => return Ok(Reached::Unbuilt),
    };
    let mut particles = render::Particles::default();
    for _ in 0..TICKS {
        if world.is_over() {
            break;
        }
        world.tick();
        particles.observe(&world.drain_events());
    }
    for a in world.agents() {
        for (l, limb) in a.body().limbs.iter().enumerate() {
            if limb.chain.joint_positions().iter().any(|p| !p.is_finite()) {
                return Err(format!(
                    "{}: limb {l} has a joint that is not finite",
                    a.name()
                ));
            }
        }
        if !a.energy().is_finite() || !a.stats().path_length.is_finite() {
            return Err(format!("{}: energy or path length not finite", a.name()));
        }
    }
    let options = render::DrawOptions {
        roadmap: true,
        paths: true,
        slip_paths: true,
        margins: true,
        stick_figures: true,
        particles: true,
        waterfall: true,
        reveal_slippery: true,
        stones: true,
    };
    let frame = render::Frame::build(&world, &options, &particles);
    if !frame.is_finite() {
        return Err("the frame holds a coordinate that is not finite".into());
    }
    Ok(Reached::Ran)
}

/// Runs cases `first..first + count`; panics naming the first failing case.
fn fuzz(first: u64, count: u64) {
    static CASE: AtomicU64 = AtomicU64::new(u64::MAX);
    static STARTED_MS: AtomicU64 = AtomicU64::new(0);
    let corpus = corpus();
    let t0 = Instant::now();
    let ms = move || u64::try_from(t0.elapsed().as_millis()).unwrap_or(u64::MAX);
    std::thread::spawn(move || {
        loop {
            std::thread::sleep(Duration::from_secs(1));
            let case = CASE.load(Ordering::SeqCst);
            let since = ms().saturating_sub(STARTED_MS.load(Ordering::SeqCst));
            if case != u64::MAX && since > u64::try_from(HANG.as_millis()).unwrap() {
                eprintln!("fuzz case {case} has run {since} ms: a hang");
                std::process::exit(101);
            }
        }
    });
    let (mut parsed, mut built) = (0u64, 0u64);
    for case in first..first + count {
        let mut rng = Pcg64::seed_from_u64(case);
        let (name, text) = &corpus[rng.random_range(0..corpus.len())];
        let bytes = mutate(text, &mut rng);
        STARTED_MS.store(ms(), Ordering::SeqCst);
        CASE.store(case, Ordering::SeqCst);
        let outcome = std::panic::catch_unwind(|| check(&bytes, case % 4 + 1));
        CASE.store(u64::MAX, Ordering::SeqCst);
        let failure = match outcome {
            Ok(Ok(reached)) => {
                parsed += u64::from(reached != Reached::Refused);
                built += u64::from(reached == Reached::Ran);
                None
            }
            Ok(Err(why)) => Some(why),
            Err(_) => Some("a panic".to_owned()),
        };
        if let Some(why) = failure {
            let dir = root().join("target/fuzz-failures");
            let _ = std::fs::create_dir_all(&dir);
            let file = dir.join(format!("case-{case}.ron"));
            let _ = std::fs::write(&file, &bytes);
            panic!(
                "fuzz case {case} (from {name}): {why}; written to {}",
                file.display()
            );
        }
        if (case - first + 1).is_multiple_of(100_000) {
            eprintln!(
                "fuzz: {} cases, {parsed} parsed, {built} built, {:.0} s",
                case - first + 1,
                t0.elapsed().as_secs_f32()
            );
        }
    }
    eprintln!(
        "fuzz: cases {first}..{}: clean; {parsed} parsed, {built} built worlds, {:.1} s",
        first + count,
        t0.elapsed().as_secs_f32()
    );
    assert!(
        parsed > 0 && built > 0,
        "the mutations never reach the world"
    );
}

fn env(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

#[test]
fn mutated_walls_never_panic_hang_or_go_nan() {
    fuzz(0, 3_000);
}

#[test]
#[ignore = "the long form: a million cases, an hour or more on two cores"]
fn a_million_mutated_walls_never_panic_hang_or_go_nan() {
    fuzz(env("FUZZ_FIRST", 0), env("FUZZ_CASES", 1_000_000));
}

#[test]
fn every_case_the_fuzzing_ever_found_stays_fixed() {
    let dir = root().join("tests/fuzz");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no regressions in {}", dir.display());
    for file in files {
        let bytes = std::fs::read(&file).unwrap();
        if let Err(why) = check(&bytes, 1) {
            panic!("{}: {why}", file.display());
        }
    }
}
