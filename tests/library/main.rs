//! The motion library: import, physics, sides and its codebook.
#[path = "../common/mod.rs"]
mod common;

mod active;
mod calibrate;
mod import;
mod physics;
mod sides;
mod tokens;
