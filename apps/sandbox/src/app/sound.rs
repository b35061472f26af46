//! Sound effects, synthesized here: a knock for a grab, a scrape for a slip, a low
//! sigh for a rest, a chime for the finish. With no audio device the sandbox runs
//! silently and says so once.

use std::num::NonZero;

use agents::{Event, EventKind};

/// Samples per second of the clips.
pub const SAMPLE_RATE: u32 = 44_100;

/// The sandbox's sounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sound {
    /// A hand or foot grips a hold.
    Grab,
    /// A slip.
    Slip,
    /// A rest begins.
    Rest,
    /// The finish.
    Finish,
}

impl Sound {
    /// The sound an event makes, if any.
    #[must_use]
    pub fn of(event: &Event) -> Option<Self> {
        match event.kind {
            EventKind::Grab { .. } => Some(Self::Grab),
            EventKind::Slip { .. } => Some(Self::Slip),
            EventKind::RestStart => Some(Self::Rest),
            EventKind::Finish => Some(Self::Finish),
            _ => None,
        }
    }
}

/// A deterministic noise source (the same clip every run).
fn noise(i: usize) -> f32 {
    let mut x = (i as u32).wrapping_mul(0x9E37_79B9) ^ 0x5BD1_E995;
    x ^= x >> 13;
    x = x.wrapping_mul(0x85EB_CA6B);
    x ^= x >> 16;
    (x as f32 / u32::MAX as f32) * 2.0 - 1.0
}

/// A clip's mono samples at [`SAMPLE_RATE`], in -1 to 1.
///
/// ```
/// use sandbox::app::sound::{clip, Sound};
/// let c = clip(Sound::Finish);
/// assert!(c.len() > 10_000 && c.iter().all(|s| s.abs() <= 1.0));
/// ```
#[must_use]
pub fn clip(sound: Sound) -> Vec<f32> {
    let sr = SAMPLE_RATE as f32;
    let (seconds, f): (f32, Box<dyn Fn(f32, usize) -> f32>) = match sound {
        Sound::Grab => (
            0.09,
            Box::new(|t, _| (std::f32::consts::TAU * 180.0 * t).sin() * (-t * 60.0).exp() * 0.6),
        ),
        Sound::Slip => (
            0.45,
            Box::new(|t, i| {
                let env = (t * 20.0).min(1.0) * (-t * 6.0).exp();
                (noise(i) * 0.7 + (std::f32::consts::TAU * (420.0 - 500.0 * t) * t).sin() * 0.3)
                    * env
                    * 0.5
            }),
        ),
        Sound::Rest => (
            0.7,
            Box::new(|t, _| {
                let env = (t * 8.0).min(1.0) * (-t * 3.0).exp();
                (std::f32::consts::TAU * (220.0 - 60.0 * t) * t).sin() * env * 0.35
            }),
        ),
        Sound::Finish => (
            0.9,
            Box::new(|t, _| {
                let notes = [523.25, 659.25, 783.99];
                let k = ((t / 0.2) as usize).min(2);
                let local = t - k as f32 * 0.2;
                (std::f32::consts::TAU * notes[k] * t).sin() * (-local * 5.0).exp() * 0.4
            }),
        ),
    };
    let n = (seconds * sr) as usize;
    (0..n)
        .map(|i| f(i as f32 / sr, i).clamp(-1.0, 1.0))
        .collect()
}

/// The audio output, if there is one.
pub struct Audio {
    sink: Option<rodio::MixerDeviceSink>,
    /// Whether sounds are switched off.
    pub muted: bool,
    /// Why there is no sound, to say once.
    pub unavailable: Option<String>,
}

impl std::fmt::Debug for Audio {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Audio")
            .field("open", &self.sink.is_some())
            .field("muted", &self.muted)
            .finish_non_exhaustive()
    }
}

impl Audio {
    /// Opens the default audio device; without one, a silent `Audio` that says why.
    #[must_use]
    pub fn open() -> Self {
        match rodio::DeviceSinkBuilder::open_default_sink() {
            Ok(mut sink) => {
                sink.log_on_drop(false);
                Self {
                    sink: Some(sink),
                    muted: false,
                    unavailable: None,
                }
            }
            Err(e) => Self::silent(format!("no audio device ({e}); running silently")),
        }
    }

    /// No output at all (tests, `--mute`).
    #[must_use]
    pub fn silent(why: impl Into<String>) -> Self {
        Self {
            sink: None,
            muted: false,
            unavailable: Some(why.into()),
        }
    }

    /// Whether sound can be heard (a device, not muted).
    #[must_use]
    pub fn is_audible(&self) -> bool {
        self.sink.is_some() && !self.muted
    }

    /// Plays the sounds of these events (at most one of each kind at a time).
    pub fn play(&self, events: &[Event]) {
        let Some(sink) = &self.sink else { return };
        if self.muted {
            return;
        }
        let mut played: Vec<Sound> = Vec::new();
        for s in events.iter().filter_map(Sound::of) {
            if played.contains(&s) {
                continue;
            }
            played.push(s);
            let (Some(ch), Some(sr)) = (NonZero::new(1u16), NonZero::new(SAMPLE_RATE)) else {
                return;
            };
            sink.mixer()
                .add(rodio::buffer::SamplesBuffer::new(ch, sr, clip(s)));
        }
    }
}
