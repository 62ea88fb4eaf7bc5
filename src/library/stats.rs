//! Kinematic statistics of a clip, computed the same way for authored and
//! captured motion, so the built-in library can be held against real mocap.
//!
//! Three families, each with the measures biomechanics reports for it:
//! - **gait** (walk, run, sprint, walk backward, side step): speed, cadence,
//!   stride length, pelvis bounce per step, arm swing, peak knee flexion,
//!   foot lift and trunk lean;
//! - **gesture** (wave, punch, kick): the working hand's or foot's height,
//!   peak speed, path and time per repetition, and how far the pelvis sways
//!   meanwhile;
//! - **bow**: trunk flexion depth, time to the deepest point, time held bent.
//!
//! Everything is measured on joint positions at 30 fps in metres, seconds and
//! degrees; directions are taken from the body itself (its facing, its
//! travel), never from the world axes, so a clip measures the same wherever it
//! stands.

use crate::motion::{JointPositions, Motion, TOOL_FPS, joint};
use glam::Vec3;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Which measures fit a motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Family {
    Gait,
    Gesture,
    Bow,
}

impl Family {
    /// The family of a built-in action, if it has one.
    pub fn of_action(action: &str) -> Option<Family> {
        match action {
            "walk_forward" | "walk_backward" | "side_step" | "jog" | "run" | "sprint" | "march"
            | "tiptoe" | "shuffle" => Some(Family::Gait),
            "wave" | "wave_both_hands" | "punch" | "jab_cross" | "kick" | "point" | "throw"
            | "reach" => Some(Family::Gesture),
            "bow" | "bend_forward" => Some(Family::Bow),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Family::Gait => "gait",
            Family::Gesture => "gesture",
            Family::Bow => "bow",
        }
    }
}

/// A clip's statistics of one family: name -> value, in the units of
/// [`unit`].
pub type Stats = BTreeMap<&'static str, f32>;

/// The unit a statistic is reported in.
pub fn unit(name: &str) -> &'static str {
    match name {
        "speed" | "effector_peak_speed" => "m/s",
        "cadence" => "steps/min",
        "knee_flexion" | "trunk_lean" | "flexion_depth" => "deg",
        "time_per_repetition" | "time_to_depth" | "time_bent" => "s",
        _ => "m",
    }
}

/// The statistics of `motion` for `family`; `None` when the clip is too short
/// or (for gaits) takes fewer than two steps.
pub fn measure(motion: &Motion, family: Family) -> Option<Stats> {
    let motion = motion.resample(TOOL_FPS);
    if motion.len() < 8 || !motion.is_finite() {
        return None;
    }
    let joints = motion.joints();
    match family {
        Family::Gait => gait(&joints),
        Family::Gesture => gesture(&joints),
        Family::Bow => bow(&joints),
    }
}

/// Every family's statistics that can be measured on `motion`, by family name.
pub fn measure_all(motion: &Motion) -> BTreeMap<&'static str, Stats> {
    [Family::Gait, Family::Gesture, Family::Bow]
        .into_iter()
        .filter_map(|f| measure(motion, f).map(|s| (f.name(), s)))
        .collect()
}

const DT: f32 = 1.0 / TOOL_FPS;
/// A foot moving slower than this over the floor is planted, m/s.
const PLANTED_SPEED: f32 = 0.35;
/// An effector moving faster than this relative to the pelvis is working, m/s.
const ACTIVE_SPEED: f32 = 0.25;

fn flat(v: Vec3) -> Vec3 {
    Vec3::new(v.x, 0.0, v.z)
}

/// The direction the body faces: perpendicular to the hip line, level.
fn facing(f: &JointPositions) -> Vec3 {
    let across = flat(f[joint::L_HIP] - f[joint::R_HIP]);
    across.cross(Vec3::Y).normalize_or(Vec3::Z)
}

