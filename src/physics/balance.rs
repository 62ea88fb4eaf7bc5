//! Balance feedback on the joint targets, so the legs rather than the pelvis
//! assist hold the body up: a hip strategy, where the stance hips turn the
//! unactuated pelvis back to its reference orientation, pushing against the
//! planted legs (as SIMBICON's stance hip does for the torso), and swing
//! clearance, where a reference sole sliding over the floor while the other
//! foot stands is lifted clear of it.
//!
//! The slouched Bandai walks (sad, not-confident, an angry one) fell with
//! the trunk pitched 0.8 rad forward and the assist saturated, but neither
//! the mass model nor the spine was the cause: the centres of mass of the
//! reference and the body (same segment table) agreed within 1 cm until the
//! fall began, and the spine joints tracked within 0.03 rad. A landing foot
//! in these clips skates on 20 cm at 1.5 m/s, its sole 3 to 5 mm above the
//! floor; the body's sole touched, friction held it, the legs pushed the
//! body back off it (the other foot slid 21 cm back in 5 frames), and the
//! assist, pulling the lagging pelvis forward at hip height, pitched the
//! body over its feet. Lifting such soles clear (3.5 cm from the simulated
//! hip) took the grounded Bandai falls from 8 to 0, walk family mean R 0.593
//! -> 0.676 and assist share 0.419 -> 0.344 (walk-back 0.478 -> 0.658, 0.572
//! -> 0.351). No walk falls from 2 to 5 cm, but the fast clips are on an
//! edge: at 2, 2.5 and 5 cm, 3, 2 and 2 of the musical run and the dashes
//! fell. Measured from the reference's hip instead, 1 cm changed nothing,
//! 2 cm left 6 falls and 3.5 cm the musical run and dash: their body sags
//! 6 cm below the reference, and the swing foot struck the floor at speed.
//!
//! Every Bandai stance foot stands 0.27 rad toes-down (its ankle 3.2 cm
//! above a flat foot's: the retarget points the foot along the source's
//! steeper foot bone), on the front edge of its sole. Turning the ankles
//! 0.27 rad flat (toes kept) made it worse, 8 -> 29 falls, as the heels then
//! dig in at heel strike. A lower friction (0.4 for 0.9) also cut the falls
//! to 2, but by letting planted feet skate.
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

use super::body::sole_corners;
use crate::motion::{JOINTS, Pose, Skeleton, joint};
use glam::{Quat, Vec3};

/// A sole this far above its resting height still pushes on the floor, m;
/// the stance weight fades to zero over the next `STANCE_FADE`.
const STANCE_HEIGHT: f32 = 0.03;
const STANCE_FADE: f32 = 0.03;

/// A reference sole whose lowest point moves slower than this over the
/// floor is planted, m/s; faster than `SLIDING` it slides.
const PLANTED: f32 = 0.3;
const SLIDING: f32 = 0.6;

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

/// How the reference moves in one frame: world linear and angular velocity
/// of every joint.
pub(crate) struct Velocities<'a> {
    pub vel: &'a [Vec3; JOINTS],
    pub angvel: &'a [Vec3; JOINTS],
}

