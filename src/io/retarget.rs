//! Retargeting a BVH rig onto SMPL-22: joint-name maps for the common rigs and
//! per-bone alignment between the source's rest pose and the tool's T-pose.
//!
//! Bone directions decide joint positions, so every SMPL bone is turned to point
//! exactly where the matching source bone points in each frame. The twist about
//! each bone, which positions cannot tell, comes from the source rotation
//! through a constant per-bone alignment; rigs disagree about their rest frames,
//! so the alignment's twist is chosen to leave the bone, on average over the
//! clip, untwisted relative to its parent.

use super::LengthUnit;
use super::bvh::clip::{BvhClip, BvhError};
use super::bvh::parse::parse_clip;
use crate::motion::skeleton::{NAMES, PARENTS};
use crate::motion::{FOOT_JOINTS, JOINTS, Motion, Pose, Skeleton, joint};
use glam::{Quat, Vec3};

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

/// A BVH file that did not become a motion on the tool's skeleton.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error(transparent)]
    Bvh(#[from] BvhError),
    #[error("{file}: {source}")]
    Retarget { file: String, source: RetargetError },
}

/// Reads a BVH file and retargets it onto SMPL-22, at the file's own frame rate.
pub fn read_bvh(path: &std::path::Path, opts: &BvhReadOptions) -> Result<Motion, ReadError> {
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
pub fn parse_bvh(
    text: &str,
    source_name: &str,
    opts: &BvhReadOptions,
) -> Result<Motion, ReadError> {
    let clip = parse_clip(text, source_name)?;
    to_smpl22(&clip, opts).map_err(|source| ReadError::Retarget {
        file: source_name.to_string(),
        source,
    })
}

#[derive(Debug, thiserror::Error)]
pub enum RetargetError {
    #[error(
        "unknown rig: no joint found for {} (SMPL-22 names); the file's joints are: {}",
        missing.join(", "),
        found.join(", ")
    )]
    UnknownRig {
        missing: Vec<&'static str>,
        found: Vec<String>,
    },
    #[error("the file has no frames")]
    NoFrames,
    #[error("the legs have no length, so the skeleton's size is unknown")]
    NoLegLength,
}

/// Source names per SMPL joint, tried in order, after normalising (see
/// [`normalise`]). `{L}` stands for left/right, `{l}` for l/r.
const NAME_PATTERNS: [&[&str]; JOINTS] = [
    &["hips", "pelvis", "hip", "root"],
    &[
        "{L}upleg",
        "{L}hip",
        "{L}thigh",
        "upperleg{l}",
        "{l}thigh",
        "{l}upleg",
        "{l}hip",
        "thigh{l}",
    ],
    &[],
    &["lowerback", "waist", "spine", "spine01"],
    &[
        "{L}leg",
        "{L}knee",
        "{L}lowerleg",
        "{L}shin",
        "lowerleg{l}",
        "{l}calf",
        "{l}knee",
        "{l}shin",
        "calf{l}",
    ],
    &[],
    &["spine1", "chest", "spine01", "spine02"],
    &["{L}foot", "{L}ankle", "foot{l}", "{l}foot", "{l}ankle"],
    &[],
    &[
        "spine2",
        "chest2",
        "spine02",
        "upperchest",
        "spine3",
        "spine03",
    ],
    &[
        "{L}toebase",
        "{L}toe",
        "{L}toes",
        "toes{l}",
        "toe{l}",
        "{l}toebase",
        "{l}toe0",
        "{l}toe",
        "ball{l}",
        "{l}foot",
    ],
    &[],
    &["neck", "neck1", "neck01", "necktwist01", "lowerneck"],
    &[
        "{L}collar",
        "{L}clavicle",
        "{l}collar",
        "{l}clavicle",
        "shoulder{l}",
        "clavicle{l}",
        "{L}shoulder",
    ],
    &[],
    &["head"],
    &[
        "{L}arm",
        "{L}upperarm",
        "upperarm{l}",
        "{l}upperarm",
        "{L}shoulder",
        "{l}shoulder",
        "arm{l}",
    ],
    &[],
    &[
        "{L}forearm",
        "{L}elbow",
        "{L}lowerarm",
        "lowerarm{l}",
        "{l}forearm",
        "{l}elbow",
        "forearm{l}",
    ],
    &[],
    &[
        "{L}hand", "{L}wrist", "hand{l}", "{l}wrist", "{l}hand", "wrist{l}",
    ],
    &[],
];

