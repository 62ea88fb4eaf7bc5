//! Balance feedback on the joint targets, so the legs rather than the pelvis
//! assist hold the body up: a hip strategy (the stance hips turn the
//! unactuated pelvis back to its reference orientation, pushing against the
//! planted legs, as SIMBICON's stance hip does for the torso) and an ankle
//! strategy (the stance ankles tilt the leg to bring the capture point of the
//! centre of mass back over the reference's).

use super::body::MASS_FRACTION;
use crate::motion::{JOINTS, Pose, Skeleton, joint};
use glam::{Quat, Vec3};

const GRAVITY: f32 = 9.81;
/// Height of the centre of mass above the ankles it pivots on, m: sets the
/// capture point's time constant sqrt(h / g) and turns a shift of the centre
/// of mass into a tilt of the leg.
const PIVOT_HEIGHT: f32 = 0.85;
/// A sole this far above its resting height still pushes on the floor, m;
/// the stance weight fades to zero over the next `STANCE_FADE`.
const STANCE_HEIGHT: f32 = 0.03;
const STANCE_FADE: f32 = 0.03;
/// Largest tilt the ankle strategy adds, rad: beyond it the sole would roll
/// over its edge rather than push.
const MAX_ANKLE_TILT: f32 = 0.25;

/// The legs as (hip, knee, ankle).
const LEGS: [(usize, usize, usize); 2] = [
    (joint::L_HIP, joint::L_KNEE, joint::L_ANKLE),
    (joint::R_HIP, joint::R_KNEE, joint::R_ANKLE),
];

/// The world kinematics of one frame, of the simulated body or the reference.
pub(crate) struct Frame<'a> {
    pub pos: &'a [Vec3; JOINTS],
    pub rot: &'a [Quat; JOINTS],
    pub vel: &'a [Vec3; JOINTS],
}

/// Turns the reference local rotations `targets` into the joint targets that
/// also balance the simulated body `sim` toward the reference `reference`.
/// `gain` scales both strategies (0 leaves the targets as they are).
pub(crate) fn balanced_targets(gain: f32, sim: &Frame, reference: &Frame, targets: &mut Pose) {
    if gain <= 0.0 {
        return;
    }
    let stance = LEGS.map(|(_, _, ankle)| stance_weight(sim.pos[ankle].y));
    let support: f32 = stance.iter().sum();
    if support <= 0.0 {
        // In flight nothing pushes on the floor: only the assist can help.
        return;
    }

    // Hip strategy: with the thigh held by the planted leg, the hip target
    // q_ref_pelvis^-1 q_sim_pelvis q_target turns the pelvis onto its
    // reference; the legs share it by the weight they carry.
    let pelvis_sim = sim.rot[joint::PELVIS];
    let pelvis_ref = reference.rot[joint::PELVIS];
    let correction = (pelvis_ref.inverse() * pelvis_sim).normalize();
    for (k, (hip, _, _)) in LEGS.into_iter().enumerate() {
        let share = (gain * stance[k] / support.max(1.0)).min(1.0);
        let full = correction * targets[hip];
        targets[hip] = targets[hip].slerp(full, share).normalize();
    }

    // Ankle strategy: tilt each planted leg about its ankle so that the top
    // moves by the capture point error.
    let error = capture_point(reference) - capture_point(sim);
    let horizontal = Vec3::new(error.x, 0.0, error.z);
    let tilt = Vec3::Y.cross(horizontal) * (gain / PIVOT_HEIGHT);
    let tilt = tilt.clamp_length_max(MAX_ANKLE_TILT);
    for (k, (_, knee, ankle)) in LEGS.into_iter().enumerate() {
        if stance[k] <= 0.0 {
            continue;
        }
        // Turning the shank by R (world) with the foot still: the ankle's
        // local rotation becomes q_shank^-1 R^-1 q_shank q_ankle.
        let r = Quat::from_scaled_axis(tilt * stance[k]);
        let shank = sim.rot[knee];
        targets[ankle] = (shank.inverse() * r.inverse() * shank * targets[ankle]).normalize();
    }
}

/// How much a sole at height `ankle_y` (its ankle joint) pushes on the floor, in [0, 1].
fn stance_weight(ankle_y: f32) -> f32 {
    let rest = rest_ankle_height();
    (1.0 - (ankle_y - rest - STANCE_HEIGHT) / STANCE_FADE).clamp(0.0, 1.0)
}

