//! Props through the loop: a seat fitted where the body sits (a chair's
//! height on a chair, the floor's on the floor) and a box fitted under the
//! feet that step onto it, in the session, the NPZ (read by numpy) and beside
//! a BVH; and a long mixed prompt whose every step is simulated near the
//! motion.

use crate::common::{icmpg, ok, shared_home};
use serde_json::Value;

fn report(args: &[&str]) -> Value {
    let out = ok(icmpg(&shared_home(), args));
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

const READ_PROPS: &str = r#"
import sys, json
import numpy as np
d = np.load(sys.argv[1])
print(json.dumps({"props": d["props"].tolist(), "kinds": d["prop_kinds"].tolist()}))
"#;

#[test]
fn sitting_on_a_seat_stays_upright_with_the_seat_in_the_session_and_exports() {
    for (prompt, kind, actions, height) in [
        (
            "sit on a chair, wait, then stand up",
            "seat",
            &["sit_chair", "sit_chair_idle", "rise_from_chair"][..],
            0.38..0.5,
        ),
        (
            "sit down, wait, then stand up",
            "seat",
            &["sit_down", "sit_idle", "stand_up"][..],
            0.0..0.05,
        ),
        ("step onto a box", "box", &["step_up"][..], 0.2..0.36),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let npz = dir.path().join("sit.npz");
        let bvh = dir.path().join("sit.bvh");
        let r = report(&[
            "generate",
            prompt,
            "--seed",
            "3",
            "--json",
            "--out",
            npz.to_str().unwrap(),
            "--out",
            bvh.to_str().unwrap(),
        ]);
        assert_eq!(r["success"], true, "{prompt}: the body fell: {r}");
        let segments = r["segments"].as_array().unwrap();
        let planned: Vec<&str> = segments
            .iter()
            .map(|s| s["action"].as_str().unwrap())
            .collect();
        assert_eq!(planned, actions, "{prompt}");
        let seat = segments[0]["prop"].clone();
        assert_eq!(seat["kind"], kind, "{prompt}: {seat}");
        let size: Vec<f64> = serde_json::from_value(seat["size"].clone()).unwrap();
        assert!(size[0] > 0.0, "{prompt}: the prop was never placed: {seat}");
        assert!(
            height.contains(&size[1]),
            "{prompt}: the {kind} is {} m high",
            size[1]
        );
        // Sitting still and standing up use the seat sat down on.
        for s in segments {
            assert_eq!(s["prop"], seat, "{prompt}: {}", s["action"]);
        }
        let beside: Value =
            serde_json::from_slice(&std::fs::read(dir.path().join("sit.props.json")).unwrap())
                .unwrap();
        assert_eq!(beside, Value::Array(vec![seat.clone()]), "{prompt}");
        let Some(python) = crate::common::python() else {
            continue;
        };
        let out = python
            .command()
            .args(["-c", READ_PROPS, npz.to_str().unwrap()])
            .output()
            .expect("python runs");
        assert!(
            out.status.success(),
            "numpy: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let read: Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(read["kinds"], serde_json::json!([kind]));
        let row: Vec<f64> = serde_json::from_value(read["props"][0].clone()).unwrap();
        let want: Vec<f64> = seat["position"]
            .as_array()
            .unwrap()
            .iter()
            .chain(seat["size"].as_array().unwrap())
            .map(|v| v.as_f64().unwrap())
            .collect();
        for (a, b) in row.iter().zip(&want) {
            assert!((a - b).abs() < 1e-5, "{row:?} against {want:?}");
        }
    }
}

#[test]
fn a_long_mixed_prompt_keeps_every_step_simulated_near_the_motion() {
    // Seed 3 fell turning left and then ran on from where it fell: the body
    // was left 4.5 m behind and a step was kept unsimulated.
    let r = report(&[
        "generate",
        "walk forward, jump, wave, squat, turn left, run, kick, bow",
        "--seed",
        "3",
        "--json",
    ]);
    let warnings = crate::common::warnings(&r);
    assert!(
        !warnings.iter().any(|w| w.contains("unsimulated")),
        "{warnings:?}"
    );
    let drift = &r["drift_m"];
    assert!(drift["end"].as_f64().unwrap() < 0.5, "{drift}");
    assert!(drift["max"].as_f64().unwrap() < 1.5, "{drift}");
}