/// Angle of the trunk (pelvis to neck) from vertical, degrees, signed by
/// whether it leans towards `toward`.
fn trunk_angle(f: &JointPositions, toward: Vec3) -> f32 {
    let trunk = (f[joint::NECK] - f[joint::PELVIS]).normalize_or(Vec3::Y);
    let tilt = trunk.dot(Vec3::Y).clamp(-1.0, 1.0).acos().to_degrees();
    if flat(trunk).dot(toward) < 0.0 {
        -tilt
    } else {
        tilt
    }
}

fn knee_flexion(f: &JointPositions, hip: usize, knee: usize, ankle: usize) -> f32 {
    let thigh = (f[knee] - f[hip]).normalize_or(Vec3::NEG_Y);
    let shank = (f[ankle] - f[knee]).normalize_or(Vec3::NEG_Y);
    thigh.dot(shank).clamp(-1.0, 1.0).acos().to_degrees()
}

/// The `q` quantile (0..=1) of `values` (0 when empty).
fn quantile(values: &[f32], q: f32) -> f32 {
    let mut v: Vec<f32> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f32::total_cmp);
    let pos = q.clamp(0.0, 1.0) * (v.len() - 1) as f32;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    v[lo] + (v[hi] - v[lo]) * (pos - lo as f32)
}

fn median(values: &[f32]) -> f32 {
    quantile(values, 0.5)
}

/// Range between the 5th and 95th percentiles: the swing of a value, without
/// one noisy frame.
fn spread(values: &[f32]) -> f32 {
    quantile(values, 0.95) - quantile(values, 0.05)
}

/// Frames in which a foot (ankle or toe) stands still on the floor.
fn planted(joints: &[JointPositions], ankle: usize, toe: usize) -> Vec<bool> {
    let n = joints.len();
    let floor = |j: usize| quantile(&joints.iter().map(|f| f[j].y).collect::<Vec<_>>(), 0.05);
    let (ankle_floor, toe_floor) = (floor(ankle), floor(toe));
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            let steps = (b - a).max(1) as f32 * DT;
            let still = |j: usize, ground: f32| {
                flat(joints[b][j] - joints[a][j]).length() / steps < PLANTED_SPEED
                    && joints[i][j].y - ground < 0.06
            };
            still(ankle, ankle_floor) || still(toe, toe_floor)
        })
        .collect()
}

/// Frames at which a contact of at least two frames begins.
fn strikes(contact: &[bool]) -> Vec<usize> {
    (0..contact.len().saturating_sub(1))
        .filter(|&i| contact[i] && contact[i + 1] && (i == 0 || !contact[i - 1]))
        .filter(|&i| i > 0)
        .collect()
}

fn gait(joints: &[JointPositions]) -> Option<Stats> {
    let left = planted(joints, joint::L_ANKLE, joint::L_FOOT);
    let right = planted(joints, joint::R_ANKLE, joint::R_FOOT);
    let mut steps: Vec<usize> = strikes(&left).into_iter().chain(strikes(&right)).collect();
    steps.sort_unstable();
    steps.dedup();
    if steps.len() < 3 {
        return None;
    }
    let (first, last) = (steps[0], steps[steps.len() - 1]);
    let seconds = (last - first) as f32 * DT;
    let cadence = (steps.len() - 1) as f32 / seconds * 60.0;
    let pelvis = |i: usize| flat(joints[i][joint::PELVIS]);
    let travel = pelvis(last) - pelvis(first);
    let speed = travel.length() / seconds;
    let stride = speed * 120.0 / cadence;

    let window = first..=last;
    let bounce: Vec<f32> = steps
        .windows(2)
        .map(|w| {
            spread(
                &(w[0]..=w[1])
                    .map(|i| joints[i][joint::PELVIS].y)
                    .collect::<Vec<_>>(),
            )
        })
        .collect();
    let heading = travel.normalize_or(facing(&joints[first]));
    let swing = |wrist: usize| {
        spread(
            &window
                .clone()
                .map(|i| flat(joints[i][wrist] - joints[i][joint::PELVIS]).dot(heading))
                .collect::<Vec<_>>(),
        )
    };
    let knees: Vec<f32> = window
        .clone()
        .flat_map(|i| {
            let f = &joints[i];
            [
                knee_flexion(f, joint::L_HIP, joint::L_KNEE, joint::L_ANKLE),
                knee_flexion(f, joint::R_HIP, joint::R_KNEE, joint::R_ANKLE),
            ]
        })
        .collect();
    let lift = |ankle: usize| {
        spread(
            &window
                .clone()
                .map(|i| joints[i][ankle].y)
                .collect::<Vec<_>>(),
        )
    };
    let lean: Vec<f32> = window
        .clone()
        .map(|i| trunk_angle(&joints[i], facing(&joints[i])))
        .collect();
    Some(Stats::from([
        ("speed", speed),
        ("cadence", cadence),
        ("stride_length", stride),
        ("pelvis_bounce", median(&bounce)),
        (
            "arm_swing",
            (swing(joint::L_WRIST) + swing(joint::R_WRIST)) / 2.0,
        ),
        ("knee_flexion", quantile(&knees, 0.95)),
        (
            "foot_lift",
            (lift(joint::L_ANKLE) + lift(joint::R_ANKLE)) / 2.0,
        ),
        ("trunk_lean", median(&lean)),
    ]))
}

