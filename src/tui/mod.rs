//! The terminal UI: watch the MPG loop live, steer segments from the
//! keyboard, preview the skeleton, export.
//!
//! Data flows one way: terminal input and engine events become [`Action`]s,
//! [`update`] folds them into the [`State`] and returns [`Effect`]s for the
//! event loop to carry out, and the view draws an immutable `&State`.

pub mod action;
pub mod app;
pub mod keymap;
pub mod run;
pub mod terminal;
pub mod theme;
pub mod update;
pub mod view;

pub use action::{Action, Effect, KeyCommand};
pub use app::State;
pub use keymap::Keymap;
pub use run::{RunOptions, run};
pub use theme::Theme;
pub use update::update;

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Terminal UI settings (the `[tui]` table of the settings file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TuiSettings {
    /// A built-in theme (`dark`, `light`, `high-contrast`) or the name of a
    /// `<config dir>/themes/<name>.toml`.
    pub theme: String,
    /// Preview frame rate and redraw ceiling.
    pub fps: u32,
    /// `auto`: sixel, kitty or iTerm2 graphics when the environment names a
    /// terminal that has them (TERM, TERM_PROGRAM, KITTY_WINDOW_ID, ...),
    /// braille otherwise; `braille`: always braille; `image`: an image
    /// (half blocks where no protocol is known); `sixel`, `kitty`, `iterm2`:
    /// that protocol, for terminals the environment does not give away
    /// (e.g. `xterm -ti vt340`).
    pub preview: PreviewMode,
    /// Key overrides: command name (as in `assets/keymap.toml`) to key list,
    /// e.g. `accept = ["a", "Ctrl+a"]`.
    pub keys: BTreeMap<String, Vec<String>>,
}

impl Default for TuiSettings {
    fn default() -> Self {
        TuiSettings {
            theme: "dark".to_string(),
            fps: 30,
            preview: PreviewMode::Auto,
            keys: BTreeMap::new(),
        }
    }
}

/// How the skeleton preview is drawn.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PreviewMode {
    #[default]
    Auto,
    Braille,
    Image,
    Sixel,
    Kitty,
    Iterm2,
}

/// Everything that can go wrong setting the UI up; nothing after setup is
/// fatal (engine errors go to the status line and the log).
#[derive(Debug, thiserror::Error)]
pub enum TuiError {
    #[error("keymap: {0}")]
    Keymap(#[from] keymap::KeymapError),
    #[error("theme: {0}")]
    Theme(#[from] theme::ThemeError),
    #[error("terminal: {0}")]
    Terminal(#[from] std::io::Error),
}
