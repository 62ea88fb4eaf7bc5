//! `--library NAME[,NAME]` and making the parts of the chosen libraries,
//! shared by every command that generates motion.

use icmpg::config::Config;
use icmpg::library::{ActiveNames, LibrarySettings};
use icmpg::mpg::Parts;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::time::Duration;

/// The libraries the motion is made from.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct LibraryArgs {
    /// Libraries whose clips make the motion, e.g. `studio` or
    /// `builtin,studio` (default: `[library] active`).
    #[arg(long, value_name = "NAME[,NAME]")]
    pub library: Option<String>,
}

impl LibraryArgs {
    /// The flag over the settings file's `[library] active`.
    pub fn apply(&self, settings: &mut LibrarySettings) {
        if let Some(list) = &self.library {
            settings.active = ActiveNames::parse(list);
        }
    }
}

/// The parts of `config`'s active libraries. Their first use trains the
/// codebook, which takes a while: a spinner shows it on a terminal, and a
/// line on stderr says how long it took either way.
pub fn load_parts(config: &Config) -> anyhow::Result<Parts> {
    let name = config.library.active.names().join("+");
    let spinner = std::io::stderr().is_terminal().then(|| {
        let bar = ProgressBar::new_spinner();
        bar.set_style(
            ProgressStyle::with_template("{spinner} {msg} {elapsed}")
                .unwrap_or_else(|_| ProgressStyle::default_spinner()),
        );
        bar.set_message(format!("preparing library `{name}`"));
        bar.enable_steady_tick(Duration::from_millis(100));
        bar
    });
    let parts = Parts::from_config(config);
    if let Some(bar) = &spinner {
        bar.finish_and_clear();
    }
    let parts = parts?;
    eprintln!("{}", parts.build_summary());
    Ok(parts)
}
