//! NPZ and NPY in and out: the tool's exports (HumanML3D joints plus AMASS-style
//! SMPL parameters), HumanML3D `new_joints` files and AMASS clips.
//!
//! The tool's skeleton has its pelvis at the origin of the rest pose, so in its
//! exports `trans` is the pelvis position itself (Y-up), and FK of `poses` and
//! `trans` on the tool's skeleton gives `joints`.

use super::{IoError, atomic::write_atomic};
use crate::llm::Prop;
use crate::motion::{JOINTS, JointPositions, Motion, Pose};
use glam::{Quat, Vec3};
use npyz::WriterBuilder;
use std::io::Cursor;
use std::path::Path;

/// Frame rate of HumanML3D's `new_joints` files.
pub const HUMANML3D_FPS: f32 = 20.0;

/// The SMPL neutral body's pelvis joint in its rest pose (metres, model frame):
/// AMASS `trans` moves the model origin, and the pelvis sits here from it.
const SMPL_NEUTRAL_PELVIS: Vec3 = Vec3::new(0.0018, -0.2233, 0.0282);

/// What an export knows beyond the motion.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct NpzExtras {
    pub text: Option<String>,
    pub tokens: Option<Vec<u16>>,
    /// The seats and boxes the motion uses (also written beside a BVH).
    pub props: Vec<Prop>,
}

