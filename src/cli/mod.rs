//! One file per command; each parses its own flags and runs on the library.
//!
//! Commands print with `writeln!` to a locked stdout and pass its errors on
//! with `?`: `println!` panics once the reader has closed the pipe
//! (`icmpg sessions | head -1`), and main ends such a run quietly instead.

pub mod backend;
pub mod batch;
pub mod bench;
pub mod calibrate;
pub mod check;
pub mod config;
pub mod convert;
pub mod doctor;
pub mod eval;
pub mod export_sft;
pub mod generate;
pub mod library;
pub mod library_args;
pub mod models;
pub mod sessions;
pub mod train_aligner;
pub mod tui;

use icmpg::config::Config;
use icmpg::logging::LogLevel;
use std::path::PathBuf;

/// Options every command takes.
#[derive(Debug, Clone, clap::Args)]
pub struct GlobalArgs {
    /// Settings file to use instead of the one in the config dir.
    #[arg(long, global = true, env = "ICMPG_CONFIG", value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// How much goes to the log file in the data dir: off, error, warn,
    /// info, debug or trace [default: the settings' `[log] level`, warn]
    #[arg(long, global = true, env = "ICMPG_LOG_LEVEL", value_name = "LEVEL")]
    pub log_level: Option<LogLevel>,
}

/// Starts the log file at the flag's level, else the settings file's. A log
/// that cannot be opened is said on stderr and the command goes on without.
pub fn start_log(global: &GlobalArgs) {
    // A broken settings file is the command's to report, with its line.
    let level = global.log_level.unwrap_or_else(|| {
        Config::load(global.config.as_deref())
            .map(|c| c.log.level)
            .unwrap_or_default()
    });
    match icmpg::logging::install(level) {
        Ok(Some(_)) => {
            let args: Vec<String> = std::env::args().skip(1).collect();
            tracing::info!(
                "icmpg {} started: {}",
                env!("CARGO_PKG_VERSION"),
                args.join(" ")
            );
        }
        Ok(None) => {}
        Err(err) => eprintln!("warning: {err}; nothing is logged"),
    }
}
