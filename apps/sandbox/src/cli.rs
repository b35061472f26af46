//! The command line.
//!
//! ```text
//! sandbox [WALL] [--seed N] [--screenshot FILE --frames N] [--mute] [--crowd N] [--full-quality]
//! sandbox run WALL [--seed N] [--max-seconds T] [--json] [--trace FILE]
//! sandbox validate WALL
//! sandbox generate --kind K --direction D [--seed N] [--reach R] --out FILE
//! sandbox suite [--walls N] [--first I] [--seeds S] [--reach R] [--json]
//! sandbox render WALL (--out FILE.png | --frames DIR | --gif FILE) [--at SECONDS]
//!     [--size WxH] [--seed N] [--fps F] [--seconds T] [--roadmap] [--margins]
//!     [--stick] [--no-particles] [--reveal-slippery] [--models DIR] [--follow NAME] [--zoom Z]
//! ```
//!
//! Exit status: 0 when every climber reached the finish, 1 when some did not, 2 for bad
//! input (the message on stderr).

use std::fmt::Write as _;
use std::io::{IsTerminal, Write};
use std::path::PathBuf;

use agents::generate::{Direction, WallKind, WallParams};
use agents::scenario::{MAX_AGENTS, MAX_SECONDS};
use agents::suite::{SuiteParams, SuiteReport};
use agents::{Scenario, World};

use crate::shots::{self, Output, RenderOptions};

const USAGE: &str = "usage:
  sandbox [WALL] [--seed N] [--screenshot FILE [--frames N]] [--mute] [--crowd N] [--full-quality]   (the window)
  sandbox run WALL [--seed N] [--max-seconds T] [--json] [--trace FILE]
  sandbox validate WALL
  sandbox generate --kind K --direction D [--seed N] [--reach R] --out FILE
      (kinds: open cluttered sparse dense slippery chimney maze roof traverse;
       directions: up down left right diagonal)
  sandbox suite [--walls N] [--first I] [--seeds S] [--reach R] [--json]
  sandbox render WALL (--out FILE.png | --frames DIR | --gif FILE) [--at SECONDS]
      [--size WxH] [--seed N] [--fps F] [--seconds T] [--roadmap] [--margins]
      [--stick] [--no-particles] [--reveal-slippery] [--models DIR] [--follow NAME] [--zoom Z]";

/// Options of `sandbox run`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOptions {
    /// The scenario file.
    pub wall: PathBuf,
    /// The seed (default: 1).
    pub seed: u64,
    /// Simulated time limit in seconds (default: 600).
    pub max_seconds: f32,
    /// Print one JSON object on stdout instead of the table.
    pub json: bool,
    /// Write every tick's joint positions here.
    pub trace: Option<PathBuf>,
}

/// Options of `sandbox generate`.
#[derive(Debug, Clone, PartialEq)]
pub struct GenerateOptions {
    /// What to generate (the seed defaults to 1, the reach to 14).
    pub params: WallParams,
    /// Where to write it.
    pub out: PathBuf,
}

/// Options of `sandbox suite`.
#[derive(Debug, Clone, PartialEq)]
pub struct SuiteOptions {
    /// What to run (default: 200 walls, 3 seeds, reach 14).
    pub params: SuiteParams,
    /// Print one JSON object instead of the table.
    pub json: bool,
}

/// A parsed command.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// Simulate a climb.
    Run(RunOptions),
    /// Check a file.
    Validate(PathBuf),
    /// Write a generated wall.
    Generate(GenerateOptions),
    /// Climb generated walls with every body.
    Suite(SuiteOptions),
    /// Draw pictures of a climb.
    Render(RenderOptions),
    /// Open the window.
    Window(crate::app::WindowOptions),
}

/// The value that follows option `name`.
fn value_of<'a>(it: &mut std::slice::Iter<'a, String>, name: &str) -> Result<&'a String, String> {
    it.next()
        .ok_or_else(|| format!("`{name}` needs a value\n{USAGE}"))
}

fn seed(v: &str) -> Result<u64, String> {
    v.parse()
        .map_err(|_| "`--seed` takes a whole number".to_owned())
}

