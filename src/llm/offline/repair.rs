//! Keeping the body's posture through a plan, whoever planned it: every
//! segment starts in the posture the one before ended in. A wait in a posture
//! is that posture's idle ("sits down, waits" holds the seat); standing up
//! starts from the posture the body is in; an action that needs another
//! posture gets the transitions to it inserted and marked as inserted.
use super::actions::ActionIndex;
use super::extent::{Extent, segment_frames};
use crate::library::actions::Postures;
use crate::llm::{Plan, Posture, Prop, PropKind, Segment};

/// A seat of unknown place and size: the physics world fits it to the motion.
pub fn seat() -> Prop {
    Prop {
        kind: PropKind::Seat,
        position: [0.0; 3],
        size: [0.0; 3],
    }
}

fn posture_words(p: Posture) -> &'static str {
    match p {
        Posture::Standing => "standing",
        Posture::Sitting => "sitting",
        Posture::Seated => "seated",
        Posture::Kneeling => "kneeling",
        Posture::Crouching => "crouching",
        Posture::Lying => "lying",
    }
}

/// The postures' idles and the transitions between them, from the action set.
struct Moves<'a> {
    actions: &'a ActionIndex,
}

impl Moves<'_> {
    fn find(&self, wanted: impl Fn(Postures) -> bool) -> Option<&str> {
        self.actions
            .all_postures()
            .find(|(_, _, p)| wanted(*p))
            .map(|(name, _, _)| name)
    }

    fn idle(&self, posture: Posture) -> Option<&str> {
        self.find(|p| p.idle && p.start == posture)
    }

    fn transition(&self, from: Posture, to: Posture) -> Option<&str> {
        self.find(|p| !p.idle && p.start == from && p.end == to)
    }

    /// The transitions from one posture to another, through standing when
    /// there is no direct one; empty when the set has no way.
    fn path(&self, from: Posture, to: Posture) -> Vec<&str> {
        if from == to {
            return Vec::new();
        }
        if let Some(direct) = self.transition(from, to) {
            return vec![direct];
        }
        let up = self.transition(from, Posture::Standing);
        let down = self.transition(Posture::Standing, to);
        match (up, down) {
            (Some(up), Some(down)) => vec![up, down],
            _ => Vec::new(),
        }
    }
}

/// `segment` doing `action` instead, worded as the set words it; its asked
/// count and duration kept.
fn redo(mut segment: Segment, action: &str, actions: &ActionIndex) -> Segment {
    if let Some(found) = actions.get(action) {
        segment.text = format!("he {}", found.verb);
        segment.action = found.name;
        segment.frames = segment_frames(
            found.frames,
            &Extent {
                count: segment.detail.count.map(|c| c as usize),
                seconds: segment.detail.seconds,
                ..Extent::default()
            },
        );
    }
    segment
}

