//! The built-in motions, authored in code: one generator per atomic action,
//! shaped by speed, amplitude, side, count and style.
//!
//! Every generator builds body-level controls per frame (`pose::Body`) and
//! solves legs and arms with two-bone IK, which is what makes the motions
//! physically sound by construction: planted feet stay put, the pelvis
//! travels at the speed the strides imply, flight follows g = 9.81 m/s^2
//! between frames that take off and land, and nothing goes below the floor.

mod acrobatics;
mod footwork;
mod gestures;
pub mod ik;
mod jumps;
mod locomotion;
mod lower_body;
pub mod pose;
mod postures;
mod step_up;
mod steps;
mod upper_body;
mod whole_body;

use super::{Action, ActionSet, LibraryError};
use crate::motion::{Motion, TOOL_FPS};
use glam::Vec3;
use pose::{Body, LEFT, RIGHT};
use serde::{Deserialize, Serialize};

/// Gravity used for every flight phase, m/s^2.
pub const GRAVITY: f32 = 9.81;

/// Frames an authored motion may have.
pub const FRAMES: std::ops::RangeInclusive<usize> = 8..=1800;

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    Left,
    #[default]
    Right,
}

/// The manner of a motion: how much secondary motion and energy it carries.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Style {
    Relaxed,
    #[default]
    Neutral,
    Energetic,
}

impl Style {
    /// Multiplier on secondary motion (arm swing, bounce, lean).
    pub fn energy(self) -> f32 {
        match self {
            Style::Relaxed => 0.75,
            Style::Neutral => 1.0,
            Style::Energetic => 1.3,
        }
    }
}

/// What shapes one authored motion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ActionParams {
    /// Tempo multiplier (1 = the action's natural pace).
    pub speed: f32,
    /// Range-of-motion multiplier (step length, depth, height).
    pub amplitude: f32,
    /// For sided actions, the working side (the waving hand, the kicking leg).
    pub side: Side,
    /// Repetitions (jumps, squats, punches); ignored by cyclic actions.
    pub count: u32,
    pub style: Style,
    /// Length in frames at 30 fps; `None` takes the action's natural length.
    pub frames: Option<usize>,
}

impl Default for ActionParams {
    fn default() -> ActionParams {
        ActionParams {
            speed: 1.0,
            amplitude: 1.0,
            side: Side::Right,
            count: 1,
            style: Style::Neutral,
            frames: None,
        }
    }
}

/// One named variation of an action.
#[derive(Debug, Clone, PartialEq)]
pub struct Variation {
    pub label: String,
    pub params: ActionParams,
}

/// What a generator is asked for.
pub(crate) struct Spec<'a> {
    pub params: &'a ActionParams,
    pub frames: usize,
}

impl Spec<'_> {
    /// Index of the working side (`pose::LEFT` or `pose::RIGHT`).
    pub fn side(&self) -> usize {
        match self.params.side {
            Side::Left => LEFT,
            Side::Right => RIGHT,
        }
    }

    pub fn amp(&self) -> f32 {
        self.params.amplitude
    }

    pub fn count(&self) -> usize {
        self.params.count.max(1) as usize
    }

    /// Seconds from the first frame to the last (phase 0 to 1 in `stand`).
    pub fn duration(&self) -> f32 {
        (self.frames.max(2) - 1) as f32 / TOOL_FPS
    }

    pub fn speed(&self) -> f32 {
        self.params.speed
    }

    pub fn energy(&self) -> f32 {
        self.params.style.energy()
    }
}

/// Authors one action.
pub fn generate(action: &str, params: &ActionParams) -> Result<Motion, LibraryError> {
    let Some(def) = ActionSet::builtin().get(action) else {
        return Err(LibraryError::UnknownAction(action.to_string()));
    };
    check(def, params)?;
    let frames = params.frames.unwrap_or_else(|| natural_frames(def, params));
    if !FRAMES.contains(&frames) {
        return Err(LibraryError::Frames {
            action: action.to_string(),
            frames,
            low: *FRAMES.start(),
            high: *FRAMES.end(),
        });
    }
    let spec = Spec { params, frames };
    let motion = locomotion::author(action, &spec)
        .or_else(|| jumps::author(action, &spec))
        .or_else(|| lower_body::author(action, &spec))
        .or_else(|| upper_body::author(action, &spec))
        .or_else(|| whole_body::author(action, &spec))
        .or_else(|| postures::author(action, &spec))
        .or_else(|| gestures::author(action, &spec))
        .or_else(|| footwork::author(action, &spec))
        .or_else(|| acrobatics::author(action, &spec))
        .or_else(|| step_up::author(action, &spec))
        .ok_or_else(|| LibraryError::UnknownAction(action.to_string()))?;
    Ok(to_origin(motion))
}

