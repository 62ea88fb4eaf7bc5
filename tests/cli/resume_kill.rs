//! A long `generate` killed with SIGKILL at ten step counts resumes with
//! `--resume` every time and ends with the motion of the run never killed.

use crate::common::ok;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const PROMPT: &str = "walk forward, then wave, then jump, then squat, then turn left, then kick";
const SEED: &str = "11";

fn icmpg(home: &Path) -> Command {
    crate::common::command(home)
}

/// Tokens of the `--json` report and the exported BVH's text.
fn motion_of(out: &Output, bvh: &Path) -> (Vec<u64>, String) {
    let report: Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    let tokens = report["tokens"]
        .as_array()
        .expect("tokens")
        .iter()
        .map(|t| t.as_u64().expect("a token"))
        .collect();
    (tokens, std::fs::read_to_string(bvh).expect("the BVH"))
}

/// The one session file in `dir` and its accepted step count, once it parses.
fn saved_steps(dir: &Path) -> Option<(PathBuf, usize, bool)> {
    // Atomic writes leave a hidden temporary file beside it for a moment.
    let entry = std::fs::read_dir(dir)
        .ok()?
        .flatten()
        .find(|e| e.path().extension().is_some_and(|x| x == "json"))?;
    let text = std::fs::read_to_string(entry.path()).ok()?;
    let session: Value = serde_json::from_str(&text).ok()?;
    let steps = session["segments"]
        .as_array()?
        .iter()
        .map(|s| s["steps"].as_array().map_or(0, Vec::len))
        .sum();
    Some((entry.path(), steps, session["finished"] == true))
}

#[test]
fn a_generate_killed_at_ten_step_counts_resumes_to_the_same_motion() {
    let home = Path::new(env!("CARGO_TARGET_TMPDIR")).join("kill-home");
    let sessions = home.join("data").join("sessions");
    let dir = tempfile::tempdir().unwrap();
    let whole_bvh = dir.path().join("whole.bvh");
    std::fs::remove_dir_all(&sessions).ok();
    let out = ok(icmpg(&home)
        .args(["generate", PROMPT, "--seed", SEED, "--json", "--out"])
        .arg(&whole_bvh)
        .output()
        .unwrap());
    let whole = motion_of(&out, &whole_bvh);
    let total = saved_steps(&sessions).map_or(0, |(_, n, _)| n);
    assert!(
        total >= 12,
        "the run has {total} steps: too short to kill at ten"
    );

    let mut killed_at = Vec::new();
    for k in 0..10 {
        // Kill points spread over the run, by steps saved.
        let at = 1 + k * (total - 2) / 10;
        std::fs::remove_dir_all(&sessions).ok();
        let mut child = icmpg(&home)
            .args(["generate", PROMPT, "--seed", SEED, "--json"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let started = Instant::now();
        let session = loop {
            if let Some((path, n, _)) = saved_steps(&sessions)
                && n >= at
            {
                // std's kill is SIGKILL on Unix: no clean-up runs.
                child.kill().unwrap();
                break path;
            }
            assert!(
                child.try_wait().unwrap().is_none(),
                "the run ended before {at} steps were saved"
            );
            assert!(started.elapsed() < Duration::from_secs(300), "no progress");
            std::thread::sleep(Duration::from_millis(1));
        };
        child.wait().unwrap();
        let (_, steps, finished) = saved_steps(&sessions).unwrap();
        assert!(
            !finished && steps < total,
            "killed too late: {steps} of {total}"
        );
        killed_at.push(steps);
        let id = session.file_stem().unwrap().to_str().unwrap().to_string();
        let bvh = dir.path().join(format!("resumed-{k}.bvh"));
        let out = ok(icmpg(&home)
            .args(["generate", "--resume", &id, "--json", "--out"])
            .arg(&bvh)
            .output()
            .unwrap());
        assert!(
            motion_of(&out, &bvh) == whole,
            "killed after {steps} steps, the resumed run ended elsewhere"
        );
    }
    killed_at.dedup();
    assert_eq!(killed_at.len(), 10, "kill points {killed_at:?}");
}