/// Joints a clip cannot do without.
const REQUIRED: [usize; 15] = [
    joint::PELVIS,
    joint::L_HIP,
    joint::R_HIP,
    joint::L_KNEE,
    joint::R_KNEE,
    joint::L_ANKLE,
    joint::R_ANKLE,
    joint::L_SHOULDER,
    joint::R_SHOULDER,
    joint::L_ELBOW,
    joint::R_ELBOW,
    joint::L_WRIST,
    joint::R_WRIST,
    joint::HEAD,
    joint::NECK,
];

/// Lower case, letters and digits only, without rig namespaces (`mixamorig:`)
/// and vendor prefixes (`CC_Base_`, `Bip01`).
pub fn normalise(name: &str) -> String {
    let base = name.rsplit(':').next().unwrap_or(name);
    let flat: String = base
        .chars()
        .filter(|c| c.is_ascii_alphanumeric())
        .map(|c| c.to_ascii_lowercase())
        .collect();
    for prefix in ["ccbase", "bip01", "bip001"] {
        if let Some(rest) = flat.strip_prefix(prefix)
            && !rest.is_empty()
        {
            return rest.to_string();
        }
    }
    flat
}

fn expand(pattern: &str, right: bool) -> String {
    let (long, short) = if right { ("right", "r") } else { ("left", "l") };
    pattern.replace("{L}", long).replace("{l}", short)
}

/// Which source joint drives each SMPL joint, if any.
pub fn map_joints(clip: &BvhClip) -> Result<[Option<usize>; JOINTS], RetargetError> {
    let names: Vec<String> = clip.joints.iter().map(|j| normalise(&j.name)).collect();
    let mut map = [None; JOINTS];
    // The tool's own export maps one to one.
    let own: Vec<Option<usize>> = NAMES
        .iter()
        .map(|n| clip.joints.iter().position(|j| j.name == *n))
        .collect();
    if own.iter().all(Option::is_some) {
        for (m, o) in map.iter_mut().zip(own) {
            *m = o;
        }
        return Ok(map);
    }
    let mut taken = vec![false; names.len()];
    // Shoulders before collars: "LeftShoulder" is the arm on CMU rigs and the
    // clavicle on Mixamo ones, and a rig with an "Arm" joint has it as the arm.
    let mut order: Vec<usize> = (0..JOINTS).collect();
    order.sort_by_key(|&j| match j {
        joint::L_SHOULDER | joint::R_SHOULDER => 0,
        _ => 1,
    });
    for j in order {
        let (patterns, right) = match NAME_PATTERNS[j] {
            [] => (NAME_PATTERNS[crate::motion::skeleton::MIRROR[j]], true),
            p => (p, false),
        };
        for pattern in patterns {
            let want = expand(pattern, right);
            if let Some(i) = (0..names.len()).find(|&i| !taken[i] && names[i] == want) {
                map[j] = Some(i);
                taken[i] = true;
                break;
            }
        }
    }
    let missing: Vec<&'static str> = REQUIRED
        .iter()
        .filter(|&&j| map[j].is_none())
        .map(|&j| NAMES[j])
        .collect();
    if !missing.is_empty() {
        return Err(RetargetError::UnknownRig {
            missing,
            found: clip.joints.iter().map(|j| j.name.clone()).collect(),
        });
    }
    Ok(map)
}

