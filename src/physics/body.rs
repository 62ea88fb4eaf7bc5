//! The humanoid: a rigid body per SMPL-22 segment, sized and weighed like a
//! 70 kg adult, joined by motorised impulse joints whose targets stay within
//! anatomical limits, plus the kinematic anchor whose bounded spring is the
//! assist on the pelvis.
//!
//! Body j has its origin at joint j and the joint's world rotation, so the
//! relative rotation across the impulse joint to its parent is the motion's
//! local rotation of joint j, and body positions are joint positions. In the
//! light humanoid the toes, the collars, the neck and the wrists (6 % of the
//! mass) have no body of their own: they ride on their parent's, turned as
//! the motion turns them, and the segments below them hang from the carrier
//! at the place and turn those riding joints give them. Seven bodies fewer
//! take a third of the joint rows out of the solver, where the time goes.

use crate::motion::{JOINTS, Pose, Skeleton, global_transforms, joint};
use glam::{Quat, Vec3};
use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};

/// Body mass, kg.
pub(crate) const BODY_MASS: f32 = 70.0;

/// Share of the body mass in each joint's segment (Winter / de Leva fractions,
/// the trunk split over pelvis and three spine segments; sums to 1).
const MASS_FRACTION: [f32; JOINTS] = [
    0.142, // pelvis
    0.100, 0.100, // thighs
    0.100, // spine1 (abdomen)
    0.0465, 0.0465, // shanks
    0.100,  // spine2
    0.012, 0.012, // feet
    0.135, // spine3 (thorax)
    0.0025, 0.0025, // toes
    0.020,  // neck
    0.010, 0.010, // collars (shoulder girdle)
    0.061, // head
    0.028, 0.028, // upper arms
    0.016, 0.016, // forearms
    0.006, 0.006, // hands
];

/// Anatomical range of each joint's local rotation, per axis (x, y, z) of the
/// parent frame, radians, measured as 2 asin of the quaternion's imaginary part. Knees only flex (+x moves the shin back); elbows only
/// flex forward (-y on the left arm, +y on the right).
const LIMITS: [[[f32; 2]; 3]; JOINTS] = {
    const HIP: [[f32; 2]; 3] = [[-2.4, 0.7], [-0.9, 0.9], [-0.9, 0.9]];
    const KNEE: [[f32; 2]; 3] = [[0.0, 2.6], [-0.4, 0.4], [-0.25, 0.25]];
    const SPINE: [[f32; 2]; 3] = [[-0.9, 0.9], [-0.7, 0.7], [-0.6, 0.6]];
    const ANKLE: [[f32; 2]; 3] = [[-1.0, 1.0], [-0.6, 0.6], [-0.6, 0.6]];
    const TOE: [[f32; 2]; 3] = [[-0.9, 0.9], [-0.3, 0.3], [-0.3, 0.3]];
    const NECK: [[f32; 2]; 3] = [[-1.0, 1.0], [-1.2, 1.2], [-0.8, 0.8]];
    const COLLAR: [[f32; 2]; 3] = [[-0.6, 0.6], [-0.6, 0.6], [-0.6, 0.6]];
    const SHOULDER: [[f32; 2]; 3] = [[-3.0, 3.0], [-3.0, 3.0], [-3.0, 3.0]];
    const L_ELBOW: [[f32; 2]; 3] = [[-1.8, 1.8], [-2.7, 0.1], [-0.4, 0.4]];
    const R_ELBOW: [[f32; 2]; 3] = [[-1.8, 1.8], [-0.1, 2.7], [-0.4, 0.4]];
    const WRIST: [[f32; 2]; 3] = [[-1.4, 1.4], [-1.4, 1.4], [-1.4, 1.4]];
    const FREE: [[f32; 2]; 3] = [[-3.2, 3.2], [-3.2, 3.2], [-3.2, 3.2]];
    [
        FREE, HIP, HIP, SPINE, KNEE, KNEE, SPINE, ANKLE, ANKLE, SPINE, TOE, TOE, NECK, COLLAR,
        COLLAR, NECK, SHOULDER, SHOULDER, L_ELBOW, R_ELBOW, WRIST, WRIST,
    ]
};

