//! The codebook on the built-in library and on the real mocap clips:
//! reconstruction error (MPJPE, printed) and smooth token joins.

use icmpg::io::bvh::{BvhReadOptions, read_bvh};
use icmpg::library::{ActionSet, Library};
use icmpg::motion::{Motion, TOOL_FPS};
use icmpg::tokens::cache::train_for;
use icmpg::tokens::{
    Codebook, CodebookSettings, FRAMES_PER_TOKEN, join_and_inner_jumps, local_mpjpe,
};
use std::path::PathBuf;

fn median(mut xs: Vec<f32>) -> f32 {
    xs.sort_by(f32::total_cmp);
    xs[xs.len() / 2]
}

/// Mean, median and worst per-clip MPJPE (mm) of an encode-decode round trip.
fn round_trip_errors(book: &Codebook, motions: &[Motion]) -> (f32, f32, f32) {
    let errors: Vec<f32> = motions
        .iter()
        .map(|m| {
            let tokens = book.encode(m);
            assert!(tokens.iter().all(|&t| book.contains(t)));
            let decoded = book.decode(&tokens);
            assert_eq!(decoded.len(), tokens.len() * FRAMES_PER_TOKEN);
            assert!(decoded.len() >= m.len() && decoded.is_finite());
            local_mpjpe(m, &decoded) * 1000.0
        })
        .collect();
    let drift: Vec<f32> = motions
        .iter()
        .map(|m| {
            let decoded = book.decode(&book.encode(m));
            let last = m.len() - 1;
            let travelled: f32 = m.root.windows(2).map(|w| (w[1] - w[0]).length()).sum();
            let off = (decoded.root[last] - m.root[last]).length();
            // The path is integrated from quantised velocities, so it drifts,
            // but by a small part of the way travelled.
            assert!(
                off <= 0.1 + 0.15 * travelled,
                "end of path off by {off:.3} m after {travelled:.2} m"
            );
            off * 1000.0
        })
        .collect();
    println!("root path: end off by median {:.1} mm", median(drift));
    let mean = errors.iter().sum::<f32>() / errors.len() as f32;
    let worst = errors.iter().copied().fold(0.0, f32::max);
    (mean, median(errors), worst)
}

/// Every clip's joins stay within twice its largest in-token jump (plus a
/// millimetre, so clips that barely move are not judged on noise).
fn assert_smooth_joins(book: &Codebook, motions: &[Motion], what: &str) {
    let mut worst: f32 = 0.0;
    for (i, m) in motions.iter().enumerate() {
        let decoded = book.decode(&book.encode(m));
        let (join, inner) = join_and_inner_jumps(&decoded);
        worst = worst.max(join / inner.max(1e-3));
        assert!(
            join <= 2.0 * inner + 1e-3,
            "{what} clip {i}: join jump {join:.4} m vs {inner:.4} m inside tokens"
        );
    }
    println!("{what}: largest join jump / largest in-token jump, worst clip {worst:.2}");
}

#[test]
fn the_built_in_library_reconstructs_within_25_mm_with_smooth_joins() {
    let mut library = Library::builtin();
    // Decoding starts facing +Z, so compare with clips turned to start that way.
    for clip in &mut library.clips {
        clip.motion = clip.motion.canonicalized();
    }
    let motions: Vec<Motion> = library.clips.iter().map(|c| c.motion.clone()).collect();
    let book = train_for(&library, &CodebookSettings::default());
    let (mean, median, worst) = round_trip_errors(&book, &motions);
    println!(
        "built-in library ({} clips, k = {}): MPJPE mean {mean:.1} mm, median {median:.1} mm, worst {worst:.1} mm",
        motions.len(),
        book.size()
    );
    // 72 actions (238 clips, cartwheels and rolls among them) share the
    // paper's 512 entries: 22.3 mm, where 46 actions measured 17.4 mm.
    assert!(mean <= 25.0, "library MPJPE {mean:.1} mm");
    assert_smooth_joins(&book, &motions, "built-in library");
}

#[test]
fn actions_added_to_the_built_in_library_leave_the_other_clips_tokens_as_they_were() {
    let library = Library::builtin();
    let actions = ActionSet::builtin();
    let extends = |c: &&icmpg::library::Clip| {
        c.action
            .as_deref()
            .and_then(|a| actions.get(a))
            .is_some_and(|a| a.extends_codebook)
    };
    let (added, base): (Vec<_>, Vec<_>) = library.clips.iter().partition(extends);
    assert!(!added.is_empty(), "no built-in action extends the codebook");
    let settings = CodebookSettings::default();
    let base_motions: Vec<Motion> = base.iter().map(|c| c.motion.clone()).collect();
    let drawn = Codebook::train(&base_motions, &settings);
    let grown = train_for(&library, &settings);
    assert!(
        grown.size() > drawn.size(),
        "the added clips got no entries"
    );
    let changed: Vec<&str> = base
        .iter()
        .filter(|c| grown.encode(&c.motion) != drawn.encode(&c.motion))
        .map(|c| c.name.as_str())
        .collect();
    assert!(
        changed.is_empty(),
        "these clips now encode differently: {changed:?}"
    );
    // The added clips play better on entries of their own.
    let mean_mpjpe = |book: &Codebook| {
        let total: f32 = added
            .iter()
            .map(|c| {
                let m = c.motion.canonicalized();
                local_mpjpe(&m, &book.decode(&book.encode(&m))) * 1000.0
            })
            .sum();
        total / added.len() as f32
    };
    let (before, after) = (mean_mpjpe(&drawn), mean_mpjpe(&grown));
    println!(
        "{} added clips, {} -> {} entries: MPJPE {before:.1} -> {after:.1} mm",
        added.len(),
        drawn.size(),
        grown.size()
    );
    assert!(after < before, "MPJPE {before:.1} -> {after:.1} mm");
}

fn real_clips() -> Option<Vec<Motion>> {
    let dir = crate::common::mocap("bvh")?;
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("mocap folder")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "bvh"))
        .collect();
    files.sort();
    let clips = files
        .iter()
        .map(|f| {
            let m = read_bvh(f, &BvhReadOptions::default()).expect("real clip reads");
            m.resample(TOOL_FPS).canonicalized()
        })
        .collect();
    Some(clips)
}

#[test]
fn real_clips_reconstruct_under_their_own_codebook() {
    let Some(clips) = real_clips() else { return };
    let book = Codebook::train(&clips, &CodebookSettings::default());
    let (own, median, worst) = round_trip_errors(&book, &clips);
    println!(
        "real clips ({}, k = {}): MPJPE mean {own:.1} mm, median {median:.1} mm, worst {worst:.1} mm",
        clips.len(),
        book.size()
    );
    assert!(own <= 20.0, "real-clip MPJPE {own:.1} mm");
    assert_smooth_joins(&book, &clips, "real clips");
    // The same clips under the built-in library's codebook, which never saw
    // them: how far authored tokens are from real motion.
    let builtin = train_for(&Library::builtin(), &CodebookSettings::default());
    let errors: Vec<f32> = clips
        .iter()
        .map(|m| local_mpjpe(m, &builtin.decode(&builtin.encode(m))) * 1000.0)
        .collect();
    let mean = errors.iter().sum::<f32>() / errors.len() as f32;
    println!(
        "real clips under the built-in codebook: MPJPE mean {mean:.1} mm, worst {:.1} mm",
        errors.iter().copied().fold(0.0, f32::max)
    );
    // Importing is what makes the tool fit a person's own motion.
    assert!(
        own < mean,
        "own codebook {own:.1} mm vs built-in {mean:.1} mm"
    );
}