/// Rotation taking frame (a, b) onto frame (c, d): `a` onto `c` exactly, and
/// `b` as close to `d` as that allows.
fn frame_rotation(a: Vec3, b: Vec3, c: Vec3, d: Vec3) -> Quat {
    let basis = |x: Vec3, y: Vec3| {
        let x = x.normalize_or(Vec3::X);
        let z = x.cross(y).normalize_or(x.any_orthonormal_vector());
        let y = z.cross(x);
        Quat::from_mat3(&glam::Mat3::from_cols(x, y, z))
    };
    (basis(c, d) * basis(a, b).inverse()).normalize()
}

/// Angle of the twist of `q` about the unit axis `axis` (swing-twist split).
fn twist_angle(q: Quat, axis: Vec3) -> f32 {
    let p = Vec3::new(q.x, q.y, q.z).dot(axis);
    2.0 * p.atan2(q.w)
}

fn wrap_angle(a: f32) -> f32 {
    let t = std::f32::consts::TAU;
    a - t * ((a + t / 2.0) / t).floor()
}

/// Moves the clip up or down so that the feet are on y = 0 where they are
/// planted. Source rigs keep their foot joints at different heights above
/// their floor (inside the foot, at the ankle bone), so the source's height is
/// not ours. A foot is taken to be planted in the frames where the lower foot
/// is lowest: the floor is the 20th percentile of the lowest foot joint's
/// height, which one stray frame cannot move.
fn put_feet_on_floor(motion: &mut Motion) {
    let mut lowest: Vec<f32> = motion
        .joints()
        .iter()
        .map(|j| {
            FOOT_JOINTS
                .iter()
                .map(|&f| j[f].y)
                .fold(f32::INFINITY, f32::min)
        })
        .collect();
    if lowest.is_empty() {
        return;
    }
    lowest.sort_by(f32::total_cmp);
    let floor = lowest[lowest.len() / 5];
    for r in &mut motion.root {
        r.y -= floor;
    }
}

/// Turns joint `j` about its bone axis `axis` (in its own frame) by the
/// constant that makes its twist relative to its parent zero on average over
/// the clip: the rest frames of rigs disagree by such a constant.
fn remove_mean_twist(j: usize, axis: Vec3, world: &mut [[Quat; JOINTS]]) {
    let parent = PARENTS[j].unwrap_or(0);
    let (mut sin, mut cos) = (0.0f32, 0.0f32);
    for w in world.iter() {
        let twist = twist_angle(w[parent].inverse() * w[j], axis);
        sin += twist.sin();
        cos += twist.cos();
    }
    let untwist = Quat::from_axis_angle(axis, -wrap_angle(sin.atan2(cos)));
    for w in world.iter_mut() {
        w[j] = (w[j] * untwist).normalize();
    }
}

/// The clip in metres, Y-up: its world joint transforms per frame.
struct Posed {
    pos: Vec<Vec<Vec3>>,
    rot: Vec<Vec<Quat>>,
}

fn pose_clip(clip: &BvhClip, scale: f32, to_y_up: Quat) -> Posed {
    let mut pos = Vec::with_capacity(clip.frames.len());
    let mut rot = Vec::with_capacity(clip.frames.len());
    for f in 0..clip.frames.len() {
        let world = clip.world_transforms(f);
        pos.push(world.iter().map(|(p, _)| to_y_up * (*p * scale)).collect());
        rot.push(world.iter().map(|(_, r)| to_y_up * *r).collect());
    }
    Posed { pos, rot }
}

/// Leg length (hip to knee to ankle, both sides averaged) in the file's units.
fn source_leg_length(clip: &BvhClip, map: &[Option<usize>; JOINTS]) -> f32 {
    let rest = clip.rest_positions();
    let at = |j: usize| map[j].map(|i| rest[i]).unwrap_or(Vec3::ZERO);
    let side = |hip, knee, ankle| (at(knee) - at(hip)).length() + (at(ankle) - at(knee)).length();
    0.5 * (side(joint::L_HIP, joint::L_KNEE, joint::L_ANKLE)
        + side(joint::R_HIP, joint::R_KNEE, joint::R_ANKLE))
}

