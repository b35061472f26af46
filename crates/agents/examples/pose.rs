//! Pose figures of the two-arm and four-limb climbers, on the shipped walls and on the
//! generated suite (see `agents::pose`): one line per climber, then the worst of each.
//!
//! ```text
//! cargo run --release -p stick-solo-agents --example pose -- [WALLS] [SEEDS]
//! ```
//!
//! climbs every shipped wall with arms on it with seeds 1 to SEEDS (default 3), then the
//! generated walls 0 to WALLS - 1 (default 45: every kind and direction) with the suite's
//! two-arm and four-limb bodies, seed 1.

use agents::generate::generate;
use agents::pose::{PoseMeter, PoseStats};
use agents::suite::{bodies, wall_params, with_body};
use agents::{Scenario, World};

/// The worst of each figure so far.
#[derive(Default)]
struct Worst {
    climbs: usize,
    unfinished: usize,
    figures: [f32; 5],
}

impl Worst {
    fn add(&mut self, p: &PoseStats) {
        let f = [
            p.fraction(p.crossing),
            p.fraction(p.inward),
            p.fraction(p.hands_together),
            p.fraction(p.foot_above_hips),
            p.max_joint_step,
        ];
        for (w, x) in self.figures.iter_mut().zip(f) {
            *w = w.max(x);
        }
    }

    fn print(&self, what: &str) {
        let [c, i, h, f, s] = self.figures;
        println!(
            "{what}: {} climbs, {} unfinished; worst crossing {:.1}%, inwards {:.1}%, hands together {:.1}%, foot above hips {:.1}%, joint step {s:.2}",
            self.climbs,
            self.unfinished,
            100.0 * c,
            100.0 * i,
            100.0 * h,
            100.0 * f
        );
    }
}

fn climb(scenario: Scenario, seed: u64, label: &str, worst: &mut Worst) {
    let mut world = match World::new(scenario, seed) {
        Ok(w) => w,
        Err(e) => {
            println!("{label}: {e}");
            return;
        }
    };
    let mut meter = PoseMeter::new(&world);
    while !world.is_over() && world.time() < 600.0 {
        world.tick();
        meter.observe(&world);
    }
    for (i, a) in world.agents().iter().enumerate() {
        let Some(p) = meter.stats(i) else { continue };
        worst.climbs += 1;
        worst.unfinished += usize::from(!a.finished());
        worst.add(&p);
        println!(
            "{label} {}: finished {} at {:.1} s; crossing {:.1}% (cross-throughs {}, {:.1}%), inwards {:.1}%, hands together {:.1}%, foot above hips {:.1}%, beyond the ranges {:.1}%; joint step {:.2}, jerk {:.0}",
            a.name(),
            a.finished(),
            world.time(),
            100.0 * p.fraction(p.crossing),
            a.stats().cross_throughs,
            100.0 * p.fraction(p.cross_through),
            100.0 * p.fraction(p.inward),
            100.0 * p.fraction(p.hands_together),
            100.0 * p.fraction(p.foot_above_hips),
            100.0 * p.fraction(p.relaxed),
            p.max_joint_step,
            p.rms_jerk
        );
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let walls: usize = args.next().map_or(Ok(45), |a| a.parse())?;
    let seeds: u64 = args.next().map_or(Ok(3), |a| a.parse())?;
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/walls");
    let mut files: Vec<_> = std::fs::read_dir(&dir)?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    let mut shipped = Worst::default();
    for path in files {
        let scenario = Scenario::load(&path)?;
        if !scenario.agents.iter().any(|a| a.body.roles().len() >= 2) {
            continue;
        }
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
        for seed in 1..=seeds {
            let label = format!("{} seed {seed}", name.as_deref().unwrap_or("?"));
            climb(scenario.clone(), seed, &label, &mut shipped);
        }
    }
    let mut suite = Worst::default();
    let bodies = bodies(14.0);
    for i in 0..walls {
        let params = wall_params(i, 14.0);
        let wall = generate(&params)?;
        for body in bodies
            .iter()
            .filter(|b| b.name == "two-arm" || b.name == "four-limb")
        {
            let label = format!("wall {i} ({:?}) {}", params.direction, body.name);
            climb(with_body(&wall, body), 1, &label, &mut suite);
        }
    }
    shipped.print("shipped walls");
    suite.print("generated walls");
    Ok(())
}
