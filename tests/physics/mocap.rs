//! Real mocap and the built-in library through the physics reward: every clip
//! that stays on the ground tracks without falling. Whole clips run (the real
//! ones are 1 to 13 s at 30 fps); the simulation is optimised even in the dev
//! profile, so each test takes a few seconds.

use icmpg::io::bvh::{BvhReadOptions, read_bvh};
use icmpg::library::Library;
use icmpg::motion::{FOOT_JOINTS, Motion, Skeleton, TOOL_FPS};
use icmpg::physics::{PhysicsSettings, Simulator};
use std::path::PathBuf;

/// A foot joint this close to its resting height counts as on the ground here:
/// looser than the metrics' contact so shuffling and toe rolls count.
const GROUNDED_M: f32 = 0.08;

fn mocap_bvh_dir() -> Option<PathBuf> {
    crate::common::mocap("bvh")
}

/// Whether some foot is on the floor in every frame (no flight phase).
fn stays_on_the_ground(m: &Motion) -> bool {
    let rest = Skeleton::smpl22().rest_positions();
    let floor = rest.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
    m.joints().iter().all(|f| {
        FOOT_JOINTS
            .iter()
            .any(|&j| f[j].y - (rest[j].y - floor) < GROUNDED_M)
    })
}

/// Feet can only push on the floor, so a body's centre of mass
/// cannot drop faster than free fall: a reference that asks for much more
/// is not physical, whatever tracks it. Beyond this it is not a tracking case.
const MAX_DROP_G: f32 = 2.0;

/// The largest downward acceleration of the pelvis, in g, over 0.1 s windows.
fn pelvis_drop_g(m: &Motion) -> f32 {
    let w = ((0.1 * m.fps).round() as usize).max(1);
    (w..m.len().saturating_sub(w))
        .map(|i| {
            let y = |k: usize| m.root[k].y;
            -(y(i + w) - 2.0 * y(i) + y(i - w)) * (m.fps / w as f32).powi(2) / 9.81
        })
        .fold(0.0, f32::max)
}

/// Tracks `motion` from rest in its first pose; prints its mean R and
/// returns whether the body fell.
fn tracks(sim: &Simulator, name: &str, motion: &Motion) -> bool {
    let start = sim.initial_state(motion.root[0], &motion.rotations[0]);
    let run = match sim.rollout(&start, motion) {
        Ok(r) => r,
        Err(e) => panic!("{name}: rejected: {e}"),
    };
    let n = run.rewards.len().max(1) as f32;
    eprintln!(
        "{name}: {} frames, mean R {:.3}, mean assist {:.3}{}",
        motion.len(),
        run.rewards.iter().sum::<f32>() / n,
        run.assist.iter().sum::<f32>() / run.assist.len().max(1) as f32,
        if run.fell { ", FELL" } else { "" }
    );
    run.fell
}

#[test]
fn every_grounded_real_clip_tracks_without_falling() {
    let Some(dir) = mocap_bvh_dir() else { return };
    let mut files: Vec<PathBuf> = match std::fs::read_dir(&dir) {
        Ok(entries) => entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "bvh"))
            .collect(),
        Err(e) => panic!("{}: {e}", dir.display()),
    };
    files.sort();
    let sim = Simulator::new(&PhysicsSettings::default());
    let mut grounded = 0;
    let mut falls = Vec::new();
    for path in &files {
        let name = path
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let motion = match read_bvh(path, &BvhReadOptions::default()) {
            Ok(m) => m.resample(TOOL_FPS).canonicalized(),
            Err(e) => panic!("{name}: {e}"),
        };
        if !stays_on_the_ground(&motion) {
            eprintln!("{name}: leaves the ground, not a tracking case");
            continue;
        }
        grounded += 1;
        if tracks(&sim, &name, &motion) {
            falls.push(name);
        }
    }
    assert!(grounded >= 5, "only {grounded} grounded clips found");
    assert!(falls.is_empty(), "fell while tracking: {falls:?}");
}

#[test]
fn every_grounded_builtin_clip_tracks_without_falling() {
    let library = Library::builtin();
    let sim = Simulator::new(&PhysicsSettings::default());
    let mut grounded = 0;
    let mut falls = Vec::new();
    for clip in &library.clips {
        if !stays_on_the_ground(&clip.motion) {
            eprintln!("{}: leaves the ground, not a tracking case", clip.name);
            continue;
        }
        let drop = pelvis_drop_g(&clip.motion);
        if drop > MAX_DROP_G {
            eprintln!(
                "{}: drops its pelvis at {drop:.1} g, faster than anything standing can: not a tracking case",
                clip.name
            );
            continue;
        }
        grounded += 1;
        if tracks(&sim, &clip.name, &clip.motion) {
            falls.push(clip.name.clone());
        }
    }
    assert!(
        grounded * 2 >= library.clips.len(),
        "only {grounded} of {} built-in clips stay on the ground",
        library.clips.len()
    );
    assert!(falls.is_empty(), "fell while tracking: {falls:?}");
}
