//! `icmpg library train-aligner` end to end: fits, reports both accuracies,
//! writes a projection the aligner can load.
use crate::common::command;

/// The percentage after `label` in the report line.
fn percent_after(line: &str, label: &str) -> f32 {
    let rest = &line[line.find(label).expect("label") + label.len()..];
    let num: String = rest
        .trim_start()
        .chars()
        .take_while(|c| c.is_ascii_digit() || *c == '.')
        .collect();
    num.parse().expect("a number")
}

#[test]
fn train_aligner_reports_top3_with_and_without_the_projection() {
    let home = crate::common::temp_home();
    let out = home.path().join("p.json");
    let run = command(home.path())
        .args(["library", "train-aligner", "--epochs", "5", "--out"])
        .arg(&out)
        .output()
        .expect("runs");
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let line = stdout
        .lines()
        .find(|l| l.starts_with("top-3 retrieval accuracy"))
        .expect("accuracy line");
    let without = percent_after(line, "without projection");
    let with = percent_after(line, "with projection");
    assert!(
        (0.0..=100.0).contains(&without) && (0.0..=100.0).contains(&with),
        "{line}"
    );
    assert!(
        without > 50.0,
        "the built-in encoder alone should retrieve: {line}"
    );
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&out).expect("written")).expect("JSON");
    let dim = json["input_dim"].as_u64().expect("input_dim") as usize;
    assert_eq!(
        json["weights"].as_array().expect("weights").len(),
        dim * dim
    );
}

#[test]
fn an_unwritable_output_is_a_clear_error() {
    let home = crate::common::temp_home();
    let blocker = home.path().join("file");
    std::fs::write(&blocker, b"x").expect("write");
    let run = command(home.path())
        .args(["library", "train-aligner", "--epochs", "1", "--out"])
        .arg(blocker.join("p.json"))
        .output()
        .expect("runs");
    assert!(!run.status.success());
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        stderr.contains("p.json") || stderr.contains("file"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}
