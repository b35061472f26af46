//! The sandbox's model, without any UI: the world being climbed, its wall file, the
//! clock, undo and redo, saving and autosave.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use agents::{AgentError, Event, Scenario, World};
use render::Particles;

/// The most undo steps kept.
const UNDO_LIMIT: usize = 200;
/// Samples kept for the plots (at 20 a second: half a minute... of 10x speed).
const SERIES_LIMIT: usize = 1200;
/// How often an edited wall is autosaved.
pub const AUTOSAVE_EVERY: Duration = Duration::from_secs(3);

/// One sample of the plotted series.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Simulated time.
    pub time: f32,
    /// Per agent: energy.
    pub energy: Vec<f32>,
    /// Per agent: the latest IK residual.
    pub residual: Vec<f32>,
}

/// A message for the status line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Status {
    /// The text.
    pub text: String,
    /// Whether it reports a failure.
    pub error: bool,
    /// When it was said: the status line shows a message for [`Status::SHOWN`] (a
    /// failure for twice that), and a failure also goes at the next action that works.
    pub at: Instant,
}

impl Status {
    /// How long the status line shows a message, in seconds.
    pub const SHOWN: f32 = 5.0;

    /// Whether the status line still shows it at `now`.
    #[must_use]
    pub fn shown(&self, now: Instant) -> bool {
        let keep = if self.error { 2.0 } else { 1.0 } * Self::SHOWN;
        now.duration_since(self.at).as_secs_f32() < keep
    }
}

/// The first line of an autosave says which file its wall came from.
const AUTOSAVE_OF: &str = "// stick-solo autosave of ";

/// The comment lines at the head of a wall file (a byte-order mark aside), each ending in
/// a newline: what a save writes back above the wall.
///
/// ```
/// use sandbox::app::session::head_comments;
/// assert_eq!(head_comments("// mine\n//\n\n(version: 1)"), "// mine\n//\n");
/// assert_eq!(head_comments("(version: 1) // not a head"), "");
/// ```
#[must_use]
pub fn head_comments(text: &str) -> String {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut head = String::new();
    for line in text.lines() {
        let t = line.trim();
        if t.starts_with("//") {
            head.push_str(line.trim_end());
            head.push('\n');
        } else if !t.is_empty() {
            break;
        }
    }
    head
}

/// An autosave read back: the wall, the file it came from and that file's head comments.
#[derive(Debug, Clone, PartialEq)]
pub struct Autosave {
    /// The autosaved wall.
    pub scenario: Scenario,
    /// The file the edits were made to, if the wall had one.
    pub origin: Option<PathBuf>,
    /// The head comments of that file, kept for its next save.
    pub header: String,
}

impl Autosave {
    /// Reads an autosave; `None` if there is none or it does not read.
    #[must_use]
    pub fn read(path: &Path) -> Option<Self> {
        let text = std::fs::read_to_string(path).ok()?;
        let scenario = Scenario::from_ron(&text, &path.display().to_string()).ok()?;
        let mut header = head_comments(&text);
        let mut origin = None;
        if let Some(rest) = header.strip_prefix(AUTOSAVE_OF) {
            let (line, tail) = rest.split_once('\n').unwrap_or((rest, ""));
            origin = Some(PathBuf::from(line));
            header = tail.to_owned();
        }
        Some(Self {
            scenario,
            origin,
            header,
        })
    }
}

/// The sandbox's state apart from the UI.
pub struct Session {
    /// The wall file, if the wall came from one (or was saved to one).
    pub path: Option<PathBuf>,
    /// The comment lines at the head of that file, written back on save.
    pub header: String,
    /// The world.
    pub world: World,
    /// Its seed.
    pub seed: u64,
    /// Whether time runs.
    pub playing: bool,
    /// Simulated seconds per real second, 0.1 to 10.
    pub speed: f32,
    /// Dust bursts for the renderer.
    pub particles: Particles,
    /// The wall and climbers as last saved or opened (to tell whether there are changes).
    saved: Scenario,
    undo: Vec<Scenario>,
    redo: Vec<Scenario>,
    /// The plotted series.
    pub series: Vec<Sample>,
    /// The latest message.
    pub status: Option<Status>,
    /// Where the autosave goes; `None` switches it off.
    pub autosave_path: Option<PathBuf>,
    last_autosave: Option<(Instant, Scenario)>,
    /// This frame's events (for sounds).
    pub events: Vec<Event>,
    /// Which world this is: a new number each time it changes (see [`Session::revision`]).
    revision: u64,
}

/// A number no session's world has had yet.
fn next_revision() -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
    NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

