//! The `icmpg` command line: the TUI by default, and headless commands.

mod cli;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Author human motion from text: plan, propose, simulate, score, keep the best.
#[derive(Debug, Parser)]
#[command(name = "icmpg", version, about, long_about = None)]
struct Cli {
    #[command(flatten)]
    global: cli::GlobalArgs,
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    tui: cli::tui::Args,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Generate a motion from text, headless.
    Generate(cli::generate::Args),
    /// Convert a clip between formats: BVH, NPZ, AMASS, HumanML3D in; BVH, NPZ, glTF out.
    Convert(cli::convert::Args),
    /// Score the loop on a file of prompts.
    Eval(cli::eval::Args),
    /// Generate many prompts at once against one LLM server.
    Batch(cli::batch::Args),
    /// List saved sessions.
    Sessions(cli::sessions::Args),
    /// Motion libraries: import mocap, list, export training pairs, train the aligner.
    #[command(subcommand)]
    Library(cli::library::Command),
    /// Optional models: download better encoders into the cache.
    #[command(subcommand)]
    Models(cli::models::Command),
    /// Benchmarks (release build): figures printed, nothing asserted.
    #[command(subcommand)]
    Bench(cli::bench::Command),
    /// Physics report and R_sem of clips on disk (BVH, NPZ, HumanML3D .npy).
    Check(cli::check::Args),
    /// Check the configured LLM server and ONNX Runtime.
    Doctor(cli::doctor::Args),
    /// The settings file.
    #[command(subcommand)]
    Config(cli::config::Command),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    cli::start_log(&cli.global);
    let result = match cli.command {
        None => cli::tui::run(&cli.global, cli.tui),
        Some(Command::Generate(a)) => cli::generate::run(&cli.global, a),
        Some(Command::Convert(a)) => cli::convert::run(&cli.global, a),
        Some(Command::Eval(a)) => cli::eval::run(&cli.global, a),
        Some(Command::Batch(a)) => cli::batch::run(&cli.global, a),
        Some(Command::Sessions(a)) => cli::sessions::run(&cli.global, a),
        Some(Command::Library(c)) => cli::library::run(&cli.global, c),
        Some(Command::Models(c)) => cli::models::run(&cli.global, c),
        Some(Command::Bench(c)) => cli::bench::run(&cli.global, c),
        Some(Command::Check(a)) => cli::check::run(&cli.global, a),
        Some(Command::Doctor(a)) => cli::doctor::run(&cli.global, a),
        Some(Command::Config(c)) => cli::config::run(&cli.global, c),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // The reader of the output has gone (`icmpg bench physics | head -1`):
        // it took what it wanted, so the run ends as a success, quietly.
        Err(err) if closed_pipe(&err) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::FAILURE
        }
    }
}

fn closed_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
    })
}
