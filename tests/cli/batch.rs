//! `icmpg batch`: outputs and a manifest, resumable, bad lines named.

use crate::common::{command, shared_home};
use serde_json::Value;
use std::path::Path;
use std::process::Output;

fn batch(home: &Path, prompts: &Path, out_dir: &Path) -> Output {
    command(home)
        .args([
            "batch",
            prompts.to_str().unwrap(),
            "--out-dir",
            out_dir.to_str().unwrap(),
        ])
        .args(["--concurrency", "2", "--format", "bvh", "--format", "json"])
        .output()
        .unwrap()
}

#[test]
fn batch_writes_every_prompt_and_a_manifest_then_skips_what_is_done() {
    let home = shared_home();
    let dir = tempfile::tempdir().unwrap();
    let prompts = dir.path().join("prompts.jsonl");
    std::fs::write(
        &prompts,
        concat!(
            "{\"prompt\": \"walk forward, then wave\", \"id\": \"walk-wave\"}\n",
            "{\"text\": \"he jumps\", \"seed\": 4}\n",
            "\n",
            "{\"prompt\": \"squat down\"}\n",
        ),
    )
    .unwrap();
    let out_dir = dir.path().join("out");
    let out = batch(&home, &prompts, &out_dir);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for id in ["walk-wave", "p0002", "p0004"] {
        assert!(out_dir.join(format!("{id}.bvh")).exists(), "{id}.bvh");
        assert!(out_dir.join(format!("{id}.json")).exists(), "{id}.json");
    }
    let manifest: Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("manifest.json")).unwrap())
            .unwrap();
    let entries = manifest["entries"].as_object().unwrap();
    assert_eq!(entries.len(), 3);
    assert!(entries.values().all(|e| e["ok"] == true));
    assert_eq!(entries["p0002"]["seed"], 4);

    // A second run finds everything done and rewrites nothing.
    let before = std::fs::metadata(out_dir.join("walk-wave.bvh"))
        .unwrap()
        .modified()
        .unwrap();
    let again = batch(&home, &prompts, &out_dir);
    assert!(again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("done already"));
    let after = std::fs::metadata(out_dir.join("walk-wave.bvh"))
        .unwrap()
        .modified()
        .unwrap();
    assert_eq!(before, after);

    // A new line is the only one generated next time.
    let mut text = std::fs::read_to_string(&prompts).unwrap();
    text.push_str("{\"prompt\": \"he waves\", \"id\": \"wave\"}\n");
    std::fs::write(&prompts, text).unwrap();
    let third = batch(&home, &prompts, &out_dir);
    assert!(third.status.success());
    assert!(String::from_utf8_lossy(&third.stdout).contains("1 of 1 prompts"));
    assert!(out_dir.join("wave.bvh").exists());
}

#[test]
fn a_bad_line_is_named_and_nothing_is_generated() {
    let home = shared_home();
    let dir = tempfile::tempdir().unwrap();
    let prompts = dir.path().join("prompts.jsonl");
    std::fs::write(&prompts, "{\"prompt\": \"he waves\"}\nnot json\n").unwrap();
    let out = batch(&home, &prompts, &dir.path().join("out"));
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("line 2"));
    std::fs::write(&prompts, "{\"prompt\": \"\"}\n").unwrap();
    let out = batch(&home, &prompts, &dir.path().join("out"));
    assert!(String::from_utf8_lossy(&out.stderr).contains("empty"));
    std::fs::write(&prompts, "{\"prompt\": \"a\", \"id\": \"../x\"}\n").unwrap();
    let out = batch(&home, &prompts, &dir.path().join("out"));
    assert!(String::from_utf8_lossy(&out.stderr).contains("id"));
    assert!(!dir.path().join("out").join("manifest.json").exists());
}