/// Height of an ankle joint above the floor when standing at rest, m.
fn rest_ankle_height() -> f32 {
    let skel = Skeleton::smpl22();
    skel.rest_positions()[joint::L_ANKLE].y + skel.standing_pelvis_height()
}

/// The capture point of the centre of mass: where it comes to rest over a
/// pivot, x + v / omega with omega = sqrt(g / h). The centre of mass is
/// taken at the joints, weighted by their segments' masses, the same way
/// for the body and the reference.
fn capture_point(f: &Frame) -> Vec3 {
    let (mut x, mut v) = (Vec3::ZERO, Vec3::ZERO);
    for j in 0..JOINTS {
        x += f.pos[j] * MASS_FRACTION[j];
        v += f.vel[j] * MASS_FRACTION[j];
    }
    let omega = (GRAVITY / PIVOT_HEIGHT).sqrt();
    x + v / omega
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::global_transforms;

    fn frame(root: Vec3, pose: &Pose) -> ([Vec3; JOINTS], [Quat; JOINTS]) {
        global_transforms(Skeleton::smpl22(), root, pose)
    }

    #[test]
    fn a_tilted_pelvis_turns_the_stance_hips_against_the_tilt() {
        let skel = Skeleton::smpl22();
        let root = Vec3::new(0.0, skel.standing_pelvis_height(), 0.0);
        let rest = [Quat::IDENTITY; JOINTS];
        let (ref_pos, ref_rot) = frame(root, &rest);
        // The body has pitched 0.2 rad forward about its pelvis.
        let mut tilted = rest;
        tilted[joint::PELVIS] = Quat::from_rotation_x(0.2);
        let (mut pos, rot) = frame(root, &tilted);
        // The feet stay on the floor.
        for (_, _, a) in LEGS {
            pos[a].y = ref_pos[a].y;
        }
        let still = [Vec3::ZERO; JOINTS];
        let sim = Frame { pos: &pos, rot: &rot, vel: &still };
        let reference = Frame { pos: &ref_pos, rot: &ref_rot, vel: &still };
        assert!(rot[joint::PELVIS].angle_between(ref_rot[joint::PELVIS]) > 0.19);

        let mut targets = rest;
        balanced_targets(1.0, &sim, &reference, &mut targets);
        // Each stance hip carries half the correction: reaching its target
        // with the thigh held turns the pelvis back by 0.1 rad.
        for (hip, _, _) in LEGS {
            let angle = targets[hip].angle_between(Quat::IDENTITY);
            assert!((angle - 0.1).abs() < 0.01, "hip turned {angle}");
            let pelvis_after = rot[hip] * targets[hip].inverse();
            assert!(pelvis_after.angle_between(ref_rot[joint::PELVIS]) < 0.11);
        }
        // No balance gain, no change.
        let mut untouched = rest;
        balanced_targets(0.0, &sim, &reference, &mut untouched);
        assert_eq!(untouched, rest);
    }

    #[test]
    fn a_body_behind_its_reference_tilts_its_legs_forward() {
        let skel = Skeleton::smpl22();
        let root = Vec3::new(0.0, skel.standing_pelvis_height(), 0.0);
        let rest = [Quat::IDENTITY; JOINTS];
        let (pos, rot) = frame(root, &rest);
        let still = [Vec3::ZERO; JOINTS];
        // The reference moves forward (+z) at 0.5 m/s; the body stands.
        let ahead = [Vec3::new(0.0, 0.0, 0.5); JOINTS];
        let sim = Frame { pos: &pos, rot: &rot, vel: &still };
        let reference = Frame { pos: &pos, rot: &rot, vel: &ahead };
        let mut targets = rest;
        balanced_targets(1.0, &sim, &reference, &mut targets);
        for (_, knee, ankle) in LEGS {
            // The shank tilts forward: its top moves toward +z.
            // With the foot still, the shank ends at q_foot q_ankle^-1.
            let shank_after = rot[ankle] * targets[ankle].inverse();
            let up = shank_after * Vec3::Y;
            assert!(rot[knee].angle_between(Quat::IDENTITY) < 1e-6);
            assert!(up.z > 0.05, "shank up {up}");
        }
        // In the air nothing changes.
        let mut lifted = pos;
        for p in &mut lifted {
            p.y += 0.3;
        }
        let flying = Frame { pos: &lifted, rot: &rot, vel: &still };
        let mut untouched = rest;
        balanced_targets(1.0, &flying, &reference, &mut untouched);
        assert_eq!(untouched, rest);
    }
}
