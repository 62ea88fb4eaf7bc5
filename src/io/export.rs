//! The one export path: every file the tool writes from a motion (generate's
//! `--out`, the UI's export dialog, `icmpg convert`) is written by [`export`]
//! with the same options: which motion (the kinematic one, or what the
//! physics body did playing it back), format from the file's extension, frame
//! rate, in-place, rig names, rest pose and the glTF mannequin.

use super::bvh::{BvhWriteOptions, write_bvh};
use super::gltf::{GltfOptions, to_glb, to_gltf};
use super::npz::{NpzExtras, write_npz};
use super::rig::{Armature, RestPose, Rig};
use super::{IoError, LengthUnit, atomic::write_atomic};
use crate::llm::Prop;
use crate::motion::Motion;
use crate::physics::{RolloutRejected, Simulator};
use serde::{Deserialize, Deserializer, Serialize};
use std::path::{Path, PathBuf};

/// The highest export frame rate: above it a clip is mostly repeated frames.
pub const MAX_FPS: f32 = 1000.0;

/// What a file's extension says to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Bvh,
    Npz,
    Glb,
    Gltf,
    /// The caller's record of how the motion was made (a report, a session).
    Json,
}

const FORMATS_ALLOWED: &str = ".bvh (Blender, Maya, MotionBuilder), .npz (numpy, training pipelines), .glb or .gltf (Unity, Unreal, Godot, three.js) or .json (the record of the run)";

impl Format {
    pub const ALL: [Format; 5] = [
        Format::Bvh,
        Format::Npz,
        Format::Glb,
        Format::Gltf,
        Format::Json,
    ];

    /// The format a file's extension names.
    pub fn of(path: &Path) -> Result<Format, ExportError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        Format::ALL
            .into_iter()
            .find(|f| Some(f.extension()) == ext.as_deref())
            .ok_or_else(|| ExportError::UnknownFormat {
                path: path.to_path_buf(),
            })
    }

    pub fn extension(self) -> &'static str {
        match self {
            Format::Bvh => "bvh",
            Format::Npz => "npz",
            Format::Glb => "glb",
            Format::Gltf => "gltf",
            Format::Json => "json",
        }
    }

    /// What the format is for, as a person choosing one reads it.
    pub fn label(self) -> &'static str {
        match self {
            Format::Bvh => "BVH (Blender, Maya, MotionBuilder)",
            Format::Npz => "NPZ (numpy, training pipelines)",
            Format::Glb => "glTF binary .glb (Unity, Unreal, Godot, three.js)",
            Format::Gltf => "glTF text .gltf, buffer embedded",
            Format::Json => "JSON (the record of the run)",
        }
    }

    /// Whether the file holds the motion (rather than a record of the run).
    pub fn holds_motion(self) -> bool {
        self != Format::Json
    }
}

/// An export that could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("{}: unknown output format; name the file {}", path.display(), FORMATS_ALLOWED)]
    UnknownFormat { path: PathBuf },
    #[error(
        "frame rate {fps}: an export's frame rate is above 0 and at most {} fps (24, 25, 30, 50, 60 and 120 are common)",
        MAX_FPS
    )]
    Fps { fps: f32 },
    #[error("nothing to export: the motion has no frames")]
    Empty,
    #[error("{}: there is no record to write as JSON here; name the file .bvh, .npz, .glb or .gltf", path.display())]
    NoRecord { path: PathBuf },
    #[error("the physics body cannot play this motion back: {0}")]
    Simulation(#[from] RolloutRejected),
    #[error(transparent)]
    Io(#[from] IoError),
}

/// Which motion an export holds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum MotionSource {
    /// The motion as decoded from the chosen tokens.
    #[default]
    Kinematic,
    /// What the physics body did tracking it from its first frame
    /// (PhysDiff's physics projection): no sliding or floating the body
    /// could not do, at the cost of some tracking error.
    Simulated,
}

impl MotionSource {
    pub const ALL: [MotionSource; 2] = [MotionSource::Kinematic, MotionSource::Simulated];

    pub fn name(self) -> &'static str {
        match self {
            MotionSource::Kinematic => "kinematic",
            MotionSource::Simulated => "simulated",
        }
    }
}

/// Checks an export frame rate.
pub fn check_fps(fps: f32) -> Result<f32, ExportError> {
    if fps.is_finite() && fps > 0.0 && fps <= MAX_FPS {
        Ok(fps)
    } else {
        Err(ExportError::Fps { fps })
    }
}

fn fps_in_range<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    let fps = f32::deserialize(d)?;
    check_fps(fps).map_err(serde::de::Error::custom)
}

