//! The TUI, what `icmpg` with no subcommand opens.

use super::GlobalArgs;
use anyhow::Context;
use icmpg::config::Config;
use icmpg::tui::RunOptions;
use std::io::IsTerminal;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Colour theme: dark, light, high-contrast, or the name of a
    /// <config dir>/themes/<name>.toml (default: `[tui] theme`, else dark).
    #[arg(long, value_name = "NAME")]
    pub theme: Option<String>,
    /// Text to start with in the prompt editor.
    #[arg(long, value_name = "TEXT")]
    pub prompt: Option<String>,
    #[command(flatten)]
    pub library: super::library_args::LibraryArgs,
}

pub fn run(global: &GlobalArgs, args: Args) -> anyhow::Result<()> {
    if !std::io::stdout().is_terminal() || !std::io::stdin().is_terminal() {
        anyhow::bail!(
            "`icmpg` opens a terminal UI and needs a terminal on stdin and stdout; \
             for scripts use `icmpg generate \"<prompt>\" -o <file>`"
        );
    }
    let mut config = Config::load(global.config.as_deref()).context("loading the settings")?;
    args.library.apply(&mut config.library);
    let export_dir = std::env::current_dir().context("finding the working directory")?;
    icmpg::tui::run(
        config,
        RunOptions {
            theme: args.theme,
            prompt: args.prompt,
            export_dir,
        },
    )
    .context("running the terminal UI")
}
