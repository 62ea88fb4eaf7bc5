//! The offline planner: split the text into clauses in time order, match each
//! onto the action set (or, for a motion the set lacks, onto the nearest
//! action, said in a warning), size each segment from counts, steps and
//! durations, and keep the body's posture through the plan.
use super::actions::{ActionIndex, ActionMatch};
use super::repair::{repair, seat};
use crate::llm::{LlmError, Plan, Planner, Posture, Prop, PropKind, Segment, Side};
use crate::motion::TOOL_FPS;
use crate::tokens::FRAMES_PER_TOKEN;
use async_trait::async_trait;

/// Words that end one clause and start the next, in time order.
const SEQUENCERS: &[&[&str]] = &[
    &["and", "then"],
    &["after", "that"],
    &["and", "afterwards"],
    &["afterwards"],
    &["followed", "by"],
    &["then"],
    &["before"],
    &["while"],
    &["next"],
    &["finally"],
    &["and", "finally"],
    &["until"],
];

/// Frames of one walking step at a natural cadence (about two steps a second).
const FRAMES_PER_STEP: usize = 16;

const NUMBERS: &[(&str, usize)] = &[
    ("one", 1),
    ("two", 2),
    ("three", 3),
    ("four", 4),
    ("five", 5),
    ("six", 6),
    ("seven", 7),
    ("eight", 8),
    ("nine", 9),
    ("ten", 10),
    ("eleven", 11),
    ("twelve", 12),
    ("several", 3),
    ("multiple", 3),
    ("few", 3),
    ("couple", 2),
    ("half", 0),
];

/// How often and how long a clause asks for, and on which side.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Extent {
    pub count: Option<usize>,
    pub steps: Option<usize>,
    pub seconds: Option<f32>,
    pub side: Option<Side>,
}

/// Words the planner itself reads (sequencers, numbers, units, sides), so
/// that a misspelling is not read as one of them.
pub fn planner_words() -> String {
    let sequencers = SEQUENCERS.iter().flat_map(|s| s.iter().copied());
    let numbers = NUMBERS.iter().map(|(w, _)| *w);
    let units = [
        "after",
        "times",
        "steps",
        "seconds",
        "minutes",
        "left",
        "right",
        "thrice",
        "repeatedly",
        "floor",
        "ground",
        "chair",
        "bench",
        "seat",
        "box",
    ];
    sequencers
        .chain(numbers)
        .chain(units)
        .collect::<Vec<_>>()
        .join(" ")
}

/// One clause of the text, lowercased, with whether it happened before the
/// clause it follows ("sits down after walking").
#[derive(Debug, Clone, PartialEq)]
struct Clause {
    text: String,
    earlier: bool,
}

#[derive(Debug, Clone)]
pub struct OfflinePlanner {
    actions: ActionIndex,
}

impl OfflinePlanner {
    pub fn new(actions: ActionIndex) -> OfflinePlanner {
        OfflinePlanner { actions }
    }

    pub fn actions(&self) -> &ActionIndex {
        &self.actions
    }

    /// The clauses of a text in time order.
    pub fn clauses(&self, text: &str) -> Vec<String> {
        let mut ordered: Vec<String> = Vec::new();
        for clause in self.split(text) {
            if clause.earlier && !ordered.is_empty() {
                let at = ordered.len() - 1;
                ordered.insert(at, clause.text);
            } else {
                ordered.push(clause.text);
            }
        }
        ordered
    }

    fn split(&self, text: &str) -> Vec<Clause> {
        let lower = text.to_lowercase();
        let words = tokenize(&lower);
        let mut clauses = Vec::new();
        let mut current: Vec<&str> = Vec::new();
        let mut earlier = false;
        let mut i = 0;
        while i < words.len() {
            let word = words[i].as_str();
            if matches!(word, "," | ";" | "." | "!" | "?") {
                push_clause(&mut clauses, &mut current, &mut earlier, false);
                i += 1;
                continue;
            }
            if let Some(len) = sequencer_at(&words, i) {
                push_clause(&mut clauses, &mut current, &mut earlier, false);
                i += len;
                continue;
            }
            if word == "after" {
                push_clause(&mut clauses, &mut current, &mut earlier, true);
                i += 1;
                continue;
            }
            if word == "and" && self.and_joins_actions(&current, &words[i + 1..]) {
                push_clause(&mut clauses, &mut current, &mut earlier, false);
                i += 1;
                continue;
            }
            current.push(word);
            i += 1;
        }
        push_clause(&mut clauses, &mut current, &mut earlier, false);
        clauses
    }

