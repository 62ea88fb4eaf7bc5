//! Moves that put more than the feet on the floor: the cartwheel and the
//! forward roll, which turn the whole body over its hands, feet and back, and
//! crawling on hands and knees.
//!
//! A roll is authored as a body shape turning about its pelvis; every frame
//! then rests on the floor by its lowest joint, which stays where it was the
//! frame before, so the body rolls over its contacts without sliding or
//! sinking. The crawl plants hands and knees like feet.

use super::pose::{Arm, Body, Foot, LEFT, RIGHT, ankle_height, lerp, outward, smooth, window};
use super::steps::{FootTrack, Plant};
use super::{Spec, animate};
use crate::motion::{
    FOOT_JOINTS, JOINTS, JointPositions, Motion, Skeleton, forward_kinematics, joint,
};
use glam::{Quat, Vec3};
use std::f32::consts::{PI, TAU};

pub(super) fn author(action: &str, spec: &Spec) -> Option<Motion> {
    Some(match action {
        "cartwheel" => cartwheel(spec),
        "forward_roll" => forward_roll(spec),
        "crawl" => crawl(spec),
        _ => return None,
    })
}

/// Samples `body_at(u, t)` (clip phase in [0, 1], seconds) and rests every
/// frame on the floor: the joint nearest it (a foot joint measured from where
/// it is when its foot stands flat) touches it and keeps the place it had the
/// frame before.
fn rolled(spec: &Spec, mut body_at: impl FnMut(f32, f32) -> Body) -> Motion {
    let last = spec.duration();
    let skel = Skeleton::smpl22();
    let soles = skel.sole_heights();
    let mut motion = animate(spec.frames, |t| body_at(t / last, t));
    let mut previous: Option<JointPositions> = None;
    for i in 0..motion.len() {
        let joints = forward_kinematics(skel, motion.root[i], &motion.rotations[i]);
        let clearance = |j: usize| {
            if FOOT_JOINTS.contains(&j) {
                joints[j].y - soles[j]
            } else {
                joints[j].y
            }
        };
        let support = (0..JOINTS)
            .min_by(|&a, &b| clearance(a).total_cmp(&clearance(b)))
            .unwrap_or(0);
        let mut shift = Vec3::new(0.0, -clearance(support), 0.0);
        if let Some(before) = previous {
            shift.x = before[support].x - joints[support].x;
            shift.z = before[support].z - joints[support].z;
        }
        motion.root[i] += shift;
        previous = Some(joints.map(|p| p + shift));
    }
    motion
}

/// The feet of `b` turned with the body by `turn` about the pelvis.
fn turn_feet(b: &mut Body, turn: Quat) {
    for s in [LEFT, RIGHT] {
        let f = b.feet[s];
        b.feet[s] = Foot {
            ankle: b.pelvis + turn * (f.ankle - b.pelvis),
            rotation: turn * f.rotation,
        };
        b.knee_pole[s] = turn * (f.rotation * Vec3::Z);
    }
}

/// Arms up in a V, legs apart, the body turns a full circle sideways over
/// the hands toward the working side, and lands on its feet facing as it
/// started: hand, hand, foot, foot.
fn cartwheel(spec: &Spec) -> Motion {
    let (a, e, s) = (spec.amp(), spec.energy(), spec.side());
    let o = outward(s);
    rolled(spec, |u, _| {
        let up = window(u, 0.0, 0.15, 0.85, 1.0);
        let wheel = smooth((u - 0.15) / 0.7);
        // Legs open into a wide straddle over the hands.
        let spread = 0.22 + 0.3 * a.min(1.2) * (PI * wheel).sin();
        let mut b = Body::standing(Vec3::ZERO, 0.0);
        for side in [LEFT, RIGHT] {
            let reach = 0.82 * spread.sin();
            b.feet[side] = Foot::flat(
                Vec3::new(0.1 * outward(side) + reach * outward(side), 0.0, 0.0),
                0.0,
            );
        }
        b = b.within_reach();
        let lean = TAU * wheel * o;
        b.pelvis_tilt.lean = lean;
        turn_feet(&mut b, Quat::from_rotation_z(-lean));
        // The trunk reaches toward the floor on the way over.
        b.spine.lean = 0.25 * o * (PI * wheel).sin() * e.min(1.2);
        let arm = Arm::Angles {
            flex: 0.1,
            abduct: lerp(0.12, 2.75, up),
            elbow: lerp(0.2, 0.08, up),
            twist: 0.0,
        };
        b.arms = [arm; 2];
        b.neck.lean = 0.2 * o * up;
        b
    })
}

