//! The command line, run as the real binary.
#[path = "../common/mod.rs"]
mod common;

mod batch;
mod config;
mod eval;
mod generate;
mod log;
mod output;
mod props;
mod resume_kill;