/// The range of the head on the thorax in the light humanoid, where it
/// turns through the riding neck: the neck's and its own together.
const HEAD_ON_THORAX: [[f32; 2]; 3] = [[-2.0, 2.0], [-2.4, 2.4], [-1.6, 1.6]];

/// Which segments of the humanoid have a rigid body of their own (the
/// `[physics] humanoid` setting).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Humanoid {
    /// A body per SMPL-22 joint: 22 bodies.
    #[default]
    Full,
    /// The toes, the collars, the neck and the wrists ride on their
    /// parent's body: 15 bodies.
    Light,
}

impl Humanoid {
    /// The joint whose body carries each joint.
    pub(crate) fn carriers(self) -> Carriers {
        let mut carrier: [usize; JOINTS] = std::array::from_fn(|j| j);
        if self == Humanoid::Light {
            carrier[joint::L_FOOT] = joint::L_ANKLE;
            carrier[joint::R_FOOT] = joint::R_ANKLE;
            carrier[joint::NECK] = joint::SPINE3;
            carrier[joint::L_COLLAR] = joint::SPINE3;
            carrier[joint::R_COLLAR] = joint::SPINE3;
            carrier[joint::L_WRIST] = joint::L_ELBOW;
            carrier[joint::R_WRIST] = joint::R_ELBOW;
        }
        Carriers(carrier)
    }

    /// How many rigid bodies the humanoid has.
    pub fn bodies(self) -> usize {
        let carriers = self.carriers();
        (0..JOINTS).filter(|&j| carriers.has_body(j)).count()
    }
}

/// The joint whose body carries each joint: its own, or its parent's for a
/// joint that rides on it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Carriers([usize; JOINTS]);

impl Carriers {
    /// The joint whose body carries joint `j`.
    pub fn of(&self, j: usize) -> usize {
        self.0[j]
    }

    /// Whether joint `j` has a body of its own.
    pub fn has_body(&self, j: usize) -> bool {
        self.0[j] == j
    }

    /// Where the body of joint `j` hangs from its parent body, in that
    /// body's frame, and the rotation of joint `j` relative to that body,
    /// with the riding joint between them (if any) turned as `pose` turns
    /// it. `None` for the pelvis.
    pub fn attachment(&self, j: usize, pose: &Pose) -> Option<(Vec3, Quat)> {
        let skel = Skeleton::smpl22();
        let parent = skel.parent(j)?;
        let off = skel.offsets;
        Some(if self.has_body(parent) {
            (off[j], pose[j])
        } else {
            (off[parent] + pose[parent] * off[j], pose[parent] * pose[j])
        })
    }

    /// The anatomical range of joint `j` on its parent body, per axis.
    pub fn limits(&self, j: usize) -> [[f32; 2]; 3] {
        if j == joint::HEAD && !self.has_body(joint::NECK) {
            HEAD_ON_THORAX
        } else {
            LIMITS[j]
        }
    }
}

/// The joints of the two legs: in single stance one leg carries the whole
/// upper body, so their gains scale with that load too.
const LEG: [usize; 6] = [
    joint::L_HIP,
    joint::R_HIP,
    joint::L_KNEE,
    joint::R_KNEE,
    joint::L_ANKLE,
    joint::R_ANKLE,
];

/// Rotational inertia added to every segment about each axis, kg m^2 (the
/// "armature" of character simulators). The iterative solver cannot hold a
/// chain of 0.2 to 2 kg segments under 70 kg at these step rates: standing
/// still for 3 s, mean R went 0.25 -> 0.67 -> 0.82 -> 0.88 -> 0.94 with
/// 0, 0.02, 0.05, 0.1 and 0.3 added (4 substeps, 4 iterations). Motion stays
/// crisp because the joint motors are stiff; only impacts are softened.
const ARMATURE: f32 = 0.3;

/// Radius of the pelvis capsule between the hips, m: what a seat carries.
pub(crate) const PELVIS_RADIUS: f32 = 0.09;

const BODY_GROUP: Group = Group::GROUP_1;
const GROUND_GROUP: Group = Group::GROUP_2;

