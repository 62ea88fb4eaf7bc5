//! The atomic action set: the verbs the planner may use and the library authors,
//! shipped as data in `assets/actions.toml`.

use crate::llm::{Posture, PropKind};
use serde::{Deserialize, Serialize};
use std::sync::LazyLock;

/// How an action leaves the body: the posture it starts from and ends in,
/// and whether it is the posture's idle (holding it, breathing).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Postures {
    pub start: Posture,
    pub end: Posture,
    pub idle: bool,
}

impl Postures {
    /// Does the action take the body from one posture to another?
    pub fn is_transition(&self) -> bool {
        self.start != self.end
    }
}

/// One atomic action.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Action {
    /// Identifier, e.g. `walk_forward`.
    pub name: String,
    /// Third-person verb phrase, e.g. `walks forward`.
    pub verb: String,
    pub category: String,
    /// Default length in frames at 30 fps.
    pub frames: usize,
    /// Whether the action has a left and a right version.
    pub sided: bool,
    /// Whether the action repeats to fill any length (a gait, a wave).
    pub cyclic: bool,
    pub synonyms: Vec<String>,
    /// Full sentences, each starting with "he" or "a person".
    pub phrasings: Vec<String>,
    /// Accepted range of the tempo multiplier.
    pub speed: [f32; 2],
    /// Accepted range of the range-of-motion multiplier.
    pub amplitude: [f32; 2],
    /// Accepted range of repetitions.
    pub count: [u32; 2],
    /// Posture the action starts from (standing unless set).
    #[serde(default)]
    pub start: Posture,
    /// Posture the action ends in (standing unless set).
    #[serde(default)]
    pub end: Posture,
    /// Holding its posture: what a wait, a rest or a hold becomes there.
    #[serde(default)]
    pub idle: bool,
    /// The prop the motion is made for (the box a step-up stands on, the
    /// chair a sit sits on); none when left out.
    #[serde(default)]
    pub prop: Option<PropKind>,
    /// Added after the built-in codebook was drawn: its clips give the
    /// codebook entries of their own instead of redrawing it, so every other
    /// action decodes as before (see `Codebook::train_growing`).
    #[serde(default)]
    pub extends_codebook: bool,
    /// What a clause right after this action may say that its motion does
    /// already ("step down" after a step-up, which steps back down): the
    /// offline planner plans nothing more for it.
    #[serde(default)]
    pub includes: Vec<String>,
}

impl Action {
    pub fn postures(&self) -> Postures {
        Postures {
            start: self.start,
            end: self.end,
            idle: self.idle,
        }
    }
}

/// The whole action set, in file order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActionSet {
    #[serde(rename = "action")]
    actions: Vec<Action>,
}

/// Why an action set could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ActionSetError {
    #[error("action set is not valid TOML: {0}")]
    Toml(#[from] toml::de::Error),
    #[error("action `{name}`: {problem}")]
    Invalid { name: String, problem: String },
}

const BUILTIN_TOML: &str = include_str!("../../assets/actions.toml");

static BUILTIN: LazyLock<ActionSet> = LazyLock::new(|| match ActionSet::parse(BUILTIN_TOML) {
    Ok(set) => set,
    // The file ships inside the binary and is checked by the tests, so this
    // can only fail for a broken build.
    Err(e) => panic!("assets/actions.toml: {e}"),
});

