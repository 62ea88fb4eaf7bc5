//! Exports as other tools open them: `icmpg convert` over the real mocap,
//! frame rate, in-place, rig names, bad input, and glTF files checked by the
//! Khronos glTF-Validator.

use icmpg::io::bvh::{BvhReadOptions, parse_clip, read_bvh};
use icmpg::io::npz::read_npz;
use icmpg::motion::{JOINTS, Motion};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::common::in_ci as on_ci;

fn icmpg(args: &[&str]) -> Output {
    crate::common::icmpg(&crate::common::shared_home(), args)
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn mocap_clips() -> Option<Vec<PathBuf>> {
    let dir = crate::common::mocap("bvh")?;
    let mut clips: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "bvh"))
        .collect();
    clips.sort();
    assert!(!clips.is_empty());
    Some(clips)
}

fn arg(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn farthest_gap(a: &Motion, b: &Motion) -> f32 {
    assert_eq!(a.len(), b.len());
    a.joints()
        .iter()
        .zip(&b.joints())
        .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (*p - *q).length()))
        .fold(0.0, f32::max)
}

#[test]
fn every_mocap_clip_converts_to_npz_and_back_to_bvh_within_a_millimetre() {
    let Some(clips) = mocap_clips() else { return };
    let dir = tempfile::tempdir().unwrap();
    for clip in clips {
        let name = clip.file_stem().unwrap().to_string_lossy().to_string();
        let npz = dir.path().join(format!("{name}.npz"));
        let bvh = dir.path().join(format!("{name}.bvh"));
        ok(&icmpg(&["convert", arg(&clip), arg(&npz)]));
        ok(&icmpg(&["convert", arg(&npz), arg(&bvh)]));
        let direct = read_bvh(&clip, &BvhReadOptions::default()).unwrap();
        let back = read_bvh(&bvh, &BvhReadOptions::default()).unwrap();
        assert_eq!(back.fps, direct.fps, "{name}");
        let gap = farthest_gap(&direct, &back);
        assert!(gap < 1e-3, "{name}: {:.3} mm", gap * 1000.0);
    }
}

fn a_walk() -> Option<PathBuf> {
    let clips = mocap_clips()?;
    clips
        .into_iter()
        .find(|p| p.ends_with("bandai1_walk_normal_001.bvh"))
}

#[test]
fn sixty_fps_doubles_the_frames_and_in_place_keeps_a_walk_on_its_spot() {
    let Some(walk) = a_walk() else { return };
    let dir = tempfile::tempdir().unwrap();
    let at30 = dir.path().join("walk30.npz");
    let at60 = dir.path().join("walk60.npz");
    ok(&icmpg(&["convert", arg(&walk), arg(&at30), "--fps", "30"]));
    ok(&icmpg(&[
        "convert",
        arg(&walk),
        arg(&at60),
        "--fps",
        "60",
        "--in-place",
    ]));
    let (a, b) = (read_npz(&at30).unwrap(), read_npz(&at60).unwrap());
    assert_eq!((a.fps, b.fps), (30.0, 60.0));
    // The same duration: every 30 fps frame, and one between each pair.
    assert_eq!(b.len(), 2 * a.len() - 1);
    let travel = (a.root[a.len() - 1] - a.root[0]) * glam::Vec3::new(1.0, 0.0, 1.0);
    assert!(travel.length() > 1.0, "the walk travels {travel}");
    for (f, r) in b.root.iter().enumerate() {
        let d = (*r - b.root[0]) * glam::Vec3::new(1.0, 0.0, 1.0);
        assert!(d.length() < 0.01, "frame {f} drifts {d}");
    }
    // The height is kept.
    assert!((b.root[20].y - a.root[10].y).abs() < 1e-4);
}

#[test]
fn a_mixamo_bvh_has_only_mixamo_names_and_the_same_joints() {
    let Some(walk) = a_walk() else { return };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("walk_mixamo.bvh");
    ok(&icmpg(&[
        "convert",
        arg(&walk),
        arg(&out),
        "--rig",
        "mixamo",
        "--rest",
        "t-pose",
    ]));
    let text = std::fs::read_to_string(&out).unwrap();
    let clip = parse_clip(&text, "walk_mixamo.bvh").unwrap();
    assert_eq!(clip.joints.len(), JOINTS);
    for j in &clip.joints {
        assert!(j.name.starts_with("mixamorig:"), "{}", j.name);
    }
    let direct = read_bvh(&walk, &BvhReadOptions::default()).unwrap();
    let back = read_bvh(&out, &BvhReadOptions::default()).unwrap();
    // Read back through the retargeter, shapes about the pelvis agree.
    for (a, b) in direct.joints().iter().zip(&back.joints()).step_by(7) {
        for j in 0..JOINTS {
            let gap = ((a[j] - a[0]) - (b[j] - b[0])).length();
            assert!(gap < 0.01, "joint {j}: {gap} m");
        }
    }
}

