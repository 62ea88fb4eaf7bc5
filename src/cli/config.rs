//! `icmpg config`: write out or locate the settings file.

use super::GlobalArgs;
use anyhow::Context;
use icmpg::config::Config;
use std::io::Write;

#[derive(Debug, clap::Subcommand)]
pub enum Command {
    /// Write every setting with its default value to the settings file.
    Init {
        /// Overwrite an existing file.
        #[arg(long)]
        force: bool,
    },
    /// Print where the settings file is (whether or not it exists yet).
    Path,
    /// Check the settings file and print the settings in effect.
    Show,
}

pub fn run(global: &GlobalArgs, command: Command) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    match command {
        Command::Init { force } => {
            let path = Config::init(global.config.as_deref(), force)?;
            writeln!(out, "{}", path.display())?;
        }
        Command::Path => {
            let path = match &global.config {
                Some(p) => p.clone(),
                None => Config::default_path()
                    .context("no home directory; pass --config FILE or set ICMPG_HOME")?,
            };
            writeln!(out, "{}", path.display())?;
        }
        Command::Show => {
            let config = Config::load(global.config.as_deref())?;
            write!(out, "{}", config.to_toml_string())?;
        }
    }
    Ok(())
}
