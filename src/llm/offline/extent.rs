//! How much and on which side a clause asks for (counts, steps, durations,
//! sides), a segment's length from it, and the words the planner itself
//! reads, for the planner, the repair pass and the action matcher alike.
use crate::llm::Side;
use crate::motion::TOOL_FPS;
use crate::tokens::FRAMES_PER_TOKEN;

/// Words that end one clause and start the next, in time order.
pub(super) const SEQUENCERS: &[&[&str]] = &[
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

pub(super) fn tokenize(text: &str) -> Vec<String> {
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
        if word == "half" {
            if next == "a" {
                out.seconds = Some(0.5);
            }
            continue;
        }
        // The unit may come after a word or two: "three big steps", "a
        // couple of steps", "two jumping jacks".
        let Some(unit) = words[i + 1..]
            .iter()
            .take(UNIT_REACH)
            .take_while(|w| number(w).is_none() && !w.chars().all(|c| c.is_ascii_punctuation()))
            .find_map(|w| unit_of(w))
        else {
            continue;
        };
        match unit {
            Unit::Times => out.count = Some(n.max(1)),
            Unit::Steps => out.steps = Some(n.max(1)),
            Unit::Seconds(each) => out.seconds = Some(each * n as f32),
            // "do three squats": so many of the action itself.
            Unit::Repetitions => out.count = out.count.or(Some(n.max(1))),
        }
    }
    out
}

/// How many words after a number its unit may come.
const UNIT_REACH: usize = 3;

/// Plurals after a number that count something other than the action's
/// repetitions: body parts, distances, angles and the like.
const NOT_REPETITIONS: &[&str] = &[
    "hands",
    "arms",
    "legs",
    "feet",
    "fingers",
    "knees",
    "fists",
    "shoulders",
    "hips",
    "toes",
    "elbows",
    "heels",
    "meters",
    "metres",
    "kilometers",
    "kilometres",
    "miles",
    "yards",
    "inches",
    "centimeters",
    "centimetres",
    "degrees",
    "hours",
    "people",
    "persons",
    "others",
    "ways",
    "sides",
    "directions",
    "places",
    "things",
    "stairs",
    "this",
    "lbs",
    "kilos",
    "kg",
];

/// What a number counts.
enum Unit {
    Times,
    Steps,
    /// Seconds, so many seconds each.
    Seconds(f32),
    /// A plural naming repetitions of the action ("squats", "jacks").
    Repetitions,
}

/// What a number before `word` counts, if `word` names a unit.
fn unit_of(word: &str) -> Option<Unit> {
    match word {
        "times" | "time" => Some(Unit::Times),
        "steps" | "step" => Some(Unit::Steps),
        "seconds" | "second" | "secs" | "sec" | "s" => Some(Unit::Seconds(1.0)),
        "minutes" | "minute" => Some(Unit::Seconds(60.0)),
        _ if word.len() > 3
            && word.ends_with('s')
            && !word.ends_with("ss")
            && !NOT_REPETITIONS.contains(&word) =>
        {
            Some(Unit::Repetitions)
        }
        _ => None,
    }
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
        assert_eq!(extent("take three big steps to the left").steps, Some(3));
        assert_eq!(extent("wave for half a second").seconds, Some(0.5));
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
    fn a_number_before_a_plural_of_the_action_counts_it() {
        assert_eq!(extent("do three squats").count, Some(3));
        assert_eq!(extent("do two jumping jacks").count, Some(2));
        assert_eq!(extent("5 push-ups").count, Some(5));
        assert_eq!(extent("throw a few punches").count, Some(3));
        assert_eq!(extent("spin two full turns").count, Some(2));
        assert_eq!(segment_frames(70, &extent("do three squats")), 208);
        // Numbers of body parts, distances and angles count no repetitions.
        for text in [
            "wave with two hands",
            "turn 90 degrees",
            "walk 10 meters forward",
            "stand on one leg",
            "kneel on one knee",
        ] {
            assert_eq!(extent(text).count, None, "{text}");
        }
        // The first count said wins, and a count is not read past a comma.
        assert_eq!(extent("jump twice, then two squats").count, Some(2));
        assert_eq!(extent("three, then squats").count, None);
    }
}
