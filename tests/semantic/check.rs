//! `icmpg check` on real clips: a row per clip with physics and R_sem, and a
//! broken file reported by name and line while the others still are.
use icmpg::io::npz::{NpzExtras, write_npz};
use icmpg::library::Library;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn mocap_dir() -> Option<PathBuf> {
    crate::common::mocap_dir()
}

fn home() -> PathBuf {
    let home = Path::new(env!("CARGO_TARGET_TMPDIR")).join("semantic-check-home");
    std::fs::create_dir_all(&home).expect("home");
    home
}

fn check(args: &[&str]) -> std::process::Output {
    Command::new(crate::common::BIN)
        .arg("check")
        .args(args)
        .env("ICMPG_HOME", home())
        .output()
        .expect("runs")
}

#[test]
fn every_clip_gets_a_row_and_a_truncated_bvh_fails_by_file_and_line() {
    let Some(mocap) = mocap_dir() else { return };
    let mut files: Vec<PathBuf> = std::fs::read_dir(mocap.join("bvh"))
        .expect("bvh folder")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "bvh"))
        .collect();
    files.sort();
    assert_eq!(files.len(), 15);
    let tmp = tempfile::tempdir().expect("temp dir");
    // A clip cut off inside its motion data.
    let walk = files
        .iter()
        .find(|f| f.to_string_lossy().contains("bandai1_walk_normal"))
        .expect("a walk");
    let text = std::fs::read_to_string(walk).expect("reads");
    let lines: Vec<&str> = text.lines().collect();
    let motion_at = lines
        .iter()
        .position(|l| l.trim() == "MOTION")
        .expect("MOTION");
    let keep = motion_at + 3 + 10;
    let mut cut = lines[..keep].join("\n");
    cut.push('\n');
    // Half of the next frame's numbers.
    let next: Vec<&str> = lines[keep].split_whitespace().collect();
    cut.push_str(&next[..next.len() / 2].join(" "));
    let truncated = tmp.path().join("truncated_walk.bvh");
    std::fs::write(&truncated, cut).expect("writes");
    let mut args: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
    args.insert(3, truncated.display().to_string());
    args.extend(["--json", "--text", "he walks forward", "--text", "he waves"].map(String::from));
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = check(&refs);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    let rows: Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    let rows = rows.as_array().expect("an array");
    assert_eq!(rows.len(), 15, "{stderr}");
    let name = truncated.display().to_string();
    let line = stderr
        .lines()
        .find(|l| l.contains(&name))
        .unwrap_or_else(|| panic!("no error names the file: {stderr}"));
    let after = &line[line.find(&name).expect("named") + name.len()..];
    assert!(
        after.starts_with(':') && after[1..].starts_with(|c: char| c.is_ascii_digit()),
        "no line number: {line}"
    );
    for row in rows {
        for key in [
            "file",
            "frames",
            "fps",
            "seconds",
            "r_phy",
            "fell",
            "fell_frame",
            "phys_err_mm",
            "skate_ratio",
            "r_sem",
            "best_text",
        ] {
            assert!(row.get(key).is_some(), "{key} missing in {row}");
        }
        for key in ["penetrate", "float", "skate", "total"] {
            assert!(row["phys_err_mm"][key].is_number(), "{row}");
        }
        let r_phy = row["r_phy"].as_f64().expect("r_phy");
        assert!((0.0..=1.0).contains(&r_phy), "{row}");
        let ratio = row["skate_ratio"].as_f64().expect("ratio");
        assert!((0.0..=1.0).contains(&ratio), "{row}");
        assert_eq!(
            row["fell"].as_bool(),
            Some(!row["fell_frame"].is_null()),
            "{row}"
        );
        let r_sem = row["r_sem"].as_object().expect("r_sem");
        assert_eq!(r_sem.len(), 2);
        let fps = row["fps"].as_f64().expect("fps");
        let frames = row["frames"].as_f64().expect("frames");
        assert!((row["seconds"].as_f64().expect("seconds") - frames / fps).abs() < 1e-3);
    }
    let row_of = |part: &str| {
        rows.iter()
            .find(|r| r["file"].as_str().is_some_and(|f| f.contains(part)))
            .unwrap_or_else(|| panic!("no row for {part}"))
    };
    // The recorded walk reads as walking rather than waving.
    assert_eq!(
        row_of("bandai1_walk_normal")["best_text"].as_str(),
        Some("he walks forward")
    );
    assert_eq!(row_of("cmu_131_01")["fps"].as_f64(), Some(120.0));
    // The walk measures as a gait: it travels about a metre a second.
    let gait = &row_of("bandai1_walk_normal")["stats"]["gait"];
    let speed = gait["speed"].as_f64().expect("a gait speed");
    assert!((0.6..2.0).contains(&speed), "{gait}");
    assert!(gait["cadence"].as_f64().expect("cadence") > 60.0, "{gait}");
}

#[test]
fn the_tools_npz_and_humanml3d_joints_are_checked_too() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let library = Library::builtin();
    let clip = library
        .clips
        .iter()
        .find(|c| c.action.as_deref() == Some("wave"))
        .expect("a wave");
    let npz = tmp.path().join("wave.npz");
    write_npz(&npz, &clip.motion, &NpzExtras::default()).expect("writes");
    let mut args = vec![npz.display().to_string()];
    if let Some(mocap) = mocap_dir() {
        args.push(
            mocap
                .join("humanml3d/new_joints_012314.npy")
                .display()
                .to_string(),
        );
    }
    args.extend(["--json", "--text", "he waves", "--text", "he walks forward"].map(String::from));
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = check(&refs);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let rows = rows.as_array().expect("array");
    assert_eq!(rows.len(), args.len() - 5);
    let wave = &rows[0];
    assert_eq!(wave["frames"].as_u64(), Some(clip.motion.len() as u64));
    assert_eq!(wave["best_text"].as_str(), Some("he waves"), "{wave}");
    assert_eq!(wave["fell"].as_bool(), Some(false), "{wave}");
    let r_sem = &wave["r_sem"];
    assert!(r_sem["he waves"].as_f64() > r_sem["he walks forward"].as_f64());
    if let Some(h) = rows.get(1) {
        assert_eq!(h["fps"].as_f64(), Some(20.0));
    }
}
