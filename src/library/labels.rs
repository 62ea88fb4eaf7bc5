//! The active libraries as the loop sees them: their clips together, each
//! clip tagged with the action it shows, and the action set grown by every
//! label that means no built-in action ("slash", "golf swing").
//!
//! A label means a built-in action when the import already named one
//! ("walk back" -> walk_backward) or when the planner's own matching finds
//! one for "he <label>" ("bye" -> wave); otherwise it becomes an action of
//! its own, with the label's words as its verb, so the planner can plan it
//! and the generator finds its clips as that action's demonstrations.
//! `load_active` loads them from the store by the names the settings give.

use super::actions::{Action, ActionSet};
use super::store::{BUILTIN, StoreError, load_named};
use super::{Clip, Library, LibrarySettings};
use crate::llm::offline::ActionIndex;
use std::collections::BTreeMap;

/// The category new actions are listed under.
pub const LIBRARY_CATEGORY: &str = "library";

/// The libraries a run uses, combined.
#[derive(Debug, Clone)]
pub struct ActiveLibrary {
    /// The names as given, joined by `+` ("builtin+studio").
    pub name: String,
    /// Every clip of every library, as stored (its content hash keys the
    /// codebook cache, so it is the one `library import` built).
    pub library: Library,
    /// The clips again, each tagged with its action (built-in or new).
    pub tagged: Vec<Clip>,
    /// The library each clip came from, in clip order.
    pub sources: Vec<String>,
    /// Built-in actions and the new ones.
    pub actions: ActionSet,
    /// New action name to the library whose label made it.
    pub new_actions: BTreeMap<String, String>,
}

impl ActiveLibrary {
    /// `libraries` (name, library) combined, in the order given.
    pub fn combine(libraries: Vec<(String, Library)>) -> Result<ActiveLibrary, StoreError> {
        let name = libraries
            .iter()
            .map(|(n, _)| n.as_str())
            .collect::<Vec<_>>()
            .join("+");
        if let Some((empty, _)) = libraries.iter().find(|(_, l)| l.clips.is_empty()) {
            return Err(StoreError::Empty(empty.clone()));
        }
        let builtin = ActionSet::builtin();
        let matcher = Matcher::new(builtin);
        let mut sources = Vec::new();
        let mut clips = Vec::new();
        let mut tagged = Vec::new();
        let mut new_actions: BTreeMap<String, String> = BTreeMap::new();
        let mut new_clips: BTreeMap<String, Vec<usize>> = BTreeMap::new();
        for (source, library) in libraries {
            for clip in library.clips {
                let action = match &clip.action {
                    Some(a) => Some(a.clone()),
                    None => matcher.builtin_for(&clip.text).or_else(|| {
                        let name = action_name(&clip.text)?;
                        new_actions.entry(name.clone()).or_insert(source.clone());
                        new_clips.entry(name.clone()).or_default().push(clips.len());
                        Some(name)
                    }),
                };
                tagged.push(Clip {
                    action,
                    ..clip.clone()
                });
                sources.push(source.clone());
                clips.push(clip);
            }
        }
        let more = new_clips
            .iter()
            .map(|(name, at)| new_action(name, &clips[at[0]].text, at.iter().map(|&i| &clips[i])))
            .collect();
        Ok(ActiveLibrary {
            library: Library {
                name: name.clone(),
                clips,
            },
            name,
            tagged,
            sources,
            actions: builtin.extended(more),
            new_actions,
        })
    }

    /// The built-in library alone.
    pub fn builtin() -> ActiveLibrary {
        // The built-in library is never empty, so combining it cannot fail.
        match ActiveLibrary::combine(vec![(BUILTIN.to_string(), Library::builtin())]) {
            Ok(active) => active,
            Err(e) => unreachable!("the built-in library: {e}"),
        }
    }

    /// The library the clip at `index` came from.
    pub fn source(&self, index: usize) -> &str {
        self.sources.get(index).map_or(BUILTIN, String::as_str)
    }

    /// The library an action of the set came from: the one whose label
    /// made it, else the built-in set.
    pub fn action_source(&self, action: &str) -> &str {
        self.new_actions.get(action).map_or(BUILTIN, String::as_str)
    }

