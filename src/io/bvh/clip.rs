//! A BVH file's skeleton and channel values as the file describes them.

use glam::{Quat, Vec3};

/// A BVH file could not be read or parsed.
#[derive(Debug, thiserror::Error)]
pub enum BvhError {
    #[error("cannot read {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("{file}:{line}: {message}")]
    Syntax {
        file: String,
        line: usize,
        message: String,
    },
}

/// One channel of a BVH joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    Position(usize),
    Rotation(usize),
}

/// A joint of a source rig as the file describes it.
#[derive(Debug, Clone, PartialEq)]
pub struct BvhJoint {
    pub name: String,
    pub parent: Option<usize>,
    /// Offset from the parent in the file's units and the parent's frame.
    pub offset: Vec3,
    pub channels: Vec<Channel>,
    /// Index of this joint's first channel in a frame's values.
    pub first_channel: usize,
    /// Offset of the End Site, when the joint has one.
    pub end_site: Option<Vec3>,
    /// Whether this joint's position channels add to its offset rather than
    /// replace it. Files differ; see [`super::detect_position_semantics`].
    pub adds_offset: bool,
}

/// A parsed BVH file on its own rig, before retargeting.
#[derive(Debug, Clone, PartialEq)]
pub struct BvhClip {
    pub joints: Vec<BvhJoint>,
    pub frame_time: f32,
    /// Channel values per frame, `channels()` numbers each, degrees for rotations.
    pub frames: Vec<Vec<f32>>,
}

impl BvhClip {
    pub fn channels(&self) -> usize {
        self.joints.iter().map(|j| j.channels.len()).sum()
    }

    /// Frames per second; a frame time written with few digits (0.0333333)
    /// is read as the whole rate it stands for.
    pub fn fps(&self) -> f32 {
        let fps = 1.0 / self.frame_time;
        if (fps - fps.round()).abs() < 0.01 {
            fps.round()
        } else {
            fps
        }
    }

    pub fn find(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Local translation and rotation of every joint in one frame. Position
    /// channels replace the joint's offset (as Blender and MotionBuilder read them).
    pub fn local_transforms(&self, frame: usize) -> Vec<(Vec3, Quat)> {
        let values = &self.frames[frame];
        self.joints
            .iter()
            .map(|j| {
                let mut t = j.offset;
                let mut r = Quat::IDENTITY;
                for (k, c) in j.channels.iter().enumerate() {
                    let v = values[j.first_channel + k];
                    match *c {
                        Channel::Position(axis) if j.adds_offset => t[axis] += v,
                        Channel::Position(axis) => t[axis] = v,
                        Channel::Rotation(axis) => r *= axis_rotation(axis, v.to_radians()),
                    }
                }
                (t, r)
            })
            .collect()
    }

    /// World positions and rotations of every joint in one frame, file units.
    pub fn world_transforms(&self, frame: usize) -> Vec<(Vec3, Quat)> {
        let local = self.local_transforms(frame);
        let mut world: Vec<(Vec3, Quat)> = Vec::with_capacity(local.len());
        for (j, joint) in self.joints.iter().enumerate() {
            let (t, r) = local[j];
            world.push(match joint.parent {
                None => (t, r),
                Some(p) => {
                    let (pt, pr) = world[p];
                    (pt + pr * t, pr * r)
                }
            });
        }
        world
    }

    /// World positions of every joint in the rest pose (all channels zero,
    /// offsets only), file units.
    pub fn rest_positions(&self) -> Vec<Vec3> {
        let mut out: Vec<Vec3> = Vec::with_capacity(self.joints.len());
        for joint in &self.joints {
            out.push(match joint.parent {
                None => joint.offset,
                Some(p) => out[p] + joint.offset,
            });
        }
        out
    }
}

fn axis_rotation(axis: usize, angle: f32) -> Quat {
    match axis {
        0 => Quat::from_rotation_x(angle),
        1 => Quat::from_rotation_y(angle),
        _ => Quat::from_rotation_z(angle),
    }
}
