//! The offline planner on real captions: 100 KIT-ML annotations sampled with a
//! fixed seed, split into clauses, each mapped onto the built-in action set and
//! checked against hand labels (tests/data/kitml_clauses.tsv: a clause, a tab,
//! the action ids a person would call right; "-" for a fragment that is no
//! motion of its own, right only when no action is chosen; "?" for a motion the
//! action set lacks, always a miss). A second, disjoint sample with its own
//! labels (tests/data/kitml_clauses_heldout.tsv) was measured before any tuning
//! on it, and changes since are general ones: it shows how the word lists generalise.
use icmpg::library::actions::ActionSet;
use icmpg::llm::offline::{ActionIndex, OfflinePlanner};
use icmpg::rng::Rng;
use std::collections::BTreeMap;

pub const CAPTIONS: usize = 100;
/// The sample the planner's word lists were tuned on.
pub const TUNED_SEED: u64 = 20_240_531;
const REQUIRED_RATE: f64 = 0.9;
/// A second sample, disjoint from the tuned one, labelled before any tuning on
/// it (80.6% then). Its floor is the rate after the general changes since
/// (light verbs, subject participles, pushes from the side, moves "to the
/// left", "to the front": 87.1%, 121 of 139) less 2.5 points, so a change that only fits the tuned
/// sample shows here.
pub const HELD_OUT_SEED: u64 = 7_190_823;
pub const HELD_OUT_FLOOR: f64 = 0.846;
/// A third sample, disjoint from both, of fewer captions: its clauses were
/// listed without the planner's choices and labelled before it was run.
const THIRD_SEED: u64 = 3_141_593;
const THIRD_CAPTIONS: usize = 40;
/// Its first measure (39 of 49, 79.6%) less 2.5 points.
const THIRD_FLOOR: f64 = 0.771;

pub fn annotations() -> Option<Vec<String>> {
    let path = crate::common::mocap("labels/kitml_annotations_tmr.json")?;
    let text = std::fs::read_to_string(path).unwrap();
    let clips: BTreeMap<String, serde_json::Value> = serde_json::from_str(&text).unwrap();
    Some(
        clips
            .values()
            .flat_map(|clip| clip["annotations"].as_array().cloned().unwrap_or_default())
            .filter_map(|a| a["text"].as_str().map(str::to_string))
            .collect(),
    )
}

/// `captions` distinct caption indices drawn with `seed`, none of them in `taken`.
pub fn sample(count: usize, seed: u64, taken: &[usize], captions: usize) -> Vec<usize> {
    let mut rng = Rng::new(seed);
    let mut picked: Vec<usize> = Vec::new();
    while picked.len() < captions.min(count - taken.len()) {
        let i = rng.below(count);
        if !picked.contains(&i) && !taken.contains(&i) {
            picked.push(i);
        }
    }
    picked
}

/// What a labelled clause should map to.
enum Expect {
    Any(Vec<String>),
    Nothing,
    Lacking,
}

fn labels(text: &str) -> BTreeMap<String, Expect> {
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            let (clause, ids) = l
                .split_once('\t')
                .unwrap_or_else(|| panic!("no tab in label line {l:?}"));
            let expect = match ids.trim() {
                "-" => Expect::Nothing,
                "?" => Expect::Lacking,
                ids => Expect::Any(ids.split_whitespace().map(str::to_string).collect()),
            };
            (clause.trim().to_string(), expect)
        })
        .collect()
}