/// The hand or foot that travels farthest relative to the pelvis.
fn working_effector(joints: &[JointPositions]) -> (usize, Vec<Vec3>) {
    [
        joint::L_WRIST,
        joint::R_WRIST,
        joint::L_ANKLE,
        joint::R_ANKLE,
    ]
    .into_iter()
    .map(|e| {
        let path: Vec<Vec3> = joints.iter().map(|f| f[e] - f[joint::PELVIS]).collect();
        (e, path)
    })
    .max_by(|a, b| path_length(&a.1).total_cmp(&path_length(&b.1)))
    .expect("four effectors")
}

fn path_length(path: &[Vec3]) -> f32 {
    path.windows(2).map(|w| (w[1] - w[0]).length()).sum()
}

/// Bursts of work: runs of frames above `ACTIVE_SPEED`, joined across
/// pauses shorter than 0.2 s, as (first, last) frame pairs.
fn bursts(speeds: &[f32]) -> Vec<(usize, usize)> {
    let gap = (0.2 * TOOL_FPS) as usize;
    let mut out: Vec<(usize, usize)> = Vec::new();
    for (i, _) in speeds
        .iter()
        .enumerate()
        .filter(|(_, v)| **v > ACTIVE_SPEED)
    {
        match out.last_mut() {
            Some(last) if i <= last.1 + gap => last.1 = i,
            _ => out.push((i, i)),
        }
    }
    // A burst of a frame or two is a tremor, not a repetition.
    out.retain(|(a, b)| b - a >= 2);
    out
}

fn gesture(joints: &[JointPositions]) -> Option<Stats> {
    let (effector, path) = working_effector(joints);
    let speeds: Vec<f32> = path
        .windows(2)
        .map(|w| (w[1] - w[0]).length() / DT)
        .collect();
    let work = bursts(&speeds);
    let (start, end) = (work.first()?.0, work.last()?.1);
    let reps = work.len() as f32;
    let active_frames: usize = work.iter().map(|(a, b)| b + 1 - a).sum();
    let active_path: f32 = work
        .iter()
        .map(|&(a, b)| path_length(&path[a..=b + 1]))
        .sum();
    let floor = joints
        .iter()
        .flat_map(|f| [f[joint::L_FOOT].y, f[joint::R_FOOT].y])
        .fold(f32::INFINITY, f32::min);
    let span = &joints[start..=end + 1];
    let height = span
        .iter()
        .map(|f| f[effector].y - floor)
        .fold(f32::NEG_INFINITY, f32::max);
    let axis = |pick: fn(Vec3) -> f32| {
        spread(
            &span
                .iter()
                .map(|f| pick(f[joint::PELVIS]))
                .collect::<Vec<_>>(),
        )
    };
    let sway = axis(|p| p.x).hypot(axis(|p| p.z));
    Some(Stats::from([
        ("effector_height", height),
        ("path_per_repetition", active_path / reps),
        ("effector_peak_speed", quantile(&speeds[start..=end], 0.95)),
        ("time_per_repetition", active_frames as f32 * DT / reps),
        ("pelvis_sway", sway),
    ]))
}

