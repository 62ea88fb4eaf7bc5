//! Balance feedback on the joint targets, so the legs rather than the pelvis
//! assist hold the body up: a hip strategy, where the stance hips turn the
//! unactuated pelvis back to its reference orientation, pushing against the
//! planted legs (as SIMBICON's stance hip does for the torso).
//!
//! An ankle strategy (tilting the stance legs to bring the capture point of
//! the centre of mass over the reference's) was tried and left out: on the
//! Bandai walks it tipped the body over (walk-left_normal mean R 0.69 -> 0.19
//! at gain 1.5; at 3 substeps x 4 iterations walk_normal fell), as real gait
//! keeps its weight ahead of the capture point the feedback pulled it to.
//!
//! On the Bandai clips the gain hardly matters (run family assist share 0.72
//! at gain 0, 0.73 at 1, 0.75 at 4), and most of the assist that fast motion
//! needs is force on the pelvis in the horizontal (run 0.43 of 0.73, the
//! vertical part near zero) plus torque (0.29): the legs do not push the body
//! along. Swinging the stance legs against the pelvis's horizontal lag behind
//! the reference made it worse (half the lag added to each stance leg's
//! hip-to-ankle vector: walk assist 0.42 -> 0.47, run 0.73 -> 0.77), and so
//! did leaving flight to the body alone (the assist off whenever nothing
//! touches: 8 of 11 runs fell).

use crate::motion::{JOINTS, Pose, Skeleton, joint};
use glam::{Quat, Vec3};

/// A sole this far above its resting height still pushes on the floor, m;
/// the stance weight fades to zero over the next `STANCE_FADE`.
const STANCE_HEIGHT: f32 = 0.03;
const STANCE_FADE: f32 = 0.03;

/// The legs as (hip, ankle).
const LEGS: [(usize, usize); 2] = [
    (joint::L_HIP, joint::L_ANKLE),
    (joint::R_HIP, joint::R_ANKLE),
];

/// The world kinematics of one frame, of the simulated body or the reference.
pub(crate) struct Frame<'a> {
    pub pos: &'a [Vec3; JOINTS],
    pub rot: &'a [Quat; JOINTS],
}

/// Turns the reference local rotations `targets` into the joint targets that
/// also balance the simulated body `sim` toward the reference `reference`.
/// `gain` scales the correction (0 leaves the targets as they are).
pub(crate) fn balanced_targets(gain: f32, sim: &Frame, reference: &Frame, targets: &mut Pose) {
    if gain <= 0.0 {
        return;
    }
    let stance = LEGS.map(|(_, ankle)| stance_weight(sim.pos[ankle].y));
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
    for (k, (hip, _)) in LEGS.into_iter().enumerate() {
        let share = (gain * stance[k] / support.max(1.0)).min(1.0);
        let full = correction * targets[hip];
        targets[hip] = targets[hip].slerp(full, share).normalize();
    }
}

/// How much a sole at height `ankle_y` (its ankle joint) pushes on the floor, in [0, 1].
fn stance_weight(ankle_y: f32) -> f32 {
    let rest = Skeleton::smpl22().sole_heights()[joint::L_ANKLE];
    (1.0 - (ankle_y - rest - STANCE_HEIGHT) / STANCE_FADE).clamp(0.0, 1.0)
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
        for (_, a) in LEGS {
            pos[a].y = ref_pos[a].y;
        }
        let sim = Frame {
            pos: &pos,
            rot: &rot,
        };
        let reference = Frame {
            pos: &ref_pos,
            rot: &ref_rot,
        };
        assert!(rot[joint::PELVIS].angle_between(ref_rot[joint::PELVIS]) > 0.19);

        let mut targets = rest;
        balanced_targets(1.0, &sim, &reference, &mut targets);
        // Each stance hip carries half the correction: reaching its target
        // with the thigh held turns the pelvis back by 0.1 rad.
        for (hip, _) in LEGS {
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
}
