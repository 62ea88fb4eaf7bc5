//! The skeleton an export is written on: the joint names a retargeter expects
//! (SMPL, Mixamo, the UE5 mannequin) and the rest pose (SMPL's own, or a
//! T-pose). Renaming or re-posing the rest leaves the world joint positions of
//! every frame as they are.

use crate::motion::skeleton::{NAMES, PARENTS};
use crate::motion::{JOINTS, Pose, Skeleton, joint};
use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

/// The joint names written into exports.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Rig {
    /// SMPL-22 names: `pelvis`, `l_hip`, ...
    #[default]
    Smpl,
    /// Mixamo's: `mixamorig:Hips`, `mixamorig:LeftUpLeg`, ...
    Mixamo,
    /// The UE5 mannequin's: `pelvis`, `thigh_l`, `spine_01`, ...
    Ue5,
}

const MIXAMO: [&str; JOINTS] = [
    "mixamorig:Hips",
    "mixamorig:LeftUpLeg",
    "mixamorig:RightUpLeg",
    "mixamorig:Spine",
    "mixamorig:LeftLeg",
    "mixamorig:RightLeg",
    "mixamorig:Spine1",
    "mixamorig:LeftFoot",
    "mixamorig:RightFoot",
    "mixamorig:Spine2",
    "mixamorig:LeftToeBase",
    "mixamorig:RightToeBase",
    "mixamorig:Neck",
    "mixamorig:LeftShoulder",
    "mixamorig:RightShoulder",
    "mixamorig:Head",
    "mixamorig:LeftArm",
    "mixamorig:RightArm",
    "mixamorig:LeftForeArm",
    "mixamorig:RightForeArm",
    "mixamorig:LeftHand",
    "mixamorig:RightHand",
];

const UE5: [&str; JOINTS] = [
    "pelvis",
    "thigh_l",
    "thigh_r",
    "spine_01",
    "calf_l",
    "calf_r",
    "spine_02",
    "foot_l",
    "foot_r",
    "spine_03",
    "ball_l",
    "ball_r",
    "neck_01",
    "clavicle_l",
    "clavicle_r",
    "head",
    "upperarm_l",
    "upperarm_r",
    "lowerarm_l",
    "lowerarm_r",
    "hand_l",
    "hand_r",
];

impl Rig {
    pub const ALL: [Rig; 3] = [Rig::Smpl, Rig::Mixamo, Rig::Ue5];

    pub fn name(self) -> &'static str {
        match self {
            Rig::Smpl => "smpl",
            Rig::Mixamo => "mixamo",
            Rig::Ue5 => "ue5",
        }
    }

    /// Joint names in SMPL-22 order.
    pub fn joint_names(self) -> &'static [&'static str; JOINTS] {
        match self {
            Rig::Smpl => &NAMES,
            Rig::Mixamo => &MIXAMO,
            Rig::Ue5 => &UE5,
        }
    }
}

impl std::str::FromStr for Rig {
    type Err = String;
    fn from_str(s: &str) -> Result<Rig, String> {
        Rig::ALL
            .into_iter()
            .find(|r| r.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| format!("unknown rig `{s}`; the rigs are smpl, mixamo and ue5"))
    }
}

/// The rest pose written into exports.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum RestPose {
    /// SMPL's mean-shape rest: arms a little below level, legs a little apart.
    #[default]
    #[serde(rename = "smpl")]
    Smpl,
    /// Arms straight out along the body's left-right axis, legs straight down.
    #[serde(rename = "t-pose")]
    TPose,
}

impl std::str::FromStr for RestPose {
    type Err = String;
    fn from_str(s: &str) -> Result<RestPose, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "smpl" => Ok(RestPose::Smpl),
            "t-pose" | "tpose" => Ok(RestPose::TPose),
            _ => Err(format!(
                "unknown rest pose `{s}`; the rest poses are smpl and t-pose"
            )),
        }
    }
}