fn bow(joints: &[JointPositions]) -> Option<Stats> {
    let toward = facing(&joints[0]);
    let flexion: Vec<f32> = joints.iter().map(|f| trunk_angle(f, toward)).collect();
    let upright = quantile(&flexion, 0.05).max(flexion[0].min(flexion[flexion.len() - 1]));
    // The first frame of the deepest bend, not the last of a held one.
    let (deepest, depth) = flexion
        .iter()
        .enumerate()
        .map(|(i, a)| (i, a - upright))
        .fold(
            (0, f32::NEG_INFINITY),
            |best, x| if x.1 > best.1 { x } else { best },
        );
    if depth < 5.0 {
        return None;
    }
    let onset = (0..=deepest)
        .rev()
        .find(|&i| flexion[i] - upright < 0.1 * depth)
        .unwrap_or(0);
    let bent = flexion
        .iter()
        .filter(|a| *a - upright > 0.5 * depth)
        .count();
    Some(Stats::from([
        ("flexion_depth", depth),
        ("time_to_depth", (deepest - onset) as f32 * DT),
        ("time_bent", bent as f32 * DT),
    ]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::Skeleton;
    use glam::Quat;

    /// A body whose pelvis walks at `speed` along +Z with steps of `step`
    /// seconds: each foot alternately planted and swung ahead, lifted `lift` m.
    fn synthetic_walk(speed: f32, step: f32, lift: f32, seconds: f32) -> Vec<JointPositions> {
        let rest = Skeleton::smpl22().rest_positions();
        let frames = (seconds * TOOL_FPS) as usize;
        let stride = speed * 2.0 * step;
        (0..frames)
            .map(|i| {
                let t = i as f32 * DT;
                let mut f = rest;
                let pelvis = Vec3::new(0.0, 0.0, speed * t);
                for p in f.iter_mut() {
                    *p += pelvis;
                }
                // Foot k is planted during its own steps and swings during the other's.
                for (k, (ankle, toe)) in [
                    (joint::L_ANKLE, joint::L_FOOT),
                    (joint::R_ANKLE, joint::R_FOOT),
                ]
                .into_iter()
                .enumerate()
                {
                    let phase = t / step + k as f32;
                    let cycle = (phase / 2.0).floor();
                    let within = phase - 2.0 * cycle;
                    let (z, y) = if within < 1.0 {
                        (cycle * stride, 0.0)
                    } else {
                        let s = within - 1.0;
                        let z = cycle * stride
                            + stride * (0.5 - 0.5 * (std::f32::consts::PI * s).cos());
                        (z, lift * (std::f32::consts::PI * s).sin())
                    };
                    let base = z - speed * step * k as f32;
                    for j in [ankle, toe] {
                        f[j] = Vec3::new(rest[j].x, rest[j].y + y, rest[j].z + base);
                    }
                }
                f
            })
            .collect()
    }

    #[test]
    fn a_synthetic_walk_measures_what_it_was_made_with() {
        let joints = synthetic_walk(1.2, 0.5, 0.12, 6.0);
        let s = gait(&joints).expect("steps");
        assert!((s["speed"] - 1.2).abs() < 0.05, "{s:?}");
        assert!((s["cadence"] - 120.0).abs() < 6.0, "{s:?}");
        assert!((s["stride_length"] - 1.2).abs() < 0.08, "{s:?}");
        assert!((s["foot_lift"] - 0.12).abs() < 0.02, "{s:?}");
        assert!(s["pelvis_bounce"].abs() < 1e-4, "the pelvis glides: {s:?}");
        assert!(s["trunk_lean"].abs() < 3.0, "{s:?}");
    }

    #[test]
    fn standing_still_is_no_gait() {
        let m = Motion::standing(90);
        assert!(measure(&m, Family::Gait).is_none());
    }

    #[test]
    fn a_hand_circle_measures_its_path_speed_and_time() {
        let rest = Skeleton::smpl22().rest_positions();
        // Still for 1 s, then the right hand circles 0.2 m round once in 1 s, then still.
        let joints: Vec<JointPositions> = (0..90)
            .map(|i| {
                let mut f = rest;
                let t = (i as f32 * DT - 1.0).clamp(0.0, 1.0);
                let a = std::f32::consts::TAU * t;
                f[joint::R_WRIST] += Vec3::new(0.2 * a.sin(), 0.2 * (1.0 - a.cos()), 0.0);
                f
            })
            .collect();
        let s = gesture(&joints).expect("a gesture");
        let circumference = std::f32::consts::TAU * 0.2;
        assert!(
            (s["path_per_repetition"] - circumference).abs() < 0.03,
            "{s:?}"
        );
        assert!((s["time_per_repetition"] - 1.0).abs() < 0.1, "{s:?}");
        assert!(
            (s["effector_peak_speed"] - circumference).abs() < 0.1,
            "{s:?}"
        );
        let top = rest[joint::R_WRIST].y + 0.4 - rest[joint::L_FOOT].y.min(rest[joint::R_FOOT].y);
        assert!((s["effector_height"] - top).abs() < 0.01, "{s:?}");
        assert!(s["pelvis_sway"] < 1e-5, "{s:?}");
        // Three circles with pauses between are three repetitions of the same.
        let pause = |i: usize| i % 60 >= 30;
        let thrice: Vec<JointPositions> = (0..180)
            .map(|i| {
                let mut f = rest;
                let t = if pause(i) {
                    0.0
                } else {
                    (i % 60) as f32 / 30.0
                };
                let a = std::f32::consts::TAU * t;
                f[joint::R_WRIST] += Vec3::new(0.2 * a.sin(), 0.2 * (1.0 - a.cos()), 0.0);
                f
            })
            .collect();
        let s3 = gesture(&thrice).expect("a gesture");
        assert!(
            (s3["path_per_repetition"] - circumference).abs() < 0.05,
            "{s3:?}"
        );
        assert!((s3["time_per_repetition"] - 1.0).abs() < 0.1, "{s3:?}");
    }

    #[test]
    fn a_bow_measures_its_depth_and_timing() {
        // The trunk tips forward to 40 degrees over 1 s, holds 1 s, rises over 1 s.
        let mut m = Motion::standing(120);
        for i in 0..120 {
            let t = i as f32 * DT;
            let deg = 40.0 * ((t - 0.5).clamp(0.0, 1.0) - (t - 2.5).clamp(0.0, 1.0));
            m.rotations[i][joint::PELVIS] = Quat::from_rotation_x(deg.to_radians());
        }
        let s = measure(&m, Family::Bow).expect("a bow");
        assert!((s["flexion_depth"] - 40.0).abs() < 4.0, "{s:?}");
        assert!((s["time_to_depth"] - 0.9).abs() < 0.15, "{s:?}");
        assert!((s["time_bent"] - 2.0).abs() < 0.2, "{s:?}");
    }

    #[test]
    fn measures_do_not_depend_on_where_or_which_way_the_body_goes() {
        let joints = synthetic_walk(1.0, 0.55, 0.1, 5.0);
        let turn = Quat::from_rotation_y(1.1);
        let moved: Vec<JointPositions> = joints
            .iter()
            .map(|f| f.map(|p| turn * p + Vec3::new(3.0, 0.0, -2.0)))
            .collect();
        let (a, b) = (gait(&joints).unwrap(), gait(&moved).unwrap());
        for (k, v) in &a {
            assert!(
                (v - b[k]).abs() < 1e-2 * v.abs().max(1.0),
                "{k}: {v} vs {}",
                b[k]
            );
        }
    }

    #[test]
    fn families_of_the_calibrated_actions() {
        assert_eq!(Family::of_action("sprint"), Some(Family::Gait));
        assert_eq!(Family::of_action("kick"), Some(Family::Gesture));
        assert_eq!(Family::of_action("bow"), Some(Family::Bow));
        assert_eq!(Family::of_action("squat"), None);
        assert_eq!(unit("cadence"), "steps/min");
    }
}
