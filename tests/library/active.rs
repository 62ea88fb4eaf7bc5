//! The active library drives the loop: the real Bandai clips imported as
//! `studio` make the codebook, demonstrations and actions of `generate`.

use crate::common::ok;
use glam::{Quat, Vec3};
use icmpg::library::store::load_library_in;
use icmpg::motion::{Motion, heading};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::OnceLock;

fn icmpg(home: &Path, args: &[&str]) -> Output {
    crate::common::icmpg(home, args)
}

fn json(out: &Output) -> Value {
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

/// A home with ../shared/mocap/bandai1 imported as `studio`, once per run of
/// this binary; `None` (with a note) when the mocap is not beside the checkout.
fn studio_home() -> Option<&'static Path> {
    static HOME: OnceLock<Option<PathBuf>> = OnceLock::new();
    HOME.get_or_init(|| {
        let mocap = crate::common::mocap("bandai1")?;
        let home = Path::new(env!("CARGO_TARGET_TMPDIR")).join("library-active-home");
        std::fs::create_dir_all(&home).unwrap();
        let mocap = mocap.to_str().unwrap();
        ok(icmpg(
            &home,
            &["library", "import", mocap, "--name", "studio", "--json"],
        ));
        Some(home)
    })
    .as_deref()
}

fn segments(report: &Value) -> &Vec<Value> {
    report["segments"].as_array().expect("segments")
}

fn clips(segment: &Value) -> Vec<&str> {
    segment["demo_clips"]
        .as_array()
        .expect("demo_clips")
        .iter()
        .filter_map(Value::as_str)
        .collect()
}

/// Joint positions of frame `f` seen from the pelvis, facing +Z.
fn local_joints(m: &Motion, f: usize) -> Vec<Vec3> {
    let joints = m.joints();
    let turn = Quat::from_rotation_y(-heading(m.rotations[f][0]));
    joints[f]
        .iter()
        .map(|j| turn * (*j - joints[f][0]))
        .collect()
}

/// Mean over `a`'s frames of the distance (per joint, metres) to the
/// closest pose of `b`.
fn distance_to_poses_of(a: &Motion, b: &Motion) -> f32 {
    let b_poses: Vec<Vec<Vec3>> = (0..b.len()).map(|f| local_joints(b, f)).collect();
    let total: f32 = (0..a.len())
        .map(|f| {
            let pose = local_joints(a, f);
            b_poses
                .iter()
                .map(|q| pose.iter().zip(q).map(|(x, y)| x.distance(*y)).sum::<f32>())
                .fold(f32::INFINITY, f32::min)
                / pose.len() as f32
        })
        .sum();
    total / a.len().max(1) as f32
}

#[test]
fn a_slash_is_planned_from_the_imported_label_and_moves_like_the_real_clip() {
    let Some(home) = studio_home() else { return };
    let dir = tempfile::tempdir().unwrap();
    let npz = dir.path().join("slash.npz");
    let prompt = "he slashes, then bows";
    let out = ok(icmpg(
        home,
        &[
            "generate",
            prompt,
            "--library",
            "studio",
            "--seed",
            "2",
            "--json",
            "--out",
            npz.to_str().unwrap(),
        ],
    ));
    let report = json(&out);
    let segs = segments(&report);
    assert_eq!(segs[0]["action"], "slash", "{segs:?}");
    assert_eq!(segs[0]["library"], "studio");
    let demos = clips(&segs[0]);
    assert!(
        !demos.is_empty() && demos.iter().all(|c| c.starts_with("studio/")),
        "{demos:?}"
    );
    assert!(demos[0].starts_with("studio/slash_"), "{demos:?}");

    // The slash segment's poses against the real slash clips'.
    let motion = icmpg::io::npz::read_npz(&npz).unwrap();
    let frames = segs[0]["frames"].as_u64().unwrap() as usize;
    let slash = Motion {
        root: motion.root[..frames].to_vec(),
        rotations: motion.rotations[..frames].to_vec(),
        ..motion.clone()
    };
    let studio = load_library_in(&home.join("data").join("libraries"), "studio").unwrap();
    let real: Vec<&Motion> = studio
        .clips
        .iter()
        .filter(|c| c.name.starts_with("slash_"))
        .map(|c| &c.motion)
        .collect();
    assert!(!real.is_empty());
    let cm = 100.0
        * real
            .iter()
            .map(|r| distance_to_poses_of(&slash, r))
            .fold(f32::INFINITY, f32::min);
    eprintln!("slash poses lie {cm:.1} cm from the real clip's (pelvis-relative, heading-aligned)");
    assert!(cm < 5.0, "{cm:.1} cm");

    // The built-in library has no slash: the nearest built-in action is
    // planned in its place, with a warning that says so.
    let out = ok(icmpg(
        home,
        &[
            "generate",
            prompt,
            "--library",
            "builtin",
            "--seed",
            "2",
            "--json",
        ],
    ));
    let report = json(&out);
    let segs = segments(&report);
    assert!(segs.iter().all(|s| s["action"] != "slash"), "{segs:?}");
    assert!(segs.iter().all(|s| s["library"] == "builtin"), "{segs:?}");
    assert_eq!(segs.len(), 2, "no clause dropped: {segs:?}");
    let warned = segs[0]["warnings"].to_string();
    assert!(
        warned.contains("slashes") && warned.contains(segs[0]["action"].as_str().unwrap()),
        "{segs:?}"
    );
}

