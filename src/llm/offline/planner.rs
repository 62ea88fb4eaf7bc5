//! The offline planner: split the text into clauses in time order, match each
//! onto the action set (or, for a motion the set lacks, onto the nearest
//! action, said in a warning), size each segment from counts, steps and
//! durations, and keep the body's posture through the plan.
use super::actions::{ActionIndex, ActionMatch};
use super::extent::{SEQUENCERS, extent, segment_frames, tokenize};
use super::repair::{named_seat, repair, seat};
use crate::llm::{LlmError, Plan, Planner, Prop, PropKind, Segment};
use async_trait::async_trait;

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
        let text = match self.actions.seat_named(clause) {
            Some(seat) => named_seat(&text, &seat),
            None => text,
        };
        let mut segment = Segment::new(text, &found.name, segment_frames(found.frames, &extent));
        let d = &mut segment.detail;
        d.side = extent.side.filter(|_| found.sided);
        d.count = extent.count.map(|c| c as u32);
        d.seconds = extent.seconds;
        let sits = self
            .actions
            .postures(&found.name)
            .is_some_and(|p| p.end.sits() && !p.start.sits());
        d.prop = prop_named(clause, sits, self.actions.prop(&found.name));
        segment
    }

    /// The segment for a clause that names a motion the action set lacks:
    /// the nearest action the lexicon gives, with a warning naming both.
    fn approximated(&self, clause: &str) -> Option<Segment> {
        let (word, found) = self.actions.lacking(clause)?;
        let warning = format!("{word} is not in the action set; planned as {}", found.name);
        Some(self.stand_in(&found, clause, warning))
    }

    /// The segment for a clause with a word nothing knows: the closest
    /// action, with a warning naming both.
    fn closest(&self, clause: &str) -> Option<Segment> {
        let (word, found) = self.actions.closest(clause)?;
        let warning = format!(
            "\"{word}\" names no action in the set; planned as {}, the closest",
            found.name
        );
        Some(self.stand_in(&found, clause, warning))
    }

    /// The segment of an action planned in place of the one a clause asks
    /// for, with the warning that says so.
    fn stand_in(&self, found: &ActionMatch, clause: &str, warning: String) -> Segment {
        let mut segment = self.segment_from(found, format!("he {}", found.verb), clause);
        segment.detail.warnings.push(warning);
        segment
    }

    /// The plan for a text, without any model: every clause that names a
    /// motion or a wait becomes a segment, and so does one with a word
    /// nothing knows (as its closest action, with a warning).
    pub fn plan_text(&self, text: &str) -> Result<Plan, LlmError> {
        if text.trim().is_empty() {
            return Err(LlmError::EmptyPrompt);
        }
        let mut segments: Vec<Segment> = Vec::new();
        let mut notes = Vec::new();
        // Said on the segment before a skipped clause (or the first after
        // it), so the person sees what the plan left out.
        let mut skipped = Vec::new();
        for clause in self.clauses(text) {
            if let Some(previous) = segments.last()
                && self.actions.already_done(&previous.action, &clause)
            {
                notes.push(format!(
                    "\"{clause}\": {} does it already; nothing more planned",
                    previous.action
                ));
                continue;
            }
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
                    segment.detail.warnings.append(&mut skipped);
                    segments.push(segment);
                }
                None => {
                    let warning = format!("\"{clause}\" names no action in the set; skipped");
                    notes.push(warning.clone());
                    match segments.last_mut() {
                        Some(before) => before.detail.warnings.push(warning),
                        None => skipped.push(warning),
                    }
                }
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

/// The prop a segment needs: the one its action is made for when the body
/// stands on it (a step-up's box; lifting a box carries none), or the seat a
/// sitting clause sits on (a chair, a bench, or nothing named; not the floor).
fn prop_named(clause: &str, sits: bool, made_for: Option<PropKind>) -> Option<Prop> {
    if let Some(kind) = made_for.filter(|k| *k != PropKind::Seat) {
        return Some(Prop { kind, ..seat() });
    }
    let lower = clause.to_lowercase();
    let words = tokenize(&lower);
    let has = |w: &str| words.iter().any(|x| x == w || x == &format!("{w}s"));
    let on_floor = has("floor") || has("ground");
    (sits && !on_floor).then(seat)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::library::actions::ActionSet;
    use crate::llm::Side;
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
    fn getting_down_after_a_step_up_is_the_step_up_itself() {
        let p = OfflinePlanner::new(ActionIndex::from_action_set(ActionSet::builtin()));
        let actions = |text: &str| -> Vec<String> {
            let plan = p.plan_text(text).unwrap();
            plan.segments.iter().map(|s| s.action.clone()).collect()
        };
        // The step-up steps back down: saying so plans nothing more.
        for text in [
            "step onto a box, then step down",
            "step onto a box and step back down",
            "climb onto a box, then climb down",
            "step up onto the box, then step off it",
        ] {
            assert_eq!(actions(text), ["step_up"], "{text}");
        }
        let plan = p.plan_text("step onto a box, then step down").unwrap();
        assert!(plan.cot.contains("step_up does it already"), "{}", plan.cot);
        // What else the text says is still planned, and only right after
        // the step-up is getting down part of it.
        assert_eq!(
            actions("step onto a box, then step down, then wave"),
            ["step_up", "wave"]
        );
        assert_eq!(
            actions("step onto a box, then walk forward"),
            ["step_up", "walk_forward"]
        );
        assert_ne!(actions("walk forward, then step down"), ["walk_forward"]);
    }

    #[test]
    fn a_verb_nothing_knows_is_planned_as_the_closest_action_with_a_warning() {
        let p = planner();
        for text in [
            "he moonwalks backwards, then waves",
            "moonwalk backwards, then wave",
            "perform a moonwalk backwards, then wave",
        ] {
            let plan = p.plan_text(text).unwrap();
            assert_eq!(plan.segments.len(), 2, "{text}: {plan:?}");
            assert_eq!(plan.segments[0].action, "walk_back", "{text}");
            assert_eq!(plan.segments[1].action, "wave");
            let warning = plan.segments[0].detail.warnings.join(" ");
            assert!(
                warning.contains("moonwalk") && warning.contains("walk_back"),
                "{text}: {warning}"
            );
        }
        // With nothing else to go on, it is left out and said so: no action
        // picked at random.
        for text in ["he moonwalks, then waves", "perform a moonwalk, then wave"] {
            let plan = p.plan_text(text).unwrap();
            assert_eq!(plan.segments.len(), 1, "{text}: {plan:?}");
            let warning = plan.segments[0].detail.warnings.join(" ");
            assert!(warning.contains("skipped"), "{text}: {warning}");
        }
        // A fragment or a sentence that is no action stays out of the plan.
        let plan = p.plan_text("walk forward, then slowly").unwrap();
        assert_eq!(plan.segments.len(), 1, "{plan:?}");
    }

    #[test]
    fn a_skipped_clause_is_said_on_the_segment_beside_it() {
        let p = OfflinePlanner::new(ActionIndex::from_action_set(ActionSet::builtin()));
        let plan = p
            .plan_text("he sits on a chair, crosses his arms, then gets up")
            .unwrap();
        let warnings: Vec<&[String]> = plan
            .segments
            .iter()
            .map(|s| s.detail.warnings.as_slice())
            .collect();
        assert_eq!(
            warnings[0],
            ["\"crosses his arms\" names no action in the set; skipped"],
            "{plan:?}"
        );
        assert!(warnings[1..].iter().all(|w| w.is_empty()), "{plan:?}");
        // Before any action, it goes on the first.
        let plan = p.plan_text("the sky is blue, then wave").unwrap();
        assert_eq!(plan.segments.len(), 1);
        assert!(
            plan.segments[0].detail.warnings[0].contains("\"the sky is blue\""),
            "{plan:?}"
        );
    }

    #[test]
    fn a_seat_keeps_the_name_the_text_gives_it() {
        let p = OfflinePlanner::new(ActionIndex::from_action_set(ActionSet::builtin()));
        let texts = |text: &str| -> Vec<String> {
            let plan = p.plan_text(text).unwrap();
            plan.segments.iter().map(|s| s.text.clone()).collect()
        };
        assert_eq!(
            texts("a man sits on a bench, then gets up and walks away"),
            [
                "he sits down on a bench",
                "he stands up from the bench",
                "he walks forward"
            ]
        );
        assert_eq!(
            texts("take a seat on the stool, wait, get up"),
            [
                "he sits down on a stool",
                "he sits still on the stool",
                "he stands up from the stool"
            ]
        );
        assert_eq!(
            texts("she sits in an armchair")[0],
            "he sits down on an armchair"
        );
        // A chair stays a chair; on the floor there is none.
        assert_eq!(
            texts("sit on a chair, then stand up"),
            ["he sits down on a chair", "he stands up from the chair"]
        );
        assert!(!texts("sit on the floor")[0].contains("chair"));
    }
}
