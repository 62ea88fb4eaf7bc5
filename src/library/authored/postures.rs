//! Staying in a posture and moving between postures: the idles of sitting,
//! kneeling, crouching and lying, lying down, and standing up from each.
//! An idle holds the pose its way down ends in, breathing; standing up is the
//! way down played backwards, which passes the same supported poses (both
//! feet or the seat on the floor at every frame) and is as slow.

use super::pose::{Arm, Foot, lerp, outward, smooth, standing_height, window};
use super::{Spec, keyed, stand};
use crate::library::actions::ActionSet;
use crate::motion::{Motion, TOOL_FPS, joint};
use glam::{Quat, Vec3};
use std::f32::consts::TAU;

pub(super) fn author(action: &str, spec: &Spec) -> Option<Motion> {
    match action {
        "sit_idle" => hold("sit_down", spec),
        "kneel_idle" => hold("kneel", spec),
        "crouch_idle" => hold("crouch", spec),
        "lie_idle" => hold("lie_down", spec),
        "lie_down" => Some(lie_down(spec)),
        "get_up_from_lying" => way_down("lie_down", spec, spec.frames).map(reversed),
        "rise_from_kneel" => way_down("kneel", spec, spec.frames).map(reversed),
        "rise_from_crouch" => way_down("crouch", spec, spec.frames).map(reversed),
        _ => None,
    }
}

/// The motion that takes the body down into a posture, at `frames`.
fn way_down(action: &str, spec: &Spec, frames: usize) -> Option<Motion> {
    let spec = Spec {
        params: spec.params,
        frames,
    };
    match action {
        "lie_down" => Some(lie_down(&spec)),
        _ => super::lower_body::author(action, &spec),
    }
}

/// The last pose of `action`'s way down, held for the segment's length with
/// the chest rising and falling about every four seconds.
fn hold(action: &str, spec: &Spec) -> Option<Motion> {
    let natural = ActionSet::builtin().get(action)?.frames;
    let down = way_down(action, spec, natural)?;
    let (root, pose) = (*down.root.last()?, *down.rotations.last()?);
    let (a, pace) = (spec.amp(), spec.speed());
    let mut motion = Motion {
        fps: TOOL_FPS,
        root: Vec::with_capacity(spec.frames),
        rotations: Vec::with_capacity(spec.frames),
    };
    for i in 0..spec.frames {
        let t = i as f32 / TOOL_FPS;
        let breath = (TAU * t * pace / 4.0).sin();
        let mut held = pose;
        held[joint::SPINE3] *= Quat::from_rotation_x(-0.02 * a * breath);
        held[joint::NECK] *= Quat::from_rotation_x(0.01 * a * breath);
        motion.root.push(root);
        motion.rotations.push(held);
    }
    Some(motion)
}

fn reversed(mut motion: Motion) -> Motion {
    motion.root.reverse();
    motion.rotations.reverse();
    motion
}

/// Sitting down on the floor, then reclining onto the back with the legs
/// sliding out straight: the seat, then the back, carries the body.
fn lie_down(spec: &Spec) -> Motion {
    let (a, e) = (spec.amp(), spec.energy());
    let half = 0.12 + 0.04 * a;
    stand(spec, |u, _, b| {
        let lower = window(u, 0.05, 0.22, 0.28, 0.42);
        let seated = smooth((u - 0.3) / 0.15);
        let recline = smooth((u - 0.5) / 0.35);
        b.pelvis = keyed(
            &[
                (0.0, Vec3::new(0.0, standing_height(), 0.0)),
                (0.22, Vec3::new(0.0, 0.5, -0.2)),
                (0.4, Vec3::new(0.0, 0.14, -0.45)),
                (0.5, Vec3::new(0.0, 0.14, -0.47)),
                (0.85, Vec3::new(0.0, 0.11, -0.55)),
            ],
            u,
        );
        for side in 0..2 {
            let seat = Foot::flat(
                Vec3::new(half * outward(side), 0.0, 0.0),
                0.2 * outward(side),
            );
            // Lying, the feet point away with the toes on the floor.
            let toe = Vec3::new(0.13 * outward(side), 0.0, b.pelvis.z + 0.8);
            let lying = Foot::on_toe(toe, 0.2 * outward(side), 1.3);
            b.feet[side] = Foot {
                ankle: seat.ankle.lerp(lying.ankle, recline),
                rotation: seat.rotation.slerp(lying.rotation, recline),
            }
            .above_floor();
            b.knee_pole[side] = Vec3::new(0.35 * outward(side), 1.5 * smooth(u / 0.3), 1.0);
        }
        b.pelvis_tilt.bend = 0.6 * lower - 0.3 * seated - 1.15 * recline;
        b.spine.bend = 0.3 * lower + 0.35 * seated * (1.0 - recline);
        b.neck.bend = -0.3 * lower + 0.2 * recline;
        let settled = seated * (1.0 - recline);
        let arms = Arm::angles(
            1.3 * lower * e.min(1.2) + 0.8 * settled + 0.15 * recline,
            0.2 + 0.15 * recline,
            lerp(0.3 + 0.5 * seated, 0.25, recline),
        );
        b.arms = [arms; 2];
    })
}

#[cfg(test)]
mod tests {
    use super::super::{ActionParams, generate};
    use crate::motion::joint;

    #[test]
    fn idles_hold_their_posture_and_rising_ends_standing() {
        let p = ActionParams::default();
        let pelvis = |name: &str| -> Vec<f32> {
            let m = generate(name, &p).unwrap();
            m.joints().iter().map(|j| j[joint::PELVIS].y).collect()
        };
        let head = |name: &str| -> Vec<f32> {
            let m = generate(name, &p).unwrap();
            m.joints().iter().map(|j| j[joint::HEAD].y).collect()
        };
        let sit = pelvis("sit_idle");
        assert!(sit.iter().all(|y| *y < 0.25), "sitting stays low: {sit:?}");
        let kneel = pelvis("kneel_idle");
        assert!(kneel.iter().all(|y| *y < 0.75), "kneeling stays down");
        let lying = head("lie_idle");
        assert!(lying.iter().all(|y| *y < 0.35), "lying keeps the head low");
        for rise in ["rise_from_kneel", "rise_from_crouch", "get_up_from_lying"] {
            let h = head(rise);
            assert!(h[0] < 1.3, "{rise} starts low: {}", h[0]);
            assert!(*h.last().unwrap() > 1.45, "{rise} ends standing: {h:?}");
        }
        let down = head("lie_down");
        assert!(
            down[0] > 1.45 && *down.last().unwrap() < 0.35,
            "lying down ends low"
        );
    }
}
