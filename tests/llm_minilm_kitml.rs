//! The offline planner's clause-to-action matching with a text encoder
//! behind the lexicon: all-MiniLM-L6-v2 and the built-in encoder on the
//! KIT-ML samples of tests/llm_kitml.rs, and on a fresh sample of 40 captions
//! (FRESH_SEED, disjoint from both) labelled by hand before the planner was
//! run on it (tests/data/kitml_clauses_fresh.tsv).
#[path = "llm_kitml.rs"]
mod kitml;
mod minilm_support;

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
            let home = minilm_support::install_home("minilm-kitml-home")?;
            let dir = minilm_support::model_dir(&home);
            let enc = icmpg::text::sentence::SentenceEncoder::load(&dir, 128)
                .expect("installed model loads");
            Some(Arc::new(enc) as Arc<dyn TextEncoder>)
        })
        .clone()
}

fn fresh(all: &[String]) -> Vec<usize> {
    let tuned = kitml::sample(all.len(), kitml::TUNED_SEED, &[]);
    let held_out = kitml::sample(all.len(), kitml::HELD_OUT_SEED, &tuned);
    let taken: Vec<usize> = tuned.into_iter().chain(held_out).collect();
    kitml::sample(all.len(), FRESH_SEED, &taken)
        .into_iter()
        .take(FRESH_CAPTIONS)
        .collect()
}

#[test]
fn print_fresh_clauses() {
    let Some(all) = kitml::annotations() else {
        return;
    };
    let planner = icmpg::llm::offline::OfflinePlanner::new(ActionIndex::from_action_set(
        ActionSet::builtin(),
    ));
    let mut seen = std::collections::BTreeSet::new();
    for i in fresh(&all) {
        for c in planner.clauses(&all[i]) {
            if seen.insert(c.clone()) {
                println!("CLAUSE\t{c}\t\t{}", all[i]);
            }
        }
    }
}