#[test]
fn demonstrations_come_from_every_active_library_and_only_from_them() {
    let Some(home) = studio_home() else { return };
    let walk = |libraries: &str| {
        let out = ok(icmpg(
            home,
            &[
                "generate",
                "he walks forward",
                "--library",
                libraries,
                "--seed",
                "1",
                "--json",
            ],
        ));
        let report = json(&out);
        clips(&segments(&report)[0])
            .iter()
            .map(|c| c.to_string())
            .collect::<Vec<_>>()
    };
    let both = walk("builtin,studio");
    assert!(both.iter().any(|c| c.starts_with("builtin/")), "{both:?}");
    assert!(both.iter().any(|c| c.starts_with("studio/")), "{both:?}");
    let studio = walk("studio");
    assert!(
        !studio.is_empty() && studio.iter().all(|c| c.starts_with("studio/")),
        "{studio:?}"
    );
}

#[test]
fn a_first_use_builds_and_says_how_long_and_the_next_loads_from_the_cache() {
    let Some(home) = studio_home() else { return };
    // A fresh home holding the stored library only: nothing cached yet.
    let fresh = tempfile::tempdir().unwrap();
    let libraries = fresh.path().join("data").join("libraries").join("studio");
    std::fs::create_dir_all(&libraries).unwrap();
    std::fs::copy(
        home.join("data/libraries/studio/library.json"),
        libraries.join("library.json"),
    )
    .unwrap();
    let run = || {
        let out = ok(icmpg(
            fresh.path(),
            &[
                "generate",
                "he bows",
                "--library",
                "studio",
                "--seed",
                "1",
                "--json",
            ],
        ));
        String::from_utf8_lossy(&out.stderr).to_string()
    };
    let first = run();
    assert!(
        first.contains("library `studio`: built its codebook and index in"),
        "{first}"
    );
    let second = run();
    assert!(
        second.contains("library `studio`: loaded from the cache in"),
        "{second}"
    );
    eprintln!("{}{}", first.trim(), second.trim());
}

#[test]
fn a_missing_corrupt_or_empty_library_is_an_error_naming_it() {
    let home = tempfile::tempdir().unwrap();
    let dir = home.path().join("data").join("libraries");
    let fail = |library: &str| {
        let out = icmpg(home.path(), &["generate", "he walks", "--library", library]);
        assert!(!out.status.success(), "{library} did not fail");
        String::from_utf8_lossy(&out.stderr).to_string()
    };
    let missing = fail("nope");
    assert!(
        missing.contains("`nope`") && missing.contains("icmpg library import"),
        "{missing}"
    );

    std::fs::create_dir_all(dir.join("broken")).unwrap();
    std::fs::write(dir.join("broken/library.json"), b"{ not json").unwrap();
    let corrupt = fail("builtin,broken");
    assert!(
        corrupt.contains("broken") && corrupt.contains("library.json"),
        "{corrupt}"
    );

    std::fs::create_dir_all(dir.join("bare")).unwrap();
    std::fs::write(
        dir.join("bare/library.json"),
        br#"{"format": 1, "library": {"name": "bare", "clips": []}}"#,
    )
    .unwrap();
    let empty = fail("bare");
    assert!(
        empty.contains("`bare` has no clips") && empty.contains("icmpg library import"),
        "{empty}"
    );
}

#[test]
fn library_show_lists_labels_new_actions_and_the_codebook_error() {
    let Some(home) = studio_home() else { return };
    let report = json(&ok(icmpg(home, &["library", "show", "studio", "--json"])));
    let labels = report["labels"].as_array().unwrap();
    let slash = labels
        .iter()
        .find(|l| l["label"] == "slash")
        .expect("a slash label");
    assert_eq!(slash["clips"], 2);
    assert_eq!(slash["new_action"], true);
    assert!(slash["frames"].as_u64().unwrap() > 0);
    let walk = labels
        .iter()
        .find(|l| l["label"] == "walk")
        .expect("a walk label");
    assert_eq!(walk["action"], "walk_forward");
    assert_eq!(walk["new_action"], false);
    let new: Vec<&str> = report["new_actions"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(Value::as_str)
        .collect();
    assert!(new.contains(&"slash") && !new.contains(&"walk"), "{new:?}");
    let mm = report["reconstruction_error_mm"].as_f64().unwrap();
    assert!(mm > 0.0 && mm < 100.0, "{mm} mm");
}
