//! The shared real mocap: BVH clips import onto SMPL-22 and survive a BVH round
//! trip; the HumanML3D sample reads as numpy reads it.

use crate::common::mocap_dir;
use glam::Vec3;
use icmpg::io::bvh::{BvhReadOptions, parse_clip, read_bvh};
use icmpg::io::retarget::map_joints;
use icmpg::motion::skeleton::PARENTS;
use icmpg::motion::{JOINTS, Skeleton, joint};
use std::path::{Path, PathBuf};

fn clips(dir: &Path) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir.join("bvh"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "bvh"))
        .collect();
    out.sort();
    out
}

/// Every bone whose parent has one child points exactly where the source's
/// matching bone points (the pelvis and chest spread over several children, so
/// their bones keep the tool's own proportions).
#[test]
fn every_real_clip_imports_with_the_source_bone_directions() {
    let Some(dir) = mocap_dir() else { return };
    let files = clips(&dir);
    assert_eq!(files.len(), 15, "the shared set has 15 clips");
    let skel = Skeleton::smpl22();
    for path in files {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let m = read_bvh(&path, &BvhReadOptions::default()).unwrap();
        let clip = parse_clip(&std::fs::read_to_string(&path).unwrap(), &name).unwrap();
        assert!(m.is_finite(), "{name}");
        assert_eq!(m.fps, clip.fps(), "{name}");
        assert!(
            [30.0, 60.0, 120.0].contains(&m.fps),
            "{name}: {} fps",
            m.fps
        );
        let map = map_joints(&clip).unwrap();
        let skip = clip.frames.len() - m.len();
        assert!(skip <= 1, "{name}");
        let ours = m.joints();
        let mut worst = 0.0f32;
        for (f, joints) in ours.iter().enumerate() {
            let w = clip.world_transforms(f + skip);
            for j in 1..JOINTS {
                let p = PARENTS[j].unwrap();
                if skel.children(p).count() != 1 {
                    continue;
                }
                let (Some(a), Some(b)) = (map[p], map[j]) else {
                    continue;
                };
                let source = (w[b].0 - w[a].0).normalize_or_zero();
                if source == Vec3::ZERO {
                    continue;
                }
                let here = (joints[j] - joints[p]).normalize();
                worst = worst.max(source.dot(here).clamp(-1.0, 1.0).acos().to_degrees());
            }
            // Upright: the head is above the pelvis, the feet below it.
            assert!(
                joints[joint::HEAD].y > joints[joint::PELVIS].y,
                "{name} frame {f}"
            );
        }
        assert!(
            worst < 0.5,
            "{name}: a bone is {worst} degrees off its source"
        );
    }
}

fn max_gap(a: &[icmpg::motion::JointPositions], b: &[icmpg::motion::JointPositions]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .map(|(p, q)| (*p - *q).length())
        .fold(0.0, f32::max)
}

#[test]
fn every_real_clip_reads_back_from_its_export_within_a_tenth_of_a_millimetre() {
    use icmpg::io::LengthUnit;
    use icmpg::io::bvh::{BvhWriteOptions, write_bvh};
    let Some(dir) = mocap_dir() else { return };
    let out = tempfile::tempdir().unwrap();
    for path in clips(&dir) {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let m = read_bvh(&path, &BvhReadOptions::default()).unwrap();
        for units in [LengthUnit::M, LengthUnit::Cm] {
            let target = out.path().join(&name);
            write_bvh(
                &target,
                &m,
                &BvhWriteOptions {
                    units,
                    ..Default::default()
                },
            )
            .unwrap();
            let back = read_bvh(&target, &BvhReadOptions::default()).unwrap();
            assert_eq!(back.len(), m.len(), "{name}");
            assert_eq!(back.fps, m.fps, "{name}");
            let gap = max_gap(&back.joints(), &m.joints());
            assert!(gap < 1e-4, "{name} in {units:?}: {} mm apart", gap * 1e3);
        }
    }
}

/// In the imported Bandai walk, whichever foot is planted (the lower one,
/// moving slowest) is on the floor.
#[test]
fn the_bandai_walk_keeps_its_stance_foot_on_the_floor() {
    let Some(dir) = mocap_dir() else { return };
    let m = read_bvh(
        &dir.join("bvh/bandai1_walk_normal_001.bvh"),
        &BvhReadOptions::default(),
    )
    .unwrap();
    let j = m.joints();
    let mut planted = 0;
    for f in 1..j.len() {
        for (ankle, toe) in [
            (joint::L_ANKLE, joint::L_FOOT),
            (joint::R_ANKLE, joint::R_FOOT),
        ] {
            let speed = (j[f][toe] - j[f - 1][toe]).length() * m.fps;
            if speed < 0.15 {
                planted += 1;
                let height = j[f][toe].y.min(j[f][ankle].y);
                assert!(height.abs() < 0.02, "frame {f}: planted foot at {height} m");
            }
        }
    }
    assert!(planted > j.len() / 2, "only {planted} planted foot-frames");
}

#[test]
fn the_humanml3d_sample_reads_as_numpy_reads_it() {
    use icmpg::io::npz::read_humanml3d_joints;
    let Some(dir) = mocap_dir() else { return };
    let Some(python) = crate::common::python() else {
        return;
    };
    let path = dir.join("humanml3d/new_joints_012314.npy");
    let joints = read_humanml3d_joints(&path).unwrap();
    let script = "import sys, numpy as np; a = np.load(sys.argv[1]); \
                  print(a.shape[0], repr(float(a[7, 15, 1])), repr(float(a[169, 21, 0])))";
    let out = python
        .command()
        .args(["-c", script])
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let v: Vec<f64> = text
        .split_whitespace()
        .map(|w| w.parse().unwrap())
        .collect();
    assert_eq!(joints.len(), v[0] as usize);
    assert_eq!(f64::from(joints[7][joint::HEAD].y), v[1]);
    assert_eq!(f64::from(joints[169][joint::R_WRIST].x), v[2]);
    // A person standing: the pelvis about 0.9 m up, the feet on the floor.
    let lowest = joints[0].iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
    assert!(lowest.abs() < 0.05 && joints[0][joint::PELVIS].y > 0.7);
    let err = read_humanml3d_joints(&dir.join("humanml3d/Mean.npy")).unwrap_err();
    assert!(err.to_string().contains("(T, 22, 3)"), "{err}");
}
