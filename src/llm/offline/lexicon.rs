//! The offline planner's words as data (`assets/lexicon.toml`, or the config
//! directory's own `lexicon.toml`): stopwords, spellings made one, everyday
//! words for the action set's verbs, word pairs and runs that mean something
//! of their own, and the motions the action set lacks with their nearest action.
use serde::Deserialize;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::sync::LazyLock;
use toml::Spanned;

/// The name of the lexicon file, in `assets/` and in the config directory.
pub const FILE_NAME: &str = "lexicon.toml";

const BUILTIN_TOML: &str = include_str!("../../../assets/lexicon.toml");

static BUILTIN: LazyLock<Lexicon> =
    LazyLock::new(
        || match Lexicon::parse(BUILTIN_TOML, "assets/lexicon.toml") {
            Ok(lexicon) => lexicon,
            // The file ships inside the binary and is checked by the tests, so
            // this can only fail for a broken build.
            Err(e) => panic!("{e}"),
        },
    );

/// Why a lexicon could not be read: the file, the line and the key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{path}:{line}: key `{key}`: {reason}")]
pub struct LexiconError {
    pub path: String,
    pub line: usize,
    pub key: String,
    pub reason: String,
}

/// A motion the action set lacks and the action planned in its place.
#[derive(Debug, Clone, PartialEq)]
pub struct Lacking {
    pub action: String,
    /// Where the entry is, for errors found once the action set is known.
    pub line: usize,
}

/// The words the offline planner reads clauses with.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Lexicon {
    /// Where it was read from, for errors.
    pub source: String,
    pub stopwords: BTreeSet<String>,
    pub subjects: BTreeSet<String>,
    pub directions: BTreeSet<String>,
    pub body_parts: BTreeSet<String>,
    pub light_verbs: BTreeSet<String>,
    /// Stem to the stem it is one with.
    pub same: BTreeMap<String, String>,
    /// Stem to the action-set words it stands for.
    pub also: BTreeMap<String, Vec<String>>,
    /// Two stems to the action-set words they stand for together.
    pub together: Vec<([String; 2], Vec<String>)>,
    /// A run of stems read as another run.
    pub phrases: Vec<(Vec<String>, Vec<String>)>,
    /// Stem of a motion the set lacks to the action planned instead.
    pub lacking: BTreeMap<String, Lacking>,
    /// Stem of a verb whose passive ("is pushed") says what is done to the
    /// body, to the stem that passive reads as.
    pub passive: BTreeMap<String, String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    stopwords: Vec<Spanned<String>>,
    subjects: Vec<Spanned<String>>,
    directions: Vec<Spanned<String>>,
    body_parts: Vec<Spanned<String>>,
    light_verbs: Vec<Spanned<String>>,
    same: BTreeMap<String, Spanned<String>>,
    also: BTreeMap<String, Spanned<String>>,
    together: BTreeMap<String, Spanned<String>>,
    #[serde(default)]
    phrases: BTreeMap<String, Spanned<String>>,
    #[serde(default)]
    lacking: BTreeMap<String, Spanned<String>>,
    #[serde(default)]
    passive: BTreeMap<String, Spanned<String>>,
}