fn parse_window(args: &[String]) -> Result<Command, String> {
    let mut o = crate::app::WindowOptions::new(crate::app::default_wall());
    let mut wall = None;
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--seed" => {
                o.seed = seed(value_of(&mut it, "--seed")?)?;
            }
            "--screenshot" => o.screenshot = Some(value_of(&mut it, "--screenshot")?.into()),
            "--frames" => {
                o.frames = value_of(&mut it, "--frames")?
                    .parse()
                    .ok()
                    .filter(|&n: &u32| n >= 1)
                    .ok_or_else(|| "`--frames` takes a whole number of at least 1".to_owned())?;
            }
            "--mute" => o.mute = true,
            "--full-quality" => o.full_quality = true,
            "--crowd" => {
                o.crowd = Some(
                    value_of(&mut it, "--crowd")?
                        .parse()
                        .ok()
                        .filter(|n: &usize| (1..=MAX_AGENTS).contains(n))
                        .ok_or_else(|| {
                            format!("`--crowd` takes a number of climbers, 1 to {MAX_AGENTS}")
                        })?,
                );
            }
            flag if flag.starts_with("--") => {
                return Err(format!("unknown option `{flag}`\n{USAGE}"));
            }
            file if wall.is_none() => wall = Some(PathBuf::from(file)),
            extra => return Err(format!("unexpected argument `{extra}`\n{USAGE}")),
        }
    }
    if let Some(w) = wall {
        o.wall = w;
    }
    Ok(Command::Window(o))
}

fn number(name: &str, v: &str) -> Result<f32, String> {
    let t: f32 = v
        .parse()
        .map_err(|_| format!("`{name}` takes a number, not `{v}`"))?;
    if t.is_finite() && t >= 0.0 {
        Ok(t)
    } else {
        Err(format!(
            "`{name}` must be a finite number of at least 0, not {v}"
        ))
    }
}

/// The longest animation `render --frames` or `--gif` makes, in simulated seconds.
pub const MAX_ANIMATION_SECONDS: f32 = 3600.0;

/// A time in seconds from 0 to `max`.
fn seconds(name: &str, v: &str, max: f32) -> Result<f32, String> {
    let t = number(name, v)?;
    if t > max {
        return Err(format!("`{name}` must be at most {max} seconds, not {v}"));
    }
    Ok(t)
}

fn parse_render(mut it: std::slice::Iter<'_, String>) -> Result<Command, String> {
    let mut wall = None;
    let mut output = None;
    let mut o = RenderOptions::new(PathBuf::new(), Output::Png(PathBuf::new()));
    let set_output = |out: Output, output: &mut Option<Output>| {
        if output.is_some() {
            return Err(format!(
                "give one of `--out`, `--frames` and `--gif`\n{USAGE}"
            ));
        }
        *output = Some(out);
        Ok(())
    };
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--out" => set_output(Output::Png(value_of(&mut it, "--out")?.into()), &mut output)?,
            "--frames" => set_output(
                Output::Frames(value_of(&mut it, "--frames")?.into()),
                &mut output,
            )?,
            "--gif" => set_output(Output::Gif(value_of(&mut it, "--gif")?.into()), &mut output)?,
            "--at" => o.at = seconds("--at", value_of(&mut it, "--at")?, MAX_SECONDS)?,
            "--size" => o.size = Some(shots::parse_size(value_of(&mut it, "--size")?)?),
            "--seed" => {
                o.seed = seed(value_of(&mut it, "--seed")?)?;
            }
            "--fps" => {
                let fps = number("--fps", value_of(&mut it, "--fps")?)?;
                if !(fps > 0.0 && fps <= 120.0) {
                    return Err("`--fps` must be above 0 and at most 120".into());
                }
                o.fps = Some(fps);
            }
            "--follow" => o.follow = Some(value_of(&mut it, "--follow")?.to_owned()),
            "--zoom" => {
                o.zoom = number("--zoom", value_of(&mut it, "--zoom")?)?;
                if !(1.0..=100.0).contains(&o.zoom) {
                    return Err("`--zoom` must be from 1 (the whole wall) to 100".into());
                }
            }
            "--seconds" => {
                o.seconds = seconds(
                    "--seconds",
                    value_of(&mut it, "--seconds")?,
                    MAX_ANIMATION_SECONDS,
                )?;
            }
            "--models" => o.models = Some(value_of(&mut it, "--models")?.into()),
            "--roadmap" => o.draw.roadmap = true,
            "--margins" => o.draw.margins = true,
            "--stick" => o.draw.stick_figures = true,
            "--no-particles" => o.draw.particles = false,
            "--reveal-slippery" => o.draw.reveal_slippery = true,
            flag if flag.starts_with("--") => {
                return Err(format!("unknown option `{flag}`\n{USAGE}"));
            }
            file if wall.is_none() => wall = Some(PathBuf::from(file)),
            extra => return Err(format!("unexpected argument `{extra}`\n{USAGE}")),
        }
    }
    o.wall = wall.ok_or_else(|| format!("`render` needs a WALL file\n{USAGE}"))?;
    o.output = output.ok_or_else(|| {
        format!("`render` needs `--out FILE.png`, `--frames DIR` or `--gif FILE`\n{USAGE}")
    })?;
    Ok(Command::Render(o))
}

