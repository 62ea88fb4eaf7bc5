//! The offline planner's clause-to-action matching with a text encoder
//! behind the lexicon: all-MiniLM-L6-v2 and the built-in encoder on the
//! KIT-ML samples of tests/llm_kitml.rs, and on a fresh sample of 40 captions
//! (FRESH_SEED, disjoint from both) labelled by hand before the planner was
//! run on it (tests/data/kitml_clauses_fresh.tsv).
use crate::kitml;

use icmpg::library::actions::ActionSet;
use icmpg::llm::offline::ActionIndex;
use icmpg::text::{BuiltinEncoder, TextEncoder};
use std::sync::{Arc, OnceLock};

const FRESH_SEED: u64 = 5_550_123;
const FRESH_CAPTIONS: usize = 40;

fn minilm() -> Option<Arc<dyn TextEncoder>> {
    static ENCODER: OnceLock<Option<Arc<dyn TextEncoder>>> = OnceLock::new();
    ENCODER
        .get_or_init(|| {
            let home = crate::common::minilm::install_home("minilm-kitml-home")?;
            let dir = crate::common::minilm::model_dir(&home);
            let enc = icmpg::text::sentence::SentenceEncoder::load(&dir, 128)
                .expect("installed model loads");
            Some(Arc::new(enc) as Arc<dyn TextEncoder>)
        })
        .clone()
}

fn fresh(all: &[String]) -> Vec<usize> {
    let tuned = kitml::sample(all.len(), kitml::TUNED_SEED, &[], kitml::CAPTIONS);
    let held_out = kitml::sample(all.len(), kitml::HELD_OUT_SEED, &tuned, kitml::CAPTIONS);
    let taken: Vec<usize> = tuned.into_iter().chain(held_out).collect();
    kitml::sample(all.len(), FRESH_SEED, &taken, FRESH_CAPTIONS)
        .into_iter()
        .take(FRESH_CAPTIONS)
        .collect()
}

/// Clause rates (tuned, held-out, fresh) of the lexicon with `encoder` behind it.
fn rates(encoder: Arc<dyn TextEncoder>) -> Option<[f64; 3]> {
    let all = kitml::annotations()?;
    let set = ActionSet::builtin();
    let index = || ActionIndex::from_action_set(set).with_encoder(Arc::clone(&encoder));
    let tuned = kitml::sample(all.len(), kitml::TUNED_SEED, &[], kitml::CAPTIONS);
    let held_out = kitml::sample(all.len(), kitml::HELD_OUT_SEED, &tuned, kitml::CAPTIONS);
    let rates = [
        kitml::clause_rate(
            index(),
            &all,
            &tuned,
            include_str!("../data/kitml_clauses.tsv"),
            "tests/data/kitml_clauses.tsv",
        ),
        kitml::clause_rate(
            index(),
            &all,
            &held_out,
            include_str!("../data/kitml_clauses_heldout.tsv"),
            "tests/data/kitml_clauses_heldout.tsv",
        ),
        kitml::clause_rate(
            index(),
            &all,
            &fresh(&all),
            include_str!("../data/kitml_clauses_fresh.tsv"),
            "tests/data/kitml_clauses_fresh.tsv",
        ),
    ];
    println!(
        "{}: tuned {:.1}%, held-out {:.1}%, fresh {:.1}%",
        encoder.name(),
        100.0 * rates[0],
        100.0 * rates[1],
        100.0 * rates[2]
    );
    Some(rates)
}

/// Both unseen samples stay above the held-out floor of tests/llm_kitml.rs
/// (set before these encoders were measured, never raised from them).
fn check(rates: [f64; 3]) {
    for (rate, name) in rates[1..].iter().zip(["held-out", "fresh"]) {
        assert!(
            *rate >= kitml::HELD_OUT_FLOOR,
            "{name}: {:.1}% below the floor {:.1}%",
            100.0 * rate,
            100.0 * kitml::HELD_OUT_FLOOR
        );
    }
}

#[test]
fn kit_ml_clauses_with_minilm_behind_the_word_lists() {
    let Some(encoder) = minilm() else { return };
    if let Some(r) = rates(encoder) {
        check(r);
    }
}

#[test]
fn kit_ml_clauses_with_the_builtin_encoder_behind_the_word_lists() {
    let encoder = Arc::new(BuiltinEncoder::new(ActionSet::builtin()));
    if let Some(r) = rates(encoder) {
        check(r);
    }
}

/// Clauses in words the action set's lists do not hold, and what a person
/// would call right (labelled before MiniLM was run on them). The last ten
/// replaced a sofa the lists came to name: every clause tried since that the
/// lists miss, kept whether MiniLM is right or not.
const UNKNOWN_WORDS: [(&str, &[&str]); 19] = [
    ("a person saunters down the street", &["walk_forward"]),
    ("someone scurries away", &["run", "jog", "sprint"]),
    ("she curtsies", &["bow"]),
    ("takes a swing with a club", &["punch", "throw"]),
    ("a person shimmies", &["dance"]),
    ("he hurdles", &["leap", "jump_forward"]),
    ("a man stoops to grab a coin", &["pick_up", "bend_forward"]),
    ("he beckons someone over", &["wave", "point"]),
    ("a person applauds the performers", &["clap"]),
    ("someone plops down onto the rug", &["sit_down"]),
    (
        "someone plops down onto the settee",
        &["sit_down", "sit_chair"],
    ),
    (
        "a person perches on the windowsill",
        &["sit_chair", "sit_down"],
    ),
    ("a person sprawls out on the grass", &["lie_down"]),
    ("he kowtows", &["bow", "kneel"]),
    ("someone waddles along", &["walk_forward", "shuffle"]),
    ("he guzzles a soda", &["drink"]),
    ("he dials his mom", &["phone_call"]),
    ("a person paddles through the water", &["swim"]),
    ("someone yanks a rope", &["pull"]),
];

/// The encoder adds matches the word lists cannot make, and the swing of a
/// club reaches a striking action.
#[test]
fn minilm_reaches_actions_the_word_lists_do_not_name() {
    let Some(encoder) = minilm() else { return };
    let set = ActionSet::builtin();
    let words_only = ActionIndex::from_action_set(set);
    let with_minilm = ActionIndex::from_action_set(set).with_encoder(encoder);
    let (mut by_words, mut by_minilm) = (0, 0);
    for (clause, wanted) in UNKNOWN_WORDS {
        let right = |m: Option<icmpg::llm::offline::ActionMatch>| {
            m.is_some_and(|m| wanted.contains(&m.name.as_str()))
        };
        let (lexicon, chosen) = (words_only.best(clause), with_minilm.best(clause));
        println!(
            "{clause:?}: word lists {:?}, with MiniLM {:?} (right: {wanted:?})",
            lexicon.as_ref().map(|m| &m.name),
            chosen.as_ref().map(|m| (&m.name, m.score))
        );
        by_words += usize::from(right(lexicon));
        by_minilm += usize::from(right(chosen));
    }
    println!(
        "of {}: {by_words} right by the word lists, {by_minilm} with MiniLM behind them",
        UNKNOWN_WORDS.len()
    );
    assert!(by_minilm > by_words, "{by_minilm} against {by_words}");
    let swing = with_minilm
        .best("takes a swing with a club")
        .map(|m| m.name);
    assert!(swing.as_deref() == Some("golf_swing"), "{swing:?}");
}