    /// "walks forward and turns" joins two actions; "jumps up and down" and
    /// "left and right" join two words of one.
    fn and_joins_actions(&self, before: &[&str], after: &[String]) -> bool {
        let next: Vec<&str> = after
            .iter()
            .map(String::as_str)
            .take_while(|w| !matches!(*w, "," | ";" | "." | "!" | "?" | "and"))
            .collect();
        self.actions.names_an_action(&before.join(" "))
            && self.actions.names_an_action(&next.join(" "))
    }

    /// The segment a clause asks for, `None` when it names no action.
    pub fn segment_for(&self, clause: &str) -> Option<Segment> {
        let found = self.actions.best(clause)?;
        Some(self.segment_from(&found, format!("he {}", found.verb), clause))
    }

    /// The segment of `found`, worded `text`, with the side, count,
    /// duration and prop the clause asks for.
    pub fn segment_from(&self, found: &ActionMatch, text: String, clause: &str) -> Segment {
        let extent = extent(clause);
        let mut segment = Segment::new(text, &found.name, segment_frames(found.frames, &extent));
        let d = &mut segment.detail;
        d.side = extent.side.filter(|_| found.sided);
        d.count = extent.count.map(|c| c as u32);
        d.seconds = extent.seconds;
        let sits = self
            .actions
            .postures(&found.name)
            .is_some_and(|p| p.end == Posture::Sitting && p.start != Posture::Sitting);
        d.prop = prop_named(clause, sits);
        segment
    }

    /// The segment for a clause that names a motion the action set lacks:
    /// the nearest action the lexicon gives, with a warning naming both.
    fn approximated(&self, clause: &str) -> Option<Segment> {
        let (word, found) = self.actions.lacking(clause)?;
        let mut segment = self.segment_from(&found, format!("he {}", found.verb), clause);
        segment.detail.warnings.push(format!(
            "{word} is not in the action set; planned as {}",
            found.name
        ));
        Some(segment)
    }

    /// The segment for a clause with a word nothing knows: the closest
    /// action, with a warning naming both.
    fn closest(&self, clause: &str) -> Option<Segment> {
        let (word, found) = self.actions.closest(clause)?;
        let mut segment = self.segment_from(&found, format!("he {}", found.verb), clause);
        segment.detail.warnings.push(format!(
            "\"{word}\" names no action in the set; planned as {}, the closest",
            found.name
        ));
        Some(segment)
    }

    /// The plan for a text, without any model: every clause that names a
    /// motion or a wait becomes a segment, and so does one with a word
    /// nothing knows (as its closest action, with a warning).
    pub fn plan_text(&self, text: &str) -> Result<Plan, LlmError> {
        if text.trim().is_empty() {
            return Err(LlmError::EmptyPrompt);
        }
        let mut segments = Vec::new();
        let mut notes = Vec::new();
        for clause in self.clauses(text) {
            match self
                .segment_for(&clause)
                .or_else(|| self.approximated(&clause))
                .or_else(|| self.closest(&clause))
            {
                Some(mut segment) => {
                    for (typed, read) in self.actions.respellings(&clause) {
                        segment
                            .detail
                            .warnings
                            .push(format!("read \"{typed}\" as \"{read}\""));
                    }
                    notes.push(format!("\"{clause}\" -> {}", segment.action));
                    segments.push(segment);
                }
                None => notes.push(format!("\"{clause}\" names no action; skipped")),
            }
        }
        if segments.is_empty() {
            return Err(LlmError::NoAction(text.trim().to_string()));
        }
        let mut plan = Plan {
            segments,
            cot: notes.join("; "),
        };
        repair(&mut plan, &self.actions);
        Ok(plan)
    }
}

