//! Matching a clause onto the atomic action set by its words.
//!
//! Each action is indexed by its head verb (the first word of its verb), the
//! heads of its synonyms (weaker, and weaker still when many actions share
//! them), its modifiers (the verb's other words: "forward", "left", "both")
//! and the bag of words of its phrasings. A clause scores an action by the
//! strongest head it names, the modifiers it agrees or disagrees with, and the
//! phrasing words it shares. Words are stemmed, and a clause's everyday words
//! gain the action set's words they stand for ("strolls", "goes" gain "walk"),
//! which count for less than the clause's own words.
use super::lexicon::{Lexicon, LexiconError};
use crate::library::actions::{ActionSet, Postures};
use crate::llm::PropKind;
use crate::text::{TextEncoder, cosine};
use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;

/// Stems a word so that inflections meet: "waving", "waves", "wave" -> "wave".
/// `same` makes spellings of one meaning one ("stood" -> "stand").
pub fn stem(word: &str, same: &BTreeMap<String, String>) -> String {
    let w = word.to_lowercase();
    let mut s = w.as_str();
    for suffix in ["ing", "ed", "es", "s"] {
        if s.len() >= suffix.len() + 3
            && s.ends_with(suffix)
            && !(suffix == "s" && (s.ends_with("ss") || s.ends_with("us")))
        {
            s = &s[..s.len() - suffix.len()];
            break;
        }
    }
    let mut out = s.to_string();
    if out.len() > 3 && out.ends_with('e') {
        out.pop();
    }
    let bytes = out.as_bytes();
    let n = bytes.len();
    if n > 3 && bytes[n - 1] == bytes[n - 2] && !b"aeiouls".contains(&bytes[n - 1]) {
        out.pop();
    }
    same.get(&out).cloned().unwrap_or(out)
}

/// Most letters an unknown word may differ from a known one and still be
/// read as it, by the word's length: short words are too easily another word.
fn spelling_tolerance(len: usize) -> usize {
    match len {
        0..=4 => 0,
        5..=7 => 1,
        _ => 2,
    }
}

/// The words a clause is read with: the lexicon, and every word the action
/// set and the lexicon know (an unknown word near one of them is a misspelling).
#[derive(Debug, Clone)]
struct Reader {
    lexicon: Arc<Lexicon>,
    /// Every known word as written.
    known: BTreeSet<String>,
    /// Every known word's stem.
    known_stems: BTreeSet<String>,
}

impl Reader {
    fn new(lexicon: Arc<Lexicon>) -> Reader {
        let mut reader = Reader {
            known: BTreeSet::new(),
            known_stems: BTreeSet::new(),
            lexicon,
        };
        let l = reader.lexicon.clone();
        let lists = [&l.stopwords, &l.subjects, &l.directions, &l.body_parts];
        let words: Vec<String> = lists.into_iter().flatten().cloned().collect();
        reader.learn(&words.join(" "));
        reader.learn(&super::extent::planner_words());
        let stems = l
            .same
            .iter()
            .flat_map(|(a, b)| [a, b])
            .chain(l.also.keys())
            .chain(l.together.iter().flat_map(|(p, _)| p))
            .chain(l.lacking.keys())
            .cloned();
        reader.known_stems.extend(stems);
        reader
    }

    /// Adds the words of a text to the known ones.
    fn learn(&mut self, text: &str) {
        for word in split_words(&text.to_lowercase().replace('-', "")) {
            self.known_stems.insert(stem(word, &self.lexicon.same));
            self.known.insert(word.to_string());
        }
    }

    fn stem(&self, word: &str) -> String {
        stem(word, &self.lexicon.same)
    }

    /// The known word an unknown one misspells: the nearest within the
    /// tolerance, starting with the same letter (typos rarely hit the first),
    /// and only when no other is as near.
    fn respelled(&self, word: &str) -> Option<String> {
        if self.known.contains(word) || self.known_stems.contains(&self.stem(word)) {
            return None;
        }
        let limit = spelling_tolerance(word.len());
        if limit == 0 {
            return None;
        }
        let first = word.chars().next()?;
        let mut best: Option<(usize, &String)> = None;
        let mut tied = false;
        for known in self.known.iter().filter(|k| k.starts_with(first)) {
            let d = strsim::osa_distance(word, known);
            if d > limit {
                continue;
            }
            match best {
                Some((b, _)) if d > b => {}
                // Two inflections of one word ("jump", "jumps") are no tie.
                Some((b, k)) if d == b => tied |= self.stem(k) != self.stem(known),
                _ => {
                    best = Some((d, known));
                    tied = false;
                }
            }
        }
        best.filter(|_| !tied).map(|(_, k)| k.clone())
    }

