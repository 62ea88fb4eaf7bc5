//! BVH in and out. The reader takes files from the wild (any rotation order,
//! 3- or 6-channel joints, End Sites, CRLF, tabs, any units and frame rate) and
//! retargets them onto SMPL-22; the writer emits the SMPL-22 hierarchy.

use super::retarget::{self, RetargetError};
use super::{IoError, LengthUnit, atomic::write_atomic};
use crate::motion::{JOINTS, Motion, Skeleton, skeleton::NAMES};
use glam::{DQuat, EulerRot, Quat, Vec3};
use std::fmt::Write as _;
use std::path::Path;

/// How to read a BVH file.
#[derive(Debug, Clone, PartialEq)]
pub struct BvhReadOptions {
    /// The file's length unit; `None` detects it from the skeleton's height.
    pub units: Option<LengthUnit>,
    /// Drop a leading T-pose frame (iClone and some Mixamo exports start with one).
    pub drop_tpose_frame: bool,
}

impl Default for BvhReadOptions {
    fn default() -> Self {
        BvhReadOptions {
            units: None,
            drop_tpose_frame: true,
        }
    }
}

/// How to write a BVH file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BvhWriteOptions {
    pub units: LengthUnit,
}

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
    #[error("{file}: {source}")]
    Retarget { file: String, source: RetargetError },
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
    /// replace it. Files differ; see [`detect_position_semantics`].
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

/// Reads a BVH file and retargets it onto SMPL-22, at the file's own frame rate.
pub fn read_bvh(path: &Path, opts: &BvhReadOptions) -> Result<Motion, BvhError> {
    let text = std::fs::read(path).map_err(|source| BvhError::Read {
        path: path.display().to_string(),
        source,
    })?;
    parse_bvh(
        &String::from_utf8_lossy(&text),
        &path.display().to_string(),
        opts,
    )
}

/// Parses BVH text (`source_name` names it in errors) and retargets it onto SMPL-22.
pub fn parse_bvh(text: &str, source_name: &str, opts: &BvhReadOptions) -> Result<Motion, BvhError> {
    let clip = parse_clip(text, source_name)?;
    retarget::to_smpl22(&clip, opts).map_err(|source| BvhError::Retarget {
        file: source_name.to_string(),
        source,
    })
}

/// Whitespace-separated words with the line each is on (1-based).
struct Words<'a> {
    file: &'a str,
    lines: std::iter::Peekable<std::iter::Enumerate<std::str::Lines<'a>>>,
    current: std::vec::IntoIter<&'a str>,
    line: usize,
}

impl<'a> Words<'a> {
    fn new(text: &'a str, file: &'a str) -> Self {
        Words {
            file,
            lines: text.lines().enumerate().peekable(),
            current: Vec::new().into_iter(),
            line: 0,
        }
    }

    fn error(&self, message: impl Into<String>) -> BvhError {
        BvhError::Syntax {
            file: self.file.to_string(),
            line: self.line.max(1),
            message: message.into(),
        }
    }

    fn next(&mut self) -> Option<&'a str> {
        loop {
            if let Some(w) = self.current.next() {
                return Some(w);
            }
            let (i, line) = self.lines.next()?;
            self.line = i + 1;
            self.current = line.split_whitespace().collect::<Vec<_>>().into_iter();
        }
    }

    fn expect_word(&mut self, what: &str) -> Result<&'a str, BvhError> {
        self.next()
            .ok_or_else(|| self.error(format!("file ends where {what} was expected")))
    }

    fn expect(&mut self, keyword: &str) -> Result<(), BvhError> {
        let w = self.expect_word(keyword)?;
        if w.eq_ignore_ascii_case(keyword) {
            Ok(())
        } else {
            Err(self.error(format!("expected `{keyword}`, found `{w}`")))
        }
    }

    fn number(&mut self, what: &str) -> Result<f32, BvhError> {
        let w = self.expect_word(what)?;
        parse_number(w).ok_or_else(|| self.error(format!("{what}: `{w}` is not a number")))
    }

    fn vec3(&mut self, what: &str) -> Result<Vec3, BvhError> {
        Ok(Vec3::new(
            self.number(what)?,
            self.number(what)?,
            self.number(what)?,
        ))
    }
}