/// The length an action takes when none is asked for: the set's default, for
/// counted actions once per repetition, slower actions taking longer.
fn natural_frames(def: &Action, params: &ActionParams) -> usize {
    if def.cyclic {
        return def.frames;
    }
    let reps = params.count.max(1) as f32 / def.count[0].max(1) as f32;
    (def.frames as f32 * reps / params.speed).round() as usize
}

fn check(def: &Action, p: &ActionParams) -> Result<(), LibraryError> {
    let range = |param: &'static str, value: f32, [low, high]: [f32; 2]| {
        if value.is_finite() && (low..=high).contains(&value) {
            Ok(())
        } else {
            Err(LibraryError::OutOfRange {
                action: def.name.clone(),
                param,
                value,
                low,
                high,
            })
        }
    };
    range("speed", p.speed, def.speed)?;
    range("amplitude", p.amplitude, def.amplitude)?;
    range(
        "count",
        p.count as f32,
        [def.count[0] as f32, def.count[1] as f32],
    )
}

/// The variations the built-in library holds of one action: its natural
/// form, a slower smaller relaxed one and a faster larger energetic one, and
/// for sided actions both sides.
pub fn variations(def: &Action) -> Vec<Variation> {
    let at = |share: f32, [low, high]: [f32; 2]| (low + (high - low) * share).clamp(low, high);
    let make = |label: &str, speed: f32, amplitude: f32, style, side, count: u32| Variation {
        label: label.to_string(),
        params: ActionParams {
            speed: speed.clamp(def.speed[0], def.speed[1]),
            amplitude: amplitude.clamp(def.amplitude[0], def.amplitude[1]),
            side,
            count: count.clamp(def.count[0], def.count[1]),
            style,
            frames: None,
        },
    };
    let low = def.count[0];
    let mut out = vec![
        make("neutral", 1.0, 1.0, Style::Neutral, Side::Right, low),
        make(
            "relaxed",
            at(0.2, def.speed),
            at(0.25, def.amplitude),
            Style::Relaxed,
            Side::Left,
            low,
        ),
        make(
            "energetic",
            at(0.75, def.speed),
            at(0.85, def.amplitude),
            Style::Energetic,
            Side::Right,
            low + 1,
        ),
    ];
    if def.sided {
        out[0].label = "neutral_right".into();
        out.insert(
            1,
            make("neutral_left", 1.0, 1.0, Style::Neutral, Side::Left, low),
        );
    }
    out
}

/// Samples `body_at(t)` (t in seconds) into a 30 fps motion.
pub(crate) fn animate(frames: usize, mut body_at: impl FnMut(f32) -> Body) -> Motion {
    let mut motion = Motion {
        fps: TOOL_FPS,
        root: Vec::with_capacity(frames),
        rotations: Vec::with_capacity(frames),
    };
    for i in 0..frames {
        let (root, pose) = body_at(i as f32 / TOOL_FPS).pose();
        motion.root.push(root);
        motion.rotations.push(pose);
    }
    motion
}

/// A motion with both feet where `Body::standing` puts them unless the
/// script moves them: `script(u, t, body)` shapes the body at clip phase
/// `u` in [0, 1] and time `t` in seconds; the pelvis is then kept within reach
/// of the feet.
pub(crate) fn stand(spec: &Spec, mut script: impl FnMut(f32, f32, &mut Body)) -> Motion {
    let last = spec.duration();
    animate(spec.frames, |t| {
        let mut body = Body::standing(Vec3::ZERO, 0.0);
        script(t / last, t, &mut body);
        body.within_reach()
    })
}

/// Which of `count` equal repetitions phase `u` falls in, and the phase within it.
pub(crate) fn reps(u: f32, count: usize) -> (usize, f32) {
    let x = u.clamp(0.0, 1.0) * count as f32;
    let k = (x as usize).min(count - 1);
    (k, x - k as f32)
}

/// Smooth interpolation through keys of (phase, value), holding outside.
pub(crate) fn keyed(keys: &[(f32, Vec3)], u: f32) -> Vec3 {
    let Some(first) = keys.first() else {
        return Vec3::ZERO;
    };
    if u <= first.0 {
        return first.1;
    }
    for w in keys.windows(2) {
        if u <= w[1].0 {
            let s = pose::smooth((u - w[0].0) / (w[1].0 - w[0].0).max(1e-6));
            return w[0].1.lerp(w[1].1, s);
        }
    }
    keys[keys.len() - 1].1
}

