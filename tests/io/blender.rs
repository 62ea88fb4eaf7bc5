//! Blender imports the exports: Debian's Blender runs the scripts in
//! tests/blender on a BVH and a glTF file written from one generated motion
//! and compares every joint with the NPZ written beside them.

use std::path::Path;
use std::process::Command;

/// Runs `script` in Blender with `args`; gives its output, or fails with it.
fn in_blender(script: &str, args: &[&Path], extra: &[&str]) -> String {
    let scripts = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/blender");
    let out = Command::new("blender")
        .args([
            "-b",
            "--factory-startup",
            "--python-exit-code",
            "1",
            "--python",
        ])
        .arg(scripts.join(script))
        .arg("--")
        .args(args)
        .args(extra)
        .output()
        .expect("blender starts");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{script} failed:\n{text}");
    text
}

#[test]
fn blender_imports_the_bvh_and_gltf_exports_with_the_joints_where_the_npz_has_them() {
    if !crate::common::require_blender() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for rig in ["smpl", "mixamo", "ue5"] {
        let [bvh, glb, npz] = ["bvh", "glb", "npz"].map(|e| dir.path().join(format!("{rig}.{e}")));
        crate::common::ok(crate::common::icmpg(
            &crate::common::shared_home(),
            &[
                "generate",
                "sit on a chair, wait, then stand up",
                "--seed",
                "1",
                "--rig",
                rig,
                "-o",
                bvh.to_str().unwrap(),
                "-o",
                glb.to_str().unwrap(),
                "-o",
                npz.to_str().unwrap(),
            ],
        ));
        let report = in_blender("check_bvh_import.py", &[&bvh, &npz], &["1", rig]);
        assert!(report.contains("BLENDER-CHECK ok"), "{rig} BVH:\n{report}");
        let report = in_blender("check_gltf_import.py", &[&glb, &npz], &[rig]);
        assert!(report.contains("BLENDER-GLTF ok"), "{rig} glTF:\n{report}");
    }
}
