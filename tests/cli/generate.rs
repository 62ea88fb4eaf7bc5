//! `icmpg generate` and `icmpg sessions`, run as the binary with a private ICMPG_HOME.

use crate::common::{icmpg, shared_home};
use serde_json::Value;
use std::process::Output;

fn ok_json(out: &Output) -> Value {
    assert!(
        out.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

#[test]
fn json_report_has_the_documented_fields_and_files_follow_their_extension() {
    let home = shared_home();
    let dir = tempfile::tempdir().unwrap();
    let bvh = dir.path().join("walk.bvh");
    let npz = dir.path().join("walk.npz");
    let json = dir.path().join("walk.json");
    let out = icmpg(
        &home,
        &[
            "generate",
            "walk forward, then wave",
            "--seed",
            "3",
            "--json",
            "--out",
            bvh.to_str().unwrap(),
            "--out",
            npz.to_str().unwrap(),
            "--out",
            json.to_str().unwrap(),
        ],
    );
    let r = ok_json(&out);
    for key in [
        "prompt",
        "segments",
        "frames",
        "fps",
        "tokens",
        "r_phy",
        "r_sem",
        "success",
        "phys_err_mm",
        "elapsed_ms",
        "settings",
    ] {
        assert!(r.get(key).is_some(), "missing {key} in {r}");
    }
    assert_eq!(r["prompt"], "walk forward, then wave");
    let segments = r["segments"].as_array().unwrap();
    assert_eq!(segments.len(), 2);
    assert!(
        segments
            .iter()
            .all(|s| s["action"].is_string() && s["frames"].as_u64() > Some(0))
    );
    let tokens = r["tokens"].as_array().unwrap().len() as u64;
    assert_eq!(r["frames"].as_u64(), Some(tokens * 8));
    let r_phy = r["r_phy"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&r_phy));
    assert!(r["phys_err_mm"]["total"].as_f64().unwrap() >= 0.0);
    assert_eq!(r["settings"]["horizon"], 4);
    assert_eq!(r["settings"]["seed"], 3);
    // Progress goes to a terminal only: stdout is only the JSON.
    assert!(
        String::from_utf8_lossy(&out.stdout)
            .trim_start()
            .starts_with('{')
    );

    let text = std::fs::read_to_string(&bvh).unwrap();
    assert!(
        text.starts_with("HIERARCHY"),
        "{}",
        &text[..text.len().min(40)]
    );
    let frames_line = text.lines().find(|l| l.starts_with("Frames:")).unwrap();
    assert_eq!(frames_line.trim(), format!("Frames: {}", tokens * 8));
    let saved: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(saved["tokens"], r["tokens"]);
    if let Some(files) = numpy(
        "import sys, numpy as np; d = np.load(sys.argv[1]); print(sorted(d.files))",
        &[&npz],
    ) {
        assert!(!files.is_empty());
    }
}

/// What `script` prints run by the test venv's python with `files` as its
/// arguments (it must succeed); `None` when there is no python here.
fn numpy(script: &str, files: &[&std::path::Path]) -> Option<String> {
    let python = crate::common::python()?;
    let out = python
        .command()
        .arg("-c")
        .arg(script)
        .args(files)
        .output()
        .expect("python runs");
    assert!(
        out.status.success(),
        "numpy could not read the export: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    Some(String::from_utf8_lossy(&out.stdout).into_owned())
}

#[test]
fn the_same_seed_repeats_and_open_loop_takes_one_candidate() {
    let home = shared_home();
    let run = |extra: &[&str]| {
        let mut args = vec!["generate", "he jumps", "--json", "--seed", "11"];
        args.extend_from_slice(extra);
        ok_json(&icmpg(&home, &args))
    };
    let a = run(&[]);
    let b = run(&[]);
    assert_eq!(a["tokens"], b["tokens"]);
    let open = run(&["--open-loop"]);
    assert_eq!(open["settings"]["open_loop"], true);
    let tuned = run(&[
        "--candidates",
        "4",
        "--horizon",
        "2",
        "--top-k",
        "2",
        "--beta",
        "0.5",
        "--epsilon",
        "-1",
    ]);
    assert_eq!(tuned["settings"]["candidates"], 4);
    assert_eq!(tuned["settings"]["horizon"], 2);
    assert_eq!(tuned["settings"]["top_k"], 2);
    assert_eq!(tuned["settings"]["beta"], 0.5);
}

#[test]
fn bad_input_is_an_error_with_a_message_and_no_file() {
    let home = shared_home();
    let dir = tempfile::tempdir().unwrap();
    let out_file = dir.path().join("x.bvh");
    let out = icmpg(
        &home,
        &["generate", "   ", "--out", out_file.to_str().unwrap()],
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("prompt is empty"));
    assert!(!out_file.exists());

    let fbx = dir.path().join("x.fbx");
    let out = icmpg(
        &home,
        &["generate", "he waves", "--out", fbx.to_str().unwrap()],
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("unknown output format") && err.contains(".bvh"),
        "{err}"
    );

    let out = icmpg(&home, &["generate", "he waves", "--horizon", "0"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--horizon"));

    let out = icmpg(&home, &["generate", "--resume", "nope"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no session `nope`"));

    let blocked = dir.path().join("file");
    std::fs::write(&blocked, "x").unwrap();
    let unwritable = blocked.join("out.bvh");
    let out = icmpg(
        &home,
        &[
            "generate",
            "he waves",
            "--out",
            unwritable.to_str().unwrap(),
        ],
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("out.bvh"));
}

#[test]
fn sessions_are_listed_and_a_finished_one_resumes_to_the_same_motion() {
    let home = shared_home();
    let first = ok_json(&icmpg(&home, &["generate", "squat down", "--json"]));
    let id = first["session"].as_str().unwrap().to_string();
    let list = ok_json(&icmpg(&home, &["sessions", "--json"]));
    let listed = list.as_array().unwrap();
    let mine = listed
        .iter()
        .find(|s| s["id"] == id.as_str())
        .expect("the session is listed");
    assert_eq!(mine["finished"], true);
    assert_eq!(mine["prompt"], "squat down");
    let human = icmpg(&home, &["sessions"]);
    assert!(String::from_utf8_lossy(&human.stdout).contains("squat down"));
    let again = ok_json(&icmpg(&home, &["generate", "--resume", &id, "--json"]));
    assert_eq!(again["tokens"], first["tokens"]);
    assert_eq!(again["session"], id.as_str());
}

#[test]
fn the_simulated_export_is_another_file_numpy_reads_with_the_phys_err_reported() {
    let home = shared_home();
    let dir = tempfile::tempdir().unwrap();
    let kinematic = dir.path().join("kinematic.npz");
    let simulated = dir.path().join("simulated.npz");
    let first = ok_json(&icmpg(
        &home,
        &[
            "generate",
            "walk forward, then jump",
            "--seed",
            "4",
            "--json",
            "--out",
            kinematic.to_str().unwrap(),
        ],
    ));
    let id = first["session"].as_str().unwrap().to_string();
    // The same session, written as the physics body played it back.
    let again = ok_json(&icmpg(
        &home,
        &[
            "generate",
            "--resume",
            &id,
            "--json",
            "--motion",
            "simulated",
            "--out",
            simulated.to_str().unwrap(),
        ],
    ));
    assert_eq!(again["tokens"], first["tokens"]);
    assert_ne!(
        std::fs::read(&kinematic).unwrap(),
        std::fs::read(&simulated).unwrap(),
        "--motion simulated wrote the same file"
    );
    // The report gives the Phys-Err of both motions, whichever was written,
    // and the body's playback is the cleaner one here (3.3 mm kinematic,
    // 2.4 simulated; on tests/data/prompts_physics.txt it is lower on 22 to
    // 27 of 32 prompts, a kick's stance foot still slipping in some).
    let total = |r: &Value, key: &str| r[key]["total"].as_f64().unwrap();
    for r in [&first, &again] {
        let (k, s) = (total(r, "phys_err_mm"), total(r, "phys_err_simulated_mm"));
        assert!(k.is_finite() && s.is_finite() && 0.0 <= s && s < k, "{r}");
    }
    assert_eq!(first["phys_err_mm"], again["phys_err_mm"]);
    assert_eq!(
        first["phys_err_simulated_mm"],
        again["phys_err_simulated_mm"]
    );
    // `[physics] playback_substeps` steps the playback only: at the loop's
    // rate the same motion plays back otherwise.
    let settings = dir.path().join("playback.toml");
    std::fs::write(&settings, "[physics]\nplayback_substeps = 4\n").unwrap();
    let coarse = ok_json(&icmpg(
        &home,
        &[
            "--config",
            settings.to_str().unwrap(),
            "generate",
            "walk forward, then jump",
            "--seed",
            "4",
            "--json",
        ],
    ));
    assert_eq!(coarse["tokens"], first["tokens"]);
    assert_eq!(coarse["phys_err_mm"], first["phys_err_mm"]);
    assert_ne!(
        coarse["phys_err_simulated_mm"],
        first["phys_err_simulated_mm"]
    );
    // Where the played-back body fell (frames inside the motion), a
    // simulated export says so; a kinematic one has no jump to warn of.
    let frames = first["frames"].as_u64().unwrap();
    let falls = again["simulated_falls"].as_array().unwrap();
    assert_eq!(&first["simulated_falls"], &again["simulated_falls"]);
    assert!(
        falls.iter().all(|f| f.as_u64().unwrap() < frames),
        "{falls:?}"
    );
    let warned = |r: &Value| {
        r["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w.as_str().unwrap().contains("fell playing the motion back"))
    };
    assert_eq!(warned(&again), !falls.is_empty(), "{again}");
    assert!(!warned(&first), "{first}");

    numpy(
        "import sys, numpy as np\n\
         k, s = np.load(sys.argv[1]), np.load(sys.argv[2])\n\
         assert set(k.files) == set(s.files), (k.files, s.files)\n\
         for key in ('joints', 'poses', 'trans'):\n\
         \x20   assert k[key].shape == s[key].shape and s[key].dtype == np.float32, key\n\
         \x20   assert np.isfinite(s[key]).all(), key\n\
         gap = np.linalg.norm(k['joints'] - s['joints'], axis=-1)\n\
         assert 0 < gap.mean() < 0.5, gap.mean()\n\
         print(f'{gap.mean() * 1000:.1f}')",
        &[&kinematic, &simulated],
    );
}

/// Sixty-four segments of mixed actions, runs and sprints among them: every
/// step is simulated (none kept unsimulated because the body had lost the
/// motion) and the body ends near the motion's root.
#[test]
fn a_sixty_four_segment_prompt_keeps_every_step_simulated() {
    let home = shared_home();
    let actions = [
        "walk forward",
        "jump",
        "wave",
        "squat down",
        "turn around",
        "run forward",
        "kick",
        "bow",
        "sprint forward",
        "clap",
        "walk backward",
        "hop",
        "punch",
        "jog",
        "stretch",
        "raise both arms",
    ];
    let prompt = vec![actions.join(", then "); 4].join(", then ");
    for seed in ["5", "6", "7"] {
        let r = ok_json(&icmpg(
            &home,
            &["generate", &prompt, "--seed", seed, "--json"],
        ));
        assert_eq!(r["segments"].as_array().unwrap().len(), 64, "seed {seed}");
        let unsimulated: Vec<&Value> = r["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|w| w.as_str().unwrap().contains("unsimulated"))
            .collect();
        assert!(unsimulated.is_empty(), "seed {seed}: {unsimulated:?}");
        let end = r["drift_m"]["end"].as_f64().unwrap();
        assert!(
            end <= 0.5,
            "seed {seed}: the body ended {end} m from the root"
        );
    }
}