/// Puts a motion in the library's canonical frame: starting over the origin
/// facing +Z, lowest joint on the floor (generators already nearly are).
fn to_origin(motion: Motion) -> Motion {
    motion.canonicalized()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::{FOOT_JOINTS, joint};
    use crate::physics::metrics::{kinematic_metrics, kinematic_metrics_on};
    use crate::physics::props;

    fn every_clip() -> Vec<(String, Motion)> {
        let mut out = Vec::new();
        for def in ActionSet::builtin().iter() {
            let vars = variations(def);
            assert!(
                vars.len() >= 3,
                "{} has {} variations",
                def.name,
                vars.len()
            );
            for v in vars {
                let m = generate(&def.name, &v.params)
                    .unwrap_or_else(|e| panic!("{} {}: {e}", def.name, v.label));
                out.push((format!("{}_{}", def.name, v.label), m));
            }
        }
        out
    }

    #[test]
    fn every_variation_is_sound_by_construction() {
        for (name, m) in every_clip() {
            assert!(m.is_finite(), "{name}");
            assert_eq!(m.fps, TOOL_FPS);
            assert!(
                m.root[0].x.abs() < 1e-5 && m.root[0].z.abs() < 1e-5,
                "{name} starts at the origin"
            );
            // Facing read from the pelvis's left, which stays level lying down.
            let left = m.rotations[0][0] * Vec3::X;
            assert!(left.x > 0.9, "{name} starts facing +Z: its left is {left}");
            for (i, j) in m.joints().iter().enumerate() {
                let low = j.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
                assert!(
                    low > -0.005,
                    "{name} frame {i}: a joint {low} m below the floor"
                );
                let feet = FOOT_JOINTS
                    .iter()
                    .map(|&f| j[f].y)
                    .fold(f32::INFINITY, f32::min);
                // Only a body on its hands (a cartwheel) has its feet high.
                let on_hands = j[joint::L_WRIST].y.min(j[joint::R_WRIST].y) < 0.3;
                assert!(feet < 1.2 || on_hands, "{name} frame {i}: feet at {feet}");
            }
            // Knees flex about +X, elbows about their rest hinge (-Y on the
            // left, +Y on the right); the rest pose's small kinks allow a
            // little slack.
            let hinges = [
                (joint::L_KNEE, Vec3::X),
                (joint::R_KNEE, Vec3::X),
                (joint::L_ELBOW, Vec3::NEG_Y),
                (joint::R_ELBOW, Vec3::Y),
            ];
            for pose in &m.rotations {
                for (j, hinge) in hinges {
                    let q = if pose[j].w < 0.0 { -pose[j] } else { pose[j] };
                    let (axis, angle) = q.to_axis_angle();
                    assert!(
                        axis.dot(hinge) * angle > -0.2,
                        "{name}: joint {j} bends backwards ({axis} {angle})"
                    );
                    assert!(angle < 2.7, "{name}: joint {j} folds {angle} rad");
                }
            }
            // Measured on the prop the motion is made for (a step-up's box).
            let made_for: Vec<_> = ActionSet::builtin()
                .iter()
                .find(|def| name.starts_with(&format!("{}_", def.name)) && def.prop.is_some())
                .and_then(|def| props::fit(def.prop?, &m))
                .into_iter()
                .collect();
            let k = kinematic_metrics_on(&m.joints(), m.fps, &made_for);
            assert!(k.total < 5.0, "{name}: {k:?}");
        }
    }

    #[test]
    fn flight_is_ballistic() {
        let m = generate("jump_forward", &ActionParams::default()).unwrap();
        let joints = m.joints();
        let soles = Motion::standing(1).frame_joints(0);
        let airborne = |i: usize| {
            FOOT_JOINTS
                .iter()
                .all(|&f| joints[i][f].y - soles[f].y > 0.03)
        };
        let mut checked = 0;
        for i in 1..m.len() - 1 {
            if airborne(i - 1) && airborne(i) && airborne(i + 1) {
                let a =
                    (m.root[i + 1].y - 2.0 * m.root[i].y + m.root[i - 1].y) * TOOL_FPS * TOOL_FPS;
                assert!(
                    (a + GRAVITY).abs() < 0.05,
                    "frame {i}: vertical acceleration {a}"
                );
                let vx = |k: usize| (m.root[k + 1] - m.root[k]).z;
                assert!(
                    (vx(i) - vx(i - 1)).abs() < 1e-4,
                    "horizontal speed is constant in flight"
                );
                checked += 1;
            }
        }
        assert!(checked >= 6, "only {checked} airborne frames");
        assert!(m.root.last().unwrap().z > 0.5, "a forward jump travels");
    }

    #[test]
    fn walking_speed_matches_the_stride() {
        let m = generate("walk_forward", &ActionParams::default()).unwrap();
        let j = m.joints();
        // A planted foot stands still, so the pelvis must cover the same ground
        // as the feet over whole cycles.
        let travel = (m.root[m.len() - 1] - m.root[0]).z;
        let feet = |i: usize| (j[i][joint::L_FOOT].z + j[i][joint::R_FOOT].z) / 2.0;
        let cycle = 33; // 2 x 0.55 s at 30 fps
        let feet_travel = feet(m.len() - 1) - feet(m.len() - 1 - 2 * cycle);
        let root_travel = m.root[m.len() - 1].z - m.root[m.len() - 1 - 2 * cycle].z;
        assert!(travel > 2.5, "walks {travel} m in 3 s");
        // The clip's heading (its pelvis at the first frame) is the way it goes.
        for gait in ["walk_forward", "run", "march", "tiptoe", "walk_backward"] {
            let end = *generate(gait, &ActionParams::default())
                .unwrap()
                .root
                .last()
                .unwrap();
            assert!(
                end.x.abs() < 0.06 * end.z.abs(),
                "{gait} strays sideways to {end}"
            );
        }
        assert!(
            (feet_travel - root_travel).abs() < 0.1,
            "feet {feet_travel} root {root_travel}"
        );
    }

    #[test]
    fn actions_look_like_their_names() {
        let joints_of = |name: &str, side| {
            let p = ActionParams {
                side,
                ..ActionParams::default()
            };
            generate(name, &p).unwrap().joints()
        };
        let mid = |j: &Vec<crate::motion::JointPositions>| j[j.len() / 2];
        let lean = mid(&joints_of("lean_left", Side::Right));
        assert!(
            lean[joint::HEAD].x - lean[joint::PELVIS].x > 0.15,
            "leaning left moves the head to +X"
        );
        let squat = joints_of("squat", Side::Right);
        let low = squat
            .iter()
            .map(|f| f[joint::PELVIS].y)
            .fold(f32::INFINITY, f32::min);
        assert!(low < 0.6, "a squat goes down: pelvis at {low}");
        let wave = mid(&joints_of("wave", Side::Left));
        assert!(
            wave[joint::L_WRIST].y > wave[joint::HEAD].y,
            "the left hand waves above the head"
        );
        assert!(
            wave[joint::R_WRIST].y < wave[joint::PELVIS].y + 0.1,
            "the other hand hangs"
        );
        let kick = joints_of("kick", Side::Right);
        let high = kick.iter().map(|f| f[joint::R_ANKLE].y).fold(0.0, f32::max);
        assert!(high > 0.5, "the right foot kicks up to {high}");
        let sit = joints_of("sit_down", Side::Right);
        assert!(
            sit.last().unwrap()[joint::PELVIS].y < 0.2,
            "sitting ends on the floor"
        );
        let turn = generate("turn_left", &ActionParams::default()).unwrap();
        let end = *turn.rotations.last().unwrap();
        let fwd = end[0] * Vec3::Z;
        assert!(fwd.x > 0.7, "turning left ends facing +X: {fwd}");
    }

    #[test]
    fn parameters_are_checked_and_named() {
        let with = |change: fn(&mut ActionParams)| {
            let mut p = ActionParams::default();
            change(&mut p);
            p
        };
        let err = generate("walk_forward", &with(|p| p.speed = 9.0)).unwrap_err();
        assert!(err.to_string().contains("speed = 9"), "{err}");
        let err = generate("fly", &ActionParams::default()).unwrap_err();
        assert_eq!(err, LibraryError::UnknownAction("fly".into()));
        let err = generate("wave", &with(|p| p.frames = Some(2))).unwrap_err();
        assert!(err.to_string().contains("2 frames"), "{err}");
        assert!(generate("squat", &with(|p| p.amplitude = f32::NAN)).is_err());
        assert!(generate("squat", &with(|p| p.count = 9)).is_err());
        let run = generate("run", &with(|p| p.frames = Some(123))).unwrap();
        assert_eq!(run.len(), 123);
        // Jumps fit the frames asked for with fewer or lower jumps.
        for (action, frames, count) in [
            ("jump_forward", 30, 1),
            ("jumping_jack", 40, 4),
            ("hop", 200, 2),
            ("leap", 8, 1),
        ] {
            let p = ActionParams {
                frames: Some(frames),
                count,
                ..ActionParams::default()
            };
            let m = generate(action, &p).unwrap();
            assert_eq!(m.len(), frames, "{action}");
            let k = kinematic_metrics(&m.joints(), m.fps);
            assert!(k.total < 5.0, "{action} in {frames} frames: {k:?}");
        }
        let once = generate("squat", &ActionParams::default()).unwrap();
        let twice = generate("squat", &with(|p| p.count = 2)).unwrap();
        assert!(twice.len() > once.len());
    }
}
