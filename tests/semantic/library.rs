//! Semantics on the built-in library and a real codebook: retrieval of
//! demonstrations for a planned segment, and R_sem telling actions apart.
use icmpg::library::Library;
use icmpg::library::actions::ActionSet;
use icmpg::library::authored::{ActionParams, generate};
use icmpg::semantic::{BuiltinScorer, SemanticScorer};
use icmpg::text::{BuiltinEncoder, SemAligner, TextEncoder};
use icmpg::tokens::{Codebook, CodebookSettings, Demonstration, Demonstrations, Token, cache};
use std::sync::{Arc, OnceLock};

struct Setup {
    codebook: Codebook,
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
            library.clips.iter().map(|c| c.motion.clone()).collect()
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
                    tokens: codebook.encode(&c.motion),
                })
                .collect(),
            ..Demonstrations::default()
        };
        let encoder: Arc<dyn TextEncoder> = Arc::new(BuiltinEncoder::new(ActionSet::builtin()));
        Setup {
            codebook,
            demos,
            encoder,
        }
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

/// Tokens of a motion made with parameters no library variation uses;
/// `None` for an action the library cannot author.
fn held_out_tokens(codebook: &Codebook, action: &str) -> Option<Vec<Token>> {
    let params = ActionParams {
        speed: 0.95,
        amplitude: 0.9,
        ..ActionParams::default()
    };
    let motion = generate(action, &params).ok()?;
    Some(codebook.encode(&motion))
}

#[test]
fn own_motion_beats_other_actions_motions_for_its_text() {
    let s = setup();
    let scorer = BuiltinScorer::new(Arc::clone(&s.encoder), &s.demos, 4);
    let mut actions = Vec::new();
    let mut motions: Vec<(Vec<Token>, usize)> = Vec::new();
    let mut missing = Vec::new();
    for a in ActionSet::builtin().iter() {
        match held_out_tokens(&s.codebook, &a.name) {
            Some(t) => {
                let frames = t.len() * icmpg::tokens::FRAMES_PER_TOKEN;
                motions.push((t, frames));
                actions.push(a);
            }
            None => missing.push(a.name.as_str()),
        }
    }
    if !missing.is_empty() {
        println!("not authored yet, left out: {missing:?}");
    }
    assert!(actions.len() >= 10, "only {} actions author", actions.len());
    let (mut wins, mut pairs, mut top1) = (0usize, 0usize, 0usize);
    let mut worst: Vec<(String, f32)> = Vec::new();
    for (i, a) in actions.iter().enumerate() {
        let text = &a.verb;
        let row: Vec<f32> = motions
            .iter()
            .map(|(t, frames)| {
                let m = icmpg::motion::Motion::standing(*frames);
                scorer.score(&format!("he {text}"), t, &m)
            })
            .collect();
        let own = row[i];
        let beaten = row
            .iter()
            .enumerate()
            .filter(|(j, r)| *j != i && **r < own)
            .count();
        wins += beaten;
        pairs += row.len() - 1;
        if beaten == row.len() - 1 {
            top1 += 1;
        }
        worst.push((a.name.clone(), beaten as f32 / (row.len() - 1) as f32));
    }
    let rate = wins as f32 / pairs as f32;
    worst.sort_by(|a, b| a.1.total_cmp(&b.1));
    println!(
        "confusion over {} actions: own motion beats another's in {:.1}% of {} pairs; own motion ranks first for {}/{}; weakest: {:?}",
        actions.len(),
        rate * 100.0,
        pairs,
        top1,
        actions.len(),
        &worst[..5.min(worst.len())]
    );
    assert!(rate >= 0.9, "win rate {rate}");
}
