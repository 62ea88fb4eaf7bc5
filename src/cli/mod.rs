//! One file per command; each parses its own flags and runs on the library.

pub mod backend;
pub mod batch;
pub mod bench;
pub mod config;
pub mod convert;
pub mod doctor;
pub mod eval;
pub mod export_sft;
pub mod generate;
pub mod library;
pub mod models;
pub mod sessions;
pub mod train_aligner;
pub mod tui;

use std::path::PathBuf;

/// Options every command takes.
#[derive(Debug, Clone, clap::Args)]
pub struct GlobalArgs {
    /// Settings file to use instead of the one in the config dir.
    #[arg(long, global = true, env = "ICMPG_CONFIG", value_name = "FILE")]
    pub config: Option<PathBuf>,
}