    /// A word the reader knows in no way: not as written, not by its stem,
    /// not as a misspelling of a known word, and not a number.
    fn is_unknown(&self, word: &str) -> bool {
        !self.known.contains(word)
            && !self.known_stems.contains(&self.stem(word))
            && !self.lexicon.stopwords.contains(word)
            && !word.chars().all(|c| c.is_ascii_digit())
            && self.respelled(word).is_none()
    }

    /// The misspelt words of a clause and how they are read.
    fn respellings(&self, clause: &str) -> Vec<(String, String)> {
        split_words(&clause.to_lowercase().replace('-', ""))
            .into_iter()
            .filter_map(|w| self.respelled(w).map(|k| (w.to_string(), k)))
            .collect()
    }

    /// The content words of a text, stemmed: hyphens joined
    /// ("counter-clockwise"), misspellings read as the word meant (when
    /// `respell`), stopwords and numbers removed, runs of stems the lexicon
    /// names read as it says, and a direction after "from" read as where a
    /// force came from, not where the body goes: "from the left", "from the
    /// right" or "from the side" becomes "lateral", "from the back" nothing.
    fn stems(&self, text: &str, respell: bool) -> Vec<String> {
        let l = &self.lexicon;
        let lower = text.to_lowercase().replace('-', "");
        let words: Vec<String> = split_words(&lower)
            .into_iter()
            .map(|w| match respell.then(|| self.respelled(w)).flatten() {
                Some(known) => known,
                None => w.to_string(),
            })
            .collect();
        let mut out = Vec::new();
        let mut after_from = false;
        for (i, word) in words.iter().enumerate() {
            let word = word.as_str();
            let next = words.get(i + 1).map(String::as_str);
            if word == "from" {
                after_from = true;
                continue;
            }
            if l.stopwords.contains(word) {
                continue;
            }
            let describes_subject =
                word.ends_with("ing") && next.is_some_and(|n| l.subjects.contains(n));
            // "looks like he fell" says how it seems, not that he looks around.
            let seems = next == Some("like") && self.stem(word) == "look";
            if describes_subject || seems {
                after_from = false;
                continue;
            }
            // "to the front" is a way to go; "in front of him" is a place.
            let stemmed = if word == "front" && i >= 2 && words[i - 2] == "to" {
                "forward".to_string()
            } else {
                self.stem(word)
            };
            // "is pushed", "gets pushed": done to the body, not by it.
            let passive = word.ends_with("ed")
                && i >= 1
                && PASSIVE_AUXILIARIES.contains(&words[i - 1].as_str());
            let stemmed = match l.passive.get(&stemmed) {
                Some(read) if passive => read.clone(),
                _ => stemmed,
            };
            let source = after_from && l.directions.contains(&stemmed);
            after_from = false;
            if source {
                if matches!(stemmed.as_str(), "left" | "right" | "side") {
                    out.push("lateral".to_string());
                }
            } else if !l.stopwords.contains(&stemmed) {
                // "to the left", "to his right": the body goes sideways.
                let sideways = matches!(stemmed.as_str(), "left" | "right")
                    && words[..i].iter().rev().take(2).any(|w| w == "to");
                out.push(stemmed);
                if sideways {
                    out.push("lateral".to_string());
                }
            }
        }
        self.rephrased(out)
    }

    /// Runs of stems the lexicon reads as other runs ("get back up" -> "get up").
    fn rephrased(&self, stems: Vec<String>) -> Vec<String> {
        let mut out = Vec::with_capacity(stems.len());
        let mut i = 0;
        'at: while i < stems.len() {
            for (run, read) in &self.lexicon.phrases {
                if stems[i..].starts_with(run) {
                    out.extend(read.iter().cloned());
                    i += run.len();
                    continue 'at;
                }
            }
            out.push(stems[i].clone());
            i += 1;
        }
        out
    }

    /// Can this word name an action (not a direction, not a body part)?
    fn can_head(&self, word: &str) -> bool {
        !self.lexicon.directions.contains(word) && !self.lexicon.body_parts.contains(word)
    }

    /// A clause's own words and the action-set words they stand for.
    fn clause(&self, clause: &str) -> ClauseWords {
        let own: BTreeSet<String> = self.stems(clause, true).into_iter().collect();
        let mut gained = BTreeSet::new();
        for (from, to) in &self.lexicon.also {
            if own.contains(from) {
                gained.extend(to.iter().map(|w| self.stem(w)));
            }
        }
        for ([a, b], to) in &self.lexicon.together {
            if own.contains(a) && own.contains(b) {
                gained.extend(to.iter().map(|w| self.stem(w)));
            }
        }
        gained.retain(|w| !own.contains(w));
        ClauseWords { own, gained }
    }
}