/// Squatting with the hands on the floor in front, the chin tucked, the body
/// rolls forward over its shoulders and back into the squat, then stands.
fn forward_roll(spec: &Spec) -> Motion {
    let (a, e) = (spec.amp(), spec.energy());
    rolled(spec, |u, _| {
        let down = window(u, 0.0, 0.25, 0.8, 1.0);
        let tuck = window(u, 0.22, 0.32, 0.6, 0.72) * a.min(1.2);
        let roll = TAU * smooth((u - 0.3) / 0.35);
        let mut b = Body::standing(Vec3::ZERO, 0.0);
        b.pelvis.y -= 0.5 * down;
        b.pelvis.z = -0.08 * down;
        turn_feet(&mut b, Quat::from_rotation_x(roll));
        b.pelvis_tilt.bend = 0.45 * down + roll;
        b.spine.bend = 0.35 * down + 0.45 * tuck;
        b.neck.bend = 0.3 * down + 0.6 * tuck;
        let reach = Arm::angles(
            lerp(0.05, 0.9 + 0.3 * e.min(1.2), down),
            0.15,
            0.3 + 0.9 * tuck,
        );
        b.arms = [reach; 2];
        b
    })
}

/// Height of the knee joint above the floor when it rests on it.
const KNEE_ON_FLOOR: f32 = 0.005;
/// Height of the wrist joint above the floor with the palm flat on it.
const WRIST_ON_FLOOR: f32 = 0.005;

/// Plants of one limb crawling: resting at `home` until `begin`, then
/// strides of `stride` along +Z every `period` seconds starting at `offset`
/// (a share of the period), each swing taking `swing` of it, until `end`.
fn crawl_track(
    home: Vec3,
    stride: f32,
    period: f32,
    offset: f32,
    begin: f32,
    end: f32,
) -> FootTrack {
    let swing = 0.4 * period;
    let mut plants = Vec::new();
    let mut spot = home;
    let mut since = f32::NEG_INFINITY;
    let mut lift = begin + offset * period;
    while lift + swing <= end {
        plants.push(Plant::flat(since, lift, spot));
        spot.z += stride;
        since = lift + swing;
        lift += period;
    }
    plants.push(Plant::flat(since, f32::INFINITY, spot));
    FootTrack::new(plants, 0.07)
}