impl Lexicon {
    /// The lexicon shipped with the tool.
    pub fn builtin() -> &'static Lexicon {
        &BUILTIN
    }

    /// The config directory's `lexicon.toml` when there is one, else the
    /// built-in lexicon.
    pub fn load(config_dir: Option<&Path>) -> Result<Lexicon, LexiconError> {
        let Some(path) = config_dir
            .map(|d| d.join(FILE_NAME))
            .filter(|p| p.is_file())
        else {
            return Ok(Lexicon::builtin().clone());
        };
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(&path).map_err(|e| LexiconError {
            path: shown.clone(),
            line: 0,
            key: String::new(),
            reason: format!("cannot be read ({e})"),
        })?;
        Lexicon::parse(&text, &shown)
    }

    /// Reads and checks a lexicon from TOML text; `source` names it in errors.
    pub fn parse(text: &str, source: &str) -> Result<Lexicon, LexiconError> {
        let line_of = |offset: usize| 1 + text[..offset.min(text.len())].matches('\n').count();
        let error = |offset: usize, key: &str, reason: String| LexiconError {
            path: source.to_string(),
            line: line_of(offset),
            key: key.to_string(),
            reason,
        };
        let file: File = toml::from_str(text).map_err(|e| {
            let offset = e.span().map(|s| s.start).unwrap_or(0);
            error(offset, "", e.message().to_string())
        })?;
        let words = |key: &str, value: &Spanned<String>| -> Result<Vec<String>, LexiconError> {
            let words: Vec<String> = value
                .get_ref()
                .split_whitespace()
                .map(str::to_string)
                .collect();
            let bad = words.is_empty()
                || words
                    .iter()
                    .any(|w| !w.chars().all(|c| c.is_ascii_lowercase() || c == '_'));
            if bad {
                return Err(error(
                    value.span().start,
                    key,
                    format!(
                        "`{}` must be lowercase words (a-z), separated by spaces",
                        value.get_ref()
                    ),
                ));
            }
            Ok(words)
        };
        let key_words = |section: &str, key: &str, value: &Spanned<String>, n: Option<usize>| {
            let name = format!("{section}.{key}");
            let parts: Vec<String> = key.split_whitespace().map(str::to_string).collect();
            let fits = n.is_none_or(|n| parts.len() == n)
                && !parts.is_empty()
                && parts
                    .iter()
                    .all(|w| w.chars().all(|c| c.is_ascii_lowercase()));
            if !fits {
                let wanted = match n {
                    Some(1) => "one lowercase word".to_string(),
                    Some(n) => format!("{n} lowercase words"),
                    None => "lowercase words".to_string(),
                };
                return Err(error(
                    value.span().start,
                    &name,
                    format!("must be {wanted}"),
                ));
            }
            Ok((name, parts))
        };
        let set =
            |section: &str, list: &[Spanned<String>]| -> Result<BTreeSet<String>, LexiconError> {
                list.iter()
                    .enumerate()
                    .map(|(i, w)| {
                        let key = format!("{section}[{i}]");
                        match words(&key, w)?.as_slice() {
                            [one] => Ok(one.clone()),
                            _ => Err(error(w.span().start, &key, "must be one word".into())),
                        }
                    })
                    .collect()
            };
        let mut lexicon = Lexicon {
            source: source.to_string(),
            stopwords: set("stopwords", &file.stopwords)?,
            subjects: set("subjects", &file.subjects)?,
            directions: set("directions", &file.directions)?,
            body_parts: set("body_parts", &file.body_parts)?,
            light_verbs: set("light_verbs", &file.light_verbs)?,
            ..Lexicon::default()
        };
        for (key, value) in &file.same {
            let (name, _) = key_words("same", key, value, Some(1))?;
            match words(&name, value)?.as_slice() {
                [one] => lexicon.same.insert(key.clone(), one.clone()),
                _ => return Err(error(value.span().start, &name, "must be one word".into())),
            };
        }
        for (key, value) in &file.passive {
            let (name, _) = key_words("passive", key, value, Some(1))?;
            match words(&name, value)?.as_slice() {
                [one] => lexicon.passive.insert(key.clone(), one.clone()),
                _ => return Err(error(value.span().start, &name, "must be one word".into())),
            };
        }
        for (key, value) in &file.also {
            let (name, _) = key_words("also", key, value, Some(1))?;
            lexicon.also.insert(key.clone(), words(&name, value)?);
        }
        for (key, value) in &file.together {
            let (name, parts) = key_words("together", key, value, Some(2))?;
            let pair = [parts[0].clone(), parts[1].clone()];
            lexicon.together.push((pair, words(&name, value)?));
        }
        for (key, value) in &file.phrases {
            let (name, parts) = key_words("phrases", key, value, None)?;
            lexicon.phrases.push((parts, words(&name, value)?));
        }
        for (key, value) in &file.lacking {
            let (name, _) = key_words("lacking", key, value, Some(1))?;
            match words(&name, value)?.as_slice() {
                [action] => lexicon.lacking.insert(
                    key.clone(),
                    Lacking {
                        action: action.clone(),
                        line: line_of(value.span().start),
                    },
                ),
                _ => {
                    return Err(error(
                        value.span().start,
                        &name,
                        "must name one action id".into(),
                    ));
                }
            };
        }
        // Longer runs first, so "get back up" wins over a shorter run inside it.
        lexicon
            .phrases
            .sort_by_key(|p| std::cmp::Reverse(p.0.len()));
        Ok(lexicon)
    }

    /// An error about one `lacking` entry, found once the action set is known.
    pub fn lacking_error(&self, stem: &str, reason: String) -> LexiconError {
        LexiconError {
            path: self.source.clone(),
            line: self.lacking.get(stem).map(|l| l.line).unwrap_or(0),
            key: format!("lacking.{stem}"),
            reason,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_builtin_lexicon_reads_and_keeps_no_typo_entries() {
        let lexicon = Lexicon::builtin();
        assert!(lexicon.stopwords.contains("the"));
        assert_eq!(lexicon.same["stood"], "stand");
        assert_eq!(lexicon.also["wait"], ["stand", "still"]);
        assert!(lexicon.together.iter().any(|(p, _)| p == &["get", "up"]));
        assert_eq!(lexicon.lacking["juggl"].action, "throw");
        assert_eq!(lexicon.passive["push"], "stagger");
        for typo in ["huiman", "perfom"] {
            assert!(!lexicon.stopwords.contains(typo), "{typo}");
        }
        assert!(!lexicon.also.contains_key("proce"));
    }

    #[test]
    fn errors_name_the_file_line_and_key() {
        let good = BUILTIN_TOML;
        let bad = good.replacen("stood = \"stand\"", "stood = \"Stand Up\"", 1);
        let err = Lexicon::parse(&bad, "my/lexicon.toml").unwrap_err();
        let line = 1 + bad[..bad.find("stood =").unwrap()].matches('\n').count();
        assert_eq!(err.line, line, "{err}");
        assert_eq!(err.key, "same.stood");
        assert!(
            err.to_string()
                .starts_with(&format!("my/lexicon.toml:{line}: key `same.stood`"))
        );
        let bad = good.replacen("\"lift foot\"", "\"lift\"", 1);
        let err = Lexicon::parse(&bad, "x.toml").unwrap_err();
        assert_eq!(err.key, "together.lift", "{err}");
        let err = Lexicon::parse("stopwords = [", "x.toml").unwrap_err();
        assert_eq!(err.line, 1, "{err}");
        let err = Lexicon::parse(&format!("unknown = 1\n{good}"), "x.toml").unwrap_err();
        assert!(err.reason.contains("unknown"), "{err}");
    }

    #[test]
    fn a_lexicon_in_the_config_dir_replaces_the_builtin_one() {
        let dir = tempfile::tempdir().unwrap();
        assert_eq!(
            &Lexicon::load(Some(dir.path())).unwrap(),
            Lexicon::builtin()
        );
        let own = BUILTIN_TOML.replacen("twirl = \"spin\"", "twirl = \"dance\"", 1);
        std::fs::write(dir.path().join(FILE_NAME), own).unwrap();
        let loaded = Lexicon::load(Some(dir.path())).unwrap();
        assert_eq!(loaded.also["twirl"], ["dance"]);
        std::fs::write(dir.path().join(FILE_NAME), "same = 3\n").unwrap();
        let err = Lexicon::load(Some(dir.path())).unwrap_err();
        assert!(err.path.ends_with(FILE_NAME), "{err}");
    }
}
