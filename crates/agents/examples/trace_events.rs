//! Prints the events of a scenario's climb: `cargo run -p stick-solo-agents --example trace_events WALL [SEED]`.

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args.next().ok_or("usage: trace_events WALL [SEED]")?;
    let seed = args.next().map(|s| s.parse()).transpose()?.unwrap_or(1);
    let mut world = agents::World::new(agents::Scenario::load(&path)?, seed)?;
    let mut last = Vec::new();
    while !world.is_over() && world.time() < 300.0 {
        world.tick();
        for e in world.drain_events() {
            println!("{:8.2} agent {} {:?}", e.time, e.agent, e.kind);
        }
        let phases: Vec<String> = world
            .agents()
            .iter()
            .map(|a| format!("{:?}", std::mem::discriminant(a.phase())))
            .collect();
        if phases != last {
            last = phases;
        }
    }
    for a in world.agents() {
        println!(
            "{}: {:?} at {} {:?}",
            a.name(),
            a.phase(),
            a.milestone(),
            a.stats()
        );
    }
    Ok(())
}