fn count(name: &str, v: &str, range: std::ops::RangeInclusive<u64>) -> Result<u64, String> {
    v.parse().ok().filter(|n| range.contains(n)).ok_or_else(|| {
        format!(
            "`{name}` takes a whole number from {} to {}, not `{v}`",
            range.start(),
            range.end()
        )
    })
}

fn parse_generate(mut it: std::slice::Iter<'_, String>) -> Result<Command, String> {
    let (mut kind, mut direction, mut out) = (None, None, None);
    let mut params = WallParams {
        kind: WallKind::Open,
        direction: Direction::Up,
        seed: 1,
        reach: 14.0,
    };
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--kind" => kind = Some(value_of(&mut it, "--kind")?.parse::<WallKind>()?),
            "--direction" => {
                direction = Some(value_of(&mut it, "--direction")?.parse::<Direction>()?);
            }
            "--seed" => params.seed = seed(value_of(&mut it, "--seed")?)?,
            "--reach" => params.reach = number("--reach", value_of(&mut it, "--reach")?)?,
            "--out" => out = Some(PathBuf::from(value_of(&mut it, "--out")?)),
            flag if flag.starts_with("--") => {
                return Err(format!("unknown option `{flag}`\n{USAGE}"));
            }
            extra => return Err(format!("unexpected argument `{extra}`\n{USAGE}")),
        }
    }
    params.kind = kind.ok_or_else(|| format!("`generate` needs `--kind`\n{USAGE}"))?;
    params.direction =
        direction.ok_or_else(|| format!("`generate` needs `--direction`\n{USAGE}"))?;
    let out = out.ok_or_else(|| format!("`generate` needs `--out FILE`\n{USAGE}"))?;
    Ok(Command::Generate(GenerateOptions { params, out }))
}

fn parse_suite(mut it: std::slice::Iter<'_, String>) -> Result<Command, String> {
    let mut o = SuiteOptions {
        params: SuiteParams::default(),
        json: false,
    };
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--walls" => {
                o.params.walls =
                    count("--walls", value_of(&mut it, "--walls")?, 1..=100_000)? as usize;
            }
            "--first" => {
                o.params.first =
                    count("--first", value_of(&mut it, "--first")?, 0..=1_000_000)? as usize;
            }
            "--seeds" => o.params.seeds = count("--seeds", value_of(&mut it, "--seeds")?, 1..=100)?,
            "--reach" => o.params.reach = number("--reach", value_of(&mut it, "--reach")?)?,
            "--json" => o.json = true,
            flag if flag.starts_with("--") => {
                return Err(format!("unknown option `{flag}`\n{USAGE}"));
            }
            extra => return Err(format!("unexpected argument `{extra}`\n{USAGE}")),
        }
    }
    Ok(Command::Suite(o))
}