/// The alphabetic words of a lowercased text.
fn split_words(text: &str) -> Vec<&str> {
    text.split(|c: char| !c.is_ascii_alphabetic())
        .filter(|w| !w.is_empty())
        .collect()
}

/// A clause's own words and the action-set words they stand for.
#[derive(Debug, Clone, Default)]
struct ClauseWords {
    own: BTreeSet<String>,
    gained: BTreeSet<String>,
}

impl ClauseWords {
    fn has(&self, word: &str) -> bool {
        self.own.contains(word) || self.gained.contains(word)
    }
}

#[derive(Debug, Clone)]
struct IndexedAction {
    name: String,
    verb: String,
    frames: usize,
    sided: bool,
    head: Option<String>,
    secondary: BTreeSet<String>,
    modifiers: BTreeSet<String>,
    bag: BTreeSet<String>,
    /// The verb, synonyms and phrasings, each a sentence for the text encoder.
    texts: Vec<String>,
    postures: Postures,
    /// The prop the action is made for (a step-up's box), if any.
    prop: Option<PropKind>,
    /// The stems of each phrase a clause after it may say that it does
    /// already.
    includes: Vec<BTreeSet<String>>,
}

impl IndexedAction {
    fn matched(&self, score: f32, by_head: bool) -> ActionMatch {
        ActionMatch {
            name: self.name.clone(),
            verb: self.verb.clone(),
            frames: self.frames,
            sided: self.sided,
            score,
            by_head,
        }
    }
}

/// The best action for a clause and how sure the match is.
#[derive(Debug, Clone, PartialEq)]
pub struct ActionMatch {
    pub name: String,
    pub verb: String,
    pub frames: usize,
    pub sided: bool,
    pub score: f32,
    /// The clause named the action's verb or the head of one of its synonyms.
    pub by_head: bool,
}

/// A text encoder and, per action, the mean embedding of its sentences.
#[derive(Clone)]
struct Embedded {
    encoder: Arc<dyn TextEncoder>,
    actions: Vec<Vec<f32>>,
    /// Its cosines are trusted as matches; otherwise it only picks the
    /// closest action for a word nothing else knows, with a warning.
    matches: bool,
}

impl std::fmt::Debug for Embedded {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Embedded")
            .field("encoder", &self.encoder.name())
            .finish()
    }
}

/// The action set as the planner matches against it.
#[derive(Debug, Clone)]
pub struct ActionIndex {
    reader: Reader,
    actions: Vec<IndexedAction>,
    /// How many actions have each word as a head (of their verb or of a
    /// synonym): a synonym head many share names none of them surely.
    head_share: BTreeMap<String, usize>,
    /// When set, a clause whose words name no action is matched by meaning
    /// (or only given its closest action, for an encoder not trusted to match).
    embedded: Option<Embedded>,
}

/// Below this a clause names no action (a head is needed).
const MIN_SCORE: f32 = 1.5;
const HEAD: f32 = 3.0;
const GAINED_HEAD: f32 = 2.2;
const SYNONYM_HEAD: f32 = 2.5;
const GAINED_SYNONYM_HEAD: f32 = 1.8;
const MODIFIER_HIT: f32 = 1.0;
const MODIFIER_MISS: f32 = 0.6;
/// "forward" is what a verb means without a direction, so lacking it costs little.
const DEFAULT_DIRECTION_MISS: f32 = 0.15;
/// A clause without a side ("a sharp turn") leaves it open rather than
/// contradicting it.
const SIDE_MISS: f32 = 0.3;
const BAG: f32 = 0.2;
/// A clause naming a side fits an action that takes one ("his left hand").
const SIDED_FIT: f32 = 0.3;
/// Words before a participle that make it passive.
const PASSIVE_AUXILIARIES: [&str; 12] = [
    "is", "are", "was", "were", "be", "been", "being", "get", "gets", "got", "getting", "gotten",
];
/// Who a clause is about, when it says so before its verb.
const PRONOUNS: [&str; 8] = ["he", "she", "they", "someone", "somebody", "i", "we", "you"];
/// Least cosine between a clause and an action's text for the encoder to
/// call it a match when the words named none.
const MIN_COSINE: f32 = 0.35;
/// Least cosine for the closest action to a word nothing knows. The
/// built-in encoder gives a word outside its lists up to 0.22 with some
/// action (hash collisions: "proposes" met "cartwheel" at 0.05, "cheers"
/// at 0.22) and a word it knows 0.5 or more ("vaults" and "jump_forward"
/// 0.56).
const MIN_CLOSEST_COSINE: f32 = 0.3;

