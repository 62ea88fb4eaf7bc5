//! The SMPL-22 skeleton every motion inside the tool lives on.

use glam::Vec3;
use std::sync::LazyLock;

/// Number of joints in the SMPL-22 body (no hands).
pub const JOINTS: usize = 22;

/// Joint indices in SMPL order, for readable code elsewhere.
pub mod joint {
    pub const PELVIS: usize = 0;
    pub const L_HIP: usize = 1;
    pub const R_HIP: usize = 2;
    pub const SPINE1: usize = 3;
    pub const L_KNEE: usize = 4;
    pub const R_KNEE: usize = 5;
    pub const SPINE2: usize = 6;
    pub const L_ANKLE: usize = 7;
    pub const R_ANKLE: usize = 8;
    pub const SPINE3: usize = 9;
    pub const L_FOOT: usize = 10;
    pub const R_FOOT: usize = 11;
    pub const NECK: usize = 12;
    pub const L_COLLAR: usize = 13;
    pub const R_COLLAR: usize = 14;
    pub const HEAD: usize = 15;
    pub const L_SHOULDER: usize = 16;
    pub const R_SHOULDER: usize = 17;
    pub const L_ELBOW: usize = 18;
    pub const R_ELBOW: usize = 19;
    pub const L_WRIST: usize = 20;
    pub const R_WRIST: usize = 21;
}

/// The joints that touch the floor: ankles and feet (PhysDiff's foot joints).
pub const FOOT_JOINTS: [usize; 4] = [joint::L_ANKLE, joint::R_ANKLE, joint::L_FOOT, joint::R_FOOT];

pub const NAMES: [&str; JOINTS] = [
    "pelvis",
    "l_hip",
    "r_hip",
    "spine1",
    "l_knee",
    "r_knee",
    "spine2",
    "l_ankle",
    "r_ankle",
    "spine3",
    "l_foot",
    "r_foot",
    "neck",
    "l_collar",
    "r_collar",
    "head",
    "l_shoulder",
    "r_shoulder",
    "l_elbow",
    "r_elbow",
    "l_wrist",
    "r_wrist",
];

/// Parent of each joint; the pelvis (root) has none.
pub const PARENTS: [Option<usize>; JOINTS] = [
    None,
    Some(0),
    Some(0),
    Some(0),
    Some(1),
    Some(2),
    Some(3),
    Some(4),
    Some(5),
    Some(6),
    Some(7),
    Some(8),
    Some(9),
    Some(9),
    Some(9),
    Some(12),
    Some(13),
    Some(14),
    Some(16),
    Some(17),
    Some(18),
    Some(19),
];

/// The joint on the other side of the body (itself for the spine, neck and head).
pub const MIRROR: [usize; JOINTS] = [
    0, 2, 1, 3, 5, 4, 6, 8, 7, 9, 11, 10, 12, 14, 13, 15, 17, 16, 19, 18, 21, 20,
];

/// Rest-pose joint positions of a 1.7 m neutral adult in a T-pose, metres, Y-up,
/// facing +Z, the body's left on +X. They follow the SMPL neutral mean shape,
/// made left/right symmetric, with the pelvis at the origin.
const REST_POSITIONS: [[f32; 3]; JOINTS] = [
    [0.0, 0.0, 0.0],         // pelvis
    [0.069, -0.091, -0.007], // l_hip
    [-0.069, -0.091, -0.007],
    [0.0, 0.119, -0.025],    // spine1
    [0.105, -0.474, -0.011], // l_knee
    [-0.105, -0.474, -0.011],
    [0.0, 0.257, -0.002],    // spine2
    [0.090, -0.870, -0.055], // l_ankle
    [-0.090, -0.870, -0.055],
    [0.0, 0.312, 0.001],    // spine3
    [0.119, -0.927, 0.070], // l_foot
    [-0.119, -0.927, 0.070],
    [0.0, 0.528, -0.025],   // neck
    [0.078, 0.442, -0.013], // l_collar
    [-0.078, 0.442, -0.013],
    [0.0, 0.607, 0.024],    // head
    [0.170, 0.467, -0.020], // l_shoulder
    [-0.170, 0.467, -0.020],
    [0.419, 0.454, -0.041], // l_elbow
    [-0.419, 0.454, -0.041],
    [0.670, 0.463, -0.042], // l_wrist
    [-0.670, 0.463, -0.042],
];

