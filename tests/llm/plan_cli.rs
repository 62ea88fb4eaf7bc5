//! What `icmpg generate --json` shows of a plan, and the config dir's own
//! lexicon, run as the binary with a private ICMPG_HOME.
use serde_json::Value;
use std::path::Path;
use std::process::Output;

fn icmpg(home: &Path, args: &[&str]) -> Output {
    crate::common::icmpg(home, args)
}

#[test]
fn the_report_shows_inserted_transitions_sides_and_warnings() {
    let home = Path::new(env!("CARGO_TARGET_TMPDIR")).join("plan-cli-home");
    std::fs::create_dir_all(&home).unwrap();
    let prompt = "sit down, then juggle, then wave with the left hand";
    let out = icmpg(&home, &["generate", prompt, "--json", "--seed", "2"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    let segments = report["segments"].as_array().unwrap();
    let actions: Vec<&str> = segments
        .iter()
        .map(|s| s["action"].as_str().unwrap())
        .collect();
    assert_eq!(
        actions,
        ["sit_down", "stand_up", "throw", "wave"],
        "{report}"
    );
    assert_eq!(segments[1]["inserted"], true);
    assert_eq!(segments[1]["start_posture"], "sitting");
    assert_eq!(segments[0]["prop"]["kind"], "seat");
    assert_eq!(segments[3]["side"], "left");
    let juggle = "juggle is not in the action set; planned as throw";
    assert_eq!(segments[2]["warnings"][0], juggle);
    let warnings = crate::common::warnings(&report);
    assert!(
        warnings.contains(&format!("segment 3: {juggle}").as_str()),
        "{warnings:?}"
    );
}

#[test]
fn a_lexicon_in_the_config_dir_is_read_and_its_errors_name_key_and_line() {
    let home = tempfile::tempdir().unwrap();
    let config = home.path().join("config");
    std::fs::create_dir_all(&config).unwrap();
    let builtin = include_str!("../../assets/lexicon.toml");
    let broken = builtin.replacen("juggl = \"throw\"", "juggl = \"fly\"", 1);
    std::fs::write(config.join("lexicon.toml"), &broken).unwrap();
    let out = icmpg(home.path(), &["generate", "juggle", "--json"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    let line = 1 + broken[..broken.find("juggl =").unwrap()]
        .matches('\n')
        .count();
    assert!(
        err.contains(&format!("lexicon.toml:{line}: key `lacking.juggl`")) && err.contains("fly"),
        "{err}"
    );
}