fn target_leg_length() -> f32 {
    let s = Skeleton::smpl22();
    s.bone_length(joint::L_KNEE) + s.bone_length(joint::L_ANKLE)
}

/// Rotation that brings the clip to Y-up: files with the head above the pelvis
/// along +Z are Z-up (some Blender and Max exports).
fn up_axis_fix(clip: &BvhClip, map: &[Option<usize>; JOINTS]) -> Quat {
    let (Some(head), Some(pelvis)) = (map[joint::HEAD], map[joint::PELVIS]) else {
        return Quat::IDENTITY;
    };
    let mut up = Vec3::ZERO;
    for f in (0..clip.frames.len()).step_by(1 + clip.frames.len() / 16) {
        let w = clip.world_transforms(f);
        up += (w[head].0 - w[pelvis].0).normalize_or_zero();
    }
    if up.z.abs() > up.y.abs() && up.z.abs() > up.x.abs() {
        Quat::from_rotation_x(-up.z.signum() * std::f32::consts::FRAC_PI_2)
    } else {
        Quat::IDENTITY
    }
}

/// Whether the first frame holds a T-pose that the rest of the clip leaves at
/// once (a bind pose some exporters put in front of the motion).
fn starts_with_tpose(posed: &Posed, map: &[Option<usize>; JOINTS]) -> bool {
    if posed.pos.len() < 2 {
        return false;
    }
    let dir = |f: usize, a: usize, b: usize| match (map[a], map[b]) {
        (Some(a), Some(b)) => (posed.pos[f][b] - posed.pos[f][a]).normalize_or_zero(),
        _ => Vec3::ZERO,
    };
    let arms = [
        (joint::L_SHOULDER, joint::L_ELBOW),
        (joint::L_ELBOW, joint::L_WRIST),
        (joint::R_SHOULDER, joint::R_ELBOW),
        (joint::R_ELBOW, joint::R_WRIST),
    ];
    let level = arms.iter().all(|&(a, b)| dir(0, a, b).y.abs() < 0.2);
    let jump = arms
        .iter()
        .any(|&(a, b)| dir(0, a, b).dot(dir(1, a, b)) < 0.9);
    level && jump
}

/// When the file is the tool's own export (its joints, hierarchy and offsets,
/// in metres or centimetres), the factor to metres and the file's joint for
/// each SMPL joint: such files are read back as they are, rotation for rotation.
fn own_rig(
    clip: &BvhClip,
    map: &[Option<usize>; JOINTS],
    units: Option<LengthUnit>,
) -> Option<(f32, [usize; JOINTS])> {
    let skel = Skeleton::smpl22();
    let mut index = [0; JOINTS];
    for j in 0..JOINTS {
        let i = map[j]?;
        if clip.joints[i].name != NAMES[j] {
            return None;
        }
        index[j] = i;
    }
    let parents_match =
        (0..JOINTS).all(|j| clip.joints[index[j]].parent == PARENTS[j].map(|p| index[p]));
    if !parents_match {
        return None;
    }
    let unit = units.unwrap_or_else(|| {
        let knee = clip.joints[index[joint::L_KNEE]].offset.length();
        if knee > 10.0 * skel.bone_length(joint::L_KNEE) {
            LengthUnit::Cm
        } else {
            LengthUnit::M
        }
    });
    let scale = 1.0 / unit.per_metre();
    let same_offsets = (1..JOINTS)
        .all(|j| (clip.joints[index[j]].offset * scale - skel.offsets[j]).length() < 1e-4);
    same_offsets.then_some((scale, index))
}