#[test]
fn bad_extensions_rigs_and_rates_are_errors_that_say_what_is_allowed() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.bvh");
    let motion = Motion::standing(4);
    icmpg::io::bvh::write_bvh(&input, &motion, &Default::default()).unwrap();
    let npz = dir.path().join("out.npz");
    let fails = |args: &[&str], wants: &[&str]| {
        let out = icmpg(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        for w in wants {
            assert!(err.contains(w), "{args:?}: {err}");
        }
    };
    let fbx = dir.path().join("out.fbx");
    fails(
        &["convert", arg(&input), arg(&fbx)],
        &["out.fbx", ".glb or .gltf", ".bvh"],
    );
    fails(
        &["convert", arg(&input), arg(&npz), "--rig", "maya"],
        &["maya", "smpl, mixamo and ue5"],
    );
    for fps in ["0", "1001", "fast"] {
        fails(
            &["convert", arg(&input), arg(&npz), "--fps", fps],
            &["--fps"],
        );
    }
    fails(
        &["convert", arg(&input), arg(&npz), "--fps", "1001"],
        &["at most 1000 fps"],
    );
    fails(
        &["generate", "walk", "--out", arg(&fbx)],
        &["out.fbx", ".glb or .gltf"],
    );
    assert!(
        !npz.exists() && !fbx.exists(),
        "nothing is written on an error"
    );
}

/// The Khronos glTF-Validator's report on a file, run with the machine's
/// node; `None` (after one line saying why) when it cannot be installed.
fn validate(file: &Path) -> Option<serde_json::Value> {
    let prefix = Path::new(env!("CARGO_TARGET_TMPDIR")).join("npm");
    let module = prefix.join("node_modules/gltf-validator");
    if !module.is_dir() {
        let installed = Command::new("npm")
            .args(["install", "--no-audit", "--no-fund", "--prefix"])
            .arg(&prefix)
            .arg("gltf-validator")
            .output()
            .is_ok_and(|o| o.status.success());
        if !installed {
            assert!(!on_ci(), "CI=true but npm could not install gltf-validator");
            println!("skipped: gltf-validator could not be installed with npm");
            return None;
        }
    }
    let script = "const v = require(process.argv[1]); const fs = require('fs');\
        v.validateBytes(new Uint8Array(fs.readFileSync(process.argv[2])), {maxIssues: 50})\
        .then(r => console.log(JSON.stringify(r)), e => { console.error(e); process.exit(2); });";
    let out = Command::new("node")
        .args(["-e", script])
        .arg(&module)
        .arg(file)
        .output()
        .expect("node runs");
    assert!(
        out.status.success(),
        "validator: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    Some(serde_json::from_slice(&out.stdout).expect("the report is JSON"))
}

fn assert_valid(file: &Path, frames: usize) {
    let Some(report) = validate(file) else { return };
    let issues = &report["issues"];
    assert_eq!(issues["numErrors"], 0, "{file:?}: {issues}");
    assert_eq!(issues["numWarnings"], 0, "{file:?}: {issues}");
    assert_eq!(report["info"]["animationCount"], 1, "{report}");
    let doc = gltf::Gltf::from_slice(&std::fs::read(file).unwrap()).unwrap();
    let buffers: Vec<Vec<u8>> = doc
        .buffers()
        .map(|b| match b.source() {
            gltf::buffer::Source::Bin => doc.blob.clone().unwrap(),
            gltf::buffer::Source::Uri(uri) => {
                use base64::Engine as _;
                let data = uri.split_once("base64,").unwrap().1;
                base64::engine::general_purpose::STANDARD
                    .decode(data)
                    .unwrap()
            }
        })
        .collect();
    let skin = doc.skins().next().expect("a skin");
    assert_eq!(skin.joints().count(), JOINTS);
    let anim = doc.animations().next().expect("an animation");
    for ch in anim.channels() {
        let reader = ch.reader(|b| buffers.get(b.index()).map(|d| &d[..]));
        assert_eq!(reader.read_inputs().unwrap().count(), frames);
    }
}

#[test]
fn a_generated_glb_passes_the_khronos_validator_with_22_joints_and_every_frame() {
    let dir = tempfile::tempdir().unwrap();
    let glb = dir.path().join("walk.glb");
    let gltf = dir.path().join("walk.gltf");
    let bare = dir.path().join("bare.glb");
    let out = ok(&icmpg(&[
        "generate",
        "walk forward, then wave",
        "--seed",
        "5",
        "--json",
        "--rig",
        "ue5",
        "--out",
        arg(&glb),
        "--out",
        arg(&gltf),
    ]));
    let report: serde_json::Value = serde_json::from_str(&out).unwrap();
    let frames = report["frames"].as_u64().unwrap() as usize;
    assert!(frames > 30, "{frames} frames");
    assert_valid(&glb, frames);
    assert_valid(&gltf, frames);
    // At 60 fps, without the mesh, from a converted clip.
    let npz = dir.path().join("walk.npz");
    ok(&icmpg(&[
        "generate",
        "walk forward",
        "--seed",
        "5",
        "--out",
        arg(&npz),
    ]));
    let clip = read_npz(&npz).unwrap();
    ok(&icmpg(&[
        "convert",
        arg(&npz),
        arg(&bare),
        "--fps",
        "60",
        "--no-mesh",
    ]));
    assert_valid(&bare, 2 * clip.len() - 1);
    assert!(std::fs::metadata(&bare).unwrap().len() < std::fs::metadata(&glb).unwrap().len());
}