/// The handles of one built humanoid (identical for every state built by the
/// same code, and kept by every clone of the sets).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Handles {
    /// The body that carries each joint.
    pub bodies: [RigidBodyHandle; JOINTS],
    /// Which joint's body carries each joint.
    pub carriers: Carriers,
    /// The joint to the parent body, for every joint with a body but the
    /// pelvis.
    pub joints: [Option<ImpulseJointHandle>; JOINTS],
    /// The kinematic body that follows the reference root pose.
    pub anchor: RigidBodyHandle,
    /// The bounded spring from the anchor to the pelvis: the assist.
    pub assist: ImpulseJointHandle,
}

/// The bounds and gains of the assist spring.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Assist {
    /// Linear (stiffness N/m, damping N s/m) and largest force per axis, N.
    pub linear: (f32, f32, f32),
    /// Angular (stiffness N m/rad, damping N m s/rad) and largest torque per axis, N m.
    pub angular: (f32, f32, f32),
}

/// The built world, before any step.
pub(crate) struct Built {
    pub bodies: RigidBodySet,
    pub colliders: ColliderSet,
    pub joints: ImpulseJointSet,
    pub handles: Handles,
}

/// Mass below each joint (its segment and every descendant), plus the upper
/// body for leg joints.
pub(crate) fn carried_mass() -> [f32; JOINTS] {
    let skel = Skeleton::smpl22();
    let mut subtree = MASS_FRACTION.map(|f| f * BODY_MASS);
    for j in (1..JOINTS).rev() {
        if let Some(p) = skel.parent(j) {
            subtree[p] += subtree[j];
        }
    }
    let upper_body = BODY_MASS - subtree[joint::L_HIP] - subtree[joint::R_HIP];
    for j in LEG {
        subtree[j] += upper_body;
    }
    subtree
}

/// The segment's collision shape in the body frame (origin at the joint).
fn segment_shape(j: usize) -> ColliderBuilder {
    let off = Skeleton::smpl22().offsets;
    // Limb capsules stop short of the child joint, where the child's own
    // segment begins, so a straight leg's shank never reaches the floor.
    let limb = |child: usize, radius: f32| {
        ColliderBuilder::capsule_from_endpoints(Vec3::ZERO, off[child] * 0.9, radius)
    };
    match j {
        joint::PELVIS => ColliderBuilder::capsule_from_endpoints(
            off[joint::L_HIP],
            off[joint::R_HIP],
            PELVIS_RADIUS,
        ),
        joint::L_HIP | joint::R_HIP => limb(j + 3, 0.07),
        joint::L_KNEE | joint::R_KNEE => limb(j + 3, 0.05),
        joint::SPINE1 => limb(joint::SPINE2, 0.11),
        joint::SPINE2 => limb(joint::SPINE3, 0.11),
        joint::SPINE3 => limb(joint::NECK, 0.10),
        joint::NECK => limb(joint::HEAD, 0.05),
        joint::L_COLLAR | joint::R_COLLAR => limb(j + 3, 0.05),
        joint::L_SHOULDER | joint::R_SHOULDER => limb(j + 2, 0.045),
        joint::L_ELBOW | joint::R_ELBOW => limb(j + 2, 0.04),
        joint::L_ANKLE | joint::R_ANKLE => {
            // A flat sole from the heel to the toe joint, level with the floor
            // when standing at rest (the toe joint rests on y = 0). It ends at
            // the toe joint: real gait clears the floor by a centimetre or
            // two, and a sole reaching 6 cm further scraped, caught and
            // tripped every real walk (Bandai walk: fell at frame 52 of 195;
            // ending here it tracks all 195 at mean R 0.71).
            let (center, half) = sole_box(j);
            ColliderBuilder::cuboid(half.x, half.y, half.z).translation(center)
        }
        // The toes only carry mass (see `touches_ground`).
        joint::L_FOOT | joint::R_FOOT => {
            ColliderBuilder::cuboid(0.045, 0.015, 0.03).translation(Vec3::new(0.0, 0.015, 0.03))
        }
        joint::HEAD => ColliderBuilder::ball(0.1).translation(Vec3::new(0.0, 0.09, 0.02)),
        _ => {
            // The hands, reaching out along the arm.
            let side = off[j].x.signum();
            ColliderBuilder::ball(0.045).translation(Vec3::new(side * 0.08, 0.0, 0.0))
        }
    }
}