/// Checks and repairs a plan's postures in place (see the module's words);
/// fills each segment's start and end posture, and carries a seat through
/// the segments that sit on it. Segments whose action the set lacks are
/// left as they are.
pub fn repair(plan: &mut Plan, actions: &ActionIndex) {
    let moves = Moves { actions };
    let mut posture = Posture::Standing;
    let mut seat_prop = None;
    let mut seat_word = None;
    let mut out: Vec<Segment> = Vec::with_capacity(plan.segments.len());
    let mut notes = Vec::new();
    for mut segment in std::mem::take(&mut plan.segments) {
        let Some(asked) = actions.postures(&segment.action) else {
            out.push(segment);
            continue;
        };
        let here = posture_words(posture);
        // The words for waiting name standing still; in another posture they
        // mean holding it, and sitting still means staying on the seat the
        // body is on. Another posture's idle asked for is kneeling (or
        // lying...) still, reached by transitions below.
        let holds = asked.start == Posture::Standing || asked.start.sits() && posture.sits();
        if asked.idle && holds && posture != asked.start {
            if let Some(idle) = moves.idle(posture) {
                segment = redo(segment, idle, actions);
            }
        } else if asked.is_transition() && asked.start != posture {
            if asked.end == posture {
                if let Some(idle) = moves.idle(posture) {
                    let was = segment.text.clone();
                    segment = redo(segment, idle, actions);
                    segment.detail.warnings.push(format!(
                        "\"{was}\": the body is already {here}; it stays so"
                    ));
                }
            } else if let Some(way) = moves.transition(posture, asked.end) {
                segment = redo(segment, way, actions);
            }
        }
        let Some(needs) = actions.postures(&segment.action) else {
            out.push(segment);
            continue;
        };
        let mut from = posture;
        for step in moves.path(posture, needs.start) {
            let Some(found) = actions.get(step) else {
                continue;
            };
            let Some(p) = actions.postures(step) else {
                continue;
            };
            let mut inserted = Segment::new(
                format!("he {}", found.verb),
                found.name,
                segment_frames(found.frames, &Extent::default()),
            );
            inserted.detail.inserted = true;
            inserted.detail.start_posture = from;
            inserted.detail.end_posture = p.end;
            inserted.detail.warnings.push(format!(
                "inserted: the body is {} and \"{}\" starts {}",
                posture_words(from),
                segment.text,
                posture_words(needs.start)
            ));
            notes.push(format!("inserted \"{}\"", inserted.text));
            if p.end.sits() {
                inserted.detail.prop = Some(seat());
            }
            seat_prop = sitting_prop(&mut inserted, seat_prop);
            seat_word = carry_seat_name(&mut inserted, seat_word, actions);
            from = p.end;
            out.push(inserted);
        }
        if needs.start != from {
            segment.detail.warnings.push(format!(
                "the action set has no way from {} to {}",
                posture_words(from),
                posture_words(needs.start)
            ));
        }
        segment.detail.start_posture = needs.start;
        segment.detail.end_posture = needs.end;
        seat_prop = sitting_prop(&mut segment, seat_prop);
        seat_word = carry_seat_name(&mut segment, seat_word, actions);
        posture = needs.end;
        out.push(segment);
    }
    plan.segments = out;
    if !notes.is_empty() {
        let note = format!("posture kept: {}", notes.join(", "));
        plan.cot = if plan.cot.is_empty() {
            note
        } else {
            format!("{}; {note}", plan.cot)
        };
    }
}

/// The seat a segment sits on: the one it sits down on, else the one the
/// body already sits on while it starts seated. Returns the seat still in
/// use after it.
fn sitting_prop(segment: &mut Segment, seat: Option<Prop>) -> Option<Prop> {
    let d = &mut segment.detail;
    let seated = d.start_posture.sits();
    if seated && d.prop.is_none() {
        d.prop = seat;
    }
    let own = d.prop.filter(|p| p.kind == PropKind::Seat);
    d.end_posture.sits().then_some(own).flatten()
}

/// Words a segment on a seat with the word the text named that seat by:
/// after "sits on a bench", standing up is "from the bench", not the set's
/// "from the chair". Returns the word still in use after it.
fn carry_seat_name(
    segment: &mut Segment,
    word: Option<String>,
    actions: &ActionIndex,
) -> Option<String> {
    let on_seat = segment
        .detail
        .prop
        .is_some_and(|p| p.kind == PropKind::Seat);
    if !on_seat {
        return None;
    }
    let word = actions
        .seat_named(&segment.text)
        .filter(|w| w != "chair")
        .or(word);
    if let Some(seat) = &word {
        segment.text = named_seat(&segment.text, seat);
    }
    segment.detail.end_posture.sits().then_some(word).flatten()
}