fn parse_number(w: &str) -> Option<f32> {
    w.parse::<f32>().ok().filter(|v| v.is_finite())
}

fn parse_channel(w: &str) -> Option<Channel> {
    let lower = w.to_ascii_lowercase();
    let axis = match lower.as_bytes().first()? {
        b'x' => 0,
        b'y' => 1,
        b'z' => 2,
        _ => return None,
    };
    match &lower[1..] {
        "position" => Some(Channel::Position(axis)),
        "rotation" => Some(Channel::Rotation(axis)),
        _ => None,
    }
}

/// Parses BVH text into its own rig and channel values (no retargeting).
pub fn parse_clip(text: &str, source_name: &str) -> Result<BvhClip, BvhError> {
    let mut w = Words::new(text, source_name);
    w.expect("HIERARCHY")?;
    let mut joints: Vec<BvhJoint> = Vec::new();
    // Joints whose `{` is open; `None` marks an End Site block.
    let mut open: Vec<Option<usize>> = Vec::new();
    let mut channel_count = 0;
    loop {
        let word = w.expect_word("a joint or MOTION")?;
        match word.to_ascii_uppercase().as_str() {
            "ROOT" | "JOINT" => {
                let is_root = word.eq_ignore_ascii_case("ROOT");
                if is_root != open.is_empty() {
                    return Err(w.error(if is_root {
                        "ROOT inside another joint".to_string()
                    } else {
                        "JOINT outside the ROOT's braces".to_string()
                    }));
                }
                if joints.iter().any(|j| j.parent.is_none()) && is_root {
                    return Err(w.error("a second ROOT; only one skeleton per file is read"));
                }
                let name = w.expect_word("a joint name")?.to_string();
                let parent = match open.last() {
                    Some(Some(p)) => Some(*p),
                    Some(None) => return Err(w.error("a JOINT inside an End Site")),
                    None => None,
                };
                w.expect("{")?;
                w.expect("OFFSET")?;
                let offset = w.vec3("OFFSET")?;
                w.expect("CHANNELS")?;
                let n = w.number("the channel count")?;
                if !(n == 0.0 || n == 3.0 || n == 6.0) {
                    return Err(
                        w.error(format!("joint {name} has {n} channels; 0, 3 or 6 expected"))
                    );
                }
                let mut channels = Vec::with_capacity(n as usize);
                for _ in 0..n as usize {
                    let c = w.expect_word("a channel name")?;
                    channels.push(parse_channel(c).ok_or_else(|| {
                        w.error(format!("`{c}` is not a channel (Xposition ... Zrotation)"))
                    })?);
                }
                joints.push(BvhJoint {
                    name,
                    parent,
                    offset,
                    first_channel: channel_count,
                    channels,
                    end_site: None,
                    adds_offset: false,
                });
                channel_count += n as usize;
                open.push(Some(joints.len() - 1));
            }
            "END" => {
                w.expect("Site")?;
                let Some(Some(owner)) = open.last().copied() else {
                    return Err(w.error("End Site outside a joint"));
                };
                w.expect("{")?;
                w.expect("OFFSET")?;
                joints[owner].end_site = Some(w.vec3("OFFSET")?);
                w.expect("}")?;
            }
            "}" => {
                if open.pop().is_none() {
                    return Err(w.error("unmatched `}`"));
                }
            }
            "MOTION" => {
                if !open.is_empty() {
                    return Err(
                        w.error(format!("MOTION before {} joint(s) were closed", open.len()))
                    );
                }
                break;
            }
            other => return Err(w.error(format!("unexpected `{other}` in the hierarchy"))),
        }
    }
    if joints.is_empty() {
        return Err(w.error("the hierarchy has no joints"));
    }
    w.expect("Frames:")?;
    let frame_count = w.number("the frame count")?;
    if frame_count < 0.0 || frame_count.fract() != 0.0 {
        return Err(w.error(format!("frame count {frame_count} is not a whole number")));
    }
    w.expect("Frame")?;
    w.expect("Time:")?;
    let frame_time = w.number("the frame time")?;
    if frame_time <= 0.0 {
        return Err(w.error(format!("frame time {frame_time} must be positive")));
    }
    let frame_count = frame_count as usize;
    // The count is the file's claim: reserve no more than its text could hold.
    let mut frames = Vec::with_capacity(frame_count.min(text.len()));
    for f in 0..frame_count {
        let mut values = Vec::with_capacity(channel_count);
        for _ in 0..channel_count {
            let what = format!("frame {} of {frame_count}", f + 1);
            values.push(w.number(&what)?);
        }
        frames.push(values);
    }
    if let Some(extra) = w.next() {
        return Err(w.error(format!(
            "`{extra}` after the last of {frame_count} frames ({channel_count} channels each)"
        )));
    }
    let mut clip = BvhClip {
        joints,
        frame_time,
        frames,
    };
    detect_position_semantics(&mut clip);
    Ok(clip)
}