impl Default for ActionIndex {
    fn default() -> ActionIndex {
        ActionIndex::new()
    }
}

impl ActionIndex {
    /// An empty index read with the built-in lexicon.
    pub fn new() -> ActionIndex {
        ActionIndex::with_lexicon(Arc::new(Lexicon::builtin().clone()))
    }

    /// An empty index read with `lexicon`.
    pub fn with_lexicon(lexicon: Arc<Lexicon>) -> ActionIndex {
        ActionIndex {
            reader: Reader::new(lexicon),
            actions: Vec::new(),
            head_share: BTreeMap::new(),
            embedded: None,
        }
    }

    /// The action set's own text: id, verb ("walks forward"), synonyms,
    /// phrasings, default length at 30 fps, whether it takes a side.
    pub fn add_action(
        &mut self,
        name: &str,
        verb: &str,
        synonyms: &[String],
        phrasings: &[String],
        frames: usize,
        sided: bool,
    ) {
        let r = &self.reader;
        let verb_words = r.stems(verb, false);
        let head = verb_words.first().filter(|w| r.can_head(w)).cloned();
        let modifiers: BTreeSet<String> = verb_words
            .iter()
            .filter(|w| Some(*w) != head.as_ref())
            .cloned()
            .collect();
        let secondary: BTreeSet<String> = synonyms
            .iter()
            .filter_map(|s| r.stems(s, false).into_iter().next())
            .filter(|w| {
                Some(w) != head.as_ref() && r.can_head(w) && !r.lexicon.light_verbs.contains(w)
            })
            .collect();
        for word in secondary.iter().chain(&head) {
            *self.head_share.entry(word.clone()).or_insert(0) += 1;
        }
        let bag = phrasings
            .iter()
            .chain(synonyms)
            .flat_map(|p| r.stems(p, false))
            .filter(|w| {
                Some(w) != head.as_ref()
                    && !modifiers.contains(w)
                    && !r.lexicon.directions.contains(w)
            })
            .collect();
        let texts = std::iter::once(format!("he {verb}"))
            .chain(synonyms.iter().map(|s| format!("he {s}")))
            .chain(phrasings.iter().cloned())
            .collect::<Vec<String>>();
        for text in &texts {
            self.reader.learn(text);
        }
        self.embedded = None;
        self.actions.push(IndexedAction {
            postures: Postures::default(),
            prop: None,
            includes: Vec::new(),
            texts,
            name: name.to_string(),
            verb: verb.to_string(),
            frames,
            sided,
            head,
            secondary,
            modifiers,
            bag,
        });
    }

    fn indexed(&self, name: &str) -> Option<&IndexedAction> {
        self.actions.iter().find(|a| a.name == name)
    }

    fn indexed_mut(&mut self, name: &str) -> Option<&mut IndexedAction> {
        self.actions.iter_mut().find(|a| a.name == name)
    }

    /// The postures an action starts from and ends in (standing unless set).
    pub fn set_postures(&mut self, name: &str, postures: Postures) {
        if let Some(a) = self.indexed_mut(name) {
            a.postures = postures;
        }
    }

    /// The prop an action is made for: the body stands or sits on it.
    pub fn set_prop(&mut self, name: &str, prop: Option<PropKind>) {
        if let Some(a) = self.indexed_mut(name) {
            a.prop = prop;
        }
    }

    /// What a clause after the action may say that its motion does already.
    pub fn set_includes(&mut self, name: &str, phrases: &[String]) {
        let stems: Vec<BTreeSet<String>> = phrases
            .iter()
            .map(|p| self.word_stems(p))
            .filter(|s| !s.is_empty())
            .collect();
        if let Some(a) = self.indexed_mut(name) {
            a.includes = stems;
        }
    }

    /// Whether `clause`, right after action `previous`, says something that
    /// action's motion does already: it holds every word of one of the
    /// action's `includes` phrases ("step back down" holds "step down").
    pub fn already_done(&self, previous: &str, clause: &str) -> bool {
        let Some(a) = self.indexed(previous) else {
            return false;
        };
        let words = self.word_stems(clause);
        a.includes.iter().any(|phrase| phrase.is_subset(&words))
    }