/// `text` with its chair called `seat` ("a chair" -> "an armchair").
pub fn named_seat(text: &str, seat: &str) -> String {
    let mut words: Vec<String> = text.split(' ').map(str::to_string).collect();
    for i in 0..words.len() {
        if words[i] != "chair" {
            continue;
        }
        words[i] = seat.to_string();
        let vowel = seat.starts_with(['a', 'e', 'i', 'o', 'u']);
        match (i.checked_sub(1).map(|k| words[k].as_str()), vowel) {
            (Some("a"), true) => words[i - 1] = "an".to_string(),
            (Some("an"), false) => words[i - 1] = "a".to_string(),
            _ => {}
        }
    }
    words.join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::library::actions::ActionSet;

    fn index() -> ActionIndex {
        ActionIndex::from_action_set(ActionSet::builtin())
    }

    fn plan(actions: &[&str]) -> Plan {
        Plan {
            segments: actions
                .iter()
                .map(|a| Segment::new(format!("he does {a}"), *a, 64))
                .collect(),
            cot: String::new(),
        }
    }

    fn ids(plan: &Plan) -> Vec<(&str, bool)> {
        plan.segments
            .iter()
            .map(|s| (s.action.as_str(), s.detail.inserted))
            .collect()
    }

    #[test]
    fn waits_keep_the_posture_and_standing_up_starts_from_it() {
        let index = index();
        let mut p = plan(&["sit_down", "stand_idle", "stand_up", "arm_stretch"]);
        repair(&mut p, &index);
        assert_eq!(
            ids(&p),
            [
                ("sit_down", false),
                ("sit_idle", false),
                ("stand_up", false),
                ("arm_stretch", false)
            ]
        );
        assert_eq!(p.segments[1].detail.start_posture, Posture::Sitting);
        assert_eq!(p.segments[1].text, "he sits still");
        let mut p = plan(&["kneel", "stand_idle", "stand_up", "walk_forward"]);
        repair(&mut p, &index);
        assert_eq!(
            ids(&p),
            [
                ("kneel", false),
                ("kneel_idle", false),
                ("rise_from_kneel", false),
                ("walk_forward", false)
            ]
        );
        let mut p = plan(&["lie_down", "stand_up"]);
        repair(&mut p, &index);
        assert_eq!(ids(&p), [("lie_down", false), ("get_up_from_lying", false)]);
        assert_eq!(p.segments[1].detail.end_posture, Posture::Standing);
    }

    #[test]
    fn an_action_needing_another_posture_gets_transitions_inserted() {
        let index = index();
        let mut p = plan(&["sit_down", "wave"]);
        repair(&mut p, &index);
        assert_eq!(
            ids(&p),
            [("sit_down", false), ("stand_up", true), ("wave", false)]
        );
        assert!(p.segments[1].detail.warnings[0].contains("inserted"));
        assert!(p.cot.contains("inserted"), "{}", p.cot);
        let mut p = plan(&["kneel", "sit_idle"]);
        repair(&mut p, &index);
        assert_eq!(
            ids(&p),
            [
                ("kneel", false),
                ("rise_from_kneel", true),
                ("sit_down", true),
                ("sit_idle", false)
            ]
        );
        // The seat sat down on stays under the body while it sits.
        assert_eq!(
            p.segments[2].detail.prop.map(|s| s.kind),
            Some(PropKind::Seat)
        );
        assert_eq!(
            p.segments[3].detail.prop.map(|s| s.kind),
            Some(PropKind::Seat)
        );
        // Standing up while standing is standing still; every segment chains.
        let mut p = plan(&["stand_up", "squat"]);
        repair(&mut p, &index);
        assert_eq!(ids(&p), [("stand_idle", false), ("squat", false)]);
        assert!(p.segments[0].detail.warnings[0].contains("already standing"));
        let mut p = plan(&[
            "crouch",
            "lie_down",
            "jump_in_place",
            "sit_down",
            "sit_down",
        ]);
        repair(&mut p, &index);
        let mut at = Posture::Standing;
        for s in &p.segments {
            assert_eq!(s.detail.start_posture, at, "{}", s.action);
            at = s.detail.end_posture;
        }
        // A plan that keeps the rules is left as it is.
        let mut good = plan(&["walk_forward", "sit_down", "sit_idle", "stand_up"]);
        repair(&mut good, &index);
        let again = good.clone();
        repair(&mut good, &index);
        assert_eq!(good, again);
    }
}