    /// The clip at `index` as `library/clip`, as demonstrations are named.
    pub fn clip_id(&self, index: usize) -> String {
        let clip = self.tagged.get(index).map_or("", |c| c.name.as_str());
        format!("{}/{clip}", self.source(index))
    }
}

/// Finds the built-in action a bare label means, by its words: as the
/// planner matches a clause ("dash" -> run), else by every word of the label
/// being the start or end of a word of one action's synonyms or phrasings
/// ("bye" -> wave, through "wave goodbye"; "byebye" reads as "bye").
/// Matching by meaning is left out: with no words in common it joins
/// unrelated motions ("golf swing" is no leg stretch).
struct Matcher<'a> {
    actions: &'a ActionSet,
    index: ActionIndex,
}

impl<'a> Matcher<'a> {
    fn new(actions: &'a ActionSet) -> Matcher<'a> {
        Matcher {
            actions,
            index: ActionIndex::from_action_set(actions),
        }
    }

    fn builtin_for(&self, label: &str) -> Option<String> {
        let words = words_of(label);
        if words.is_empty() {
            return None;
        }
        let clause = format!("he {}", words.join(" "));
        if let Some(m) = self.index.best(&clause) {
            return Some(m.name);
        }
        let label: Vec<&str> = words
            .iter()
            .filter(|w| !matches!(w.as_str(), "he" | "a" | "person"))
            .map(|w| undoubled(w))
            .filter(|w| w.len() >= 3)
            .collect();
        if label.is_empty() {
            return None;
        }
        self.actions
            .iter()
            .find(|a| {
                let text: Vec<String> = a
                    .synonyms
                    .iter()
                    .chain(&a.phrasings)
                    .flat_map(|t| words_of(t))
                    .collect();
                label.iter().all(|w| {
                    text.iter()
                        .any(|t| t.len() > w.len() && (t.starts_with(w) || t.ends_with(w)))
                })
            })
            .map(|a| a.name.clone())
    }
}

/// Lower-case words.
fn words_of(text: &str) -> Vec<String> {
    text.to_lowercase()
        .split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(str::to_string)
        .collect()
}

/// "byebye" -> "bye": a word said twice, once.
fn undoubled(word: &str) -> &str {
    let half = word.len() / 2;
    if word.len().is_multiple_of(2) && word.is_char_boundary(half) && word[..half] == word[half..] {
        &word[..half]
    } else {
        word
    }
}

/// The action id a label makes: its words joined by `_` ("golf swing" ->
/// `golf_swing`); `None` for a label with no words.
pub fn action_name(label: &str) -> Option<String> {
    let words = words_of(label);
    (!words.is_empty()).then(|| words.join("_"))
}

/// "slash" -> "slashes", "guide" -> "guides", "golf swing" -> "golf swings"
/// (the head word is not known, so the last one takes the ending, which
/// reads right for the noun phrases labels mostly are).
fn third_person(words: &str) -> String {
    let (head, last) = match words.rsplit_once(' ') {
        Some((head, last)) => (format!("{head} "), last),
        None => (String::new(), words),
    };
    let ending = if ["s", "sh", "ch", "x", "z"]
        .iter()
        .any(|e| last.ends_with(e))
    {
        "es"
    } else {
        "s"
    };
    format!("{head}{last}{ending}")
}

/// A new action from a label and the clips that show it.
fn new_action<'a>(name: &str, label: &str, clips: impl Iterator<Item = &'a Clip>) -> Action {
    let words = name.replace('_', " ");
    let verb = third_person(&words);
    let mut frames: Vec<usize> = clips.map(|c| c.motion.len()).collect();
    frames.sort_unstable();
    let frames = frames.get(frames.len() / 2).copied().unwrap_or(30).max(1);
    let mut phrasings = vec![
        format!("he {verb}"),
        format!("a person {verb}"),
        format!("he does a {words}"),
    ];
    let label = label.trim().to_lowercase();
    if (label.starts_with("he ") || label.starts_with("a person ")) && !phrasings.contains(&label) {
        phrasings.push(label);
    }
    Action {
        name: name.to_string(),
        verb,
        category: LIBRARY_CATEGORY.to_string(),
        frames,
        sided: false,
        cyclic: false,
        synonyms: vec![words],
        phrasings,
        speed: [1.0, 1.0],
        amplitude: [1.0, 1.0],
        count: [1, 1],
        start: Default::default(),
        end: Default::default(),
        idle: false,
        prop: None,
        extends_codebook: false,
        includes: Vec::new(),
    }
}

