//! `icmpg eval` on the shipped prompt set: MPG against the open-loop ablation.

use crate::common::{command, shared_home};
use serde_json::Value;

fn eval(home: &std::path::Path, extra: &[&str]) -> Value {
    let prompts = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/prompts.txt");
    let out = command(home)
        .args(["eval", "--prompts", prompts, "--json", "--seed", "0"])
        .args(extra)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn eval_reports_totals_and_rows_and_mpg_is_no_worse_than_open_loop() {
    let home = shared_home();
    let mpg = eval(&home, &["--verbose"]);
    let open = eval(&home, &["--open-loop"]);
    let n = mpg["prompts"].as_u64().unwrap();
    assert!(n >= 10);
    assert_eq!(mpg["rows"].as_array().unwrap().len() as u64, n);
    assert!(open.get("rows").is_none());
    for key in [
        "success_rate",
        "r_phy_mean",
        "r_sem_mean",
        "elapsed_ms_median",
        "skate_ratio",
    ] {
        assert!(mpg[key].is_number() && open[key].is_number(), "{key}");
    }
    // Every fall is listed, with its prompt, segment and frame: a prompt
    // that ran and did not succeed has falls, one that succeeded has none.
    for v in [&mpg, &open] {
        let falls = v["falls"].as_array().unwrap();
        let failed = (1.0 - v["success_rate"].as_f64().unwrap()) * n as f64;
        let fell: std::collections::BTreeSet<&str> = falls
            .iter()
            .map(|x| x["prompt"].as_str().unwrap())
            .collect();
        assert_eq!(fell.len(), failed.round() as usize, "{falls:?}");
        assert!(
            falls
                .iter()
                .all(|x| x["segment"].is_u64() && x["frame"].is_u64())
        );
    }
    let rows = mpg["rows"].as_array().unwrap();
    for row in rows {
        let falls = row["falls"].as_array().unwrap();
        assert_eq!(falls.is_empty(), row["success"].as_bool().unwrap(), "{row}");
    }
    // The simulated export's falls add up from the rows, and its Phys-Err
    // is each played-back motion's.
    let played_falls: Vec<usize> = rows
        .iter()
        .map(|r| r["simulated_falls"].as_array().unwrap().len())
        .collect();
    assert_eq!(
        mpg["simulated_falls"].as_u64().unwrap() as usize,
        played_falls.iter().sum::<usize>()
    );
    assert_eq!(
        mpg["simulated_falls_prompts"].as_u64().unwrap() as usize,
        played_falls.iter().filter(|&&n| n > 0).count()
    );
    let simulated: Vec<f64> = rows
        .iter()
        .filter_map(|r| r["phys_err_simulated_mm"]["total"].as_f64())
        .collect();
    assert_eq!(simulated.len(), rows.len(), "every motion plays back");
    let mean = simulated.iter().sum::<f64>() / simulated.len() as f64;
    assert!(
        (mean - mpg["phys_err_simulated_mm"]["total"].as_f64().unwrap()).abs() < 1e-3,
        "{mean}"
    );
    let f = |v: &Value, k: &str| v[k].as_f64().unwrap();
    let err = |v: &Value| v["phys_err_mm"]["total"].as_f64().unwrap();
    // The prompts whose played-back motion is the cleaner one, counted from
    // the rows.
    let lower = rows
        .iter()
        .filter(|r| f(&r["phys_err_simulated_mm"], "total") < err(r))
        .count();
    let no_higher = rows
        .iter()
        .filter(|r| f(&r["phys_err_simulated_mm"], "total") < err(r) + 0.01)
        .count();
    assert_eq!(mpg["simulated_lower"].as_u64().unwrap() as usize, lower);
    assert_eq!(
        mpg["simulated_no_higher"].as_u64().unwrap() as usize,
        no_higher
    );
    eprintln!(
        "MPG: success {:.2} Phys-Err {:.2} R_phy {:.3} R_sem {:.3}; open loop: success {:.2} Phys-Err {:.2} R_phy {:.3} R_sem {:.3}",
        f(&mpg, "success_rate"),
        err(&mpg),
        f(&mpg, "r_phy_mean"),
        f(&mpg, "r_sem_mean"),
        f(&open, "success_rate"),
        err(&open),
        f(&open, "r_phy_mean"),
        f(&open, "r_sem_mean"),
    );
    // Selection by simulation and words beats taking what comes: on what it
    // maximises, R_phy + beta R_sem (beta = 1), on R_phy and success, and on
    // Phys-Err (measured 4.1 against 10.1 mm). R_sem alone may give a
    // little, as the rule trades it for R_phy.
    let total = |v: &Value| f(v, "r_phy_mean") + f(v, "r_sem_mean");
    assert!(total(&mpg) > total(&open));
    assert!(f(&mpg, "r_phy_mean") > f(&open, "r_phy_mean"));
    assert!(err(&mpg) < 0.8 * err(&open), "{} {}", err(&mpg), err(&open));
    assert!(f(&mpg, "success_rate") >= f(&open, "success_rate"));
}

#[test]
fn an_empty_or_missing_prompt_file_is_an_error() {
    let home = shared_home();
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty.txt");
    std::fs::write(&empty, "# nothing\n\n").unwrap();
    for path in [empty, dir.path().join("absent.txt")] {
        let out = command(&home)
            .args(["eval", "--prompts", path.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(path.file_name().unwrap().to_str().unwrap()),
            "{err}"
        );
    }
}