impl std::fmt::Debug for Session {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Session")
            .field("path", &self.path)
            .field("seed", &self.seed)
            .field("time", &self.world.time())
            .finish_non_exhaustive()
    }
}

/// Where autosaves go: `$XDG_STATE_HOME/stick-solo/autosave.ron`, else
/// `~/.local/state/stick-solo/autosave.ron`, else the temporary folder.
#[must_use]
pub fn default_autosave_path() -> PathBuf {
    let base = std::env::var_os("XDG_STATE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".local/state")))
        .unwrap_or_else(std::env::temp_dir);
    base.join("stick-solo").join("autosave.ron")
}

impl Session {
    /// A session over a scenario.
    ///
    /// # Errors
    /// The world's build error.
    pub fn new(scenario: Scenario, path: Option<PathBuf>, seed: u64) -> Result<Self, AgentError> {
        let world = World::new(scenario.clone(), seed)?;
        Ok(Self {
            path,
            header: String::new(),
            world,
            seed,
            playing: true,
            speed: 1.0,
            particles: Particles::default(),
            saved: scenario,
            undo: Vec::new(),
            redo: Vec::new(),
            series: Vec::new(),
            status: None,
            autosave_path: None,
            last_autosave: None,
            events: Vec::new(),
            revision: next_revision(),
        })
    }

    /// Opens a wall file.
    ///
    /// # Errors
    /// The load or build error (the file, line and column for a syntax error); the
    /// current wall stays open.
    pub fn open(path: &Path, seed: u64) -> Result<Self, AgentError> {
        let text = std::fs::read_to_string(path).map_err(|e| AgentError::Io {
            file: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let scenario = Scenario::from_ron(&text, &path.display().to_string())?;
        let mut session = Self::new(scenario, Some(path.to_path_buf()), seed)?;
        session.header = head_comments(&text);
        Ok(session)
    }

    /// Takes up an autosave: its wall (as an undoable edit, not yet saved) and, where it
    /// came from a file, that file as the save target, with its head comments.
    pub fn restore_autosave(&mut self, autosave: Autosave) -> bool {
        if !self.rebuild(autosave.scenario) {
            return false;
        }
        if let Some(origin) = autosave.origin {
            self.path = Some(origin);
            self.header = autosave.header;
        }
        true
    }

    /// Opens another wall in this session; on failure the current one stays and the
    /// status line says why.
    pub fn open_in_place(&mut self, path: &Path) -> bool {
        match Self::open(path, self.seed) {
            Ok(mut s) => {
                s.autosave_path = self.autosave_path.take();
                s.speed = self.speed;
                *self = s;
                self.say(format!("opened {}", path.display()), false);
                true
            }
            Err(e) => {
                let m = e.to_string();
                let m = if m.starts_with(&path.display().to_string()) {
                    m
                } else {
                    format!("{}: {m}", path.display())
                };
                self.say(m, true);
                false
            }
        }
    }

    /// Sets the status line.
    pub fn say(&mut self, text: impl Into<String>, error: bool) {
        self.status = Some(Status {
            text: text.into(),
            error,
            at: Instant::now(),
        });
    }

    /// An action worked: a failure still on the status line is out of date.
    fn succeeded(&mut self) {
        if self.status.as_ref().is_some_and(|s| s.error) {
            self.status = None;
        }
    }

    /// Changes whenever the world does (a live edit, a rebuild, an undo or redo, a restart,
    /// another wall): what shows the world compares it with the value it last saw.
    #[must_use]
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// Whether the wall differs from the one last saved or opened.
    #[must_use]
    pub fn is_dirty(&self) -> bool {
        *self.world.scenario() != self.saved
    }

    /// Saves the wall atomically (written to a temporary file, then renamed), with the
    /// head comments of the file it came from. A failed save leaves the file as it was.
    ///
    /// # Errors
    /// A message naming the file.
    pub fn save(&mut self, path: Option<&Path>) -> Result<PathBuf, String> {
        let path = path
            .map(Path::to_path_buf)
            .or_else(|| self.path.clone())
            .ok_or_else(|| "no file name: type a path to save to".to_owned())?;
        self.world
            .scenario()
            .save_with_header(&path, &self.header)
            .map_err(|e| e.to_string())?;
        self.saved = self.world.scenario().clone();
        self.path = Some(path.clone());
        self.say(format!("saved {}", path.display()), false);
        Ok(path)
    }

    /// Runs a live edit of the world. On success the wall before it goes on the undo
    /// stack; on failure nothing changes and the status line says why.
    pub fn edit<T>(&mut self, f: impl FnOnce(&mut World) -> Result<T, AgentError>) -> Option<T> {
        let before = self.world.scenario().clone();
        match f(&mut self.world) {
            Ok(v) => {
                self.succeeded();
                self.revision = next_revision();
                if *self.world.scenario() != before {
                    self.undo.push(before);
                    if self.undo.len() > UNDO_LIMIT {
                        self.undo.remove(0);
                    }
                    self.redo.clear();
                }
                Some(v)
            }
            Err(e) => {
                self.say(e.to_string(), true);
                None
            }
        }
    }

    /// Replaces the scenario and restarts the climb (for changes a running world cannot
    /// take: roadmap sampling, slip probability, adding or removing climbers). Undoable.
    pub fn rebuild(&mut self, scenario: Scenario) -> bool {
        let before = self.world.scenario().clone();
        match World::new(scenario, self.seed) {
            Ok(w) => {
                self.succeeded();
                self.world = w;
                self.revision = next_revision();
                self.particles.clear();
                self.series.clear();
                self.undo.push(before);
                self.redo.clear();
                true
            }
            Err(e) => {
                self.say(e.to_string(), true);
                false
            }
        }
    }

    fn restore(&mut self, scenario: Scenario) -> bool {
        match World::new(scenario, self.seed) {
            Ok(w) => {
                self.succeeded();
                self.world = w;
                self.revision = next_revision();
                self.particles.clear();
                self.series.clear();
                true
            }
            Err(e) => {
                self.say(e.to_string(), true);
                false
            }
        }
    }

    /// Whether there is an edit to undo.
    #[must_use]
    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    /// Whether there is an edit to redo.
    #[must_use]
    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    /// Undoes the latest edit (the climb restarts on the wall as it was).
    pub fn undo(&mut self) {
        if let Some(prev) = self.undo.pop() {
            let now = self.world.scenario().clone();
            if self.restore(prev) {
                self.redo.push(now);
            }
        }
    }

    /// Redoes the latest undone edit.
    pub fn redo(&mut self) {
        if let Some(next) = self.redo.pop() {
            let now = self.world.scenario().clone();
            if self.restore(next) {
                self.undo.push(now);
            }
        }
    }

    /// Restarts the climb on the current wall (with the current seed).
    pub fn restart(&mut self) {
        let s = self.world.scenario().clone();
        self.restore(s);
    }

    /// Advances by `dt` real seconds at the current speed when playing; keeps this
    /// frame's events and the plotted series.
    pub fn advance(&mut self, dt: f32) {
        self.events.clear();
        if self.playing && dt.is_finite() && dt > 0.0 {
            self.world.step(dt.min(0.25) * self.speed);
            self.collect();
        }
    }

    /// One simulation tick, playing or not.
    pub fn single_step(&mut self) {
        self.events.clear();
        self.world.tick();
        self.collect();
    }

    fn collect(&mut self) {
        let events = self.world.drain_events();
        self.particles.observe(&events);
        self.events = events;
        let t = self.world.time();
        if self.series.last().is_none_or(|s| t - s.time >= 0.05) {
            self.series.push(Sample {
                time: t,
                energy: self
                    .world
                    .agents()
                    .iter()
                    .map(agents::Agent::energy)
                    .collect(),
                residual: self
                    .world
                    .agents()
                    .iter()
                    .map(agents::Agent::residual)
                    .collect(),
            });
            if self.series.len() > SERIES_LIMIT {
                self.series.drain(..SERIES_LIMIT / 4);
            }
        }
    }

    /// Writes the autosave if the wall changed since the last one and `AUTOSAVE_EVERY`
    /// has passed; returns whether it wrote.
    pub fn autosave(&mut self, now: Instant) -> bool {
        let Some(path) = self.autosave_path.clone() else {
            return false;
        };
        let current = self.world.scenario();
        let due = self
            .last_autosave
            .as_ref()
            .is_none_or(|(t, s)| now.duration_since(*t) >= AUTOSAVE_EVERY && s != current);
        if !due || (!self.is_dirty() && self.last_autosave.is_none()) {
            return false;
        }
        if let Some(dir) = path.parent() {
            let _ = std::fs::create_dir_all(dir);
        }
        let origin = self
            .path
            .as_ref()
            .map(|p| {
                let p = std::path::absolute(p).unwrap_or_else(|_| p.clone());
                format!("{AUTOSAVE_OF}{}\n", p.display())
            })
            .unwrap_or_default();
        match current.save_with_header(&path, &format!("{origin}{}", self.header)) {
            Ok(()) => {
                self.last_autosave = Some((now, current.clone()));
                true
            }
            Err(e) => {
                self.say(format!("autosave failed: {e}"), true);
                self.autosave_path = None;
                false
            }
        }
    }
}
