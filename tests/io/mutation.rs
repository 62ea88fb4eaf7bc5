//! Damaged BVH and NPZ files: every one gives a motion or an error naming the
//! file (and the line, for BVH syntax), never a panic.

use crate::common::mutate;
use glam::{Quat, Vec3};
use icmpg::io::bvh::{BvhReadOptions, BvhWriteOptions, parse_bvh, to_bvh_string};
use icmpg::io::npz::{NpzExtras, read_amass, read_npz, to_npz_bytes};
use icmpg::motion::Motion;

/// A short motion that moves every joint, so no channel is constant.
fn moving(frames: usize) -> Motion {
    let mut m = Motion::standing(frames);
    for (f, pose) in m.rotations.iter_mut().enumerate() {
        for (j, q) in pose.iter_mut().enumerate() {
            let t = 0.1 * (f + j) as f32;
            *q = Quat::from_euler(glam::EulerRot::ZXY, t.sin() * 0.4, t.cos() * 0.3, t * 0.2);
        }
        m.root[f] += Vec3::new(0.05 * f as f32, 0.0, 0.02 * f as f32);
    }
    m
}

/// A real clip's hierarchy with only its first `frames` frames.
fn first_frames(text: &str, frames: usize) -> String {
    let mut out = Vec::new();
    let mut lines = text.lines();
    for line in lines.by_ref() {
        if line.trim_start().starts_with("Frames:") {
            out.push(format!("Frames: {frames}"));
            break;
        }
        out.push(line.to_string());
    }
    out.extend(lines.take(frames + 1).map(str::to_string));
    out.join("\n") + "\n"
}

#[test]
fn damaged_bvh_text_never_panics_and_every_error_names_the_file_and_line() {
    let mut fixtures = vec![to_bvh_string(&moving(4), &BvhWriteOptions::default()).into_bytes()];
    if let Some(dir) = crate::common::mocap("bvh") {
        for clip in [
            "cmu_02_04_jump_balance_ccrig.bvh",
            "bandai1_walk_normal_001.bvh",
        ] {
            let text = std::fs::read_to_string(dir.join(clip)).expect("the clip reads");
            fixtures.push(first_frames(&text, 3).into_bytes());
        }
    }
    let name = |n: usize| format!("mutant-{n}.bvh");
    let opts = BvhReadOptions::default();
    mutate::run(
        "bvh",
        0xB7B,
        &fixtures,
        |n, bytes| {
            parse_bvh(&String::from_utf8_lossy(bytes), &name(n), &opts)
                .map(drop)
                .map_err(|e| e.to_string())
        },
        |n, message| {
            // `file:line: ...` for syntax, `file: ...` for a rig that cannot be mapped.
            let rest = message.strip_prefix(&format!("{}:", name(n)));
            rest.is_some_and(|r| {
                r.starts_with(' ')
                    || r.split(':')
                        .next()
                        .is_some_and(|l| l.parse::<usize>().is_ok_and(|l| l >= 1))
            })
        },
    );
}

#[test]
fn damaged_npz_files_never_panic_and_every_error_names_the_file() {
    let extras = NpzExtras {
        text: Some("he walks forward".into()),
        tokens: Some(vec![3, 40, 511]),
        ..NpzExtras::default()
    };
    let fixtures = vec![
        to_npz_bytes(&moving(6), &extras).expect("npz bytes"),
        to_npz_bytes(&moving(1), &NpzExtras::default()).expect("npz bytes"),
    ];
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("mutant.npz");
    let shown = path.display().to_string();
    mutate::run(
        "npz",
        0x4E5A,
        &fixtures,
        |_, bytes| {
            std::fs::write(&path, bytes).expect("write the mutant");
            let own = read_npz(&path).map(drop).map_err(|e| e.to_string());
            let amass = read_amass(&path).map(drop).map_err(|e| e.to_string());
            own.and(amass)
        },
        |_, message| message.contains(&shown),
    );
}