/// Parses the arguments (without the program name).
///
/// # Errors
/// A message saying what is wrong, with the usage.
///
/// ```
/// use sandbox::cli::{parse, Command};
/// let cmd = parse(&["run".into(), "w.ron".into(), "--seed".into(), "3".into()]).unwrap();
/// assert!(matches!(cmd, Command::Run(o) if o.seed == 3));
/// assert!(parse(&["run".into()]).is_err());
/// ```
pub fn parse(args: &[String]) -> Result<Command, String> {
    let mut it = args.iter();
    let Some(cmd) = it.next() else {
        return parse_window(args);
    };
    match cmd.as_str() {
        "validate" => {
            let wall = it
                .next()
                .ok_or_else(|| format!("`validate` needs a WALL file\n{USAGE}"))?;
            if let Some(extra) = it.next() {
                return Err(format!("unexpected argument `{extra}`\n{USAGE}"));
            }
            Ok(Command::Validate(PathBuf::from(wall)))
        }
        "run" => {
            let mut options = RunOptions {
                wall: PathBuf::new(),
                seed: 1,
                max_seconds: 600.0,
                json: false,
                trace: None,
            };
            let mut wall = None;
            while let Some(arg) = it.next() {
                match arg.as_str() {
                    "--seed" => {
                        options.seed = seed(value_of(&mut it, "--seed")?)?;
                    }
                    "--max-seconds" => {
                        let t: f32 = value_of(&mut it, "--max-seconds")?
                            .parse()
                            .map_err(|_| "`--max-seconds` takes a number".to_owned())?;
                        if !(t.is_finite() && t > 0.0 && t <= MAX_SECONDS) {
                            return Err(format!(
                                "`--max-seconds` must be above 0 and at most {MAX_SECONDS} (a day), not {t}"
                            ));
                        }
                        options.max_seconds = t;
                    }
                    "--json" => options.json = true,
                    "--trace" => options.trace = Some(PathBuf::from(value_of(&mut it, "--trace")?)),
                    flag if flag.starts_with("--") => {
                        return Err(format!("unknown option `{flag}`\n{USAGE}"));
                    }
                    file if wall.is_none() => wall = Some(PathBuf::from(file)),
                    extra => return Err(format!("unexpected argument `{extra}`\n{USAGE}")),
                }
            }
            options.wall = wall.ok_or_else(|| format!("`run` needs a WALL file\n{USAGE}"))?;
            Ok(Command::Run(options))
        }
        "render" => parse_render(it),
        "generate" => parse_generate(it),
        "suite" => parse_suite(it),
        "-h" | "--help" | "help" => Err(USAGE.to_owned()),
        other
            if other.starts_with("--")
                || std::path::Path::new(other)
                    .extension()
                    .is_some_and(|e| e.eq_ignore_ascii_case("ron")) =>
        {
            parse_window(args)
        }
        other => Err(format!("unknown command `{other}`\n{USAGE}")),
    }
}

/// The result of a headless run.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The world at the end.
    pub world: World,
    /// How human each climber's poses were, tick by tick.
    pub pose: agents::pose::PoseMeter,
}

/// Tells stderr how a long build is going: nothing for the first second, then a line at
/// most each second naming the file and the stage just begun ("big.ron: roadmap:
/// triangulating (1.0 s)"). With `SANDBOX_PROGRESS=all` in the environment, every stage
/// at once.
struct BuildReporter<'a> {
    file: &'a std::path::Path,
    started: std::time::Instant,
    next: f32,
    every: f32,
}

impl<'a> BuildReporter<'a> {
    fn new(file: &'a std::path::Path) -> Self {
        let every = if std::env::var_os("SANDBOX_PROGRESS").is_some_and(|v| v == "all") {
            0.0
        } else {
            1.0
        };
        Self {
            file,
            started: std::time::Instant::now(),
            next: every,
            every,
        }
    }

    fn report(&mut self) -> impl FnMut(agents::Progress) + '_ {
        |p| {
            let t = self.started.elapsed().as_secs_f32();
            if t >= self.next {
                self.next = t + self.every;
                eprintln!("{}: {p} ({t:.1} s)", self.file.display());
            }
        }
    }
}

/// Simulates a scenario to the finish or the time limit. `progress` is called with the
/// simulated time now and then. With `options.trace`, the trace file is created before
/// the first tick and written as the run goes (buffered), so memory stays flat however
/// long the run.
///
/// # Errors
/// The scenario's load or build error, or [`agents::AgentError::Io`] naming the trace
/// file when it cannot be created or written (before any tick, for a path that cannot be
/// created).
pub fn simulate(
    options: &RunOptions,
    mut progress: impl FnMut(f32),
) -> Result<RunOutcome, agents::AgentError> {
    let scenario = Scenario::load(&options.wall)?;
    let mut world = World::new_reporting(
        scenario,
        options.seed,
        &mut BuildReporter::new(&options.wall).report(),
    )?;
    let mut trace = options
        .trace
        .as_deref()
        .map(TraceFile::create)
        .transpose()?;
    if let Some(t) = trace.as_mut() {
        t.write(&world)?;
    }
    let mut pose = agents::pose::PoseMeter::new(&world);
    while !world.is_over() && world.time() < options.max_seconds {
        world.tick();
        pose.observe(&world);
        if let Some(t) = trace.as_mut() {
            t.write(&world)?;
        }
        if world.ticks() % 60 == 0 {
            progress(world.time());
        }
    }
    if let Some(t) = trace {
        t.finish()?;
    }
    Ok(RunOutcome { world, pose })
}