/// Joint names, parents and rest offsets (each joint relative to its parent, in
/// the parent's rest frame; rest rotations are the identity, so the rest pose
/// is a T-pose).
#[derive(Debug, Clone, PartialEq)]
pub struct Skeleton {
    pub offsets: [Vec3; JOINTS],
}

static SMPL22: LazyLock<Skeleton> = LazyLock::new(|| {
    let mut offsets = [Vec3::ZERO; JOINTS];
    for j in 0..JOINTS {
        let here = Vec3::from(REST_POSITIONS[j]);
        offsets[j] = match PARENTS[j] {
            Some(p) => here - Vec3::from(REST_POSITIONS[p]),
            None => here,
        };
    }
    Skeleton { offsets }
});

impl Skeleton {
    /// The tool's own body: SMPL-22 proportions for a 1.7 m adult.
    pub fn smpl22() -> &'static Skeleton {
        &SMPL22
    }

    pub fn names(&self) -> &'static [&'static str; JOINTS] {
        &NAMES
    }

    pub fn parent(&self, joint: usize) -> Option<usize> {
        PARENTS[joint]
    }

    /// Rest-pose world positions with the pelvis at the origin.
    pub fn rest_positions(&self) -> [Vec3; JOINTS] {
        let mut out = [Vec3::ZERO; JOINTS];
        for j in 0..JOINTS {
            out[j] = match PARENTS[j] {
                Some(p) => out[p] + self.offsets[j],
                None => self.offsets[j],
            };
        }
        out
    }

    /// Height of the pelvis above the floor when standing in the rest pose
    /// (the floor is where the lowest joint, a foot, rests).
    pub fn standing_pelvis_height(&self) -> f32 {
        let rest = self.rest_positions();
        -rest.iter().map(|p| p.y).fold(f32::INFINITY, f32::min)
    }

    /// Height above the floor of every joint when standing in the rest pose:
    /// where a foot joint is when that foot stands flat.
    pub fn sole_heights(&self) -> [f32; JOINTS] {
        let rest = self.rest_positions();
        let floor = rest.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
        rest.map(|p| p.y - floor)
    }

    /// Length of the bone from a joint's parent to the joint.
    pub fn bone_length(&self, joint: usize) -> f32 {
        self.offsets[joint].length()
    }

    /// Children of a joint, in index order.
    pub fn children(&self, joint: usize) -> impl Iterator<Item = usize> {
        (0..JOINTS).filter(move |&c| PARENTS[c] == Some(joint))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parents_match_design_order() {
        let expected: [i32; JOINTS] = [
            -1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19,
        ];
        for j in 0..JOINTS {
            assert_eq!(
                PARENTS[j].map_or(-1, |p| p as i32),
                expected[j],
                "joint {j}"
            );
            if let Some(p) = PARENTS[j] {
                assert!(p < j, "parents come before children");
            }
        }
    }

    #[test]
    fn rest_pose_is_a_standing_adult() {
        let skel = Skeleton::smpl22();
        let rest = skel.rest_positions();
        let floor = rest.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
        // The head joint sits about 10 cm below the top of the skull.
        let height = rest[joint::HEAD].y - floor + 0.10;
        assert!((1.6..1.8).contains(&height), "height {height}");
        assert!(rest[joint::L_HIP].x > 0.0, "left is +X when facing +Z");
        assert!(
            rest[joint::L_FOOT].z > rest[joint::L_ANKLE].z,
            "toes point +Z"
        );
        for j in 0..JOINTS {
            let m = MIRROR[j];
            assert_eq!(MIRROR[m], j);
            let (a, b) = (rest[j], rest[m]);
            assert!(
                (a.x + b.x).abs() < 1e-6 && (a.y - b.y).abs() < 1e-6,
                "{j} symmetric"
            );
        }
    }
}