    /// The stems of a text's words, as typed: no phrase of the lexicon read
    /// into another ("step down" stays itself).
    fn word_stems(&self, text: &str) -> BTreeSet<String> {
        let lower = text.to_lowercase().replace('-', "");
        split_words(&lower)
            .into_iter()
            .map(|w| self.reader.stem(w))
            .collect()
    }

    /// The index of an action set (the built-in one, or a person's own)
    /// under the built-in lexicon; an entry of its `lacking` table that names
    /// an action this set does not have is left out.
    pub fn from_action_set(set: &ActionSet) -> ActionIndex {
        let mut lexicon = Lexicon::builtin().clone();
        lexicon.lacking.retain(|_, l| set.get(&l.action).is_some());
        ActionIndex::read_with(set, Arc::new(lexicon))
    }

    /// The index of an action set read with `lexicon`, whose `lacking`
    /// entries must name actions of the set.
    pub fn from_action_set_with(
        set: &ActionSet,
        lexicon: Lexicon,
    ) -> Result<ActionIndex, LexiconError> {
        if let Some((stem, l)) = lexicon
            .lacking
            .iter()
            .find(|(_, l)| set.get(&l.action).is_none())
        {
            return Err(lexicon.lacking_error(
                stem,
                format!("`{}` is not an action of the action set", l.action),
            ));
        }
        Ok(ActionIndex::read_with(set, Arc::new(lexicon)))
    }

    fn read_with(set: &ActionSet, lexicon: Arc<Lexicon>) -> ActionIndex {
        let mut index = ActionIndex::with_lexicon(lexicon);
        for a in set.iter() {
            index.add_action(
                &a.name,
                &a.verb,
                &a.synonyms,
                &a.phrasings,
                a.frames,
                a.sided,
            );
            index.set_postures(&a.name, a.postures());
            index.set_prop(&a.name, a.prop);
            index.set_includes(&a.name, &a.includes);
        }
        index
    }

    /// An action of the set by its id, as a match of no particular score.
    pub fn get(&self, name: &str) -> Option<ActionMatch> {
        self.indexed(name).map(|a| a.matched(0.0, false))
    }

    /// The postures an action starts from and ends in, `None` for an id
    /// not in the set.
    pub fn postures(&self, name: &str) -> Option<Postures> {
        self.indexed(name).map(|a| a.postures)
    }

    /// The prop an action is made for, `None` for one made for the bare
    /// floor or an id not in the set.
    pub fn prop(&self, name: &str) -> Option<PropKind> {
        self.indexed(name)?.prop
    }

    /// The actions with their postures, in the set's order.
    pub fn all_postures(&self) -> impl Iterator<Item = (&str, &str, Postures)> {
        self.actions
            .iter()
            .map(|a| (a.name.as_str(), a.verb.as_str(), a.postures))
    }

    /// The motion the action set lacks that a clause names, with the action
    /// the lexicon plans instead: (the clause's word, the action).
    pub fn lacking(&self, clause: &str) -> Option<(String, ActionMatch)> {
        let lower = clause.to_lowercase().replace('-', "");
        split_words(&lower).into_iter().find_map(|word| {
            let key = self.reader.stem(word);
            let lacking = self.reader.lexicon.lacking.get(&key)?;
            let action = self.indexed(&lacking.action)?;
            Some((word.to_string(), action.matched(0.0, false)))
        })
    }

    /// The word a text names a seat by ("a bench", "the stool"): the last
    /// that is "chair" or that the lexicon reads as it ("take a seat on the
    /// stool" sits on a stool).
    pub fn seat_named(&self, text: &str) -> Option<String> {
        let lower = text.to_lowercase();
        let also = &self.reader.lexicon.also;
        split_words(&lower)
            .into_iter()
            .rfind(|w| {
                let key = self.reader.stem(w);
                key == "chair"
                    || also
                        .get(&key)
                        .is_some_and(|a| a.iter().any(|x| x == "chair"))
            })
            .map(str::to_string)
    }

    /// The misspelt words of a clause with the known words they are read as.
    pub fn respellings(&self, clause: &str) -> Vec<(String, String)> {
        self.reader.respellings(clause)
    }

    /// Matches by meaning through `encoder` where a clause's words name no
    /// action ("he saunters" with an encoder that knows "saunter").
    pub fn with_encoder(self, encoder: Arc<dyn TextEncoder>) -> ActionIndex {
        self.embedded_with(encoder, true)
    }

