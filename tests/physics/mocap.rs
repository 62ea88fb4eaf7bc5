//! Real mocap and the built-in library through the physics reward: every clip
//! that stays on the ground tracks without falling. Whole clips run (the real
//! ones are 1 to 13 s at 30 fps); the simulation is optimised even in the dev
//! profile, so each test takes a few seconds.

use icmpg::io::bvh::{BvhReadOptions, read_bvh};
use icmpg::library::Library;
use icmpg::motion::{FOOT_JOINTS, Motion, Skeleton, TOOL_FPS};
use icmpg::physics::{PhysicsSettings, Simulator};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::light;

/// A foot joint this close to its resting height counts as on the ground here:
/// looser than the metrics' contact so shuffling and toe rolls count.
const GROUNDED_M: f32 = 0.08;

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

/// What tracking one clip did: mean R, the assist's share of the work (its
/// impulse over the clip as a fraction of body weight times duration), the
/// part of it that was force on the pelvis (the rest turned it) and whether
/// the body fell.
struct Tracked {
    mean_r: f32,
    assist_share: f32,
    assist_force: f32,
    fell: bool,
}

/// Tracks `motion` from rest in its first pose and prints the figures.
fn tracks(sim: &Simulator, name: &str, motion: &Motion) -> Tracked {
    let start = sim.initial_state(motion.root[0], &motion.rotations[0]);
    let run = match sim.rollout(&start, motion) {
        Ok(r) => r,
        Err(e) => panic!("{name}: rejected: {e}"),
    };
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len().max(1) as f32;
    let t = Tracked {
        mean_r: mean(&run.rewards),
        assist_share: mean(&run.assist),
        assist_force: mean(&run.assist_force),
        fell: run.fell,
    };
    eprintln!(
        "{name}: {} frames, mean R {:.3}, assist share {:.3} (force {:.3}){}",
        motion.len(),
        t.mean_r,
        t.assist_share,
        t.assist_force,
        if t.fell { ", FELL" } else { "" }
    );
    t
}

/// Sums over the clips of one family.
#[derive(Default)]
struct Family {
    clips: usize,
    mean_r: f32,
    assist_share: f32,
    assist_force: f32,
    falls: usize,
}

/// Tracks every BVH clip of `dir` and prints mean R and assist share (and its
/// force part) per family (the file name up to its style and take, e.g. `walk-back`); returns
/// the grounded clips tracked and the names of those that fell.
fn track_dir(
    dir: &Path,
    settings: &PhysicsSettings,
    family: impl Fn(&str) -> String,
) -> (usize, Vec<String>) {
    let mut files: Vec<PathBuf> = match std::fs::read_dir(dir) {
        Ok(entries) => entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "bvh"))
            .collect(),
        Err(e) => panic!("{}: {e}", dir.display()),
    };
    files.sort();
    let sim = Simulator::new(settings);
    let mut families: BTreeMap<String, Family> = BTreeMap::new();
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
        let t = tracks(&sim, &name, &motion);
        let f = families.entry(family(&name)).or_default();
        f.clips += 1;
        f.mean_r += t.mean_r;
        f.assist_share += t.assist_share;
        f.assist_force += t.assist_force;
        if t.fell {
            f.falls += 1;
            falls.push(name);
        }
    }
    for (family, f) in &families {
        let n = f.clips as f32;
        eprintln!(
            "family {family:24} clips {:3}  mean R {:.3}  assist share {:.3} (force {:.3})  falls {}",
            f.clips,
            f.mean_r / n,
            f.assist_share / n,
            f.assist_force / n,
            f.falls
        );
    }
    (grounded, falls)
}

/// The family of a clip of ../shared/mocap/bvh:
/// bandai1_walk-back_normal_001.bvh -> walk-back; cmu_131_03_start_hop_stop -> cmu.
fn real_family(name: &str) -> String {
    let mut parts = name.split('_');
    match (parts.next(), parts.next()) {
        (Some("cmu"), _) => "cmu".to_string(),
        (_, Some(action)) => action.to_string(),
        _ => name.to_string(),
    }
}

/// The family of a Bandai clip: walk-back_normal_001.bvh -> walk-back.
fn bandai_family(name: &str) -> String {
    name.split('_').next().unwrap_or(name).to_string()
}

#[test]
fn every_grounded_real_clip_tracks_without_falling() {
    let Some(dir) = crate::common::mocap("bvh") else {
        return;
    };
    let (grounded, falls) = track_dir(&dir, &PhysicsSettings::default(), real_family);
    assert!(grounded >= 5, "only {grounded} grounded clips found");
    assert!(falls.is_empty(), "fell while tracking: {falls:?}");
}

#[test]
fn every_grounded_bandai_clip_tracks_without_falling() {
    let Some(dir) = crate::common::mocap("bandai1") else {
        return;
    };
    let (grounded, falls) = track_dir(&dir, &PhysicsSettings::default(), bandai_family);
    assert!(grounded >= 100, "only {grounded} grounded clips found");
    assert!(
        falls.is_empty(),
        "{} of {grounded} fell while tracking: {falls:?}",
        falls.len()
    );
}

/// The light humanoid (the toes, collars, neck and wrists riding on their
/// parents' bodies) at 3 substeps tracks all the real clips the full one does.
#[test]
fn every_grounded_real_clip_tracks_without_falling_on_the_light_humanoid() {
    let (Some(real), Some(bandai)) = (crate::common::mocap("bvh"), crate::common::mocap("bandai1"))
    else {
        return;
    };
    let (real_grounded, mut falls) = track_dir(&real, &light(), real_family);
    let (bandai_grounded, bandai_falls) = track_dir(&bandai, &light(), bandai_family);
    falls.extend(bandai_falls);
    assert!(
        real_grounded >= 5 && bandai_grounded >= 100,
        "only {real_grounded} + {bandai_grounded} grounded clips found"
    );
    assert!(
        falls.is_empty(),
        "{} of {} fell while tracking: {falls:?}",
        falls.len(),
        real_grounded + bandai_grounded
    );
}

/// The slouched walks shuffle: a landing foot skates on 20 cm with its sole
/// a few millimetres off the floor. Tracked where it is, the sole catches
/// and the body falls; lifted clear while the other foot stands, it walks on.
#[test]
fn shuffling_walks_track_with_their_sliding_soles_lifted() {
    let Some(dir) = crate::common::mocap("bandai1") else {
        return;
    };
    let lifted = Simulator::new(&PhysicsSettings::default());
    let dragged = Simulator::new(&PhysicsSettings {
        swing_clearance: 0.0,
        ..PhysicsSettings::default()
    });
    for name in ["walk_sad_002.bvh", "walk-right_sad_001.bvh"] {
        let motion = match read_bvh(&dir.join(name), &BvhReadOptions::default()) {
            Ok(m) => m.resample(TOOL_FPS).canonicalized(),
            Err(e) => panic!("{name}: {e}"),
        };
        let on = tracks(&lifted, name, &motion);
        let off = tracks(&dragged, name, &motion);
        assert!(!on.fell, "{name} fell with its sliding soles lifted");
        assert!(off.fell, "{name} did not fall with its soles dragged");
        assert!(
            on.mean_r > off.mean_r + 0.2,
            "{name}: mean R {} against {}",
            on.mean_r,
            off.mean_r
        );
    }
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
        if tracks(&sim, &clip.name, &clip.motion).fell {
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
