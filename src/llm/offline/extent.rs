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
}