/// Export options (the `[export]` table of the settings file; flags override it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExportSettings {
    /// Which motion is written: "kinematic" (as decoded) or "simulated"
    /// (what the physics body did playing it back).
    pub motion: MotionSource,
    /// Length unit of exported BVH files: "m" or "cm".
    pub bvh_units: LengthUnit,
    /// Frame rate of exports (the tool works at 30 fps; exports are resampled,
    /// rotations by slerp).
    #[serde(deserialize_with = "fps_in_range")]
    pub fps: f32,
    /// Remove the root's travel over the floor (x, z), keeping its height, for
    /// game engines that drive the travel themselves.
    pub in_place: bool,
    /// Joint names of BVH and glTF exports: "smpl", "mixamo" or "ue5".
    pub rig: Rig,
    /// Rest pose of BVH and glTF exports: "smpl" or "t-pose".
    pub rest: RestPose,
    /// Put the box-per-bone mannequin mesh into glTF exports.
    pub mesh: bool,
    /// Pin planted feet in decoded motion: "auto", "always" or "never".
    pub foot_lock: FootLock,
}

/// Whether decoded motion has its planted feet pinned (the `[export]
/// foot_lock` setting). The pass runs on every decoded candidate before
/// physics and on the final motion, so what physics judges is what is
/// exported.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FootLock {
    /// On when the active library stands on the floor (a foot planted in at
    /// least `GROUNDED_SHARE` of its frames), as the built-in library does;
    /// off for one recorded off the floor, whose feet it would drag down.
    #[default]
    Auto,
    Always,
    Never,
}

/// Share of a library's frames with a planted foot from which `auto` locks.
pub const GROUNDED_SHARE: f32 = 0.5;

impl FootLock {
    /// Whether to lock, for a library with a foot planted in `grounded` of
    /// its frames.
    pub fn applies(self, grounded: f32) -> bool {
        match self {
            FootLock::Auto => grounded >= GROUNDED_SHARE,
            FootLock::Always => true,
            FootLock::Never => false,
        }
    }
}

impl Default for ExportSettings {
    fn default() -> Self {
        ExportSettings {
            motion: MotionSource::Kinematic,
            bvh_units: LengthUnit::M,
            fps: crate::motion::TOOL_FPS,
            in_place: false,
            rig: Rig::Smpl,
            rest: RestPose::Smpl,
            mesh: true,
            foot_lock: FootLock::Auto,
        }
    }
}