/// Decides per joint whether position channels are absolute (most files: the
/// values repeat the offset, or the root's offset is zero) or add to the offset
/// (iClone exports: the root's offset holds the standing height and the channels
/// move around zero). Only the axes the offset mainly lies along are compared,
/// since the root's travel on the floor says nothing either way.
pub fn detect_position_semantics(clip: &mut BvhClip) {
    for j in &mut clip.joints {
        let size = j.offset.abs().max_element();
        if size <= 0.0 {
            continue;
        }
        let (mut misfit_absolute, mut misfit_delta) = (0.0f64, 0.0f64);
        for (k, c) in j.channels.iter().enumerate() {
            let Channel::Position(axis) = *c else {
                continue;
            };
            let o = j.offset[axis];
            if o.abs() < 0.5 * size {
                continue;
            }
            for values in &clip.frames {
                let v = values[j.first_channel + k];
                misfit_absolute += f64::from((v - o).abs());
                misfit_delta += f64::from(v.abs());
            }
        }
        j.adds_offset = misfit_delta < misfit_absolute;
    }
}

fn push_vec(out: &mut String, v: Vec3) {
    let _ = write!(out, "{:.6} {:.6} {:.6}", v.x, v.y, v.z);
}

/// The SMPL-22 hierarchy and the motion as BVH text: root with 6 channels,
/// every other joint 3 rotation channels (ZXY, degrees), offsets in `opts.units`.
pub fn to_bvh_string(motion: &Motion, opts: &BvhWriteOptions) -> String {
    let skel = Skeleton::smpl22();
    let scale = opts.units.per_metre();
    let mut out = String::with_capacity(256 + motion.len() * 22 * 3 * 11);
    out.push_str("HIERARCHY\n");
    fn write_joint(out: &mut String, skel: &Skeleton, j: usize, depth: usize, scale: f32) {
        let pad = "\t".repeat(depth);
        if j == 0 {
            let _ = writeln!(out, "ROOT {}", NAMES[j]);
        } else {
            let _ = writeln!(out, "{pad}JOINT {}", NAMES[j]);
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
            write_joint(out, skel, c, depth + 1, scale);
        }
        let _ = writeln!(out, "{pad}}}");
    }
    write_joint(&mut out, skel, 0, 0, scale);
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
    use crate::motion::joint;

    const TINY: &str = "HIERARCHY\r\nROOT Hips\r\n{\r\n\tOFFSET 0 0 0\r\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\r\n\tJOINT Chest\r\n\t{\r\n\t\tOFFSET 0 10 0\r\n\t\tCHANNELS 3 Xrotation Zrotation Yrotation\r\n\t\tEnd Site\r\n\t\t{\r\n\t\t\tOFFSET 0 5 0\r\n\t\t}\r\n\t}\r\n}\r\nMOTION\r\nFrames: 2\r\nFrame Time: 0.0333333\r\n1 2 3 0 0 0 0 0 0\r\n1 2 3 90 0 0 0 0 90\r\n";

    #[test]
    fn parses_crlf_tabs_and_per_joint_rotation_orders() {
        let clip = parse_clip(TINY, "tiny.bvh").unwrap();
        assert_eq!(clip.joints.len(), 2);
        assert_eq!(clip.fps(), 30.0);
        assert_eq!(clip.joints[1].end_site, Some(Vec3::new(0.0, 5.0, 0.0)));
        assert_eq!(
            clip.joints[1].channels,
            vec![
                Channel::Rotation(0),
                Channel::Rotation(2),
                Channel::Rotation(1)
            ]
        );
        let w = clip.world_transforms(1);
        assert!((w[0].0 - Vec3::new(1.0, 2.0, 3.0)).length() < 1e-6);
        // Hips turned 90 degrees about Z: the chest sits along -X.
        assert!(
            (w[1].0 - Vec3::new(-9.0, 2.0, 3.0)).length() < 1e-5,
            "{:?}",
            w[1].0
        );
        // The chest's own Y rotation, applied last, leaves its up axis alone.
        let up = w[1].1 * Vec3::Y;
        assert!((up - Vec3::new(-1.0, 0.0, 0.0)).length() < 1e-5, "{up:?}");
    }

    #[test]
    fn a_broken_file_names_the_file_and_line() {
        let broken = TINY.replace("1 2 3 90 0 0 0 0 90", "1 2 3 90 zero 0 0 0 90");
        let err = parse_clip(&broken, "walk.bvh").unwrap_err().to_string();
        assert!(err.starts_with("walk.bvh:20:"), "{err}");
        assert!(err.contains("`zero` is not a number"), "{err}");
        let short = TINY.replace("1 2 3 90 0 0 0 0 90\r\n", "1 2 3\r\n");
        let err = parse_clip(&short, "walk.bvh").unwrap_err().to_string();
        assert!(err.contains("file ends"), "{err}");
        let unclosed = TINY.replace("\t}\r\n}\r\nMOTION", "\t}\r\nMOTION");
        let err = parse_clip(&unclosed, "walk.bvh").unwrap_err().to_string();
        assert!(err.contains("MOTION before 1 joint"), "{err}");
    }

    #[test]
    fn an_unknown_rig_lists_what_it_could_not_map() {
        let err = parse_bvh(TINY, "tiny.bvh", &BvhReadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(err.contains("tiny.bvh: unknown rig"), "{err}");
        assert!(err.contains("l_knee") && err.contains("r_wrist"), "{err}");
        assert!(err.contains("Hips, Chest"), "{err}");
    }

    /// A motion with a T-pose first frame, then arms down and a knee bent.
    fn bind_then_pose(frames: usize) -> Motion {
        let mut m = Motion::standing(frames);
        for f in 1..frames {
            let t = f as f32 / frames as f32;
            let pose = &mut m.rotations[f];
            pose[0] = Quat::from_rotation_y(0.3 + t);
            pose[joint::L_SHOULDER] = Quat::from_rotation_z(-1.2);
            pose[joint::R_SHOULDER] = Quat::from_rotation_z(1.1);
            pose[joint::L_ELBOW] = Quat::from_rotation_y(0.4 * t);
            pose[joint::R_KNEE] = Quat::from_rotation_x(0.9 * t);
            pose[joint::SPINE2] = Quat::from_rotation_x(0.2);
            m.root[f].z += t;
        }
        m
    }

    /// The tool's own export under Mixamo's joint names, in centimetres.
    fn as_mixamo(m: &Motion) -> String {
        let names = [
            ("pelvis", "Hips"),
            ("l_hip", "LeftUpLeg"),
            ("r_hip", "RightUpLeg"),
            ("spine1", "Spine"),
            ("l_knee", "LeftLeg"),
            ("r_knee", "RightLeg"),
            ("spine2", "Spine1"),
            ("l_ankle", "LeftFoot"),
            ("r_ankle", "RightFoot"),
            ("spine3", "Spine2"),
            ("l_foot", "LeftToeBase"),
            ("r_foot", "RightToeBase"),
            ("neck", "Neck"),
            ("l_collar", "LeftShoulder"),
            ("r_collar", "RightShoulder"),
            ("head", "Head"),
            ("l_shoulder", "LeftArm"),
            ("r_shoulder", "RightArm"),
            ("l_elbow", "LeftForeArm"),
            ("r_elbow", "RightForeArm"),
            ("l_wrist", "LeftHand"),
            ("r_wrist", "RightHand"),
        ];
        let text = to_bvh_string(
            m,
            &BvhWriteOptions {
                units: LengthUnit::Cm,
            },
        );
        text.lines()
            .map(|line| {
                let mut words: Vec<&str> = line.split(' ').collect();
                if let [first, name] = words.as_mut_slice()
                    && (first.ends_with("JOINT") || *first == "ROOT")
                    && let Some((_, to)) = names.iter().find(|(from, _)| from == name)
                {
                    return format!("{first} mixamorig:{to}");
                }
                line.to_string()
            })
            .collect::<Vec<_>>()
            .join("\n")
    }

    #[test]
    fn a_renamed_rig_retargets_onto_the_same_joint_positions_and_drops_its_bind_pose() {
        let m = bind_then_pose(12);
        let text = as_mixamo(&m);
        assert!(text.contains("JOINT mixamorig:LeftForeArm"));
        let back = parse_bvh(&text, "mixamo.bvh", &BvhReadOptions::default()).unwrap();
        assert_eq!(back.len(), 11, "the T-pose frame is dropped");
        let want = m.slice(1..12).joints();
        let got = back.joints();
        // The floor is set from the feet; compare shapes about the pelvis.
        for (f, (a, b)) in want.iter().zip(&got).enumerate() {
            for j in 0..JOINTS {
                let gap = ((a[j] - a[0]) - (b[j] - b[0])).length();
                assert!(gap < 1e-3, "frame {f} joint {j}: {gap} m");
            }
        }
        let kept = parse_bvh(
            &text,
            "mixamo.bvh",
            &BvhReadOptions {
                drop_tpose_frame: false,
                ..BvhReadOptions::default()
            },
        )
        .unwrap();
        assert_eq!(kept.len(), 12);
    }

    #[test]
    fn a_z_up_file_is_stood_up() {
        let m = bind_then_pose(8);
        let mut z_up = m.clone();
        let turn = Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
        for (root, pose) in z_up.root.iter_mut().zip(z_up.rotations.iter_mut()) {
            *root = turn * *root;
            pose[0] = turn * pose[0];
        }
        assert!(
            z_up.frame_joints(3)[joint::HEAD].z > 0.5,
            "the head is up along +Z"
        );
        let back = parse_bvh(&as_mixamo(&z_up), "z.bvh", &BvhReadOptions::default()).unwrap();
        let (want, got) = (m.slice(1..8).joints(), back.joints());
        for (a, b) in want.iter().zip(&got) {
            for j in 0..JOINTS {
                assert!(((a[j] - a[0]) - (b[j] - b[0])).length() < 1e-3, "joint {j}");
            }
        }
    }

    #[test]
    fn the_tool_s_own_export_reads_back_rotation_for_rotation() {
        let m = bind_then_pose(6);
        for units in [LengthUnit::M, LengthUnit::Cm] {
            let text = to_bvh_string(&m, &BvhWriteOptions { units });
            assert_eq!(text.matches("JOINT").count(), 21);
            assert_eq!(text.matches("End Site").count(), 5);
            let back = parse_bvh(&text, "own.bvh", &BvhReadOptions::default()).unwrap();
            assert_eq!(
                back.len(),
                m.len(),
                "nothing dropped from the tool's own files"
            );
            for (a, b) in m
                .rotations
                .iter()
                .flatten()
                .zip(back.rotations.iter().flatten())
            {
                assert!(a.dot(*b).abs() > 1.0 - 1e-6, "{a} vs {b}");
            }
            for (a, b) in m.root.iter().zip(&back.root) {
                assert!((*a - *b).length() < 1e-5);
            }
        }
    }
}