fn read_own_rig(clip: &BvhClip, index: &[usize; JOINTS], scale: f32) -> Motion {
    let mut motion = Motion {
        fps: clip.fps(),
        root: Vec::with_capacity(clip.frames.len()),
        rotations: Vec::with_capacity(clip.frames.len()),
    };
    for f in 0..clip.frames.len() {
        let local = clip.local_transforms(f);
        let mut pose: Pose = [Quat::IDENTITY; JOINTS];
        for (p, &i) in pose.iter_mut().zip(index) {
            *p = local[i].1;
        }
        motion.root.push(local[index[0]].0 * scale);
        motion.rotations.push(pose);
    }
    motion
}

/// Retargets a parsed BVH clip onto SMPL-22 at the clip's own frame rate.
pub fn to_smpl22(clip: &BvhClip, opts: &BvhReadOptions) -> Result<Motion, RetargetError> {
    if clip.frames.is_empty() {
        return Err(RetargetError::NoFrames);
    }
    let map = map_joints(clip)?;
    if let Some((scale, index)) = own_rig(clip, &map, opts.units) {
        return Ok(read_own_rig(clip, &index, scale));
    }
    let scale = match opts.units {
        Some(unit) => 1.0 / unit.per_metre(),
        None => {
            let leg = source_leg_length(clip, &map);
            if leg.is_nan() || leg <= 0.0 {
                return Err(RetargetError::NoLegLength);
            }
            target_leg_length() / leg
        }
    };
    let mut posed = pose_clip(clip, scale, up_axis_fix(clip, &map));
    if opts.drop_tpose_frame && starts_with_tpose(&posed, &map) {
        posed.pos.remove(0);
        posed.rot.remove(0);
    }
    let rest_src = clip.rest_positions();
    Ok(Aligner {
        skel: Skeleton::smpl22(),
        map: &map,
        posed: &posed,
        rest_src: &rest_src,
    }
    .run(clip.fps()))
}

struct Aligner<'a> {
    skel: &'a Skeleton,
    map: &'a [Option<usize>; JOINTS],
    posed: &'a Posed,
    rest_src: &'a [Vec3],
}