/// Where a simulated export's motion comes from.
#[derive(Debug, Clone, Copy)]
pub enum Body<'a> {
    /// This simulator plays the motion back, among the export's props.
    Simulate(&'a Simulator),
    /// The body has played the motion back already: what it did, one frame
    /// per frame of the motion (a run's report plays it back once for every
    /// file it writes).
    Simulated(&'a Motion),
}

/// The motion as it is written: kinematic or as `body` plays it back among
/// `props`, at the export frame rate, and without its travel over the floor
/// when in place.
pub fn prepare(
    motion: &Motion,
    props: &[Prop],
    opts: &ExportSettings,
    body: Body<'_>,
) -> Result<Motion, ExportError> {
    let fps = check_fps(opts.fps)?;
    if motion.is_empty() {
        return Err(ExportError::Empty);
    }
    let simulated;
    let motion = match (opts.motion, body) {
        (MotionSource::Kinematic, _) => motion,
        (MotionSource::Simulated, Body::Simulated(played)) => played,
        (MotionSource::Simulated, Body::Simulate(simulator)) => {
            simulated = simulator.project(motion, props)?.motion;
            &simulated
        }
    };
    let mut out = if (motion.fps - fps).abs() > 1e-3 {
        motion.resample(fps)
    } else {
        motion.clone()
    };
    if opts.in_place {
        let start = out.root[0];
        for r in &mut out.root {
            r.x = start.x;
            r.z = start.z;
        }
    }
    Ok(out)
}

/// Writes `motion` to `path` (atomically) in the format its extension names
/// and returns the motion as written (`prepare`d), or `None` for a `.json`
/// record. `extras` go into NPZ files; `record` is what a `.json` file holds;
/// `body` gives the simulated motion when it is asked for.
pub fn export(
    path: &Path,
    motion: &Motion,
    extras: &NpzExtras,
    record: Option<&serde_json::Value>,
    opts: &ExportSettings,
    body: Body<'_>,
) -> Result<Option<Motion>, ExportError> {
    let format = Format::of(path)?;
    if format == Format::Json {
        let record = record.ok_or_else(|| ExportError::NoRecord {
            path: path.to_path_buf(),
        })?;
        // A JSON value always serialises.
        let bytes = serde_json::to_vec_pretty(record).unwrap_or_default();
        write_atomic(path, &bytes)?;
        return Ok(None);
    }
    let motion = prepare(motion, &extras.props, opts, body)?;
    let gltf = GltfOptions { mesh: opts.mesh };
    match format {
        Format::Bvh => {
            write_bvh(
                path,
                &motion,
                &BvhWriteOptions {
                    units: opts.bvh_units,
                    rig: opts.rig,
                    rest: opts.rest,
                },
            )?;
            // BVH holds a skeleton only: the props go beside it.
            if !extras.props.is_empty() {
                // Props always serialise.
                let bytes = serde_json::to_vec_pretty(&extras.props).unwrap_or_default();
                write_atomic(&props_path(path), &bytes)?;
            }
        }
        Format::Npz => write_npz(path, &motion, extras)?,
        Format::Glb => write_atomic(
            path,
            &to_glb(&motion, &Armature::new(opts.rig, opts.rest), gltf),
        )?,
        Format::Gltf => write_atomic(
            path,
            &to_gltf(&motion, &Armature::new(opts.rig, opts.rest), gltf),
        )?,
        Format::Json => {}
    }
    Ok(Some(motion))
}

/// Where a BVH export's props go: `<name>.props.json` beside it.
pub fn props_path(bvh: &Path) -> PathBuf {
    bvh.with_extension("props.json")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::PhysicsSettings;
    use glam::Vec3;

    #[test]
    fn auto_locks_feet_only_for_grounded_libraries() {
        assert!(FootLock::Auto.applies(0.9));
        assert!(!FootLock::Auto.applies(0.1));
        assert!(FootLock::Always.applies(0.1));
        assert!(!FootLock::Never.applies(0.9));
        let read: ExportSettings = toml::from_str("foot_lock = \"never\"").expect("parses");
        assert_eq!(read.foot_lock, FootLock::Never);
        assert!(toml::from_str::<ExportSettings>("foot_lock = \"sometimes\"").is_err());
    }

    fn simulator() -> Simulator {
        Simulator::new(&PhysicsSettings::default())
    }

    /// `m` as written with `opts` and no props.
    fn prepared(m: &Motion, opts: &ExportSettings) -> Motion {
        prepare(m, &[], opts, Body::Simulate(&simulator())).unwrap()
    }

    fn walk(frames: usize) -> Motion {
        let mut m = Motion::standing(frames);
        for (f, r) in m.root.iter_mut().enumerate() {
            *r += Vec3::new(0.01 * f as f32, 0.02 * (f as f32).sin(), 0.04 * f as f32);
        }
        m
    }

    #[test]
    fn sixty_fps_doubles_the_frames_and_in_place_keeps_the_root_on_its_spot() {
        let m = walk(31);
        let opts = ExportSettings {
            fps: 60.0,
            in_place: true,
            ..ExportSettings::default()
        };
        let out = prepared(&m, &opts);
        assert_eq!(out.len(), 61);
        assert_eq!(out.fps, 60.0);
        for (f, r) in out.root.iter().enumerate() {
            let floor = Vec3::new(r.x - m.root[0].x, 0.0, r.z - m.root[0].z);
            assert!(floor.length() < 0.01, "frame {f}");
        }
        // The height is kept: frame 2 at 60 fps is frame 1 at 30.
        assert!((out.root[2].y - m.root[1].y).abs() < 1e-6);
        let travel = prepared(&m, &ExportSettings::default());
        assert!((travel.root[30] - m.root[30]).length() < 1e-6);
    }

    #[test]
    fn bad_names_and_rates_say_what_is_allowed() {
        let err = Format::of(Path::new("clip.fbx")).unwrap_err().to_string();
        assert!(
            err.contains("clip.fbx") && err.contains(".glb or .gltf"),
            "{err}"
        );
        for fps in [0.0, -5.0, 1000.5, f32::NAN] {
            let err = check_fps(fps).unwrap_err().to_string();
            assert!(err.contains("above 0 and at most 1000 fps"), "{err}");
        }
        assert_eq!(check_fps(1000.0).unwrap(), 1000.0);
        let err = toml::from_str::<ExportSettings>("fps = 0\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("at most 1000"), "{err}");
        let err = toml::from_str::<ExportSettings>("rig = \"maya\"\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("mixamo") && err.contains("ue5"), "{err}");
    }

    #[test]
    fn json_needs_a_record() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.json");
        let m = walk(3);
        let opts = ExportSettings::default();
        let err = export(
            &path,
            &m,
            &NpzExtras::default(),
            None,
            &opts,
            Body::Simulate(&simulator()),
        )
        .unwrap_err();
        assert!(matches!(err, ExportError::NoRecord { .. }), "{err}");
        let record = serde_json::json!({"prompt": "walk"});
        export(
            &path,
            &m,
            &NpzExtras::default(),
            Some(&record),
            &opts,
            Body::Simulate(&simulator()),
        )
        .unwrap();
        let back: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
        assert_eq!(back, record);
    }

    #[test]
    fn the_simulated_motion_is_what_the_body_did_frame_for_frame() {
        // A standing body asked to float 20 cm up and drift: the body stays
        // on its feet, so the simulated root cannot follow all the way.
        let mut m = Motion::standing(40);
        for (f, r) in m.root.iter_mut().enumerate() {
            r.y += 0.2 * (f as f32 / 39.0);
        }
        let kinematic = prepared(&m, &ExportSettings::default());
        let opts = ExportSettings {
            motion: MotionSource::Simulated,
            ..ExportSettings::default()
        };
        let simulated = prepared(&m, &opts);
        assert_eq!(simulated.len(), kinematic.len());
        assert_eq!(kinematic.root, m.root);
        let lift = |x: &Motion| x.root[39].y - x.root[0].y;
        assert!(
            lift(&simulated) < 0.15,
            "the body rose {}",
            lift(&simulated)
        );
        let err = toml::from_str::<ExportSettings>("motion = \"physical\"\n")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("kinematic") && err.contains("simulated"),
            "{err}"
        );
    }
}
