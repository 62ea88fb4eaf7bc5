//! Files in and out: BVH, NPZ/NPY and glTF, the one export path, and atomic writes.

pub mod atomic;
pub mod bvh;
pub mod export;
pub mod gltf;
pub mod npz;
pub mod paths;
pub mod retarget;
pub mod rig;
pub mod sealed;

pub use export::ExportSettings;

use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Length unit of a file the tool reads or writes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum LengthUnit {
    #[default]
    #[serde(alias = "metres", alias = "meters")]
    M,
    #[serde(alias = "centimetres", alias = "centimeters")]
    Cm,
}

impl LengthUnit {
    /// How many of this unit make a metre.
    pub fn per_metre(self) -> f32 {
        match self {
            LengthUnit::M => 1.0,
            LengthUnit::Cm => 100.0,
        }
    }
}

/// A file could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    #[error("cannot write {}: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot read {}: {source}", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: {message}", path.display())]
    Format { path: PathBuf, message: String },
}