/// The sole of the foot on ankle joint `ankle`, in the ankle's frame: the
/// box's centre and half extents.
fn sole_box(ankle: usize) -> (Vec3, Vec3) {
    let toe = Skeleton::smpl22().offsets[ankle + 3];
    let heel_z = -0.06;
    let half = Vec3::new(0.045, 0.5 * -toe.y, 0.5 * (toe.z - heel_z));
    let center = Vec3::new(0.5 * toe.x, 0.5 * toe.y, heel_z + half.z);
    (center, half)
}

/// The four bottom corners of the sole of the foot on ankle joint `ankle`,
/// in the ankle's frame: whichever is lowest meets the floor first.
pub(crate) fn sole_corners(ankle: usize) -> [Vec3; 4] {
    let (c, h) = sole_box(ankle);
    [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)]
        .map(|(sx, sz)| Vec3::new(c.x + sx * h.x, c.y - h.y, c.z + sz * h.z))
}

/// Whether a segment's collider takes contacts. The toe segments weigh under
/// 200 g; pressed between the floor and a 70 kg body they make the solver
/// chatter, so the foot segment's sole alone meets the floor.
fn touches_ground(j: usize) -> bool {
    !matches!(j, joint::L_FOOT | joint::R_FOOT)
}

/// `shape` as something the body stands, sits or leans on, like the ground.
pub(crate) fn obstacle(shape: ColliderBuilder, friction: f32) -> ColliderBuilder {
    shape
        .friction(friction)
        .collision_groups(InteractionGroups::new(
            GROUND_GROUP,
            BODY_GROUP,
            InteractionTestMode::And,
        ))
}

/// Builds the ground and the humanoid standing at rest with its pelvis at
/// `root` in `pose`, the assist anchor on the pelvis.
///
pub(crate) fn build(
    friction: f32,
    gains: &[(f32, f32); JOINTS],
    assist: &Assist,
    carriers: Carriers,
    root: Vec3,
    pose: &Pose,
) -> Built {
    let skel = Skeleton::smpl22();
    let mut bodies = RigidBodySet::new();
    let mut colliders = ColliderSet::new();
    let mut joints = ImpulseJointSet::new();

    let ground = bodies.insert(RigidBodyBuilder::fixed());
    colliders.insert_with_parent(
        obstacle(
            ColliderBuilder::halfspace(rapier3d::na::Unit::new_unchecked(Vector::Y)),
            friction,
        ),
        ground,
        &mut bodies,
    );

    let (positions, rotations) = global_transforms(skel, root, pose);
    let mut body_handles = [RigidBodyHandle::invalid(); JOINTS];
    let mut joint_handles = [None; JOINTS];
    for j in (0..JOINTS).filter(|&j| carriers.has_body(j)) {
        let body = RigidBodyBuilder::dynamic()
            .pose(Pose3::from_parts(positions[j], rotations[j]))
            .additional_mass_properties(MassProperties::new(Vec3::ZERO, 0.0, Vec3::splat(ARMATURE)))
            .can_sleep(false);
        let h = bodies.insert(body);
        // The body's own segment, and those of the joints riding on it where
        // they lie at rest (they weigh too little for their turn to matter).
        for k in (0..JOINTS).filter(|&k| carriers.of(k) == j) {
            let mut segment = segment_shape(k);
            if k != j {
                segment.position.translation += skel.offsets[k];
            }
            colliders.insert_with_parent(
                segment
                    .mass(MASS_FRACTION[k] * BODY_MASS)
                    .friction(friction)
                    // Self-contacts off: the joint limits keep limbs apart,
                    // and body-body pairs would only cost time.
                    .collision_groups(if touches_ground(k) {
                        InteractionGroups::new(BODY_GROUP, GROUND_GROUP, InteractionTestMode::And)
                    } else {
                        InteractionGroups::none()
                    }),
                h,
                &mut bodies,
            );
        }
        body_handles[j] = h;
        if let (Some(p), Some((anchor, _))) = (skel.parent(j), carriers.attachment(j, pose)) {
            let mut data = SphericalJointBuilder::new()
                .local_anchor1(anchor)
                .local_anchor2(Vector::ZERO)
                .contacts_enabled(false)
                .build();
            // Motors on the free axes, not a soft lock of all three with the
            // target carried by the joint frame: the lock tracked worse (fixed
            // walk mean R 0.595 against 0.622 at 4 x 8; at 1 x 32 the walk
            // 0.790 against 0.718 but the Bandai clips 0.618 against 0.644)
            // for 9% more instructions, and rapier 0.36 batches joints in
            // SIMD only in colours of 64 or more, which one body never has.
            let (kp, kd) = gains[j];
            for axis in ANGULAR {
                data.set_motor_model(axis, MotorModel::ForceBased)
                    .set_motor(axis, 0.0, 0.0, kp, kd);
            }
            joint_handles[j] = Some(joints.insert(body_handles[carriers.of(p)], h, data, true));
        }
    }
    for j in (0..JOINTS).filter(|&j| !carriers.has_body(j)) {
        body_handles[j] = body_handles[carriers.of(j)];
    }

    let pelvis = body_handles[joint::PELVIS];
    let anchor = bodies.insert(RigidBodyBuilder::kinematic_position_based().pose(
        Pose3::from_parts(positions[joint::PELVIS], rotations[joint::PELVIS]),
    ));
    let mut spring = GenericJointBuilder::new(JointAxesMask::empty())
        .contacts_enabled(false)
        .build();
    for (axes, (kp, kd, max)) in [(LINEAR, assist.linear), (ANGULAR, assist.angular)] {
        for axis in axes {
            spring
                .set_motor_model(axis, MotorModel::ForceBased)
                .set_motor(axis, 0.0, 0.0, kp, kd)
                .set_motor_max_force(axis, max);
        }
    }
    let assist = joints.insert(anchor, pelvis, spring, true);

    Built {
        bodies,
        colliders,
        joints,
        handles: Handles {
            bodies: body_handles,
            carriers,
            joints: joint_handles,
            anchor,
            assist,
        },
    }
}