/// A trace file written tick by tick through a buffer.
struct TraceFile<'a> {
    path: &'a std::path::Path,
    out: std::io::BufWriter<std::fs::File>,
    /// One tick's lines, reused.
    lines: String,
}

impl<'a> TraceFile<'a> {
    fn create(path: &'a std::path::Path) -> Result<Self, agents::AgentError> {
        let file = std::fs::File::create(path).map_err(|e| Self::error(path, &e))?;
        Ok(Self {
            path,
            out: std::io::BufWriter::new(file),
            lines: String::new(),
        })
    }

    fn error(path: &std::path::Path, e: &std::io::Error) -> agents::AgentError {
        agents::AgentError::Io {
            file: path.to_path_buf(),
            message: e.to_string(),
        }
    }

    fn write(&mut self, world: &World) -> Result<(), agents::AgentError> {
        use std::io::Write as _;
        self.lines.clear();
        world.write_trace(&mut self.lines);
        self.out
            .write_all(self.lines.as_bytes())
            .map_err(|e| Self::error(self.path, &e))
    }

    fn finish(mut self) -> Result<(), agents::AgentError> {
        use std::io::Write as _;
        self.out.flush().map_err(|e| Self::error(self.path, &e))
    }
}

/// The JSON summary of a run, with each climber's pose figures where `pose` watched it
/// (`null` for serial bodies).
#[must_use]
pub fn summary_json(world: &World, pose: Option<&agents::pose::PoseMeter>) -> serde_json::Value {
    use serde_json::json;
    let agents: Vec<serde_json::Value> = world
        .agents()
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let s = a.stats();
            let pose = pose.and_then(|m| m.stats(i)).map(|p| {
                json!({
                    "ticks": p.ticks,
                    "crossing": p.fraction(p.crossing),
                    "cross_through": p.fraction(p.cross_through),
                    "bent_inwards": p.fraction(p.inward),
                    "hands_together": p.fraction(p.hands_together),
                    "foot_above_hips": p.fraction(p.foot_above_hips),
                    "max_joint_step": p.max_joint_step,
                    "jumps": p.jumps,
                    "rms_jerk": p.rms_jerk,
                    "relaxed": p.fraction(p.relaxed),
                })
            });
            json!({
                "name": a.name(),
                "body": a.spec().body.kind_name(),
                "solver": a.solver().id(),
                "reached_finish": a.finished(),
                "finish_seconds": s.finish_seconds,
                "moves": s.moves,
                "slips": s.slips,
                "replans": s.replans,
                "rests": s.rests,
                "stalls": s.stalls,
                "refused_hops": s.refused_hops,
                "aborted_moves": s.aborted_moves,
                "stuck_reason": a.stuck_reason().map(|r| r.to_string()),
                "longest_without_progress": s.longest_without_progress,
                "min_energy": s.min_energy,
                "path_length": s.path_length,
                "energy": a.energy(),
                "relaxed_hops": s.relaxed_hops,
                "cross_throughs": s.cross_throughs,
                "climbed_back": s.climbed_back,
                "pose": pose,
            })
        })
        .collect();
    json!({
        "scenario": world.scenario().name,
        "seed": world.seed(),
        "sim_seconds": world.time(),
        "finished": world.agents().iter().all(agents::Agent::finished),
        "winner": world.winner().map(|i| world.agents()[i].name().to_owned()),
        "standings": world.standings().iter().map(|&i| world.agents()[i].name().to_owned()).collect::<Vec<_>>(),
        "agents": agents,
    })
}

