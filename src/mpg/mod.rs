//! The MPG engine: the receding-horizon loop as a pure state machine (`fsm`)
//! and a thin async driver that runs its effects against the real parts.
//!
//! A step proposes `candidates` continuations of `horizon` tokens, rolls each
//! in the simulator from the state the body is really in after the accepted
//! prefix, keeps the `top_k` by R_phy (of the ones whose body stayed up, when
//! any did), and appends the one with the highest R_phy + beta R_sem. A
//! choice with R_sem below `epsilon`, or one that fell, re-triggers the step,
//! at most `max_retriggers` times; then the best seen is kept (an upright one
//! before any that fell) and the segment is flagged. When every attempt fell,
//! the loop first backs off: it drops the step before and chooses it again
//! from other candidates (a step backs off once; falling again, the step
//! before it backs off in its place). The open loop, the ablation without
//! this feedback, keeps its one proposal a step as it came.
use serde::{Deserialize, Serialize};
use thiserror::Error;

pub mod driver;
pub mod epsilon;
pub mod fsm;
pub mod handle;
pub mod headless;
pub mod parts;
pub mod session;
pub mod types;

pub use driver::{Engine, SaveTo};
pub use handle::EngineHandle;
pub use parts::{Parts, PartsError};

pub use types::{
    Backends, Candidate, Command, Event, SegmentState, SegmentStatus, Session, StepRecord, Summary,
};

/// The loop's knobs (the `[mpg]` table of the settings file). Defaults are the
/// paper's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MpgSettings {
    /// Tokens a step appends (H).
    pub horizon: usize,
    /// Proposals a step.
    pub candidates: usize,
    /// Discount of later tokens in R_phy.
    pub gamma: f32,
    /// Weight of R_sem against R_phy in the selection.
    pub beta: f32,
    pub temperature: f32,
    pub top_p: f32,
    /// Key frames the semantic scorer looks at (N_G).
    pub key_frames: usize,
    /// Candidates kept by R_phy before the semantic choice (K).
    pub top_k: usize,
    /// R_sem below this re-triggers the step.
    pub epsilon: f32,
    pub max_retriggers: usize,
    pub seed: u64,
    /// The "without MPG" ablation: one candidate a step, taken as it comes.
    pub open_loop: bool,
}

impl Default for MpgSettings {
    fn default() -> Self {
        MpgSettings {
            horizon: 4,
            candidates: 10,
            gamma: 0.95,
            beta: 1.0,
            temperature: 0.6,
            top_p: 0.9,
            key_frames: 4,
            top_k: 3,
            epsilon: DEFAULT_EPSILON,
            max_retriggers: 3,
            seed: 0,
            open_loop: false,
        }
    }
}

/// See `MpgSettings::epsilon`; `epsilon` tells how it was chosen.
pub const DEFAULT_EPSILON: f32 = 0.05;

/// A setting that cannot take the value asked for.
#[derive(Debug, Error, PartialEq)]
pub enum SettingError {
    #[error(
        "unknown setting `{0}` (known: horizon, candidates, gamma, beta, temperature, top_p, key_frames, top_k, epsilon, max_retriggers)"
    )]
    Unknown(String),
    #[error("setting `{name}` = {value} is out of range: {expected}")]
    OutOfRange {
        name: String,
        value: f64,
        expected: &'static str,
    },
}

impl MpgSettings {
    /// The settings of the "without MPG" ablation built from these.
    pub fn open_loop(&self) -> MpgSettings {
        MpgSettings {
            open_loop: true,
            ..self.clone()
        }
    }

    /// Proposals asked for a step (one in open loop).
    pub fn effective_candidates(&self) -> usize {
        if self.open_loop {
            1
        } else {
            self.candidates.max(1)
        }
    }

    /// Re-triggers allowed for a step (none in open loop).
    pub fn effective_retriggers(&self) -> usize {
        if self.open_loop {
            0
        } else {
            self.max_retriggers
        }
    }

    /// Change one knob by name, as the TUI's `SetParam` does.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), SettingError> {
        let out = |expected| SettingError::OutOfRange {
            name: name.to_string(),
            value,
            expected,
        };
        let count = |lo: f64, hi: f64, expected| {
            if value.fract() == 0.0 && (lo..=hi).contains(&value) {
                Ok(value as usize)
            } else {
                Err(out(expected))
            }
        };
        let real = |lo: f64, hi: f64, expected| {
            if (lo..=hi).contains(&value) {
                Ok(value as f32)
            } else {
                Err(out(expected))
            }
        };
        match name {
            "horizon" => self.horizon = count(1.0, 64.0, "a whole number from 1 to 64")?,
            "candidates" => self.candidates = count(1.0, 256.0, "a whole number from 1 to 256")?,
            "key_frames" => self.key_frames = count(1.0, 64.0, "a whole number from 1 to 64")?,
            "top_k" => self.top_k = count(1.0, 256.0, "a whole number from 1 to 256")?,
            "max_retriggers" => {
                self.max_retriggers = count(0.0, 100.0, "a whole number from 0 to 100")?
            }
            "gamma" => self.gamma = real(0.0, 1.0, "between 0 and 1")?,
            "beta" => self.beta = real(0.0, 100.0, "between 0 and 100")?,
            "temperature" => self.temperature = real(0.0, 5.0, "between 0 and 5")?,
            "top_p" => self.top_p = real(0.0, 1.0, "between 0 and 1")?,
            "epsilon" => self.epsilon = real(-1.0, 1.0, "between -1 and 1")?,
            _ => return Err(SettingError::Unknown(name.to_string())),
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers_and_set_checks_ranges() {
        let mut s = MpgSettings::default();
        assert_eq!(
            (s.horizon, s.candidates, s.top_k, s.key_frames),
            (4, 10, 3, 4)
        );
        assert_eq!(
            (s.gamma, s.beta, s.temperature, s.top_p),
            (0.95, 1.0, 0.6, 0.9)
        );
        s.set("horizon", 6.0).unwrap();
        assert_eq!(s.horizon, 6);
        assert!(matches!(
            s.set("horizon", 2.5),
            Err(SettingError::OutOfRange { .. })
        ));
        assert!(matches!(
            s.set("gamma", 1.5),
            Err(SettingError::OutOfRange { .. })
        ));
        assert_eq!(
            s.set("nope", 1.0),
            Err(SettingError::Unknown("nope".into()))
        );
        assert_eq!(s.open_loop().effective_candidates(), 1);
        assert_eq!(s.open_loop().effective_retriggers(), 0);
    }

    #[test]
    fn settings_round_trip_through_toml_with_defaults_filled() {
        let s: MpgSettings = toml::from_str("horizon = 2\n").unwrap();
        assert_eq!(s.horizon, 2);
        assert_eq!(s.candidates, 10);
        assert!(toml::from_str::<MpgSettings>("horizn = 2\n").is_err());
    }
}
