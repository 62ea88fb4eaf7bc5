//! Reading and writing motion files.
#[path = "../common/mod.rs"]
mod common;

mod blender;
mod export;
mod mutation;
mod npz_numpy;
mod real_mocap;
