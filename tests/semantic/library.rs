//! Semantics on the built-in library and a real codebook: retrieval of
//! demonstrations for a planned segment, and R_sem telling actions apart
//! from the motion alone.
use icmpg::library::Library;
use icmpg::library::actions::ActionSet;
use icmpg::library::authored::{ActionParams, generate};
use icmpg::semantic::{SemanticSettings, scorer_from_settings};
use icmpg::text::{BuiltinEncoder, SemAligner, TextEncoder, TextSettings};
use icmpg::tokens::{CodebookSettings, Demonstration, Demonstrations, cache};
use std::sync::{Arc, OnceLock};

struct Setup {
    demos: Demonstrations,
    encoder: Arc<dyn TextEncoder>,
}

fn setup() -> &'static Setup {
    static SETUP: OnceLock<Setup> = OnceLock::new();
    SETUP.get_or_init(|| {
        let library = Library::builtin();
        let settings = CodebookSettings::default();
        // Trained once per checkout: the target dir keeps the cache.
        let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("semantic-codebook");
        let codebook = cache::load_or_train(&dir, &library.content_hash(), &settings, || {
            cache::train_for(&library, &settings)
        })
        .expect("codebook");
        // S_dem as the tokens part builds it: every labelled clip, encoded.
        let demos = Demonstrations {
            s_dem: library
                .clips
                .iter()
                .map(|c| Demonstration {
                    text: c.text.clone(),
                    action: c.action.clone(),
                    side: None,
                    tokens: codebook.encode(&c.motion),
                })
                .collect(),
            ..Demonstrations::default()
        };
        let encoder: Arc<dyn TextEncoder> = Arc::new(BuiltinEncoder::new(ActionSet::builtin()));
        Setup { demos, encoder }
    })
}

#[test]
fn a_person_strolls_retrieves_walking_first() {
    let s = setup();
    let aligner = SemAligner::new(Arc::clone(&s.encoder), &s.demos);
    assert_eq!(aligner.len(), s.demos.s_dem.len());
    let in_library = |action: &str| {
        s.demos
            .s_dem
            .iter()
            .any(|d| d.action.as_deref() == Some(action))
    };
    assert!(in_library("walk_forward"));
    // Each query with the actions that may answer it first.
    let queries: [(&str, &[&str]); 5] = [
        ("a person strolls", &["walk_forward", "walk_backward"]),
        ("someone ambles along", &["walk_forward", "walk_backward"]),
        (
            "he springs into the air",
            &["jump_in_place", "jump_forward", "jumping_jack", "leap"],
        ),
        ("a person hunkers down", &["squat", "crouch"]),
        ("he greets with his hand", &["wave", "wave_both_hands"]),
    ];
    for (query, allowed) in queries.iter().filter(|(_, a)| in_library(a[0])) {
        let top = aligner.retrieve_scored(query, 3);
        let shown: Vec<_> = top.iter().map(|(d, c)| (d.text.as_str(), *c)).collect();
        let first = top[0].0.action.as_deref().unwrap_or("");
        assert!(allowed.contains(&first), "{query}: {shown:?}");
        println!("{query:?} -> {shown:?}");
    }
}

/// A motion made with parameters no library variation uses; `None` for an
/// action the library cannot author.
fn held_out_motion(action: &str) -> Option<icmpg::motion::Motion> {
    let params = ActionParams {
        speed: 0.95,
        amplitude: 0.9,
        ..ActionParams::default()
    };
    generate(action, &params).ok()
}

#[test]
fn unseen_motions_rank_their_own_action_first() {
    let s = setup();
    let library = Library::builtin();
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("semantic-encoder");
    let scorer = scorer_from_settings(
        &SemanticSettings::default(),
        &TextSettings::default(),
        Arc::clone(&s.encoder),
        &library,
        Some(&dir),
    )
    .expect("scorer");
    let mut actions = Vec::new();
    let mut motions = Vec::new();
    let mut missing = Vec::new();
    for a in ActionSet::builtin().iter() {
        match held_out_motion(&a.name) {
            Some(m) => {
                motions.push(m);
                actions.push(a);
            }
            None => missing.push(a.name.as_str()),
        }
    }
    if !missing.is_empty() {
        println!("not authored yet, left out: {missing:?}");
    }
    assert!(actions.len() >= 10, "only {} actions author", actions.len());
    let texts: Vec<String> = actions.iter().map(|a| format!("he {}", a.verb)).collect();
    let mut top1 = 0usize;
    let mut misses: Vec<(String, String)> = Vec::new();
    for (i, motion) in motions.iter().enumerate() {
        // The token ids are left empty: the scorer judges the motion.
        let row: Vec<f32> = texts.iter().map(|t| scorer.score(t, &[], motion)).collect();
        let best = (0..row.len())
            .max_by(|&a, &b| row[a].total_cmp(&row[b]))
            .unwrap_or(0);
        if best == i {
            top1 += 1;
        } else {
            misses.push((actions[i].name.clone(), actions[best].name.clone()));
        }
    }
    let share = top1 as f32 / actions.len() as f32;
    println!(
        "unseen motions ranking their own action first: {top1}/{} ({:.1}%); taken for another: {misses:?}",
        actions.len(),
        share * 100.0
    );
    // 70 of 72 (97.2 %) before the chair and the box; with their 13 clips
    // the encoder trains on 251 and measures 72 of 76 (94.7 %): the one-arm
    // and two-arm raise and a crouch held or entered as before, and reach
    // against looking around and standing still against leaning right,
    // none of them the new actions.
    assert!(share >= 0.94, "{share}: {misses:?}");
}
