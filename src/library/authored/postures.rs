//! Staying in a posture and moving between postures: sitting down on a
//! chair, the idles of sitting (on the floor or a chair), kneeling, crouching
//! and lying, lying down, and standing up from each.
//! An idle holds the pose its way down ends in, breathing; standing up is the
//! way down played backwards, which passes the same supported poses (both
//! feet or the seat on the floor at every frame) and is as slow.

use super::pose::{
    Arm, Foot, ankle_height, hanging_hand, lerp, outward, smooth, standing_height, window,
};
use super::{Spec, keyed, stand};
use crate::library::actions::ActionSet;
use crate::motion::{Motion, Skeleton, TOOL_FPS, joint};
use glam::{Quat, Vec3};
use std::f32::consts::TAU;

pub(super) fn author(action: &str, spec: &Spec) -> Option<Motion> {
    match action {
        "sit_chair" => Some(sit_chair(spec)),
        "sit_chair_idle" => hold("sit_chair", spec),
        "rise_from_chair" => way_down("sit_chair", spec, spec.frames).map(reversed),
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
        "sit_chair" => Some(sit_chair(&spec)),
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

/// Height of a chair's seat, m.
pub const SEAT_HEIGHT: f32 = 0.43;
/// How far the hip joints rest above the seat: the flesh of the buttocks
/// (the physics body's pelvis capsule is as thick), m.
const HIPS_OVER_SEAT: f32 = 0.09;

/// The pelvis of a body seated upright on a chair, with its feet flat on the
/// floor under the knees at the origin's stance: the hips `HIPS_OVER_SEAT`
/// above a `SEAT_HEIGHT` seat, as far behind the feet as the thighs reach.
fn seated_pelvis() -> Vec3 {
    let skel = Skeleton::smpl22();
    let hip = skel.offsets[joint::L_HIP];
    let (thigh, shin) = (
        skel.bone_length(joint::L_KNEE),
        skel.bone_length(joint::L_ANKLE),
    );
    let hips = SEAT_HEIGHT + HIPS_OVER_SEAT;
    let drop = hips - (ankle_height() + shin);
    let reach = (thigh * thigh - drop * drop).max(0.0).sqrt();
    Vec3::new(0.0, hips - hip.y, -reach - hip.z)
}

/// Sitting down on a chair behind the feet: the feet stay planted while the
/// hips go back and down and the trunk leans forward to keep the weight over
/// the feet until the seat takes it; then the trunk comes upright and the
/// hands rest on the thighs.
fn sit_chair(spec: &Spec) -> Motion {
    let (a, e) = (spec.amp(), spec.energy());
    let seated = seated_pelvis();
    let half = 0.1 + 0.03 * a;
    let hang = |side: usize| hanging_hand(side) - Vec3::Y * standing_height();
    stand(spec, |u, _, b| {
        for side in 0..2 {
            b.feet[side] = Foot::flat(Vec3::new(half * outward(side), 0.0, 0.0), 0.0);
            b.knee_pole[side] = Vec3::new(0.2 * outward(side), 0.0, 1.0);
        }
        b.pelvis = keyed(
            &[
                (0.0, Vec3::new(0.0, standing_height(), 0.0)),
                (0.12, Vec3::new(0.0, standing_height() - 0.02, -0.02)),
                (
                    0.4,
                    Vec3::new(0.0, lerp(standing_height(), seated.y, 0.6), 0.6 * seated.z),
                ),
                (0.65, seated),
            ],
            u,
        );
        // Leaning forward keeps the weight over the feet while the hips are
        // behind them and the seat is not yet under them.
        let lean = window(u, 0.08, 0.4, 0.58, 0.85);
        let upright = smooth((u - 0.62) / 0.2);
        b.pelvis_tilt.bend = 0.55 * a.min(1.1) * lean;
        b.spine.bend = 0.25 * lean + 0.08 * upright;
        b.neck.bend = -0.35 * lean;
        for side in 0..2 {
            let out = outward(side);
            let offset = keyed(
                &[
                    (0.0, hang(side)),
                    (0.38, Vec3::new(0.2 * out, -0.1, 0.25 * e.min(1.2))),
                    (
                        0.8,
                        Vec3::new(0.12 * out, SEAT_HEIGHT + 0.14 - seated.y, 0.14),
                    ),
                ],
                u,
            );
            b.arms[side] = Arm::Reach {
                hand: Vec3::new(offset.x, b.pelvis.y + offset.y, offset.z),
                pole: Vec3::new(0.6 * out, -0.2, -1.0),
            };
        }
    })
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
    use super::{HIPS_OVER_SEAT, SEAT_HEIGHT};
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
        let chair = generate("sit_chair", &p).unwrap().joints();
        let seated = chair.last().unwrap();
        for (i, f) in chair.iter().enumerate() {
            for toe in [joint::L_FOOT, joint::R_FOOT] {
                assert!(f[toe].y.abs() < 1e-3, "frame {i}: a foot leaves the floor");
            }
        }
        for s in [joint::L_HIP, joint::R_HIP] {
            let (hip, knee) = (seated[s], seated[s + 3]);
            assert!(
                (hip.y - HIPS_OVER_SEAT - SEAT_HEIGHT).abs() < 0.01,
                "the hips rest on a {SEAT_HEIGHT} m seat: {}",
                hip.y
            );
            assert!(hip.y - knee.y < 0.08, "thighs about level: {hip} {knee}");
            assert!(knee.z - hip.z > 0.3, "thighs forward: {hip} {knee}");
        }
        let trunk = seated[joint::NECK] - seated[joint::PELVIS];
        assert!(trunk.z.abs() < 0.15 * trunk.y, "seated upright: {trunk}");
        for (wrist, knee) in [
            (joint::L_WRIST, joint::L_KNEE),
            (joint::R_WRIST, joint::R_KNEE),
        ] {
            assert!(
                seated[wrist].y < seated[knee].y + 0.25
                    && seated[wrist].z > seated[joint::PELVIS].z + 0.1,
                "hands on the thighs: {} (knee {})",
                seated[wrist],
                seated[knee]
            );
        }
        let idle = pelvis("sit_chair_idle");
        let still = idle.iter().fold(0.0f32, |m, y| m.max((y - idle[0]).abs()));
        assert!(
            still < 0.005,
            "sitting on the chair holds the pelvis: {still}"
        );
        assert!((idle[0] - seated[joint::PELVIS].y).abs() < 1e-3);
        let sit = pelvis("sit_idle");
        assert!(sit.iter().all(|y| *y < 0.25), "sitting stays low: {sit:?}");
        let kneel = pelvis("kneel_idle");
        assert!(kneel.iter().all(|y| *y < 0.75), "kneeling stays down");
        let lying = head("lie_idle");
        assert!(lying.iter().all(|y| *y < 0.35), "lying keeps the head low");
        for rise in [
            "rise_from_chair",
            "rise_from_kneel",
            "rise_from_crouch",
            "get_up_from_lying",
        ] {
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
