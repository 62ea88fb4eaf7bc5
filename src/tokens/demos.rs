//! Demonstrations for the planner's and generator's prompts: one short token
//! sequence per atomic action (A_dem) and every labelled clip as text plus
//! tokens (the S_dem bank SemAligner retrieves from).

use super::{Codebook, Token};
use crate::library::actions::ActionSet;
use crate::library::{Clip, Library, authored};
use crate::llm::Side;
use crate::motion::Motion;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Most tokens of an action's demonstration: enough for one cycle of the
/// action, short enough that every action fits in the generator's prompt.
pub const A_DEM_TOKENS: usize = 8;

/// One labelled clip in token form.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Demonstration {
    pub text: String,
    pub action: Option<String>,
    /// The working side of a one-sided action's clip, when known.
    #[serde(default)]
    pub side: Option<Side>,
    pub tokens: Vec<Token>,
}

/// The demonstrations of one library under one codebook.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Demonstrations {
    /// Action id to its demonstration (from the first clip of that action).
    pub a_dem: BTreeMap<String, Vec<Token>>,
    pub s_dem: Vec<Demonstration>,
}

/// A labelled clip as demonstrations see it.
pub struct LabelledClip<'a> {
    pub text: &'a str,
    pub action: Option<&'a str>,
    pub side: Option<Side>,
    pub motion: &'a Motion,
}

/// Whether a clip makes a demonstration: it has words and frames.
pub fn teaches(text: &str, motion: &Motion) -> bool {
    !text.trim().is_empty() && !motion.is_empty()
}

impl Demonstrations {
    /// Encodes every clip with text into S_dem and the first clip of each
    /// action, cut to `A_DEM_TOKENS`, into A_dem. Clips without text are
    /// skipped: a demonstration without words teaches nothing.
    pub fn from_clips<'a>(
        clips: impl IntoIterator<Item = LabelledClip<'a>>,
        codebook: &Codebook,
    ) -> Demonstrations {
        let mut demos = Demonstrations::default();
        for clip in clips {
            if !teaches(clip.text, clip.motion) {
                continue;
            }
            let text = clip.text.trim();
            let tokens = codebook.encode(clip.motion);
            if let Some(action) = clip.action {
                demos
                    .a_dem
                    .entry(action.to_string())
                    .or_insert_with(|| tokens.iter().take(A_DEM_TOKENS).copied().collect());
            }
            demos.s_dem.push(Demonstration {
                text: text.to_string(),
                action: clip.action.map(str::to_string),
                side: clip.side,
                tokens,
            });
        }
        demos
    }

    /// The demonstrations of every clip of `library`.
    pub fn build(library: &Library, codebook: &Codebook) -> Demonstrations {
        let clips = library.clips.iter().map(|c| LabelledClip {
            text: &c.text,
            action: c.action.as_deref(),
            side: side_of(c),
            motion: &c.motion,
        });
        Demonstrations::from_clips(clips, codebook)
    }

    /// The A_dem entries in action order, as the generator request takes them.
    pub fn a_dem_list(&self) -> Vec<(String, Vec<Token>)> {
        self.a_dem
            .iter()
            .map(|(a, t)| (a.clone(), t.clone()))
            .collect()
    }
}

/// The side a built-in clip of a one-sided action works with: the side of
/// the variation it was authored from (its name is the action's id and the
/// variation's label).
pub fn side_of(clip: &Clip) -> Option<Side> {
    let def = ActionSet::builtin().get(clip.action.as_deref()?)?;
    if !def.sided {
        return None;
    }
    let variation = authored::variations(def)
        .into_iter()
        .find(|v| clip.name == format!("{}_{}", def.name, v.label))?;
    Some(match variation.params.side {
        authored::Side::Left => Side::Left,
        authored::Side::Right => Side::Right,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tokens::CodebookSettings;
    use crate::tokens::test_motions::{squatting, walking};

    #[test]
    fn every_labelled_clip_is_a_demonstration_and_each_action_has_one() {
        let walk = walking(120, 1.0, 0.0, 0.0);
        let walk2 = walking(90, 1.2, 0.3, 1.0);
        let squat = squatting(90, 1.0);
        let book = Codebook::train(
            &[walk.clone(), walk2.clone(), squat.clone()],
            &CodebookSettings {
                size: 32,
                ..CodebookSettings::default()
            },
        );
        let clips = [
            ("he walks forward", Some("walk_forward"), &walk),
            ("a person walks ahead briskly", Some("walk_forward"), &walk2),
            ("he squats down", Some("squat"), &squat),
            ("", Some("squat"), &squat),
        ];
        let demos = Demonstrations::from_clips(
            clips.iter().map(|(text, action, motion)| LabelledClip {
                text,
                action: *action,
                side: None,
                motion,
            }),
            &book,
        );
        assert_eq!(demos.s_dem.len(), 3);
        assert_eq!(demos.a_dem.len(), 2);
        assert_eq!(
            demos.a_dem["walk_forward"],
            book.encode(&walk)[..A_DEM_TOKENS]
        );
        assert_eq!(demos.s_dem[2].tokens, book.encode(&squat));
        assert_eq!(demos.a_dem_list()[0].0, "squat");
    }

    #[test]
    fn built_in_clips_of_one_sided_actions_know_their_side() {
        let library = Library::builtin();
        let of = |action: &str| -> Vec<Option<Side>> {
            library
                .clips
                .iter()
                .filter(|c| c.action.as_deref() == Some(action))
                .map(side_of)
                .collect()
        };
        let waves = of("wave");
        assert!(waves.contains(&Some(Side::Left)) && waves.contains(&Some(Side::Right)));
        assert!(waves.iter().all(Option::is_some), "{waves:?}");
        assert!(of("walk_forward").iter().all(Option::is_none));
    }
}
