//! `icmpg bench`: speed figures printed from a release build (nothing asserted).

use super::GlobalArgs;

mod io;
pub mod library;
mod mpg;
mod physics;
mod semantic;
mod text;
mod tui;

#[derive(Debug, clap::Subcommand)]
pub enum Command {
    /// BVH parse/import/write and NPZ write throughput, frames per second.
    Io(io::Args),
    /// Codebook build time and encode/decode throughput on the built-in library.
    Library(library::Args),
    /// The MPG engine: time per step, a 4-segment prompt, 32 against 4 segments.
    Mpg(mpg::Args),
    /// Physics rollouts: real-time factor of tracking a 10 s walk.
    Physics(physics::Args),
    /// Built-in semantic scorer: training time and candidates scored per second.
    Semantic(semantic::Args),
    /// Text encoders' sentences per second (built-in, sentence model) and SemAligner query time.
    Text(text::Args),
    /// Render time of one 160x48 TUI frame mid-run.
    Tui(tui::Args),
}

pub fn run(global: &GlobalArgs, command: Command) -> anyhow::Result<()> {
    match command {
        Command::Io(args) => io::run(args),
        Command::Library(a) => library::run(a),
        Command::Mpg(a) => mpg::run(global, a),
        Command::Physics(a) => physics::run(global, a),
        Command::Semantic(a) => semantic::run(a),
        Command::Text(a) => text::run(a),
        Command::Tui(a) => tui::run(global, a),
    }
}