/// The share of the captions' clauses the planner maps right, checked
/// against the labels in `label_file`; fails on a clause without a label or a
/// label no clause uses.
pub fn clause_rate(
    index: ActionIndex,
    all: &[String],
    captions: &[usize],
    label_text: &str,
    label_file: &str,
) -> f64 {
    let set = ActionSet::builtin();
    let labels = labels(label_text);
    for expect in labels.values() {
        if let Expect::Any(ids) = expect {
            for id in ids {
                assert!(
                    set.get(id).is_some(),
                    "{label_file} names {id}, which is not an action"
                );
            }
        }
    }
    let planner = OfflinePlanner::new(index);
    let mut unlabelled = Vec::new();
    let mut misses = Vec::new();
    let mut total = 0;
    let mut used = std::collections::BTreeSet::new();
    for caption in captions.iter().map(|&i| &all[i]) {
        for clause in planner.clauses(caption) {
            let chosen = planner.segment_for(&clause).map(|s| s.action);
            // Listed without the planner's choice, so labels are a person's own.
            let Some(acceptable) = labels.get(&clause) else {
                unlabelled.push(format!("{clause}\t(from \"{caption}\")"));
                continue;
            };
            total += 1;
            used.insert(clause.clone());
            let (right, wanted) = match acceptable {
                Expect::Any(ids) => (
                    chosen.as_ref().is_some_and(|c| ids.contains(c)),
                    ids.join(" "),
                ),
                Expect::Nothing => (chosen.is_none(), "no action".to_string()),
                Expect::Lacking => (false, "none in the action set".to_string()),
            };
            if !right {
                let top: Vec<String> = planner
                    .actions()
                    .ranked(&clause)
                    .iter()
                    .take(3)
                    .map(|m| format!("{} {:.2}", m.name, m.score))
                    .collect();
                misses.push(format!(
                    "\"{clause}\" (from \"{caption}\") -> {}; right: {wanted}; scores: {}",
                    chosen.unwrap_or("nothing".into()),
                    top.join(", ")
                ));
            }
        }
    }
    assert!(
        unlabelled.is_empty(),
        "clauses without a label; add them to {label_file}:\n{}",
        unlabelled.join("\n")
    );
    let stale: Vec<&String> = labels.keys().filter(|c| !used.contains(*c)).collect();
    assert!(
        stale.is_empty(),
        "{label_file} labels clauses the sample no longer has: {stale:?}"
    );
    let rate = (total - misses.len()) as f64 / total as f64;
    println!(
        "{} of {total} clauses right ({:.1}%); misses:\n{}",
        total - misses.len(),
        100.0 * rate,
        misses.join("\n")
    );
    rate
}

#[test]
fn the_offline_planner_maps_kit_ml_clauses_to_the_right_action() {
    let Some(all) = annotations() else { return };
    let tuned = sample(all.len(), TUNED_SEED, &[], CAPTIONS);
    let rate = clause_rate(
        ActionIndex::from_action_set(ActionSet::builtin()),
        &all,
        &tuned,
        include_str!("../data/kitml_clauses.tsv"),
        "tests/data/kitml_clauses.tsv",
    );
    assert!(
        rate >= REQUIRED_RATE,
        "{:.1}% of clauses right, below {:.0}%",
        100.0 * rate,
        100.0 * REQUIRED_RATE
    );
}

#[test]
fn the_offline_planner_generalises_to_held_out_kit_ml_captions() {
    let Some(all) = annotations() else { return };
    let tuned = sample(all.len(), TUNED_SEED, &[], CAPTIONS);
    let held_out = sample(all.len(), HELD_OUT_SEED, &tuned, CAPTIONS);
    let rate = clause_rate(
        ActionIndex::from_action_set(ActionSet::builtin()),
        &all,
        &held_out,
        include_str!("../data/kitml_clauses_heldout.tsv"),
        "tests/data/kitml_clauses_heldout.tsv",
    );
    assert!(
        rate >= HELD_OUT_FLOOR,
        "{:.1}% of held-out clauses right, below the floor of {:.1}%",
        100.0 * rate,
        100.0 * HELD_OUT_FLOOR
    );
}

#[test]
fn the_offline_planner_maps_a_third_kit_ml_sample() {
    let Some(all) = annotations() else { return };
    let tuned = sample(all.len(), TUNED_SEED, &[], CAPTIONS);
    let mut taken = sample(all.len(), HELD_OUT_SEED, &tuned, CAPTIONS);
    taken.extend(tuned);
    let third = sample(all.len(), THIRD_SEED, &taken, THIRD_CAPTIONS);
    let rate = clause_rate(
        ActionIndex::from_action_set(ActionSet::builtin()),
        &all,
        &third,
        include_str!("../data/kitml_clauses_third.tsv"),
        "tests/data/kitml_clauses_third.tsv",
    );
    assert!(
        rate >= THIRD_FLOOR,
        "{:.1}% of the third sample's clauses right, below {:.1}%",
        100.0 * rate,
        100.0 * THIRD_FLOOR
    );
}