impl Aligner<'_> {
    /// The source joint standing in for SMPL joint `j`: its own, or the
    /// nearest mapped ancestor's.
    fn stand_in(&self, mut j: usize) -> usize {
        loop {
            if let Some(i) = self.map[j] {
                return i;
            }
            match PARENTS[j] {
                Some(p) => j = p,
                // The pelvis is required, so this is never reached on a mapped rig.
                None => return 0,
            }
        }
    }

    /// The source joint at the far end of SMPL bone `j -> child`: the child's,
    /// or the nearest mapped joint further down the chain.
    fn bone_end(&self, mut child: usize) -> Option<usize> {
        loop {
            if let Some(i) = self.map[child] {
                return Some(i);
            }
            let mut next = self.skel.children(child);
            child = next.next()?;
        }
    }

    /// World rotation of a joint whose children spread sideways (pelvis, chest),
    /// from the lateral line through two joints and the line up to a third.
    fn spread_rotation(
        &self,
        f: usize,
        origin: usize,
        left: usize,
        right: usize,
        up: usize,
    ) -> Quat {
        let rest = self.skel.rest_positions();
        let p = &self.posed.pos[f];
        let src = |j: usize| p[self.stand_in(j)];
        frame_rotation(
            rest[left] - rest[right],
            rest[up] - rest[origin],
            src(left) - src(right),
            src(up) - src(origin),
        )
    }

    fn run(&self, fps: f32) -> Motion {
        let frames = self.posed.pos.len();
        let mut world = vec![[Quat::IDENTITY; JOINTS]; frames];
        for j in 0..JOINTS {
            let children: Vec<usize> = self.skel.children(j).collect();
            match (j, children.as_slice()) {
                (joint::PELVIS, _) => {
                    for (f, w) in world.iter_mut().enumerate() {
                        w[j] =
                            self.spread_rotation(f, j, joint::L_HIP, joint::R_HIP, joint::SPINE1);
                    }
                }
                (joint::SPINE3, _) => {
                    for (f, w) in world.iter_mut().enumerate() {
                        w[j] = self.spread_rotation(
                            f,
                            j,
                            joint::L_SHOULDER,
                            joint::R_SHOULDER,
                            joint::NECK,
                        );
                    }
                }
                (_, [child]) => self.align_bone(j, *child, &mut world),
                _ => self.align_leaf(j, &mut world),
            }
        }
        let root = (0..frames)
            .map(|f| self.posed.pos[f][self.stand_in(joint::PELVIS)])
            .collect();
        let rotations = world
            .iter()
            .map(|w| {
                let mut local: Pose = [Quat::IDENTITY; JOINTS];
                for j in 0..JOINTS {
                    let q = match PARENTS[j] {
                        None => w[j],
                        Some(p) => (w[p].inverse() * w[j]).normalize(),
                    };
                    // One sign per rotation, so exports and interpolation agree.
                    local[j] = if q.w < 0.0 { -q } else { q };
                }
                local
            })
            .collect();
        let mut motion = Motion {
            fps,
            root,
            rotations,
        };
        put_feet_on_floor(&mut motion);
        motion
    }

    /// A joint with one child: the bone points where the source bone points,
    /// with the source's twist through a constant alignment.
    fn align_bone(&self, j: usize, child: usize, world: &mut [[Quat; JOINTS]]) {
        let parent = PARENTS[j].unwrap_or(0);
        let d_t = self.skel.offsets[child].normalize();
        let start = self.stand_in(j);
        let Some(end) = self.bone_end(child) else {
            // No source bone to follow: held rigid to the parent.
            for w in world.iter_mut() {
                w[j] = w[parent];
            }
            return;
        };
        let d_rest = self.rest_src[end] - self.rest_src[start];
        let align = Quat::from_rotation_arc(d_t, d_rest.normalize_or(d_t));
        for (f, w) in world.iter_mut().enumerate() {
            let p = &self.posed.pos[f];
            let base = self.posed.rot[f][start] * align;
            let want = (p[end] - p[start]).normalize_or(base * d_t);
            let g = (Quat::from_rotation_arc(base * d_t, want) * base).normalize();
            w[j] = g;
        }
        remove_mean_twist(j, d_t, world);
    }

    /// A joint without children (head, wrists, toes): the source's rotation
    /// relative to its parent, carried over in the parent's aligned frame.
    fn align_leaf(&self, j: usize, world: &mut [[Quat; JOINTS]]) {
        let parent = PARENTS[j].unwrap_or(0);
        let (src_j, src_p) = (self.stand_in(j), self.stand_in(parent));
        for (f, w) in world.iter_mut().enumerate() {
            let rot = &self.posed.rot[f];
            // The parent's alignment: the rotation from its source frame to ours.
            let align_p = rot[src_p].inverse() * w[parent];
            w[j] = (rot[src_j] * align_p).normalize();
        }
        remove_mean_twist(j, self.skel.offsets[j].normalize(), world);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::bvh::clip::BvhJoint;
    use crate::io::bvh::write::{BvhWriteOptions, to_bvh_string};

    fn rig(names: &[&str]) -> BvhClip {
        BvhClip {
            joints: names
                .iter()
                .enumerate()
                .map(|(i, n)| BvhJoint {
                    name: n.to_string(),
                    parent: i.checked_sub(1),
                    offset: Vec3::ZERO,
                    channels: Vec::new(),
                    first_channel: 0,
                    end_site: None,
                    adds_offset: false,
                })
                .collect(),
            frame_time: 1.0 / 30.0,
            frames: Vec::new(),
        }
    }

    fn mapped_names(names: &[&str]) -> Vec<String> {
        let clip = rig(names);
        map_joints(&clip)
            .unwrap()
            .iter()
            .map(|m| m.map_or("-".to_string(), |i| clip.joints[i].name.clone()))
            .collect()
    }

    #[test]
    fn common_rigs_map_joint_for_joint() {
        // 3ds Max Biped: pelvis, thigh, calf, foot, toe, three spines, clavicle.
        let biped = [
            "Bip01",
            "Bip01 Pelvis",
            "Bip01 Spine",
            "Bip01 Spine1",
            "Bip01 Spine2",
            "Bip01 Neck",
            "Bip01 Head",
            "Bip01 L Clavicle",
            "Bip01 L UpperArm",
            "Bip01 L Forearm",
            "Bip01 L Hand",
            "Bip01 R Clavicle",
            "Bip01 R UpperArm",
            "Bip01 R Forearm",
            "Bip01 R Hand",
            "Bip01 L Thigh",
            "Bip01 L Calf",
            "Bip01 L Foot",
            "Bip01 L Toe0",
            "Bip01 R Thigh",
            "Bip01 R Calf",
            "Bip01 R Foot",
            "Bip01 R Toe0",
        ];
        let m = mapped_names(&biped);
        assert_eq!(m[joint::PELVIS], "Bip01 Pelvis");
        assert_eq!(m[joint::L_COLLAR], "Bip01 L Clavicle");
        assert_eq!(m[joint::L_SHOULDER], "Bip01 L UpperArm");
        assert_eq!(m[joint::R_KNEE], "Bip01 R Calf");
        assert_eq!(m[joint::R_FOOT], "Bip01 R Toe0");
        assert_eq!(m[joint::SPINE3], "Bip01 Spine2");
        // CMU cgspeed, 3ds Max-friendly names: "LeftShoulder" is the clavicle here
        // because the arm is "LeftArm".
        let cmu_max = [
            "Hips",
            "LHipJoint",
            "LeftUpLeg",
            "LeftLeg",
            "LeftFoot",
            "LeftToeBase",
            "RHipJoint",
            "RightUpLeg",
            "RightLeg",
            "RightFoot",
            "RightToeBase",
            "LowerBack",
            "Spine",
            "Spine1",
            "Neck",
            "Neck1",
            "Head",
            "LeftShoulder",
            "LeftArm",
            "LeftForeArm",
            "LeftHand",
            "RightShoulder",
            "RightArm",
            "RightForeArm",
            "RightHand",
        ];
        let m = mapped_names(&cmu_max);
        assert_eq!(m[joint::L_HIP], "LeftUpLeg");
        assert_eq!(m[joint::L_COLLAR], "LeftShoulder");
        assert_eq!(m[joint::L_SHOULDER], "LeftArm");
        assert_eq!(m[joint::SPINE1], "LowerBack");
        assert_eq!(m[joint::NECK], "Neck");
        let taken: std::collections::BTreeSet<&String> = m.iter().filter(|n| *n != "-").collect();
        assert_eq!(
            taken.len(),
            m.iter().filter(|n| *n != "-").count(),
            "one joint each"
        );
    }

    #[test]
    fn normalising_drops_namespaces_prefixes_and_punctuation() {
        assert_eq!(normalise("mixamorig:LeftForeArm"), "leftforearm");
        assert_eq!(normalise("CC_Base_L_Thigh"), "lthigh");
        assert_eq!(normalise("Bip01 R Toe0"), "rtoe0");
        assert_eq!(normalise("Bip01"), "bip01");
        assert_eq!(normalise("UpperLeg_L"), "upperlegl");
    }

    #[test]
    fn an_unknown_rig_lists_what_it_could_not_map() {
        let tiny = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Xrotation Yrotation\n JOINT Chest\n {\n  OFFSET 0 10 0\n  CHANNELS 0\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.04\n0 0 0\n";
        let err = parse_bvh(tiny, "tiny.bvh", &BvhReadOptions::default())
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
                ..BvhWriteOptions::default()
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
            let text = to_bvh_string(
                &m,
                &BvhWriteOptions {
                    units,
                    ..BvhWriteOptions::default()
                },
            );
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
