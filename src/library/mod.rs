//! Motion libraries: the built-in atomic action set authored in code, and a
//! person's own mocap imported from BVH, HumanML3D or AMASS.

use crate::motion::Motion;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::sync::LazyLock;

pub mod actions;
pub mod authored;
pub mod calibrate;
pub mod import;
pub mod labels;
pub mod stats;
pub mod store;

pub use actions::{Action, ActionSet};

/// Which libraries are active (the `[library]` table of the settings file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LibrarySettings {
    /// `builtin`, the name of a library made by `icmpg library import`, or
    /// a list of them used together (`["builtin", "studio"]`).
    pub active: ActiveNames,
}

impl Default for LibrarySettings {
    fn default() -> LibrarySettings {
        LibrarySettings {
            active: ActiveNames::One(store::BUILTIN.to_string()),
        }
    }
}

/// One library name or several, as the settings file and `--library` give them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ActiveNames {
    One(String),
    Many(Vec<String>),
}

impl ActiveNames {
    /// From `--library`'s `NAME[,NAME]`.
    pub fn parse(list: &str) -> ActiveNames {
        let names: Vec<String> = list
            .split(',')
            .map(str::trim)
            .filter(|n| !n.is_empty())
            .map(str::to_string)
            .collect();
        match <[String; 1]>::try_from(names) {
            Ok([one]) => ActiveNames::One(one),
            Err(names) => ActiveNames::Many(names),
        }
    }

    /// The names in order, repeats dropped; an empty name means the
    /// built-in library.
    pub fn names(&self) -> Vec<String> {
        let given: Vec<&str> = match self {
            ActiveNames::One(n) => vec![n.as_str()],
            ActiveNames::Many(ns) => ns.iter().map(String::as_str).collect(),
        };
        let mut names: Vec<String> = Vec::new();
        for n in given {
            let n = match n.trim() {
                "" => store::BUILTIN,
                n => n,
            };
            if !names.iter().any(|x| x == n) {
                names.push(n.to_string());
            }
        }
        names
    }

    /// Whether `name` is among the active libraries.
    pub fn contains(&self, name: &str) -> bool {
        self.names().iter().any(|n| n == name)
    }
}

/// Why a motion could not be authored.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum LibraryError {
    #[error("unknown action `{0}`; `icmpg library list` shows the action set")]
    UnknownAction(String),
    #[error("action `{action}`: {param} = {value} is outside its range {low}..={high}")]
    OutOfRange {
        action: String,
        param: &'static str,
        value: f32,
        low: f32,
        high: f32,
    },
    #[error("action `{action}`: {frames} frames is too short or too long (allowed {low}..={high})")]
    Frames {
        action: String,
        frames: usize,
        low: usize,
        high: usize,
    },
}

/// One labelled motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Clip {
    pub name: String,
    /// What the motion shows, as a sentence ("he walks forward").
    pub text: String,
    /// The atomic action it shows, when known.
    pub action: Option<String>,
    /// 30 fps, starting at the origin facing +Z.
    pub motion: Motion,
}

static BUILTIN: LazyLock<Library> = LazyLock::new(Library::author_builtin);

/// A named set of clips.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Library {
    pub name: String,
    pub clips: Vec<Clip>,
}

impl Library {
    /// Every action of the built-in set in each of its variations, labelled
    /// with one of its phrasings (the same every time).
    pub fn builtin() -> Library {
        BUILTIN.clone()
    }

    fn author_builtin() -> Library {
        let mut clips = Vec::new();
        for action in ActionSet::builtin().iter() {
            for (k, variation) in authored::variations(action).into_iter().enumerate() {
                // The variations come from the action's own ranges, so they
                // always generate; a failure here is a bug the tests catch.
                let Ok(motion) = authored::generate(&action.name, &variation.params) else {
                    continue;
                };
                clips.push(Clip {
                    name: format!("{}_{}", action.name, variation.label),
                    text: action.phrasings[k % action.phrasings.len()].clone(),
                    action: Some(action.name.clone()),
                    motion,
                });
            }
        }
        Library {
            name: "builtin".to_string(),
            clips,
        }
    }

    /// A hash of everything in the library (names, texts, every number of
    /// every motion), hex: equal libraries hash equal on every platform.
    pub fn content_hash(&self) -> String {
        let mut h = Sha256::new();
        let text = |h: &mut Sha256, s: &str| {
            h.update((s.len() as u64).to_le_bytes());
            h.update(s.as_bytes());
        };
        text(&mut h, &self.name);
        h.update((self.clips.len() as u64).to_le_bytes());
        for c in &self.clips {
            text(&mut h, &c.name);
            text(&mut h, &c.text);
            text(&mut h, c.action.as_deref().unwrap_or("\u{0}"));
            let m = &c.motion;
            h.update(m.fps.to_le_bytes());
            h.update((m.len() as u64).to_le_bytes());
            for (r, pose) in m.root.iter().zip(&m.rotations) {
                for v in r.to_array() {
                    h.update(v.to_le_bytes());
                }
                for q in pose {
                    for v in q.to_array() {
                        h.update(v.to_le_bytes());
                    }
                }
            }
        }
        hex::encode(h.finalize())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn active_libraries_are_a_name_or_a_list() {
        let parse = |t: &str| toml::from_str::<LibrarySettings>(t).map(|s| s.active.names());
        assert_eq!(parse("active = \"studio\"").unwrap(), ["studio"]);
        assert_eq!(
            parse("active = [\"builtin\", \"studio\", \"builtin\"]").unwrap(),
            ["builtin", "studio"]
        );
        assert_eq!(parse("").unwrap(), ["builtin"]);
        assert!(parse("active = 3").is_err());
        assert_eq!(
            ActiveNames::parse("builtin, studio").names(),
            ["builtin", "studio"]
        );
        assert_eq!(
            ActiveNames::parse("studio"),
            ActiveNames::One("studio".into())
        );
        assert!(ActiveNames::parse(",").names().is_empty());
        let written = toml::to_string(&LibrarySettings::default()).unwrap();
        assert_eq!(written.trim(), "active = \"builtin\"");
    }

    #[test]
    fn content_hash_sees_every_change() {
        let lib = Library {
            name: "t".into(),
            clips: vec![Clip {
                name: "a".into(),
                text: "he stands still".into(),
                action: Some("stand_idle".into()),
                motion: Motion::standing(10),
            }],
        };
        let base = lib.content_hash();
        assert_eq!(base.len(), 64);
        assert_eq!(base, lib.clone().content_hash());
        let mut moved = lib.clone();
        moved.clips[0].motion.root[3].x += 1e-4;
        assert_ne!(base, moved.content_hash());
        let mut renamed = lib.clone();
        renamed.clips[0].text = "he waits".into();
        assert_ne!(base, renamed.content_hash());
    }
}