pub(crate) const LINEAR: [JointAxis; 3] = [JointAxis::LinX, JointAxis::LinY, JointAxis::LinZ];
pub(crate) const ANGULAR: [JointAxis; 3] = [JointAxis::AngX, JointAxis::AngY, JointAxis::AngZ];

/// Points joint `j`'s motors at the local rotation `target` turning at
/// `angvel` (parent frame), within the joint's anatomical range: a target
/// beyond it (a knee bent backwards) is held at the limit. `current` is the
/// joint's present local rotation.
pub(crate) fn drive_joint(
    joint: &mut GenericJoint,
    limits: [[f32; 2]; 3],
    target: Quat,
    current: Quat,
    angvel: Vec3,
    (kp, kd): (f32, f32),
) {
    let mut angles = angles_within(limits, target);
    // The motors measure each axis as 2 asin of the rotation's imaginary part
    // taken with w >= 0, which flips sign when a rotation passes half a turn
    // (arms swung overhead). Across that seam the target and the body read
    // far apart though they are close, and the motors drove the arm the long
    // way round and whipped the whole body over (raise_arms_energetic fell).
    // There the target is set the short way from where the joint is.
    let now = limit_angles(current);
    let apart = (0..3)
        .map(|k| (angles[k] - now[k]).abs())
        .fold(0.0, f32::max);
    if apart > current.angle_between(target) + SEAM_SLACK {
        let step = rotation_vector(target * current.inverse());
        angles = std::array::from_fn(|k| now[k] + step[k]);
    }
    for (k, axis) in ANGULAR.into_iter().enumerate() {
        joint.set_motor(axis, angles[k], angvel[k], kp, kd);
    }
}

/// How much farther apart the per-axis angles may read than the rotations
/// really are before the target counts as across the half-turn seam, rad
/// (clamping at a limit alone moves a target less than this).
const SEAM_SLACK: f32 = 1.0;

/// The rotation as axis times angle (the shortest way round).
pub(crate) fn rotation_vector(q: Quat) -> Vec3 {
    let q = if q.w < 0.0 { -q } else { q };
    let (axis, angle) = q.to_axis_angle();
    if angle.is_finite() && axis.is_finite() {
        axis * angle
    } else {
        Vec3::ZERO
    }
}