/// From kneeling upright the body leans onto its hands, crawls forward on
/// hands and knees (each hand with the other knee), and kneels up again.
fn crawl(spec: &Spec) -> Motion {
    let (a, e) = (spec.amp(), spec.energy());
    let skel = Skeleton::smpl22();
    let (thigh, shin) = (
        skel.bone_length(joint::L_KNEE),
        skel.bone_length(joint::L_ANKLE),
    );
    let dur = spec.duration();
    let settle = 0.8_f32.min(dur / 4.0);
    let period = 1.2 / spec.speed();
    let stride = 0.22 * a;
    let (begin, end) = (settle, dur - settle);
    // Knees rest under the hips; shins lie flat behind them.
    let knee_home = |s: usize| Vec3::new(0.11 * outward(s), 0.0, 0.0);
    let hand_home = |s: usize| Vec3::new(0.18 * outward(s), 0.0, 0.5);
    let knees = [LEFT, RIGHT].map(|s| {
        crawl_track(
            knee_home(s),
            stride,
            period,
            if s == LEFT { 0.0 } else { 0.5 },
            begin,
            end,
        )
    });
    let hands = [LEFT, RIGHT].map(|s| {
        crawl_track(
            hand_home(s),
            stride,
            period,
            if s == RIGHT { 0.0 } else { 0.5 },
            begin,
            end,
        )
    });
    let floor = ankle_height();
    // The ankle of a shin lying on the floor is as high as a standing one.
    let ankle_up = skel.sole_heights()[joint::L_ANKLE] - KNEE_ON_FLOOR;
    let shin_flat = (shin * shin - ankle_up * ankle_up).max(0.0).sqrt();
    animate(spec.frames, |t| {
        let mut b = Body::standing(Vec3::ZERO, 0.0);
        let down = smooth(t / settle) * (1.0 - smooth((t - end) / settle));
        let knee = [LEFT, RIGHT].map(|s| knees[s].at(t).ankle - Vec3::Y * (floor - KNEE_ON_FLOOR));
        for s in [LEFT, RIGHT] {
            // The foot lies on its top behind the knee.
            b.feet[s] = Foot {
                ankle: knee[s] + Vec3::new(0.0, ankle_up, -shin_flat),
                rotation: Quat::from_rotation_x(2.6),
            };
            b.knee_pole[s] = Vec3::new(0.0, -1.0, 0.3);
        }
        let mid = (knee[LEFT] + knee[RIGHT]) / 2.0;
        // Kneeling up the hips are over the knees; on all fours a little ahead.
        b.pelvis.x = 0.0;
        b.pelvis.z = mid.z + 0.05 * down;
        let bend = lerp(0.1, 1.75, down);
        b.pelvis_tilt.bend = 0.6 * bend;
        b.spine.bend = 0.4 * bend;
        b.neck.bend = -0.9 * down;
        // The hips as high as the knees on the floor allow, then raised
        // where a knee would still go under it.
        let resting: Vec<usize> = [LEFT, RIGHT]
            .into_iter()
            .filter(|&s| knee[s].y < KNEE_ON_FLOOR + 0.005)
            .collect();
        b.pelvis.y = resting
            .iter()
            .map(|&s| {
                let mut probe = b;
                probe.pelvis.y = 0.0;
                let hip = probe.joints()[if s == LEFT {
                    joint::L_HIP
                } else {
                    joint::R_HIP
                }];
                let flat = Vec3::new(hip.x - knee[s].x, 0.0, hip.z - knee[s].z).length();
                knee[s].y + (thigh * thigh - flat * flat).max(0.0).sqrt() - hip.y
            })
            .fold(0.0, f32::max);
        for _ in 0..2 {
            let j = b.joints();
            let low = j[joint::L_KNEE].y.min(j[joint::R_KNEE].y);
            b.pelvis.y += (KNEE_ON_FLOOR - low).max(0.0);
        }
        let sway = (TAU * t / period).sin() * down;
        b.spine.lean = 0.04 * sway * e.min(1.3);
        for s in [LEFT, RIGHT] {
            let hand = hands[s].at(t).ankle - Vec3::Y * (floor - WRIST_ON_FLOOR);
            let hang = Vec3::new(0.2 * outward(s), b.pelvis.y - 0.1, 0.05);
            b.arms[s] = Arm::Reach {
                hand: hang.lerp(hand - b.floor_spot(), down),
                pole: Vec3::new(0.3 * outward(s), 0.0, -1.0),
            };
        }
        b
    })
}

#[cfg(test)]
mod tests {
    use super::super::{ActionParams, generate};
    use crate::motion::joint;

    #[test]
    fn rolls_turn_the_body_over_and_end_standing() {
        let p = ActionParams::default();
        for (name, axis) in [("cartwheel", 0), ("forward_roll", 2)] {
            let m = generate(name, &p).unwrap();
            let j = m.joints();
            let inverted = j
                .iter()
                .filter(|f| f[joint::PELVIS].y > f[joint::NECK].y + 0.2)
                .count();
            assert!(inverted > 3, "{name}: upside down in {inverted} frames");
            let end = j.last().unwrap();
            assert!(end[joint::HEAD].y > 1.45, "{name} ends standing");
            let travel = end[joint::PELVIS][axis] - j[0][joint::PELVIS][axis];
            assert!(travel.abs() > 0.5, "{name} travels {travel} m");
        }
        let crawl = generate("crawl", &p).unwrap().joints();
        let mid = crawl[crawl.len() / 2];
        assert!(
            mid[joint::HEAD].y < 0.8 && mid[joint::L_WRIST].y.min(mid[joint::R_WRIST].y) < 0.06,
            "crawling is on all fours: head {} wrists {} {}",
            mid[joint::HEAD].y,
            mid[joint::L_WRIST].y,
            mid[joint::R_WRIST].y
        );
        let travel = crawl.last().unwrap()[joint::PELVIS].z - crawl[0][joint::PELVIS].z;
        assert!(travel > 0.4, "crawling goes forward {travel} m");
    }
}
