//! What every integration test binary shares: the binary under test, private
//! homes, the shared mocap, CI detection, loopback servers, and the Python
//! and tmux the tests talk to.
//!
//! Outside CI a missing outside thing (mocap, Python packages, tmux) skips the
//! test that needs it with one line on stderr; under `CI=true` it fails.
#![allow(dead_code)]

pub mod llm_server;
pub mod minilm;
pub mod mutate;
pub mod onnx;
pub mod tools;

#[allow(unused_imports)]
pub use tools::{Python, python, require_blender, require_tmux};

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `icmpg` binary cargo built for these tests.
pub const BIN: &str = env!("CARGO_BIN_EXE_icmpg");

/// True when running under CI (`CI=true`), where nothing may be skipped.
pub fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| v == "true")
}

/// Says in one line why a test does not run; under CI that is a failure.
pub fn skip(why: impl std::fmt::Display) {
    assert!(!in_ci(), "{why} (CI must provide it)");
    eprintln!("skipped: {why}");
}

/// The binary with `home` as its ICMPG_HOME and no settings file from outside.
pub fn command(home: &Path) -> Command {
    let mut c = Command::new(BIN);
    c.env("ICMPG_HOME", home).env_remove("ICMPG_CONFIG");
    c
}

/// Runs the binary with `args` in `home` and waits for it.
pub fn icmpg(home: &Path, args: &[&str]) -> Output {
    command(home).args(args).output().expect("the binary runs")
}

/// `out` when the run succeeded; otherwise the test fails with its stderr.
pub fn ok(out: Output) -> Output {
    assert!(
        out.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The warnings of a `--json` report.
pub fn warnings(report: &serde_json::Value) -> Vec<&str> {
    report["warnings"]
        .as_array()
        .map(|w| w.iter().filter_map(serde_json::Value::as_str).collect())
        .unwrap_or_default()
}

/// A fresh ICMPG_HOME, removed when dropped.
pub fn temp_home() -> tempfile::TempDir {
    tempfile::tempdir().expect("temp dir")
}

/// One ICMPG_HOME shared by the tests that only need a trained codebook
/// (under the target dir, never the real dirs), so it is trained once.
pub fn shared_home() -> PathBuf {
    let home = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-home");
    std::fs::create_dir_all(&home).expect("shared home");
    home
}

/// The shared real mocap beside the checkout (`../shared/mocap`; a worktree
/// sits one level deeper), or `None` after saying it is absent.
pub fn mocap_dir() -> Option<PathBuf> {
    mocap("")
}

/// `relative` inside the shared mocap, or `None` after saying it is absent.
pub fn mocap(relative: &str) -> Option<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let near = root.join("../shared/mocap").join(relative);
    let deeper = root.join("../../shared/mocap").join(relative);
    if let Some(found) = [&near, &deeper].into_iter().find(|p| p.exists()) {
        return Some(found.clone());
    }
    skip(format!("no shared mocap at {}", near.display()));
    None
}