    /// Uses `encoder` only to find the closest action for a clause whose
    /// words neither the action set nor the lexicon know (`closest`): for an
    /// encoder whose cosines are too coarse to call a match.
    pub fn with_closest_encoder(self, encoder: Arc<dyn TextEncoder>) -> ActionIndex {
        self.embedded_with(encoder, false)
    }

    fn embedded_with(mut self, encoder: Arc<dyn TextEncoder>, matches: bool) -> ActionIndex {
        // Each sentence alone, then their mean: a sentence encoder blurs a
        // run of sentences into one, and one stray phrasing should not decide.
        let actions = self
            .actions
            .iter()
            .map(|a| {
                let texts: Vec<&str> = a.texts.iter().map(String::as_str).collect();
                let mut mean = vec![0.0f32; encoder.dim()];
                for v in encoder.encode_batch(&texts) {
                    mean.iter_mut().zip(&v).for_each(|(m, x)| *m += x);
                }
                mean
            })
            .collect();
        self.embedded = Some(Embedded {
            encoder,
            actions,
            matches,
        });
        self
    }

    pub fn len(&self) -> usize {
        self.actions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    /// Action ids with their verbs, in the set's order (for prompts).
    pub fn verbs(&self) -> impl Iterator<Item = (&str, &str)> {
        self.actions
            .iter()
            .map(|a| (a.name.as_str(), a.verb.as_str()))
    }

    /// Does the clause name the head of any action? (Decides whether an
    /// "and" joins two actions or two words of one.)
    pub fn names_an_action(&self, clause: &str) -> bool {
        let words = self.reader.clause(clause);
        self.actions
            .iter()
            .any(|a| self.head_score(a, &words) > 0.0)
    }

    /// The best action for a clause, `None` when nothing reaches the
    /// threshold: by its words, else by meaning through the encoder.
    pub fn best(&self, clause: &str) -> Option<ActionMatch> {
        self.nearest(clause)
            .filter(|m| m.score >= MIN_SCORE)
            .or_else(|| {
                self.matching_by_meaning(clause)
                    .filter(|(_, c)| *c >= MIN_COSINE)
                    .map(|(m, _)| m)
            })
    }

    /// For a clause whose verb is a word nothing knows (not an action's
    /// word, not the lexicon's, not a misspelling of either): that word and
    /// the closest action, by meaning when an encoder is set and finds one,
    /// else by the clause's other words; `None` when neither has anything
    /// to go on ("he proposes": no cartwheel picked by a hash collision).
    /// The verb is the first word of a command ("moonwalk") or the word
    /// after its subject ("he slashes with a sword"); a clause that is no
    /// action ("the sky is blue", "slowly") gives `None`.
    pub fn closest(&self, clause: &str) -> Option<(String, ActionMatch)> {
        let lower = clause.to_lowercase().replace('-', "");
        let words = split_words(&lower);
        let lexicon = &self.reader.lexicon;
        let is_subject = |w: &str| PRONOUNS.contains(&w) || lexicon.subjects.contains(w);
        let at = words
            .iter()
            .position(|w| !lexicon.stopwords.contains(*w) && !is_subject(w))?;
        // "do a cartwheel", "perform an arabesque": the light verb commands,
        // the word after it is the motion.
        let commanded = at == 0 || words[..at].iter().any(|w| lexicon.light_verbs.contains(*w));
        let after_subject = words[..at].iter().any(|w| is_subject(w));
        let verb = words[at];
        if !(commanded || after_subject) || !self.reader.is_unknown(verb) {
            return None;
        }
        // Without its light verb: "does" alone is one with "he does a
        // cartwheel", whatever is done.
        let content: Vec<&str> = words
            .iter()
            .copied()
            .filter(|w| !lexicon.light_verbs.contains(*w))
            .collect();
        let found = self
            .by_meaning(&content.join(" "))
            .filter(|(_, cosine)| *cosine >= MIN_CLOSEST_COSINE)
            .map(|(m, _)| m)
            .or_else(|| self.ranked(clause).into_iter().find(|m| m.score > 0.0))?;
        Some((verb.to_string(), found))
    }

    /// The best action however weak the match (`None` only for an empty
    /// set): by its words when they name an action's head, else by meaning
    /// when an encoder is set.
    pub fn nearest(&self, clause: &str) -> Option<ActionMatch> {
        let by_words = self.ranked(clause).into_iter().next()?;
        if by_words.by_head {
            return Some(by_words);
        }
        Some(
            self.matching_by_meaning(clause)
                .map(|(m, _)| m)
                .unwrap_or(by_words),
        )
    }

    /// `by_meaning` through an encoder trusted to match.
    fn matching_by_meaning(&self, clause: &str) -> Option<(ActionMatch, f32)> {
        self.embedded
            .as_ref()
            .filter(|e| e.matches)
            .and(self.by_meaning(clause))
    }

    /// The action whose sentences the encoder finds closest, with the cosine.
    fn by_meaning(&self, clause: &str) -> Option<(ActionMatch, f32)> {
        let embedded = self.embedded.as_ref()?;
        let query = embedded.encoder.encode(clause);
        let (i, similarity) = embedded
            .actions
            .iter()
            .map(|a| cosine(&query, a))
            .enumerate()
            .max_by(|x, y| x.1.total_cmp(&y.1))?;
        let action = self.actions.get(i)?;
        Some((action.matched(similarity, false), similarity))
    }

    /// Every action scored against a clause, best first. Ties go to the action
    /// with fewer modifiers (the plain form), then to the set's order.
    pub fn ranked(&self, clause: &str) -> Vec<ActionMatch> {
        let words = self.reader.clause(clause);
        let mut scored: Vec<(f32, f32, &IndexedAction)> = self
            .actions
            .iter()
            .map(|a| {
                let head = self.head_score(a, &words);
                (
                    head + modifier_score(a, &words) + bag_score(a, &words),
                    head,
                    a,
                )
            })
            .collect();
        scored.sort_by(|x, y| {
            y.0.total_cmp(&x.0)
                .then(x.2.modifiers.len().cmp(&y.2.modifiers.len()))
        });
        scored
            .into_iter()
            .map(|(score, head, action)| action.matched(score, head > 0.0))
            .collect()
    }

    /// The strongest way the clause names the action: its verb in the
    /// clause's own words, then gained, then a synonym's head.
    fn head_score(&self, action: &IndexedAction, words: &ClauseWords) -> f32 {
        let mut best: f32 = 0.0;
        if let Some(head) = &action.head {
            if words.own.contains(head) {
                best = HEAD;
            } else if words.gained.contains(head) {
                best = GAINED_HEAD;
            }
        }
        for word in &action.secondary {
            let share = self.head_share.get(word).copied().unwrap_or(1).max(1) as f32;
            let weight = if words.own.contains(word) {
                SYNONYM_HEAD
            } else if words.gained.contains(word) {
                GAINED_SYNONYM_HEAD
            } else {
                continue;
            };
            best = best.max(weight / share.sqrt());
        }
        best
    }
}

fn modifier_score(action: &IndexedAction, words: &ClauseWords) -> f32 {
    let side_named = words.has("left") || words.has("right");
    let sided_fit = if action.sided && side_named {
        SIDED_FIT
    } else {
        0.0
    };
    sided_fit
        + action
            .modifiers
            .iter()
            .map(|m| {
                let side = m == "left" || m == "right";
                if words.has(m) {
                    MODIFIER_HIT
                } else if m == "forward" {
                    -DEFAULT_DIRECTION_MISS
                } else if side && action.sided {
                    0.0
                } else if side && !side_named {
                    -SIDE_MISS
                } else {
                    -MODIFIER_MISS
                }
            })
            .sum::<f32>()
}

fn bag_score(action: &IndexedAction, words: &ClauseWords) -> f32 {
    BAG * words.own.iter().filter(|w| action.bag.contains(*w)).count() as f32
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A few actions written the way the action set writes them.
    pub(crate) fn small_index() -> ActionIndex {
        let mut actions = ActionIndex::new();
        let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
        actions.add_action(
            "walk_forward",
            "walks forward",
            &s(&["strolls forward"]),
            &s(&["he walks forward", "a person walks ahead"]),
            60,
            false,
        );
        actions.add_action(
            "walk_back",
            "walks backward",
            &s(&["backs up"]),
            &s(&["he walks backwards"]),
            60,
            false,
        );
        actions.add_action(
            "turn_left",
            "turns left",
            &[],
            &s(&["he turns to the left"]),
            40,
            false,
        );
        actions.add_action(
            "turn_right",
            "turns right",
            &[],
            &s(&["he turns to the right"]),
            40,
            false,
        );
        actions.add_action(
            "jump",
            "jumps in place",
            &s(&["hops"]),
            &s(&["he jumps up"]),
            32,
            false,
        );
        actions.add_action(
            "wave",
            "waves",
            &s(&["greets"]),
            &s(&["he waves his hand"]),
            48,
            true,
        );
        actions.add_action("squat", "squats", &[], &s(&["he squats down"]), 48, false);
        actions.add_action(
            "sit_down",
            "sits down",
            &[],
            &s(&["he sits down on a chair"]),
            48,
            false,
        );
        actions
    }

    #[test]
    fn light_verbs_subject_participles_pushes_and_sides_read_by_their_context() {
        let index = ActionIndex::from_action_set(ActionSet::builtin());
        let best = |clause: &str| index.best(clause).map(|m| m.name);
        assert_eq!(
            best("a person gets down on the knees").as_deref(),
            Some("kneel")
        );
        assert_eq!(best("he gets up").as_deref(), Some("stand_up"));
        assert_ne!(best("a human goes around").as_deref(), Some("kneel"));
        assert_eq!(
            best("a walking person is pushed to their left").as_deref(),
            Some("side_step")
        );
        assert_eq!(
            best("he gets shoved from the side").as_deref(),
            Some("side_step")
        );
        assert_ne!(
            best("he looks like he got shoved from behind").as_deref(),
            Some("look_around")
        );
        assert_eq!(
            best("he jumps to the front").as_deref(),
            Some("jump_forward")
        );
        assert_eq!(
            best("he moves his left hand in front of him in circles").as_deref(),
            Some("wave")
        );
    }

    #[test]
    fn the_closest_action_needs_a_cosine_above_the_encoders_noise() {
        use crate::library::actions::ActionSet;
        let set = ActionSet::builtin();
        let encoder = Arc::new(crate::text::BuiltinEncoder::new(set));
        let index = ActionIndex::from_action_set(set).with_closest_encoder(encoder);
        let closest = |c: &str| index.closest(c).map(|(w, m)| (w, m.name));
        assert_eq!(
            closest("he vaults over a fence"),
            Some(("vaults".to_string(), "jump_forward".to_string()))
        );
        for clause in [
            "proposes",
            "he meditates",
            "she curtsies",
            "he cheers",
            "he does burpees",
        ] {
            assert_eq!(closest(clause), None, "{clause}");
        }
    }

    #[test]
    fn an_encoder_matches_by_meaning_where_the_words_name_nothing() {
        use crate::text::{BuiltinEncoder, Lexicon};
        let concepts = Lexicon::from_groups([
            ("walk".to_string(), vec!["walk", "saunter", "amble"]),
            ("jump".to_string(), vec!["jump", "spring"]),
        ]);
        let encoder = Arc::new(BuiltinEncoder::with_lexicon(concepts, 256));
        let words_only = small_index();
        assert_eq!(words_only.best("he saunters along"), None);
        let index = small_index().with_encoder(encoder);
        assert_eq!(
            index.best("he saunters along").map(|m| m.name).as_deref(),
            Some("walk_forward")
        );
        assert_eq!(
            index
                .best("a person walks backwards")
                .map(|m| m.name)
                .as_deref(),
            Some("walk_back")
        );
        assert_eq!(index.best("the stock market closed"), None);
    }

    #[test]
    fn stems_meet_across_inflections() {
        let same = &Lexicon::builtin().same;
        let stem = |w: &str| super::stem(w, same);
        assert_eq!(stem("waving"), stem("wave"));
        assert_eq!(stem("waves"), stem("wave"));
        assert_eq!(stem("running"), stem("run"));
        assert_eq!(stem("walked"), stem("walks"));
        assert_eq!(stem("backwards"), stem("backward"));
        assert_eq!(stem("lying"), stem("lies"));
        assert_eq!(stem("cross"), "cross");
    }

    #[test]
    fn clauses_reach_the_action_a_person_would_name() {
        let actions = small_index();
        let best = |c: &str| actions.best(c).map(|m| m.name);
        assert_eq!(best("a person strolls").as_deref(), Some("walk_forward"));
        assert_eq!(
            best("the human is walking backwards").as_deref(),
            Some("walk_back")
        );
        assert_eq!(
            best("someone turns to the right").as_deref(),
            Some("turn_right")
        );
        assert_eq!(
            best("turning counterclockwise").as_deref(),
            Some("turn_left")
        );
        assert_eq!(best("a man is waving").as_deref(), Some("wave"));
        assert_eq!(best("he sits").as_deref(), Some("sit_down"));
        assert_eq!(best("the quick brown fox"), None);
        // Back and forth goes out first; pacing is walking.
        for clause in ["he walks back and forth", "the person paces back and forth"] {
            assert_eq!(best(clause).as_deref(), Some("walk_forward"), "{clause}");
        }
    }
}
