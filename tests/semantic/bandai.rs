//! R_sem from the motion on real mocap the scorer never saw: the Bandai
//! Namco clips, labelled by the first part of their file names, scored by the
//! built-in scorer trained on the built-in library only.
use icmpg::io::bvh::{BvhReadOptions, read_bvh};
use icmpg::library::{ActionSet, Library};
use icmpg::motion::{Motion, TOOL_FPS};
use icmpg::semantic::{SemanticScorer, SemanticSettings, scorer_from_settings};
use icmpg::text::{TextSettings, encoder_from_settings};
use std::path::PathBuf;
use std::sync::Arc;

fn bandai_dir() -> Option<PathBuf> {
    crate::common::mocap("bandai1")
}

/// The Bandai labels the built-in action set covers, with how a person would
/// describe each.
const DESCRIPTIONS: [(&str, &str); 11] = [
    ("walk", "he walks forward"),
    ("run", "he runs forward"),
    ("dash", "he sprints forward"),
    ("walk-back", "he walks backward"),
    ("walk-left", "he side steps to the left"),
    ("walk-right", "he side steps to the right"),
    ("bow", "he bows"),
    ("bye", "he waves goodbye"),
    ("byebye", "he waves both hands"),
    ("punch", "he punches"),
    ("kick", "he kicks"),
];

/// What share of the covered takes rank their own description first, and
/// how many walk-left/right takes tell left from right: (first, clips,
/// sides right, sides).
fn rank_own_description_first(
    dir: &std::path::Path,
    settings: &TextSettings,
    cache: &str,
) -> (usize, usize, usize, usize) {
    // Read as recorded: every take faces the capture's forward at the start,
    // so walking left is walking toward the capture's left.
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("folder")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "bvh"))
        .collect();
    files.sort();
    let takes: Vec<(String, Motion)> = files
        .iter()
        .map(|f| {
            let name = f.file_stem().expect("stem").to_string_lossy().to_string();
            let motion = read_bvh(f, &BvhReadOptions::default()).expect("reads");
            (name, motion.resample(TOOL_FPS))
        })
        .collect();
    let text = encoder_from_settings(settings, ActionSet::builtin()).expect("text");
    let cache = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(cache);
    let scorer: Arc<dyn SemanticScorer> = scorer_from_settings(
        &SemanticSettings::default(),
        settings,
        text,
        &Library::builtin(),
        Some(&cache),
    )
    .expect("scorer");
    let (mut clips, mut first) = (0usize, 0usize);
    let mut per_label: Vec<(&str, usize, usize)> = Vec::new();
    let (mut sides, mut sides_right) = (0usize, 0usize);
    for (name, motion) in &takes {
        let label = name.split('_').next().unwrap_or("");
        let Some(own) = DESCRIPTIONS.iter().position(|(l, _)| *l == label) else {
            continue;
        };
        let row: Vec<f32> = DESCRIPTIONS
            .iter()
            .map(|(_, d)| scorer.score(d, &[], motion))
            .collect();
        let best = (0..row.len())
            .max_by(|&a, &b| row[a].total_cmp(&row[b]))
            .unwrap_or(0);
        clips += 1;
        first += usize::from(best == own);
        match per_label.iter_mut().find(|(l, _, _)| *l == label) {
            Some(entry) => {
                entry.1 += 1;
                entry.2 += usize::from(best == own);
            }
            None => per_label.push((label, 1, usize::from(best == own))),
        }
        // Left against right: which of the two side descriptions wins.
        if label == "walk-left" || label == "walk-right" {
            let (left, right) = (row[4], row[5]);
            sides += 1;
            sides_right += usize::from((left > right) == (label == "walk-left"));
        }
    }
    let share = first as f32 / clips.max(1) as f32;
    println!(
        "text encoder {:?}: Bandai clips ranking their own description first among {}: {first}/{clips} ({:.1}%, chance {:.1}%); per label (clips, first): {per_label:?}; walk-left vs walk-right told apart in {sides_right}/{sides}",
        settings.encoder,
        DESCRIPTIONS.len(),
        share * 100.0,
        100.0 / DESCRIPTIONS.len() as f32
    );
    (first, clips, sides_right, sides)
}

#[test]
fn bandai_clips_rank_their_own_description_first() {
    let Some(dir) = bandai_dir() else { return };
    let (first, clips, sides_right, sides) =
        rank_own_description_first(&dir, &TextSettings::default(), "semantic-encoder");
    let share = first as f32 / clips.max(1) as f32;
    assert!(clips >= 150, "only {clips} covered clips");
    assert!(share >= 0.45, "{share}");
    assert!(
        sides >= 20 && sides_right as f32 >= 0.9 * sides as f32,
        "{sides_right}/{sides}"
    );
}

/// The same measure with all-MiniLM-L6-v2 as the text side: the scorer is
/// trained against its embeddings instead of the built-in encoder's.
#[test]
fn bandai_clips_rank_their_own_description_first_with_minilm() {
    let Some(dir) = bandai_dir() else { return };
    let Some(home) = crate::common::minilm::install_home("bandai-minilm-home") else {
        return;
    };
    let settings = TextSettings {
        encoder: icmpg::text::EncoderKind::Folder(crate::common::minilm::model_dir(&home)),
        ..TextSettings::default()
    };
    let (first, clips, _, _) =
        rank_own_description_first(&dir, &settings, "semantic-encoder-minilm");
    assert!(clips >= 150, "only {clips} covered clips");
    // Above chance (one in eleven) by a clear margin.
    assert!(first * DESCRIPTIONS.len() >= 2 * clips, "{first}/{clips}");
}
