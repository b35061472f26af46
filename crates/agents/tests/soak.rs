//! The soak: a thousand climbers with exclusive holds, slippery holds, wind and energy, for
//! up to one simulated hour. Ignored (minutes in release); run it with
//!
//! ```text
//! cargo test --release -p stick-solo-agents --test soak -- --ignored --nocapture
//! ```
//!
//! It checks that no joint is ever NaN, that memory stays flat once the crowd is on the
//! wall, that every climber ends done or stuck with a reason, and that the motion is the
//! same bit for bit on a second run and on one CPU core (the roadmap build uses a second
//! thread when it has one; the child run is pinned with `taskset`).

#![allow(clippy::unwrap_used)]

use agents::{Scenario, WindSpec, World};

const CLIMBERS: usize = 1000;
const HOUR: f32 = 3600.0;

fn scenario() -> Scenario {
    let mut s = Scenario::crowd(CLIMBERS, true);
    s.slip_probability = 0.05;
    s.wind = WindSpec {
        strength: 0.3,
        direction: 0.5,
        gusts: 0.3,
    };
    s
}

/// Resident memory in bytes (Linux), if it can be read.
fn resident() -> Option<u64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096)
}

struct Soak {
    /// FNV-1a over every joint's bits on every tick.
    digest: u64,
    seconds: f32,
    world: World,
    /// Resident memory at each simulated minute.
    memory: Vec<u64>,
}

fn soak() -> Soak {
    let mut world = World::new(scenario(), 7).unwrap();
    let mut digest: u64 = 0xcbf2_9ce4_8422_2325;
    let mut memory = Vec::new();
    let per_minute = (60.0 / agents::TICK).round() as u64;
    while !world.is_over() && world.time() < HOUR {
        world.tick();
        for a in world.agents() {
            for limb in &a.body().limbs {
                for p in limb.chain.joint_positions() {
                    assert!(
                        p.is_finite(),
                        "{} at {:.2} s: joint {p}",
                        a.name(),
                        world.time()
                    );
                    for bits in [p.x.to_bits(), p.y.to_bits()] {
                        digest = (digest ^ u64::from(bits)).wrapping_mul(0x0100_0000_01b3);
                    }
                }
            }
            assert!(a.energy().is_finite());
        }
        let _ = world.drain_events();
        if world.ticks().is_multiple_of(per_minute) {
            memory.extend(resident());
        }
    }
    Soak {
        digest,
        seconds: world.time(),
        world,
        memory,
    }
}

#[test]
#[ignore = "minutes in release: a thousand climbers for up to an hour, run three times"]
fn a_thousand_climbers_for_an_hour_stay_sound_flat_and_the_same() {
    let t = std::time::Instant::now();
    let first = soak();
    let took = t.elapsed().as_secs_f32();
    let w = &first.world;
    let done = w.agents().iter().filter(|a| a.finished()).count();
    let stuck: Vec<String> = w
        .agents()
        .iter()
        .filter_map(|a| a.stuck_reason().map(|r| format!("{}: {r}", a.name())))
        .collect();
    println!(
        "soak: {CLIMBERS} climbers, {:.0} simulated s in {took:.1} s ({:.3} ms a tick): {done} done, {} stuck",
        first.seconds,
        1e3 * took / w.ticks() as f32,
        stuck.len()
    );
    for s in &stuck {
        println!("  {s}");
    }
    assert!(w.is_over(), "still climbing after an hour");
    assert_eq!(done + stuck.len(), CLIMBERS);
    // Memory: from the fifth minute on, within 10% (and 16 MB) of what it was then.
    if first.memory.len() > 5 {
        let base = first.memory[4];
        let top = *first.memory[4..].iter().max().unwrap();
        println!(
            "soak: resident {:.1} MB at minute 5, at most {:.1} MB after",
            base as f32 / 1e6,
            top as f32 / 1e6
        );
        assert!(
            top <= base + base / 10 + (16 << 20),
            "memory grew: {:?}",
            first.memory
        );
    }
    let second = soak();
    assert_eq!(first.digest, second.digest, "a second run differs");
    // One core: the same motion (the child prints its digest).
    let exe = std::env::current_exe().unwrap();
    match std::process::Command::new("taskset")
        .args(["-c", "0"])
        .arg(&exe)
        .args(["--ignored", "--exact", "soak_child", "--nocapture"])
        .env("SOAK_CHILD", "1")
        .output()
    {
        Ok(out) if out.status.success() => {
            let text = String::from_utf8_lossy(&out.stdout);
            let digest = text
                .lines()
                .find_map(|l| l.split("soak digest ").nth(1))
                .unwrap_or_else(|| panic!("no digest from the child: {text}"));
            assert_eq!(
                digest.trim(),
                format!("{:016x}", first.digest),
                "one core differs"
            );
            println!("soak: the same on one core");
        }
        Ok(out) => panic!(
            "the one-core child failed: {}",
            String::from_utf8_lossy(&out.stderr)
        ),
        Err(e) => println!("soak: no taskset ({e}); the one-core run is skipped"),
    }
}

/// The one-core half of the soak, run by it as a child; does nothing on its own.
#[test]
#[ignore = "run by the soak as a child process"]
fn soak_child() {
    if std::env::var_os("SOAK_CHILD").is_some() {
        println!("\nsoak digest {:016x}", soak().digest);
    }
}