/// A readable table of a run.
#[must_use]
pub fn summary_text(world: &World) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{} (seed {}), {:.1} simulated seconds",
        world.scenario().name,
        world.seed(),
        world.time()
    );
    let _ = writeln!(
        out,
        "{:<12} {:<10} {:<19} {:>8} {:>6} {:>5} {:>7} {:>5} {:>6} {:>8} {:>8}",
        "agent",
        "body",
        "solver",
        "finish",
        "moves",
        "slips",
        "replans",
        "rests",
        "stalls",
        "min_en",
        "path"
    );
    for a in world.agents() {
        let s = a.stats();
        let finish = s
            .finish_seconds
            .map_or_else(|| "-".to_owned(), |t| format!("{t:.1}s"));
        let _ = writeln!(
            out,
            "{:<12} {:<10} {:<19} {:>8} {:>6} {:>5} {:>7} {:>5} {:>6} {:>8.1} {:>8.1}",
            a.name(),
            a.spec().body.kind_name(),
            a.solver().id(),
            finish,
            s.moves,
            s.slips,
            s.replans,
            s.rests,
            s.stalls,
            s.min_energy,
            s.path_length
        );
    }
    if world.agents().len() > 1 {
        match world.winner() {
            Some(w) => {
                let _ = writeln!(out, "winner: {}", world.agents()[w].name());
            }
            None => {
                let _ = writeln!(out, "no winner: nobody finished");
            }
        }
    }
    out
}

/// A wall file's error, naming the file once: parse and read errors already name it.
fn wall_error(path: &std::path::Path, e: &agents::AgentError) -> String {
    match e {
        agents::AgentError::Parse { .. } | agents::AgentError::Io { .. } => e.to_string(),
        _ => format!("{}: {e}", path.display()),
    }
}

/// Runs the command line; returns the exit status.
#[must_use]
pub fn main(args: &[String]) -> i32 {
    let command = match parse(args) {
        Ok(c) => c,
        Err(message) => {
            eprintln!("{message}");
            return 2;
        }
    };
    match command {
        Command::Validate(path) => match Scenario::load(&path)
            .and_then(|s| World::new_reporting(s, 1, &mut BuildReporter::new(&path).report()))
        {
            Ok(world) => {
                println!(
                    "{}: ok ({} holds, {} milestones, {} obstacles, {} agents)",
                    path.display(),
                    world.scenario().holds.len(),
                    world.roadmap().milestone_count(),
                    world.roadmap().obstacles().len(),
                    world.agents().len()
                );
                0
            }
            Err(e) => {
                eprintln!("{}", wall_error(&path, &e));
                2
            }
        },
        Command::Generate(options) => generate(&options),
        Command::Suite(options) => suite(&options),
        Command::Window(options) => match crate::app::run(&options) {
            Ok(()) => 0,
            Err(message) => {
                eprintln!("{message}");
                2
            }
        },
        Command::Render(options) => match shots::render(&options) {
            Ok(r) => {
                let what = match &options.output {
                    Output::Png(p) | Output::Frames(p) | Output::Gif(p) => p.display().to_string(),
                };
                println!(
                    "{what}: {} image{} of {}x{} up to {:.2} s, on {}",
                    r.frames,
                    if r.frames == 1 { "" } else { "s" },
                    options.image_size()[0],
                    options.image_size()[1],
                    r.last_time,
                    r.adapter
                );
                if options.follow.is_none() && matches!(options.output, Output::Png(_)) {
                    println!("(the whole wall; `--follow NAME --zoom 3` frames one climber)");
                }
                0
            }
            Err(message) => {
                eprintln!("{message}");
                2
            }
        },
        Command::Run(options) => {
            let tty = std::io::stderr().is_terminal();
            let limit = options.max_seconds;
            let outcome = simulate(&options, |t| {
                if tty {
                    let done = ((t / limit) * 30.0) as usize;
                    eprint!("\r[{:<30}] {t:.0}/{limit:.0} s", "#".repeat(done.min(30)));
                }
            });
            if tty {
                eprintln!();
            }
            let outcome = match outcome {
                Ok(o) => o,
                Err(e) => {
                    eprintln!("{}", wall_error(&options.wall, &e));
                    return 2;
                }
            };
            if options.json {
                println!("{}", summary_json(&outcome.world, Some(&outcome.pose)));
            } else {
                print!("{}", summary_text(&outcome.world));
            }
            let _ = std::io::stdout().flush();
            i32::from(!outcome.world.agents().iter().all(agents::Agent::finished))
        }
    }
}