#[async_trait]
impl Planner for OfflinePlanner {
    fn name(&self) -> String {
        "offline".to_string()
    }

    async fn plan(&self, text: &str) -> Result<Plan, LlmError> {
        self.plan_text(text)
    }
}

/// Words and punctuation marks as separate items.
fn tokenize(text: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut word = String::new();
    for c in text.chars() {
        if c.is_alphanumeric() || c == '\'' || c == '-' {
            word.push(c);
        } else {
            if !word.is_empty() {
                words.push(std::mem::take(&mut word));
            }
            if matches!(c, ',' | ';' | '.' | '!' | '?') {
                words.push(c.to_string());
            }
        }
    }
    if !word.is_empty() {
        words.push(word);
    }
    words
}

fn sequencer_at(words: &[String], at: usize) -> Option<usize> {
    SEQUENCERS
        .iter()
        .filter(|seq| {
            seq.iter()
                .enumerate()
                .all(|(k, w)| words.get(at + k).is_some_and(|x| x == w))
        })
        .map(|seq| seq.len())
        .max()
}

fn push_clause(
    clauses: &mut Vec<Clause>,
    current: &mut Vec<&str>,
    earlier: &mut bool,
    next_earlier: bool,
) {
    if !current.is_empty() {
        clauses.push(Clause {
            text: current.join(" "),
            earlier: *earlier,
        });
        current.clear();
    }
    *earlier = next_earlier;
}

fn number(word: &str) -> Option<usize> {
    word.parse()
        .ok()
        .or_else(|| NUMBERS.iter().find(|(w, _)| *w == word).map(|(_, n)| *n))
}

/// Counts ("three times", "twice"), steps ("4 steps"), durations ("for 3
/// seconds") and sides ("left", "right") in a clause.
pub fn extent(clause: &str) -> Extent {
    let lower = clause.to_lowercase();
    let words = tokenize(&lower);
    let mut out = Extent::default();
    for (i, word) in words.iter().enumerate() {
        let next = words.get(i + 1).map(String::as_str).unwrap_or("");
        match word.as_str() {
            "once" => out.count = Some(1),
            "twice" => out.count = Some(2),
            "thrice" => out.count = Some(3),
            "repeatedly" => out.count = out.count.or(Some(3)),
            "left" => out.side = Some(Side::Left),
            "right" => out.side = Some(Side::Right),
            _ => {}
        }
        let Some(n) = number(word) else { continue };
        let n = if word == "half" { 0 } else { n };
        match next {
            "times" | "time" => out.count = Some(n.max(1)),
            "steps" | "step" => out.steps = Some(n.max(1)),
            "of" if matches!(words.get(i + 2).map(String::as_str), Some("steps")) => {
                out.steps = Some(n.max(1))
            }
            "seconds" | "second" | "secs" | "sec" | "s" => out.seconds = Some(n as f32),
            "minutes" | "minute" => out.seconds = Some(60.0 * n as f32),
            "a" if word == "half" => out.seconds = Some(0.5),
            _ => {}
        }
    }
    out
}

/// The prop a clause names: a box to step onto, or the seat a sitting
/// clause sits on (a chair, a bench, or nothing named; not the floor).
fn prop_named(clause: &str, sits: bool) -> Option<Prop> {
    let lower = clause.to_lowercase();
    let words = tokenize(&lower);
    let has = |w: &str| words.iter().any(|x| x == w || x == &format!("{w}s"));
    if has("box") && !sits {
        return Some(Prop {
            kind: PropKind::Box,
            ..seat()
        });
    }
    let on_floor = has("floor") || has("ground");
    (sits && !on_floor).then(seat)
}

