//! Taking the terminal over and always giving it back: raw mode and the
//! alternate screen on the way in; restored on the way out, on a panic
//! (before the panic message prints) and on SIGINT/SIGTERM. And what the
//! terminal can draw, found without asking it.

use crossterm::ExecutableCommand;
use crossterm::terminal::{
    EnterAlternateScreen, LeaveAlternateScreen, disable_raw_mode, enable_raw_mode,
};
use ratatui::Terminal;
use ratatui::backend::CrosstermBackend;
use ratatui_image::FontSize;
use ratatui_image::picker::{Picker, ProtocolType};
use std::io::{Stdout, stdout};
use std::sync::Once;

pub type Screen = Terminal<CrosstermBackend<Stdout>>;

static PANIC_HOOK: Once = Once::new();

/// Raw mode, alternate screen, and a panic hook that restores both first.
pub fn setup() -> std::io::Result<Screen> {
    PANIC_HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            restore();
            previous(info);
        }));
    });
    enable_raw_mode()?;
    if let Err(err) = stdout().execute(EnterAlternateScreen) {
        restore();
        return Err(err);
    }
    let mut screen = Terminal::new(CrosstermBackend::new(stdout()))?;
    screen.clear()?;
    Ok(screen)
}

/// Puts the terminal back as it was; safe to call more than once.
pub fn restore() {
    // Raw mode first: it has the side effects that matter most (echo,
    // line editing, Ctrl+C).
    let _ = disable_raw_mode();
    let mut out = stdout();
    let _ = out.execute(LeaveAlternateScreen);
    let _ = out.execute(crossterm::cursor::Show);
}

/// The graphics protocol the environment says this terminal has. Inside
/// tmux none: it passes images through only when told to, and the outer
/// terminal's variables may be stale.
pub fn graphics_from_env(var: impl Fn(&str) -> Option<String>) -> Option<ProtocolType> {
    let set = |name: &str| var(name).is_some_and(|v| !v.is_empty());
    let term = var("TERM").unwrap_or_default();
    let program = var("TERM_PROGRAM").unwrap_or_default();
    if term.starts_with("tmux") || term.starts_with("screen") || set("TMUX") {
        return None;
    }
    if set("KITTY_WINDOW_ID") || term == "xterm-kitty" || program == "ghostty" {
        return Some(ProtocolType::Kitty);
    }
    if program == "iTerm.app" || program == "WezTerm" || set("ITERM_SESSION_ID") {
        return Some(ProtocolType::Iterm2);
    }
    let sixel_terms = ["foot", "foot-extra", "mlterm", "contour", "yaft-256color"];
    if sixel_terms.contains(&term.as_str()) || term.contains("sixel") || set("MLTERM") {
        return Some(ProtocolType::Sixel);
    }
    None
}

/// Cell size in pixels from the window size the kernel reports; a common
/// size where the terminal leaves the pixel fields empty.
fn font_size() -> FontSize {
    match crossterm::terminal::window_size() {
        Ok(w) if w.width > 0 && w.height > 0 && w.columns > 0 && w.rows > 0 => {
            FontSize::new(w.width / w.columns, w.height / w.rows)
        }
        _ => FontSize::new(10, 20),
    }
}

/// How the preview is drawn: `None` for braille.
pub fn image_picker(mode: crate::tui::PreviewMode) -> Option<Picker> {
    use crate::tui::PreviewMode;
    let protocol = match mode {
        PreviewMode::Braille => return None,
        PreviewMode::Auto => graphics_from_env(|name| std::env::var(name).ok())?,
        PreviewMode::Image => {
            graphics_from_env(|name| std::env::var(name).ok()).unwrap_or(ProtocolType::Halfblocks)
        }
        PreviewMode::Sixel => ProtocolType::Sixel,
        PreviewMode::Kitty => ProtocolType::Kitty,
        PreviewMode::Iterm2 => ProtocolType::Iterm2,
    };
    // The only constructor that takes a cell size without querying.
    #[allow(deprecated)]
    let mut picker = Picker::from_fontsize(font_size());
    picker.set_protocol_type(protocol);
    Some(picker)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn detect(vars: &[(&str, &str)]) -> Option<ProtocolType> {
        let env: HashMap<String, String> = vars
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        graphics_from_env(|name| env.get(name).cloned())
    }

    #[test]
    fn terminals_are_told_apart_by_their_variables() {
        assert_eq!(
            detect(&[("TERM", "xterm-kitty"), ("KITTY_WINDOW_ID", "1")]),
            Some(ProtocolType::Kitty)
        );
        assert_eq!(
            detect(&[("TERM", "xterm-256color"), ("TERM_PROGRAM", "WezTerm")]),
            Some(ProtocolType::Iterm2)
        );
        assert_eq!(detect(&[("TERM", "foot")]), Some(ProtocolType::Sixel));
        assert_eq!(detect(&[("TERM", "xterm-256color")]), None);
        assert_eq!(detect(&[]), None);
    }

    #[test]
    fn the_preview_setting_picks_the_protocol_without_asking_the_terminal() {
        use crate::tui::{PreviewMode, TuiSettings};
        assert!(image_picker(PreviewMode::Braille).is_none());
        for (name, protocol) in [
            ("sixel", ProtocolType::Sixel),
            ("kitty", ProtocolType::Kitty),
            ("iterm2", ProtocolType::Iterm2),
        ] {
            let settings: TuiSettings =
                toml::from_str(&format!("preview = \"{name}\"")).expect("a preview mode");
            let picker = image_picker(settings.preview).expect("an image preview");
            assert_eq!(picker.protocol_type(), protocol, "{name}");
        }
    }

    #[test]
    fn inside_tmux_the_outer_terminal_does_not_count() {
        assert_eq!(
            detect(&[("TERM", "tmux-256color"), ("KITTY_WINDOW_ID", "3")]),
            None
        );
        assert_eq!(
            detect(&[("TERM", "xterm-kitty"), ("TMUX", "/tmp/tmux-0/default,1,0")]),
            None
        );
    }
}