/// Turns the reference local rotations `targets` into the joint targets that
/// also balance the simulated body `sim` toward the reference `reference`
/// (moving at `motion`). `gain` scales the hip strategy's correction and
/// `clearance` is the height a sliding sole is lifted to, m (0 leaves the
/// targets as they are).
pub(crate) fn balanced_targets(
    gain: f32,
    clearance: f32,
    sim: &Frame,
    reference: &Frame,
    motion: &Velocities,
    targets: &mut Pose,
) {
    if clearance > 0.0 {
        lift_sliding_feet(clearance, sim, reference, motion, targets);
    }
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

/// Lifts a reference sole that slides over the floor while the other foot
/// stands to `clearance` above it (as hung from the simulated hip), bending
/// the knee and turning the hip so the foot keeps its orientation. Captured feet skim the floor at a few
/// millimetres in a shuffle and often skate on after touching down (the
/// slouched Bandai walks slide a landing foot 20 cm at 1.5 m/s, its sole
/// 5 mm up); tracked a few millimetres low, that sole caught the floor, the
/// legs pushed the body back off it, and the assist, pulling the lagging
/// pelvis on, pitched the body forward over its feet until it fell.
fn lift_sliding_feet(
    clearance: f32,
    sim: &Frame,
    reference: &Frame,
    motion: &Velocities,
    targets: &mut Pose,
) {
    let soles = LEGS.map(|(_, ankle)| sole(reference, motion, ankle));
    for (k, (hip, ankle)) in LEGS.into_iter().enumerate() {
        let (height, speed) = soles[k];
        // Hung from the simulated hip, which sags below the reference's in
        // fast motion (6 cm in the musical run, whose swing foot then struck
        // the floor at speed and tumbled the body), the sole is that much lower.
        let height = height + sim.pos[hip].y - reference.pos[hip].y;
        let (other_height, other_speed) = soles[1 - k];
        let other_planted = (1.0 - sliding_share(other_speed))
            * (1.0 - (other_height - STANCE_HEIGHT) / STANCE_FADE).clamp(0.0, 1.0);
        let lift = (clearance - height).max(0.0) * sliding_share(speed) * other_planted;
        if lift > 0.0 {
            lift_foot(reference, hip, hip + 3, ankle, lift, targets);
        }
    }
}

/// How far a sole moving over the floor at `speed` is from planted (0) to
/// sliding (1).
fn sliding_share(speed: f32) -> f32 {
    ((speed - PLANTED) / (SLIDING - PLANTED)).clamp(0.0, 1.0)
}

/// The height of the lowest point of the reference sole on `ankle` and how
/// fast that point moves over the floor (a foot rolling over its heel or
/// toe holds that point still).
fn sole(reference: &Frame, motion: &Velocities, ankle: usize) -> (f32, f32) {
    let (pos, rot) = (reference.pos[ankle], reference.rot[ankle]);
    let lowest = sole_corners(ankle).map(|c| rot * c).into_iter().fold(
        Vec3::splat(f32::INFINITY),
        |a, c| if c.y < a.y { c } else { a },
    );
    let v = motion.vel[ankle] + motion.angvel[ankle].cross(lowest);
    (pos.y + lowest.y, v.x.hypot(v.z))
}

/// Sets the hip and knee targets that raise the reference ankle by `lift`
/// with the foot turned as before: the knee bends to shorten the leg to the
/// raised ankle's reach, then the hip swings the leg onto it.
fn lift_foot(
    reference: &Frame,
    hip: usize,
    knee: usize,
    ankle: usize,
    lift: f32,
    targets: &mut Pose,
) {
    let (pos, rot) = (reference.pos, reference.rot);
    let (h, k, a) = (pos[hip], pos[knee], pos[ankle]);
    let goal = a + Vec3::Y * lift;
    let (thigh, shank) = (k.distance(h), a.distance(k));
    let interior = |reach: f32| {
        let reach = reach.clamp((thigh - shank).abs() + 1e-3, thigh + shank - 1e-3);
        ((thigh * thigh + shank * shank - reach * reach) / (2.0 * thigh * shank))
            .clamp(-1.0, 1.0)
            .acos()
    };
    // The knee bends about its parent's x axis (+x folds the shin back).
    let bend = interior(a.distance(h)) - interior(goal.distance(h));
    let fold = Quat::from_axis_angle(rot[hip] * Vec3::X, bend);
    let folded = k + fold * (a - k);
    let swing = Quat::from_rotation_arc((folded - h).normalize(), (goal - h).normalize());
    let hip_rot = swing * rot[hip];
    let knee_rot = swing * fold * rot[knee];
    targets[hip] = (rot[joint::PELVIS].inverse() * hip_rot).normalize();
    targets[knee] = (hip_rot.inverse() * knee_rot).normalize();
    targets[ankle] = (knee_rot.inverse() * rot[ankle]).normalize();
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
        balanced_targets(1.0, 0.0, &sim, &reference, &still(), &mut targets);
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
        balanced_targets(0.0, 0.0, &sim, &reference, &still(), &mut untouched);
        assert_eq!(untouched, rest);
    }

    fn still() -> Velocities<'static> {
        static ZERO: [Vec3; JOINTS] = [Vec3::ZERO; JOINTS];
        Velocities {
            vel: &ZERO,
            angvel: &ZERO,
        }
    }

    /// A stride with the right foot behind, both soles flat on the floor.
    fn stride() -> (Vec3, Pose) {
        let mut pose = [Quat::IDENTITY; JOINTS];
        pose[joint::L_HIP] = Quat::from_rotation_x(-0.2);
        pose[joint::L_KNEE] = Quat::from_rotation_x(0.4);
        pose[joint::L_ANKLE] = Quat::from_rotation_x(-0.2);
        pose[joint::R_HIP] = Quat::from_rotation_x(0.2);
        pose[joint::R_ANKLE] = Quat::from_rotation_x(-0.2);
        let (pos, rot) = frame(Vec3::ZERO, &pose);
        let reference = Frame {
            pos: &pos,
            rot: &rot,
        };
        let lowest = LEGS
            .map(|(_, ankle)| sole(&reference, &still(), ankle).0)
            .into_iter()
            .fold(f32::INFINITY, f32::min);
        (Vec3::new(0.0, -lowest, 0.0), pose)
    }

    /// The height of the left sole of `targets` posed at `root`.
    fn left_sole(root: Vec3, targets: &Pose) -> f32 {
        let (pos, rot) = frame(root, targets);
        let posed = Frame {
            pos: &pos,
            rot: &rot,
        };
        sole(&posed, &still(), joint::L_ANKLE).0
    }

    #[test]
    fn a_sole_sliding_over_the_floor_is_lifted_while_the_other_foot_stands() {
        let (root, pose) = stride();
        let (pos, rot) = frame(root, &pose);
        let reference = Frame {
            pos: &pos,
            rot: &rot,
        };
        let sim = Frame {
            pos: &pos,
            rot: &rot,
        };
        // The left foot slides forward at 1.5 m/s; the right one stands.
        let mut vel = [Vec3::ZERO; JOINTS];
        vel[joint::L_ANKLE] = Vec3::new(0.0, 0.0, 1.5);
        let angvel = [Vec3::ZERO; JOINTS];
        let sliding = Velocities {
            vel: &vel,
            angvel: &angvel,
        };
        let (left_low, _) = sole(&reference, &sliding, joint::L_ANKLE);
        assert!(left_low.abs() < 0.005, "left sole at {left_low} m");

        let clearance = 0.03;
        let mut targets = pose;
        balanced_targets(0.0, clearance, &sim, &reference, &sliding, &mut targets);
        let (lifted, lifted_rot) = frame(root, &targets);
        let left_after = left_sole(root, &targets);
        assert!(
            (left_after - clearance).abs() < 0.002,
            "the sliding sole rose to {left_after} m"
        );
        assert!(lifted_rot[joint::L_ANKLE].angle_between(rot[joint::L_ANKLE]) < 1e-3);
        assert!(
            lifted[joint::L_ANKLE]
                .with_y(0.0)
                .distance(pos[joint::L_ANKLE].with_y(0.0))
                < 0.005
        );
        // The standing leg is left as it was.
        for j in [joint::R_HIP, joint::R_KNEE, joint::R_ANKLE] {
            assert!(targets[j].angle_between(pose[j]) < 1e-6);
        }

        // Both feet sliding (the whole body skating): nothing stands, nothing is lifted.
        let mut both = vel;
        both[joint::R_ANKLE] = Vec3::new(0.0, 0.0, 1.5);
        let skating = Velocities {
            vel: &both,
            angvel: &angvel,
        };
        let mut untouched = pose;
        balanced_targets(0.0, clearance, &sim, &reference, &skating, &mut untouched);
        assert_eq!(untouched, pose);
        // A simulated body sagging 1 cm below the reference lifts the sole 1 cm more.
        let mut sagging_pos = pos;
        for p in &mut sagging_pos {
            p.y -= 0.01;
        }
        let sagging = Frame {
            pos: &sagging_pos,
            rot: &rot,
        };
        let mut higher = pose;
        balanced_targets(0.0, clearance, &sagging, &reference, &sliding, &mut higher);
        let left_raised = left_sole(root, &higher);
        assert!(
            (left_raised - clearance - 0.01).abs() < 0.002,
            "the sliding sole rose to {left_raised} m"
        );
        // No clearance, no lift.
        let mut untouched = pose;
        balanced_targets(0.0, 0.0, &sim, &reference, &sliding, &mut untouched);
        assert_eq!(untouched, pose);
    }
}