/// `sandbox generate`: writes the wall, with a comment saying how to make it again.
fn generate(options: &GenerateOptions) -> i32 {
    let p = &options.params;
    let wall = match agents::generate::generate(p) {
        Ok(w) => w,
        Err(e) => {
            eprintln!("{e}");
            return 2;
        }
    };
    let header = format!(
        "// stick-solo scenario, format version 1 (see docs/wall-format.md).\n// Made by `sandbox generate --kind {} --direction {} --seed {} --reach {}`: solvable for hops up to {}.\n",
        p.kind.id(),
        p.direction.id(),
        p.seed,
        p.reach,
        p.reach
    );
    match wall.save_with_header(&options.out, &header) {
        Ok(()) => {
            println!(
                "{}: {} ({} holds, {} obstacles)",
                options.out.display(),
                wall.name,
                wall.holds.len(),
                wall.obstacles.len()
            );
            0
        }
        Err(e) => {
            eprintln!("{e}");
            2
        }
    }
}

/// The JSON summary of a suite: finish rates per body and direction, and every climb that
/// did not finish.
#[must_use]
pub fn suite_json(report: &SuiteReport) -> serde_json::Value {
    use serde_json::json;
    let mut bodies: Vec<&str> = Vec::new();
    for r in &report.results {
        if !bodies.contains(&r.body) {
            bodies.push(r.body);
        }
    }
    let rate = |(a, b): (usize, usize)| json!({"finished": a, "climbs": b});
    let per_body: serde_json::Map<String, serde_json::Value> = bodies
        .iter()
        .map(|&name| {
            let mut by_direction = serde_json::Map::new();
            for d in Direction::ALL {
                by_direction.insert(
                    d.id().to_owned(),
                    rate(report.rate(|r| r.body == name && r.direction == d)),
                );
            }
            let spread = |s: agents::suite::Spread| {
                json!({"mean": s.mean, "median": s.median, "worst": s.worst, "within": s.within})
            };
            let pose = report.pose(name).map(|p| {
                json!({
                    "climbs": p.climbs,
                    "crossing": spread(p.crossing),
                    "cross_through": spread(p.cross_through),
                    "bent_inwards": spread(p.inward),
                    "hands_together": spread(p.hands_together),
                    "foot_above_hips": spread(p.foot_above_hips),
                    "max_joint_step": spread(p.max_joint_step),
                })
            });
            (
                name.to_owned(),
                json!({
                    "all": rate(report.rate(|r| r.body == name)),
                    "by_direction": by_direction,
                    "pose": pose,
                }),
            )
        })
        .collect();
    let failures: Vec<serde_json::Value> = report
        .results
        .iter()
        .filter(|r| !r.finished)
        .map(|r| {
            json!({
                "wall": r.wall,
                "body": r.body,
                "seed": r.seed,
                "seconds": r.seconds,
                "stuck_reason": r.stuck_reason,
                "error": r.error,
            })
        })
        .collect();
    json!({
        "climbs": report.results.len(),
        "bodies": per_body,
        "ticks_touching_obstacles": report.results.iter().map(|r| u64::from(r.touches)).sum::<u64>(),
        "aborted_moves": report.results.iter().map(|r| u64::from(r.aborted_moves)).sum::<u64>(),
        "longest_without_progress": report.results.iter().map(|r| r.longest_without_progress).fold(0.0, f32::max),
        "wall_seconds": report.wall_seconds,
        "failures": failures,
    })
}

/// `sandbox suite`: climbs the generated walls, with a progress bar on a terminal.
fn suite(options: &SuiteOptions) -> i32 {
    let tty = std::io::stderr().is_terminal();
    let report = agents::suite::run_suite(&options.params, |done, total| {
        if tty {
            let filled = done * 30 / total.max(1);
            eprint!("\r[{:<30}] {done}/{total} climbs", "#".repeat(filled));
        }
    });
    if tty {
        eprintln!();
    }
    if options.json {
        println!("{}", suite_json(&report));
    } else {
        print!("{}", report.table());
    }
    let _ = std::io::stdout().flush();
    i32::from(report.results.iter().any(|r| !r.finished))
}