/// The skeleton of an export: names, rest offsets, and for each joint the
/// constant turn `bind` from its rest frame here to the tool's
/// (world rotation here = world rotation in the tool * bind).
#[derive(Debug, Clone, PartialEq)]
pub struct Armature {
    pub names: &'static [&'static str; JOINTS],
    pub skeleton: Skeleton,
    bind: [Quat; JOINTS],
}

impl Armature {
    pub fn new(rig: Rig, rest: RestPose) -> Armature {
        let tool = Skeleton::smpl22();
        let mut skeleton = tool.clone();
        let mut bind = [Quat::IDENTITY; JOINTS];
        if rest == RestPose::TPose {
            // A bone's new direction, for the bones a T-pose straightens.
            let straight = |child: usize| -> Option<Vec3> {
                let side = if tool.offsets[child].x >= 0.0 {
                    1.0
                } else {
                    -1.0
                };
                match child {
                    joint::L_SHOULDER
                    | joint::R_SHOULDER
                    | joint::L_ELBOW
                    | joint::R_ELBOW
                    | joint::L_WRIST
                    | joint::R_WRIST => Some(Vec3::X * side),
                    joint::L_KNEE | joint::R_KNEE | joint::L_ANKLE | joint::R_ANKLE => {
                        Some(-Vec3::Y)
                    }
                    _ => None,
                }
            };
            for j in 0..JOINTS {
                let children: Vec<usize> = tool.children(j).collect();
                bind[j] = match children[..] {
                    [child] => match straight(child) {
                        Some(dir) => {
                            let old = tool.offsets[child];
                            skeleton.offsets[child] = dir * old.length();
                            Quat::from_rotation_arc(dir, old.normalize())
                        }
                        None => Quat::IDENTITY,
                    },
                    // A leaf carries on as its parent's bone does.
                    [] => PARENTS[j].map_or(Quat::IDENTITY, |p| bind[p]),
                    // Joints whose children spread keep their offsets.
                    _ => Quat::IDENTITY,
                };
            }
        }
        Armature {
            names: rig.joint_names(),
            skeleton,
            bind,
        }
    }

    /// A pose of the tool's skeleton as local rotations of this armature.
    pub fn local_pose(&self, pose: &Pose) -> Pose {
        let mut out = *pose;
        for (j, q) in out.iter_mut().enumerate() {
            let parent = PARENTS[j].map_or(Quat::IDENTITY, |p| self.bind[p]);
            *q = (parent.inverse() * pose[j] * self.bind[j]).normalize();
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::{Motion, forward_kinematics};

    #[test]
    fn a_t_pose_rest_keeps_every_joint_where_it_was() {
        let mut m = Motion::standing(3);
        m.rotations[1][joint::L_SHOULDER] = Quat::from_rotation_z(-1.1);
        m.rotations[1][joint::R_KNEE] = Quat::from_rotation_x(0.8);
        m.rotations[2][0] = Quat::from_rotation_y(0.7);
        m.rotations[2][joint::L_ELBOW] = Quat::from_rotation_y(0.5);
        let arm = Armature::new(Rig::Ue5, RestPose::TPose);
        let rest = arm.skeleton.rest_positions();
        assert!((rest[joint::L_WRIST].y - rest[joint::L_SHOULDER].y).abs() < 1e-6);
        assert!((rest[joint::R_ANKLE].x - rest[joint::R_HIP].x).abs() < 1e-6);
        for f in 0..m.len() {
            let want = m.frame_joints(f);
            let got =
                forward_kinematics(&arm.skeleton, m.root[f], &arm.local_pose(&m.rotations[f]));
            for j in 0..JOINTS {
                assert!((want[j] - got[j]).length() < 1e-5, "frame {f} joint {j}");
            }
        }
    }

    #[test]
    fn rig_names_parse_and_a_wrong_one_lists_the_rigs() {
        assert_eq!("Mixamo".parse::<Rig>(), Ok(Rig::Mixamo));
        let err = "maya".parse::<Rig>().unwrap_err();
        assert!(
            err.contains("`maya`") && err.contains("smpl, mixamo and ue5"),
            "{err}"
        );
        assert_eq!("t-pose".parse::<RestPose>(), Ok(RestPose::TPose));
    }
}