/// The local rotation `q` of riding joint `j` held within its anatomical
/// range, as a motor would hold it.
pub(crate) fn within_limits(j: usize, q: Quat) -> Quat {
    let [x, y, z] = angles_within(LIMITS[j], q).map(|a| (0.5 * a).sin());
    let w = (1.0 - x * x - y * y - z * z).max(0.0).sqrt();
    Quat::from_xyzw(x, y, z, w).normalize()
}

/// The angles of `local` about each parent axis, each held within `limits`.
fn angles_within(limits: [[f32; 2]; 3], local: Quat) -> [f32; 3] {
    let mut angles = limit_angles(local);
    for (angle, [lo, hi]) in angles.iter_mut().zip(limits) {
        *angle = angle.clamp(lo, hi);
    }
    angles
}

/// A local rotation's angle about each parent axis, as `LIMITS` measures
/// them: 2 asin of the quaternion's imaginary part.
fn limit_angles(local: Quat) -> [f32; 3] {
    let q = if local.w < 0.0 { -local } else { local };
    [q.x, q.y, q.z].map(|c| 2.0 * c.clamp(-1.0, 1.0).asin())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masses_sum_to_the_body() {
        let total: f32 = MASS_FRACTION.iter().sum();
        assert!((total - 1.0).abs() < 1e-4, "{total}");
        let carried = carried_mass();
        assert!((carried[joint::PELVIS] - BODY_MASS).abs() < 1e-3);
        assert!(carried[joint::L_HIP] > carried[joint::L_SHOULDER] * 10.0);
    }

    #[test]
    fn riding_joints_hang_their_children_where_the_pose_puts_them() {
        assert_eq!(Humanoid::Full.bodies(), JOINTS);
        assert_eq!(Humanoid::Light.bodies(), 15);
        let light = Humanoid::Light.carriers();
        let skel = Skeleton::smpl22();
        let mut pose = [Quat::IDENTITY; JOINTS];
        pose[joint::L_COLLAR] = Quat::from_rotation_z(0.3);
        pose[joint::L_SHOULDER] = Quat::from_rotation_x(0.5);
        let (pos, rot) = global_transforms(skel, Vec3::ZERO, &pose);
        let (anchor, relative) = light.attachment(joint::L_SHOULDER, &pose).unwrap();
        let thorax = (pos[joint::SPINE3], rot[joint::SPINE3]);
        assert!((thorax.0 + thorax.1 * anchor).distance(pos[joint::L_SHOULDER]) < 1e-5);
        assert!((thorax.1 * relative).angle_between(rot[joint::L_SHOULDER]) < 1e-4);
        // A joint whose parent has a body hangs at its offset.
        assert_eq!(
            light.attachment(joint::L_ELBOW, &pose),
            Some((skel.offsets[joint::L_ELBOW], pose[joint::L_ELBOW]))
        );
        // In the full humanoid every joint hangs at its offset, and the head
        // keeps the neck's range.
        let full = Humanoid::Full.carriers();
        assert_eq!(
            full.attachment(joint::L_SHOULDER, &pose),
            Some((skel.offsets[joint::L_SHOULDER], pose[joint::L_SHOULDER]))
        );
        assert_eq!(full.limits(joint::HEAD), LIMITS[joint::NECK]);
        assert_eq!(light.limits(joint::HEAD), HEAD_ON_THORAX);
        // A riding collar turned past its range is held at the limit.
        let held = within_limits(joint::L_COLLAR, Quat::from_rotation_z(1.0));
        assert!((limit_angles(held)[2] - 0.6).abs() < 1e-4, "{held}");
        let inside = Quat::from_rotation_y(0.2);
        assert!(within_limits(joint::L_COLLAR, inside).angle_between(inside) < 1e-4);
    }

    #[test]
    fn limit_angles_recover_single_axis_rotations() {
        let a = limit_angles(Quat::from_rotation_x(0.7));
        assert!((a[0] - 0.7).abs() < 1e-5 && a[1].abs() < 1e-6 && a[2].abs() < 1e-6);
        let b = limit_angles(-Quat::from_rotation_z(-1.2));
        assert!((b[2] + 1.2).abs() < 1e-5, "{b:?}");
    }
}
