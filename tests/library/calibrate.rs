//! The built-in library held against real mocap: `icmpg library calibrate`
//! over the Bandai Namco clips finds the built-in gaits and gestures inside
//! the range real people span. (Its one kick take is one actor's, so the
//! range is widened by a quarter of it; it has no side steps: its walk-left
//! and walk-right face the way they go, so the built-in side step has no
//! counterpart.)

#[test]
fn built_in_gaits_and_gestures_lie_inside_the_real_range() {
    let Some(dir) = crate::common::mocap("bandai1") else {
        return;
    };
    let home = crate::common::temp_home();
    let dir = dir.display().to_string();
    let out = crate::common::icmpg(
        home.path(),
        &["library", "calibrate", "--json", "--against", &dir],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let actions = report["actions"].as_array().expect("actions");
    let mut outside = Vec::new();
    for expected in [
        "walk_forward",
        "run",
        "sprint",
        "walk_backward",
        "wave",
        "bow",
        "punch",
        "kick",
    ] {
        let Some(action) = actions.iter().find(|a| a["action"] == expected) else {
            panic!("no real counterpart matched to {expected}: {report:#}");
        };
        let rows = action["rows"].as_array().expect("rows");
        assert!(rows.len() >= 3, "{expected}: {rows:?}");
        for row in rows {
            let r = &row["real"];
            println!(
                "{expected:14} {:20} built-in {:8.3}  real {:8.3} .. {:8.3} (median {:8.3}, {} clips){}",
                row["name"].as_str().unwrap_or("?"),
                row["builtin"].as_f64().unwrap_or(f64::NAN),
                r["min"].as_f64().unwrap_or(f64::NAN),
                r["max"].as_f64().unwrap_or(f64::NAN),
                r["median"].as_f64().unwrap_or(f64::NAN),
                r["clips"],
                if row["inside"] == true {
                    ""
                } else {
                    "  OUTSIDE"
                }
            );
            if row["inside"] != true {
                outside.push(format!("{expected}.{}", row["name"]));
            }
        }
    }
    assert!(outside.is_empty(), "outside the real range: {outside:?}");
}