/// A segment's length: a duration wins, then steps, then a count of the
/// action's default length; rounded to whole tokens.
pub fn segment_frames(default_frames: usize, extent: &Extent) -> usize {
    let frames = if let Some(seconds) = extent.seconds {
        (seconds * TOOL_FPS).round() as usize
    } else if let Some(steps) = extent.steps {
        steps * FRAMES_PER_STEP
    } else {
        default_frames * extent.count.unwrap_or(1)
    };
    let tokens = (frames + FRAMES_PER_TOKEN / 2) / FRAMES_PER_TOKEN;
    tokens.max(1) * FRAMES_PER_TOKEN
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::llm::offline::actions::tests::small_index;

    fn planner() -> OfflinePlanner {
        OfflinePlanner::new(small_index())
    }

    #[test]
    fn clauses_split_on_sequencers_and_keep_time_order() {
        let p = planner();
        assert_eq!(
            p.clauses("Walk forward, then jump and then wave. After that squat"),
            ["walk forward", "jump", "wave", "squat"]
        );
        assert_eq!(
            p.clauses("he sits down after walking"),
            ["walking", "he sits down"]
        );
        assert_eq!(
            p.clauses("walks forward and turns left"),
            ["walks forward", "turns left"]
        );
        assert_eq!(p.clauses("jumps up and down"), ["jumps up and down"]);
        assert_eq!(p.clauses("waves while walking"), ["waves", "walking"]);
    }

    #[test]
    fn counts_steps_durations_and_sides_size_the_segment() {
        assert_eq!(extent("jump three times").count, Some(3));
        assert_eq!(extent("wave twice with the left hand").count, Some(2));
        assert_eq!(
            extent("wave twice with the left hand").side,
            Some(Side::Left)
        );
        assert_eq!(extent("walk for 3 seconds").seconds, Some(3.0));
        assert_eq!(extent("walks 4 steps forward").steps, Some(4));
        assert_eq!(extent("a couple of steps back").steps, Some(2));
        assert_eq!(segment_frames(60, &extent("walk for 3 seconds")), 88);
        assert_eq!(segment_frames(32, &extent("jump three times")), 96);
        assert_eq!(segment_frames(60, &extent("walk")), 64);
        for text in [
            "walk",
            "jump twice",
            "walk 5 steps",
            "wave for half a second",
        ] {
            assert_eq!(
                segment_frames(44, &extent(text)) % FRAMES_PER_TOKEN,
                0,
                "{text}"
            );
        }
    }

    #[test]
    fn plans_name_actions_and_refuse_empty_or_actionless_text() {
        let p = planner();
        let plan = p
            .plan_text("A person walks forward, then waves with his right hand twice")
            .unwrap();
        let actions: Vec<&str> = plan.segments.iter().map(|s| s.action.as_str()).collect();
        assert_eq!(actions, ["walk_forward", "wave"]);
        assert_eq!(plan.segments[1].text, "he waves");
        assert_eq!(plan.segments[1].detail.side, Some(Side::Right));
        assert_eq!(plan.segments[1].detail.count, Some(2));
        assert_eq!(plan.segments[1].frames, 96);
        assert_eq!(plan.motions(), "he walks forward, he waves");
        assert!(matches!(p.plan_text("   "), Err(LlmError::EmptyPrompt)));
        assert!(matches!(
            p.plan_text("the sky is blue"),
            Err(LlmError::NoAction(_))
        ));
    }

    #[test]
    fn a_verb_nothing_knows_is_planned_as_the_closest_action_with_a_warning() {
        let p = planner();
        for text in ["he moonwalks, then waves", "moonwalk, then wave"] {
            let plan = p.plan_text(text).unwrap();
            assert_eq!(plan.segments.len(), 2, "{text}: {plan:?}");
            assert_eq!(plan.segments[1].action, "wave");
            let warning = plan.segments[0].detail.warnings.join(" ");
            assert!(
                warning.contains("moonwalk") && warning.contains(&plan.segments[0].action),
                "{text}: {warning}"
            );
        }
        // A fragment or a sentence that is no action stays out of the plan.
        let plan = p.plan_text("walk forward, then slowly").unwrap();
        assert_eq!(plan.segments.len(), 1, "{plan:?}");
    }
}