impl ActionSet {
    /// The action set shipped with the tool.
    pub fn builtin() -> &'static ActionSet {
        &BUILTIN
    }

    /// Reads and checks an action set from TOML text.
    pub fn parse(text: &str) -> Result<ActionSet, ActionSetError> {
        let set: ActionSet = toml::from_str(text)?;
        let mut seen = std::collections::BTreeSet::new();
        for a in &set.actions {
            let invalid = |problem: &str| ActionSetError::Invalid {
                name: a.name.clone(),
                problem: problem.to_string(),
            };
            if !seen.insert(a.name.as_str()) {
                return Err(invalid("is defined twice"));
            }
            if a.phrasings.len() < 3 {
                return Err(invalid("needs at least 3 phrasings"));
            }
            if let Some(p) = a
                .phrasings
                .iter()
                .find(|p| !(p.starts_with("he ") || p.starts_with("a person ")))
            {
                return Err(invalid(&format!(
                    "phrasing `{p}` must start with \"he\" or \"a person\""
                )));
            }
            if a.frames == 0 {
                return Err(invalid("frames must be positive"));
            }
            let ordered = a.speed[0] > 0.0
                && a.speed[0] <= a.speed[1]
                && a.amplitude[0] > 0.0
                && a.amplitude[0] <= a.amplitude[1]
                && a.count[0] >= 1
                && a.count[0] <= a.count[1];
            if !ordered {
                return Err(invalid(
                    "parameter ranges must be positive and ordered [low, high]",
                ));
            }
            if a.idle && a.start != a.end {
                return Err(invalid("an idle must start and end in the same posture"));
            }
        }
        Ok(set)
    }

    pub fn get(&self, name: &str) -> Option<&Action> {
        self.actions.iter().find(|a| a.name == name)
    }

    pub fn iter(&self) -> impl Iterator<Item = &Action> {
        self.actions.iter()
    }

    pub fn len(&self) -> usize {
        self.actions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    /// This set with `more` after its own actions (a library's labels);
    /// an action of `more` named like one already here is left out.
    pub fn extended(&self, more: Vec<Action>) -> ActionSet {
        let mut actions = self.actions.clone();
        for a in more {
            if self.get(&a.name).is_none() {
                actions.push(a);
            }
        }
        ActionSet { actions }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_set_covers_the_issue() {
        let set = ActionSet::builtin();
        assert!(set.len() >= 40, "{} actions", set.len());
        for name in [
            "walk_forward",
            "walk_backward",
            "side_step",
            "turn_left",
            "turn_right",
            "jog",
            "run",
            "sprint",
            "tiptoe",
            "shuffle",
            "march",
            "jump_in_place",
            "jump_forward",
            "hop",
            "jumping_jack",
            "leap",
            "squat",
            "lunge",
            "kneel",
            "sit_down",
            "stand_up",
            "crouch",
            "kick",
            "balance_one_leg",
            "leg_stretch",
            "wave",
            "wave_both_hands",
            "raise_arms",
            "clap",
            "punch",
            "jab_cross",
            "throw",
            "reach",
            "pick_up",
            "lift",
            "arm_stretch",
            "bow",
            "point",
            "spin",
            "lean_left",
            "lean_right",
            "bend_forward",
            "dance",
            "stand_idle",
            "look_around",
            "climb",
        ] {
            assert!(set.get(name).is_some(), "missing {name}");
        }
        let categories: std::collections::BTreeSet<_> =
            set.iter().map(|a| a.category.as_str()).collect();
        assert_eq!(categories.len(), 5, "{categories:?}");
    }

    #[test]
    fn verbs_are_third_person() {
        for a in ActionSet::builtin().iter() {
            let first = a.verb.split_whitespace().next().unwrap_or("");
            assert!(first.ends_with('s'), "{}: `{}`", a.name, a.verb);
        }
    }

    #[test]
    fn bad_sets_are_refused_with_the_action_named() {
        let one = |phrasings: &str| {
            format!(
                "[[action]]\nname = \"x\"\nverb = \"xs\"\ncategory = \"c\"\nframes = 10\nsided = false\n\
                 cyclic = false\nsynonyms = []\nphrasings = {phrasings}\nspeed = [1.0, 1.0]\n\
                 amplitude = [1.0, 1.0]\ncount = [1, 1]\n"
            )
        };
        let ok = one("[\"he a\", \"he b\", \"a person c\"]");
        assert!(ActionSet::parse(&ok).is_ok());
        let few = ActionSet::parse(&one("[\"he a\"]"))
            .unwrap_err()
            .to_string();
        assert!(few.contains("`x`") && few.contains("3 phrasings"), "{few}");
        let bad = ActionSet::parse(&one("[\"he a\", \"he b\", \"she c\"]")).unwrap_err();
        assert!(bad.to_string().contains("she c"), "{bad}");
        assert!(ActionSet::parse("[[action]]\nname = 3").is_err());
    }
}