fn format_err(path: &Path, message: impl Into<String>) -> IoError {
    IoError::Format {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// The export as NPZ bytes: `joints` (T,22,3) f32, `poses` (T,66) f32 axis-angle,
/// `trans` (T,3) f32, `mocap_framerate` f64, `betas` (10,) f32 zeros, `gender`
/// "neutral", `text` / `tokens` (u16) when known, and for the props the
/// motion uses `props` (N,6) f32 (box centre x y z, then full size x y z,
/// metres, Y-up) with `prop_kinds` (N,) str ("seat", "box", "wall").
pub fn to_npz_bytes(motion: &Motion, extras: &NpzExtras) -> std::io::Result<Vec<u8>> {
    let t = motion.len() as u64;
    let joints: Vec<f32> = motion
        .joints()
        .iter()
        .flatten()
        .flat_map(|p| p.to_array())
        .collect();
    let poses: Vec<f32> = motion
        .rotations
        .iter()
        .flatten()
        .flat_map(|q| q.to_scaled_axis().to_array())
        .collect();
    let trans: Vec<f32> = motion.root.iter().flat_map(|p| p.to_array()).collect();
    let mut zip = npyz::npz::NpzWriter::new(Cursor::new(Vec::new()));
    // Stored, not deflated, as numpy's own `savez` writes them: ten times
    // faster to write than deflate, for files of a few MB at most.
    let opts = || {
        npyz::zip::write::FileOptions::default()
            .compression_method(npyz::zip::CompressionMethod::Stored)
    };
    write_array(&mut zip, "joints", &[t, JOINTS as u64, 3], &joints, opts())?;
    write_array(&mut zip, "poses", &[t, 3 * JOINTS as u64], &poses, opts())?;
    write_array(&mut zip, "trans", &[t, 3], &trans, opts())?;
    write_array(
        &mut zip,
        "mocap_framerate",
        &[],
        &[f64::from(motion.fps)],
        opts(),
    )?;
    write_array(&mut zip, "betas", &[10], &[0.0f32; 10], opts())?;
    write_string(&mut zip, "gender", "neutral", opts())?;
    if let Some(text) = &extras.text {
        write_string(&mut zip, "text", text, opts())?;
    }
    if let Some(tokens) = &extras.tokens {
        write_array(&mut zip, "tokens", &[tokens.len() as u64], tokens, opts())?;
    }
    if !extras.props.is_empty() {
        let n = extras.props.len() as u64;
        let boxes: Vec<f32> = extras
            .props
            .iter()
            .flat_map(|p| p.position.into_iter().chain(p.size))
            .collect();
        write_array(&mut zip, "props", &[n, 6], &boxes, opts())?;
        let kinds: Vec<&str> = extras.props.iter().map(|p| p.kind.name()).collect();
        write_strings(&mut zip, "prop_kinds", &kinds, opts())?;
    }
    let cursor = zip.zip_writer().finish().map_err(std::io::Error::other)?;
    Ok(cursor.into_inner())
}

type Zip = npyz::npz::NpzWriter<Cursor<Vec<u8>>>;

fn write_array<T: npyz::AutoSerialize + Copy>(
    zip: &mut Zip,
    name: &str,
    shape: &[u64],
    data: &[T],
    opts: npyz::zip::write::FileOptions,
) -> std::io::Result<()> {
    let mut w = zip
        .array::<T>(name, opts)?
        .default_dtype()
        .shape(shape)
        .begin_nd()?;
    w.extend(data.iter().copied())?;
    w.finish()
}

fn write_string(
    zip: &mut Zip,
    name: &str,
    value: &str,
    opts: npyz::zip::write::FileOptions,
) -> std::io::Result<()> {
    write_str_array(zip, name, &[], &[value], opts)
}

fn write_strings(
    zip: &mut Zip,
    name: &str,
    values: &[&str],
    opts: npyz::zip::write::FileOptions,
) -> std::io::Result<()> {
    write_str_array(zip, name, &[values.len() as u64], values, opts)
}

fn write_str_array(
    zip: &mut Zip,
    name: &str,
    shape: &[u64],
    values: &[&str],
    opts: npyz::zip::write::FileOptions,
) -> std::io::Result<()> {
    // numpy's own choice for a str: fixed-width UTF-32, as many code points
    // as the longest has.
    let chars = values
        .iter()
        .map(|v| v.chars().count())
        .max()
        .unwrap_or(0)
        .max(1) as u64;
    let type_str: npyz::TypeStr = format!("<U{chars}")
        .parse()
        .map_err(std::io::Error::other)?;
    let dtype = npyz::DType::new_scalar(type_str);
    let mut w = zip
        .array::<str>(name, opts)?
        .dtype(dtype)
        .shape(shape)
        .begin_nd()?;
    for v in values {
        w.push(v)?;
    }
    w.finish()
}

/// Writes the motion as an NPZ file (atomically).
pub fn write_npz(path: &Path, motion: &Motion, extras: &NpzExtras) -> Result<(), IoError> {
    let bytes = to_npz_bytes(motion, extras).map_err(|source| IoError::Write {
        path: path.to_path_buf(),
        source,
    })?;
    write_atomic(path, &bytes)
}

/// An array read from a file: its shape and its numbers as f32 (from f32 or f64).
struct Array {
    shape: Vec<u64>,
    data: Vec<f32>,
}

fn read_floats<R: std::io::Read>(
    file: npyz::NpyFile<R>,
    path: &Path,
    name: &str,
) -> Result<Array, IoError> {
    let shape = file.shape().to_vec();
    let dtype = file.dtype();
    let bad = |e: std::io::Error| format_err(path, format!("array `{name}`: {e}"));
    let data = match dtype.descr().as_str() {
        "'<f4'" => file.into_vec::<f32>().map_err(bad)?,
        "'<f8'" => file
            .into_vec::<f64>()
            .map_err(bad)?
            .into_iter()
            .map(|v| v as f32)
            .collect(),
        other => {
            return Err(format_err(
                path,
                format!("array `{name}` holds {other}; float32 or float64 expected"),
            ));
        }
    };
    Ok(Array { shape, data })
}

struct Archive<'a> {
    zip: npyz::npz::NpzArchive<std::io::BufReader<std::fs::File>>,
    path: &'a Path,
}

impl<'a> Archive<'a> {
    fn open(path: &'a Path) -> Result<Self, IoError> {
        let zip = npyz::npz::NpzArchive::open(path).map_err(|source| IoError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(Archive { zip, path })
    }

    fn floats(&mut self, name: &str) -> Result<Option<Array>, IoError> {
        let path = self.path;
        match self.zip.by_name(name) {
            Ok(Some(file)) => read_floats(file, path, name).map(Some),
            Ok(None) => Ok(None),
            Err(e) => Err(format_err(path, format!("array `{name}`: {e}"))),
        }
    }

    fn required(&mut self, name: &str) -> Result<Array, IoError> {
        self.floats(name)?.ok_or_else(|| {
            format_err(
                self.path,
                format!(
                    "no `{name}` array; an AMASS-style NPZ has poses, trans and mocap_framerate"
                ),
            )
        })
    }
}

/// A motion from axis-angle `poses` (T, >= 66; AMASS's 156 includes the hands,
/// which are ignored) and pelvis positions.
fn motion_from_poses(
    path: &Path,
    poses: &Array,
    root: Vec<Vec3>,
    fps: f32,
    to_y_up: Quat,
) -> Result<Motion, IoError> {
    let [frames, width] = poses.shape[..] else {
        return Err(format_err(
            path,
            format!("`poses` has shape {:?}; (T, 66) expected", poses.shape),
        ));
    };
    if width < 3 * JOINTS as u64 || frames as usize != root.len() {
        return Err(format_err(
            path,
            format!(
                "`poses` has shape {:?} for {} frames of `trans`; (T, 66) or wider expected",
                poses.shape,
                root.len()
            ),
        ));
    }
    let width = width as usize;
    let rotations = poses
        .data
        .chunks_exact(width)
        .map(|row| {
            let mut pose: Pose = [Quat::IDENTITY; JOINTS];
            for (j, q) in pose.iter_mut().enumerate() {
                *q = Quat::from_scaled_axis(Vec3::from_slice(&row[3 * j..3 * j + 3]));
            }
            pose[0] = (to_y_up * pose[0]).normalize();
            pose
        })
        .collect();
    let motion = Motion {
        fps,
        root,
        rotations,
    };
    if !(motion.is_finite() && fps.is_finite() && fps > 0.0) {
        return Err(format_err(
            path,
            "non-finite numbers or frame rate in the file",
        ));
    }
    Ok(motion)
}

fn trans_rows(path: &Path, trans: &Array) -> Result<Vec<Vec3>, IoError> {
    match trans.shape[..] {
        [_, 3] => Ok(trans.data.chunks_exact(3).map(Vec3::from_slice).collect()),
        _ => Err(format_err(
            path,
            format!("`trans` has shape {:?}; (T, 3) expected", trans.shape),
        )),
    }
}

fn frame_rate(path: &Path, rate: Option<Array>) -> Result<f32, IoError> {
    match rate.as_ref().and_then(|r| r.data.first()) {
        Some(&fps) if fps.is_finite() && fps > 0.0 => Ok(fps),
        Some(fps) => Err(format_err(path, format!("`mocap_framerate` is {fps}"))),
        None => Err(format_err(path, "no `mocap_framerate`")),
    }
}

/// Whether an NPZ file is one of the tool's exports (it holds `joints`
/// beside the SMPL parameters) rather than an AMASS clip.
pub fn is_tool_export(path: &Path) -> Result<bool, IoError> {
    let mut zip = Archive::open(path)?;
    Ok(zip.zip.by_name("joints").is_ok_and(|f| f.is_some()))
}

/// Reads one of the tool's own NPZ exports (or any Y-up file with `poses`,
/// `trans` as the pelvis position, and `mocap_framerate`).
pub fn read_npz(path: &Path) -> Result<Motion, IoError> {
    let mut zip = Archive::open(path)?;
    let poses = zip.required("poses")?;
    let trans = zip.required("trans")?;
    let fps = frame_rate(path, zip.floats("mocap_framerate")?)?;
    let root = trans_rows(path, &trans)?;
    motion_from_poses(path, &poses, root, fps, Quat::IDENTITY)
}

/// Reads an AMASS clip (SMPL parameters, Z-up) as a Y-up motion on the tool's
/// skeleton, at the clip's own frame rate.
pub fn read_amass(path: &Path) -> Result<Motion, IoError> {
    let mut zip = Archive::open(path)?;
    let poses = zip.required("poses")?;
    let trans = zip.required("trans")?;
    let fps = frame_rate(path, zip.floats("mocap_framerate")?)?;
    let to_y_up = Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2);
    let root = trans_rows(path, &trans)?
        .into_iter()
        .map(|t| to_y_up * (t + SMPL_NEUTRAL_PELVIS))
        .collect();
    motion_from_poses(path, &poses, root, fps, to_y_up)
}

/// Reads a HumanML3D `new_joints` file: (T, 22, 3) joint positions, Y-up,
/// at [`HUMANML3D_FPS`].
pub fn read_humanml3d_joints(path: &Path) -> Result<Vec<JointPositions>, IoError> {
    let file = std::fs::File::open(path).map_err(|source| IoError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let npy = npyz::NpyFile::new(std::io::BufReader::new(file))
        .map_err(|e| format_err(path, format!("not an .npy file: {e}")))?;
    let array = read_floats(npy, path, "joints")?;
    match array.shape[..] {
        [_, j, 3] if j == JOINTS as u64 => {}
        _ => {
            return Err(format_err(
                path,
                format!(
                    "shape {:?}; HumanML3D new_joints are (T, 22, 3)",
                    array.shape
                ),
            ));
        }
    }
    if array.data.iter().any(|v| !v.is_finite()) {
        return Err(format_err(path, "non-finite joint positions"));
    }
    Ok(array
        .data
        .chunks_exact(3 * JOINTS)
        .map(|frame| {
            let mut joints = [Vec3::ZERO; JOINTS];
            for (j, p) in joints.iter_mut().enumerate() {
                *p = Vec3::from_slice(&frame[3 * j..3 * j + 3]);
            }
            joints
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::joint;

    fn sample() -> Motion {
        let mut m = Motion::standing(9);
        for (f, pose) in m.rotations.iter_mut().enumerate() {
            pose[0] = Quat::from_rotation_y(0.1 * f as f32);
            pose[joint::L_KNEE] = Quat::from_rotation_x(0.5);
            pose[joint::R_SHOULDER] = Quat::from_rotation_z(1.0);
        }
        m
    }

    #[test]
    fn an_export_reads_back_to_the_same_motion() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("clip.npz");
        let m = sample();
        let extras = NpzExtras {
            text: Some("he waves".into()),
            tokens: Some(vec![3, 511, 7]),
            props: Vec::new(),
        };
        write_npz(&path, &m, &extras).unwrap();
        let back = read_npz(&path).unwrap();
        assert_eq!(back.len(), m.len());
        assert_eq!(back.fps, m.fps);
        for (a, b) in m
            .joints()
            .iter()
            .flatten()
            .zip(back.joints().iter().flatten())
        {
            assert!((*a - *b).length() < 1e-5);
        }
    }

    #[test]
    fn a_file_without_poses_is_a_clear_error() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.npz");
        let mut zip = npyz::npz::NpzWriter::new(Cursor::new(Vec::new()));
        write_array(&mut zip, "trans", &[1, 3], &[0.0f32; 3], Default::default()).unwrap();
        let bytes = zip.zip_writer().finish().unwrap().into_inner();
        std::fs::write(&path, bytes).unwrap();
        let err = read_npz(&path).unwrap_err().to_string();
        assert!(
            err.contains("x.npz") && err.contains("no `poses` array"),
            "{err}"
        );
        std::fs::write(&path, b"not a zip").unwrap();
        assert!(read_npz(&path).unwrap_err().to_string().contains("x.npz"));
    }

    #[test]
    fn amass_clips_turn_from_z_up_to_y_up() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("amass.npz");
        // A standing body in AMASS's frame: the root turned +90 degrees about X
        // stands the Y-up model upright along +Z. 156 numbers a frame, as AMASS has.
        let mut poses = vec![0.0f64; 2 * 156];
        poses[0] = std::f64::consts::FRAC_PI_2;
        poses[156] = std::f64::consts::FRAC_PI_2;
        let trans = [0.5f64, 2.0, 0.9, 0.5, 2.1, 0.9];
        let mut zip = npyz::npz::NpzWriter::new(Cursor::new(Vec::new()));
        write_array(&mut zip, "poses", &[2, 156], &poses, Default::default()).unwrap();
        write_array(&mut zip, "trans", &[2, 3], &trans, Default::default()).unwrap();
        write_array(
            &mut zip,
            "mocap_framerate",
            &[],
            &[120.0f64],
            Default::default(),
        )
        .unwrap();
        std::fs::write(&path, zip.zip_writer().finish().unwrap().into_inner()).unwrap();
        let m = read_amass(&path).unwrap();
        assert_eq!(m.fps, 120.0);
        let j = m.frame_joints(0);
        assert!(j[joint::HEAD].y - j[joint::PELVIS].y > 0.5, "upright in Y");
        // Moving +Y in AMASS (forward on the floor) is moving -Z here.
        assert!((m.root[1] - m.root[0] - Vec3::new(0.0, 0.0, -0.1)).length() < 1e-5);
    }
}