/// The libraries `settings.active` names, combined: the built-in one by
/// default. A library that does not load is an error naming it, never a
/// fall back to another.
pub fn load_active(settings: &LibrarySettings) -> Result<ActiveLibrary, StoreError> {
    let names = settings.active.names();
    if names.is_empty() {
        return Err(StoreError::NoneActive);
    }
    let libraries = names
        .into_iter()
        .map(|name| load_named(&name).map(|library| (name, library)))
        .collect::<Result<Vec<_>, _>>()?;
    ActiveLibrary::combine(libraries)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::Motion;

    fn clip(name: &str, text: &str, action: Option<&str>, frames: usize) -> Clip {
        Clip {
            name: name.into(),
            text: text.into(),
            action: action.map(str::to_string),
            motion: Motion::standing(frames),
        }
    }

    fn studio() -> Library {
        Library {
            name: "studio".into(),
            clips: vec![
                clip("slash_a_001", "slash", None, 40),
                clip("slash_b_001", "slash", None, 60),
                clip("walk_a_001", "walk", Some("walk_forward"), 50),
                clip("bye_a_001", "bye", None, 45),
                clip("byebye_a_001", "byebye", None, 45),
                clip("dash_a_001", "dash", None, 45),
                clip("golf_001", "golf swing", None, 90),
            ],
        }
    }

    #[test]
    fn new_labels_become_actions_and_known_ones_join_the_built_in_set() {
        let active = ActiveLibrary::combine(vec![("studio".into(), studio())]).unwrap();
        let builtin = ActionSet::builtin();
        // `golf swing` is a built-in action now: only `slash` is new.
        assert_eq!(active.actions.len(), builtin.len() + 1);
        let slash = active.actions.get("slash").expect("slash is an action");
        assert_eq!(slash.verb, "slashes");
        assert_eq!(slash.category, LIBRARY_CATEGORY);
        assert_eq!(slash.frames, 60, "the median clip's length");
        assert!(ActionSet::parse(&toml::to_string(&active.actions).unwrap()).is_ok());
        assert_eq!(
            active.actions.get("golf_swing").unwrap().verb,
            "swings a golf club"
        );
        let tags: Vec<Option<&str>> = active.tagged.iter().map(|c| c.action.as_deref()).collect();
        assert_eq!(
            tags,
            [
                Some("slash"),
                Some("slash"),
                Some("walk_forward"),
                Some("wave"),
                Some("wave"),
                Some("run"),
                Some("golf_swing")
            ]
        );
        assert_eq!(active.action_source("slash"), "studio");
        assert_eq!(active.action_source("wave"), BUILTIN);
        assert_eq!(active.clip_id(1), "studio/slash_b_001");
        // The stored clips are untouched: their hash is the imported one's.
        assert_eq!(active.library.clips, studio().clips);
    }

    #[test]
    fn libraries_combine_in_order_and_an_empty_one_is_refused() {
        let active = ActiveLibrary::combine(vec![
            (BUILTIN.into(), Library::builtin()),
            ("studio".into(), studio()),
        ])
        .unwrap();
        assert_eq!(active.name, "builtin+studio");
        let n = Library::builtin().clips.len();
        assert_eq!(active.source(0), BUILTIN);
        assert_eq!(active.source(n), "studio");
        let empty = Library {
            name: "bare".into(),
            clips: vec![],
        };
        let err = ActiveLibrary::combine(vec![("bare".into(), empty)]).unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains("`bare`") && text.contains("icmpg library import"),
            "{text}"
        );
    }

    #[test]
    fn labels_make_ids_and_verbs() {
        assert_eq!(action_name("Golf swing!").as_deref(), Some("golf_swing"));
        assert_eq!(action_name(" - "), None);
        assert_eq!(third_person("slash"), "slashes");
        assert_eq!(third_person("guide"), "guides");
        assert_eq!(third_person("golf swing"), "golf swings");
    }
}
