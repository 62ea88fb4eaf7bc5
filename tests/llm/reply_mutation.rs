//! Damaged planner and generator replies: every one is read or refused with a
//! reason that names the reply or its field, never a panic.

use crate::common::mutate;
use icmpg::llm::parse::{generator_reply, planner_reply};

const PLANNER: &[&str] = &[
    r#"{"CoT": "two actions in order", "Motions": "he walks forward, he jumps"}"#,
    "Sure! Here is the plan:\n```json\n{'cot': 'squat then wave', 'motions': ['he squats down', 'he waves his right hand',],}\n```\nAnything else?",
    r#"{"chain_of_thought": "x", "target_prompt": "he runs; he stops; he turns left"#,
];

const GENERATOR: &[&str] = &[
    r#"{"CoT": "walk then turn", "Candidate motion tokens": [["mt1", "mt2", "mt999"], ["mt3", "walk"], ["mt70"]]}"#,
    "```json\n{\"candidate_motion_tokens\": [\"mt4 mt5\", \"mt6, mt7\"]}\n```",
    r#"I propose {"tokens": ["<mt12>", "MT40", "'mt300'", 17]}"#,
];

/// The reply's parts an error may point at.
const NAMES: &[&str] = &[
    "reply",
    "JSON object",
    "\"Motions\"",
    "\"Candidate motion tokens\"",
    "tokens named",
];

#[test]
fn damaged_llm_replies_never_panic_and_every_refusal_names_what_is_wrong() {
    let fixtures: Vec<Vec<u8>> = PLANNER
        .iter()
        .chain(GENERATOR)
        .map(|r| r.as_bytes().to_vec())
        .collect();
    let count = fixtures.len();
    mutate::run(
        "llm-reply",
        0x11A,
        &fixtures,
        |n, bytes| {
            let reply = String::from_utf8_lossy(bytes);
            if n % count < PLANNER.len() {
                planner_reply(&reply).map(drop).map_err(|e| e.to_string())
            } else {
                generator_reply(&reply, 512)
                    .map(drop)
                    .map_err(|e| e.to_string())
            }
        },
        |_, message| NAMES.iter().any(|name| message.contains(name)),
    );
}
