//! icmpg: author human motion from text by In-Context Model Predictive Generation.
//!
//! Data flows one way: text -> plan (`llm`) -> candidates (`llm`, `tokens`) ->
//! scores (`physics`, `semantic`) -> selection (`mpg`) -> motion (`motion`) ->
//! export (`io`). The `tui` is one face of the `mpg` engine; the CLI is another.

pub mod config;
pub mod io;
pub mod library;
pub mod llm;
pub mod logging;
pub mod motion;
pub mod mpg;
pub mod physics;
pub mod render;
pub mod rng;
pub mod semantic;
pub mod text;
pub mod tokens;
pub mod tui;
