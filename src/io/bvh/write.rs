//! The BVH writer: the tool's skeleton, under any of the export rigs' names
//! and rest poses, with the motion.

use crate::io::rig::{Armature, RestPose, Rig};
use crate::io::{IoError, LengthUnit, atomic::write_atomic};
use crate::motion::{JOINTS, Motion};
use glam::{DQuat, EulerRot, Vec3};
use std::fmt::Write as _;
use std::path::Path;

/// How to write a BVH file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BvhWriteOptions {
    pub units: LengthUnit,
    pub rig: Rig,
    pub rest: RestPose,
}

fn push_vec(out: &mut String, v: Vec3) {
    let _ = write!(out, "{:.6} {:.6} {:.6}", v.x, v.y, v.z);
}

/// The tool's hierarchy and the motion as BVH text: root with 6 channels,
/// every other joint 3 rotation channels (ZXY, degrees), offsets in
/// `opts.units`, joints named and posed at rest as `opts.rig` and `opts.rest` say.
pub fn to_bvh_string(motion: &Motion, opts: &BvhWriteOptions) -> String {
    let armature = Armature::new(opts.rig, opts.rest);
    let scale = opts.units.per_metre();
    let mut out = String::with_capacity(256 + motion.len() * 22 * 3 * 11);
    out.push_str("HIERARCHY\n");
    fn write_joint(out: &mut String, armature: &Armature, j: usize, depth: usize, scale: f32) {
        let skel = &armature.skeleton;
        let pad = "\t".repeat(depth);
        if j == 0 {
            let _ = writeln!(out, "ROOT {}", armature.names[j]);
        } else {
            let _ = writeln!(out, "{pad}JOINT {}", armature.names[j]);
        }
        let _ = write!(out, "{pad}{{\n{pad}\tOFFSET ");
        push_vec(
            out,
            if j == 0 {
                Vec3::ZERO
            } else {
                skel.offsets[j] * scale
            },
        );
        out.push('\n');
        if j == 0 {
            let _ = writeln!(
                out,
                "{pad}\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
            );
        } else {
            let _ = writeln!(out, "{pad}\tCHANNELS 3 Zrotation Xrotation Yrotation");
        }
        let mut children = skel.children(j).peekable();
        if children.peek().is_none() {
            // A leaf's End Site carries on along its bone, so the bone has a length
            // in tools that draw bones from head to tail.
            let tail = skel.offsets[j].normalize_or(Vec3::Y) * 0.1 * scale;
            let _ = write!(out, "{pad}\tEnd Site\n{pad}\t{{\n{pad}\t\tOFFSET ");
            push_vec(out, tail);
            let _ = write!(out, "\n{pad}\t}}\n");
        }
        for c in children {
            write_joint(out, armature, c, depth + 1, scale);
        }
        let _ = writeln!(out, "{pad}}}");
    }
    write_joint(&mut out, &armature, 0, 0, scale);
    let skel = &armature.skeleton;
    let _ = write!(
        out,
        "MOTION\nFrames: {}\nFrame Time: {:.8}\n",
        motion.len(),
        1.0 / motion.fps
    );
    // Channels follow the hierarchy's depth-first order, not the joint index.
    let mut order = Vec::with_capacity(JOINTS);
    let mut stack = vec![0];
    while let Some(j) = stack.pop() {
        order.push(j);
        let children: Vec<usize> = skel.children(j).collect();
        stack.extend(children.into_iter().rev());
    }
    for (root, pose) in motion.root.iter().zip(&motion.rotations) {
        push_vec(&mut out, *root * scale);
        let pose = armature.local_pose(pose);
        for q in order.iter().map(|&j| pose[j]) {
            // f64 keeps the angles exact near gimbal lock (x near +-90 degrees).
            let q = DQuat::from_xyzw(q.x.into(), q.y.into(), q.z.into(), q.w.into()).normalize();
            let (z, x, y) = q.to_euler(EulerRot::ZXY);
            let _ = write!(
                out,
                " {:.6} {:.6} {:.6}",
                z.to_degrees(),
                x.to_degrees(),
                y.to_degrees()
            );
        }
        out.push('\n');
    }
    out
}

/// Writes the motion as a BVH file (atomically).
pub fn write_bvh(path: &Path, motion: &Motion, opts: &BvhWriteOptions) -> Result<(), IoError> {
    write_atomic(path, to_bvh_string(motion, opts).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::bvh::parse_clip;
    use crate::motion::joint;
    use glam::Quat;

    #[test]
    fn a_renamed_rig_writes_only_its_names_and_the_same_joint_positions() {
        let mut m = Motion::standing(4);
        m.rotations[2][joint::L_SHOULDER] = Quat::from_rotation_z(-1.0);
        m.rotations[3][joint::R_KNEE] = Quat::from_rotation_x(0.7);
        let opts = BvhWriteOptions {
            units: LengthUnit::Cm,
            rig: Rig::Mixamo,
            rest: RestPose::TPose,
        };
        let clip = parse_clip(&to_bvh_string(&m, &opts), "mixamo.bvh").unwrap();
        assert!(clip.joints.iter().all(|j| j.name.starts_with("mixamorig:")));
        let names: Vec<&str> = clip.joints.iter().map(|j| j.name.as_str()).collect();
        let want = m.joints();
        for (f, joints) in want.iter().enumerate() {
            let world = clip.world_transforms(f);
            for (j, name) in Rig::Mixamo.joint_names().iter().enumerate() {
                let i = names.iter().position(|n| n == name).unwrap();
                let gap = (world[i].0 / 100.0 - joints[j]).length();
                assert!(gap < 1e-4, "frame {f} {name}: {gap} m");
            }
        }
    }
}
