//! `icmpg library import` and `icmpg library list` through the binary, with
//! ICMPG_HOME in a temp dir.

use crate::common::{icmpg, mocap_dir};
use std::path::Path;

fn json(out: &std::process::Output) -> serde_json::Value {
    let text = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(text.trim()).unwrap_or_else(|e| {
        panic!(
            "not JSON ({e}): {text}\nstderr: {}",
            String::from_utf8_lossy(&out.stderr)
        )
    })
}

/// `icmpg library import PATH --name NAME --json`, which must succeed.
fn import_json(home: &Path, path: &str, name: &str) -> serde_json::Value {
    let out = icmpg(home, &["library", "import", path, "--name", name, "--json"]);
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    json(&out)
}

#[test]
fn importing_the_real_bvh_folder_gives_fifteen_clips_and_no_failures() {
    let Some(mocap) = mocap_dir() else { return };
    let home = crate::common::temp_home();
    let bvh = mocap.join("bvh");
    let report = import_json(home.path(), bvh.to_str().expect("utf-8 path"), "real");
    assert_eq!(report["clips_imported"], 15, "{report}");
    assert_eq!(report["failed"], serde_json::json!([]), "{report}");
    assert!(
        report["frames"].as_u64().expect("frames") > 1000,
        "{report}"
    );
    let k = report["codebook"].as_u64().expect("codebook");
    assert!(k > 100 && k <= 512, "{report}");
    assert!(
        home.path()
            .join("data/libraries/real/library.json")
            .is_file()
    );

    let listed = json(&icmpg(home.path(), &["library", "list", "--json"]));
    let rows = listed.as_array().expect("list");
    assert_eq!(rows[0]["name"], "builtin");
    assert_eq!(rows[0]["active"], true);
    let real = rows
        .iter()
        .find(|r| r["name"] == "real")
        .expect("imported library listed");
    assert_eq!(real["clips"], 15);
    assert_eq!(real["frames"], report["frames"]);
}

#[test]
fn a_broken_file_is_listed_and_the_rest_import() {
    let Some(mocap) = mocap_dir() else { return };
    let home = crate::common::temp_home();
    let src = tempfile::tempdir().expect("temp dir");
    let walk = "bandai1_walk_normal_001.bvh";
    std::fs::copy(mocap.join("bvh").join(walk), src.path().join(walk)).expect("copy");
    std::fs::write(
        src.path().join("bandai1_walk_normal_001.txt"),
        "a person walks briskly\n",
    )
    .expect("label");
    std::fs::write(
        src.path().join("broken.bvh"),
        "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n",
    )
    .expect("broken");
    let report = import_json(home.path(), src.path().to_str().expect("utf-8"), "mine");
    assert_eq!(report["clips_imported"], 1, "{report}");
    let failed = report["failed"].as_array().expect("failed");
    assert_eq!(failed.len(), 1, "{report}");
    assert!(
        failed[0]["file"]
            .as_str()
            .expect("file")
            .ends_with("broken.bvh")
    );
    assert!(!failed[0]["error"].as_str().expect("error").is_empty());
    let stored = std::fs::read_to_string(home.path().join("data/libraries/mine/library.json"))
        .expect("library file");
    assert!(
        stored.contains("a person walks briskly"),
        "sidecar label used"
    );
}

#[test]
fn importing_nothing_fails_with_a_clear_message() {
    let home = crate::common::temp_home();
    let empty = tempfile::tempdir().expect("temp dir");
    let out = icmpg(
        home.path(),
        &["library", "import", empty.path().to_str().expect("utf-8")],
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("nothing imported"), "{err}");
    assert!(err.contains(".bvh"), "says what it looked for: {err}");
    let missing = icmpg(
        home.path(),
        &["library", "import", "/no/such/folder", "--json"],
    );
    assert!(!missing.status.success());
    let report = json(&missing);
    assert_eq!(report["clips_imported"], 0);
    assert!(
        report["failed"][0]["error"]
            .as_str()
            .expect("error")
            .contains("cannot open")
    );
}

#[test]
fn a_humanml3d_folder_imports_with_its_captions() {
    let Some(mocap) = mocap_dir() else { return };
    let home = crate::common::temp_home();
    let src = tempfile::tempdir().expect("temp dir");
    std::fs::create_dir_all(src.path().join("new_joints")).expect("dir");
    std::fs::create_dir_all(src.path().join("texts")).expect("dir");
    std::fs::copy(
        mocap.join("humanml3d/new_joints_012314.npy"),
        src.path().join("new_joints/012314.npy"),
    )
    .expect("copy");
    std::fs::write(
        src.path().join("texts/012314.txt"),
        "a person walks forward slowly.#a/DET person/NOUN#0.0#0.0\n",
    )
    .expect("caption");
    std::fs::write(src.path().join("new_joints/bad.npy"), b"not numpy").expect("bad");
    let report = import_json(home.path(), src.path().to_str().expect("utf-8"), "hml");
    assert_eq!(report["clips_imported"], 1, "{report}");
    assert_eq!(
        report["failed"].as_array().map(Vec::len),
        Some(1),
        "{report}"
    );
    // 170 frames at 20 fps span 169 / 20 s: 253.5 frame steps at 30 fps, rounded to 254, so 255 frames.
    assert_eq!(report["frames"], 255, "{report}");
    let stored: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(home.path().join("data/libraries/hml/library.json"))
            .expect("library file"),
    )
    .expect("json");
    let clip = &stored["library"]["clips"][0];
    assert_eq!(clip["text"], "a person walks forward slowly.");
    assert_eq!(clip["action"], "walk_forward");
}
