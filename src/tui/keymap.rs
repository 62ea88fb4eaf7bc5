//! Keys to commands: the defaults in `assets/keymap.toml`, overridden by
//! `[tui.keys]` in the settings file.

use crate::tui::action::{Action, KeyCommand};
use crate::tui::app::{Overlay, Panel, State};
use crossterm::event::{KeyCode, KeyEvent, KeyEventKind, KeyModifiers};
use std::collections::BTreeMap;

const DEFAULT_KEYMAP: &str = include_str!("../../assets/keymap.toml");

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum KeymapError {
    #[error("{source_name}: {message}")]
    Toml {
        source_name: String,
        message: String,
    },
    #[error(
        "{source_name}: unknown command `{name}`; the commands are: {}",
        KeyCommand::ALL.iter().map(|c| c.name()).collect::<Vec<_>>().join(", ")
    )]
    UnknownCommand { source_name: String, name: String },
    #[error(
        "{source_name}: `{command}` has key `{key}` which is not a key; use a character or one of Enter, Esc, Tab, Space, Backspace, Up, Down, Left, Right, Home, End, PageUp, PageDown, F1..F12, with Ctrl+ or Alt+ in front"
    )]
    BadKey {
        source_name: String,
        command: String,
        key: String,
    },
}

/// One key with its modifiers, as written in the keymap ("Alt+Enter").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct KeySpec {
    pub code: KeyCode,
    pub modifiers: KeyModifiers,
}

impl KeySpec {
    pub fn parse(text: &str) -> Option<KeySpec> {
        let mut modifiers = KeyModifiers::NONE;
        let mut rest = text;
        loop {
            if let Some(r) = strip_prefix_ci(rest, "ctrl+") {
                modifiers |= KeyModifiers::CONTROL;
                rest = r;
            } else if let Some(r) = strip_prefix_ci(rest, "alt+") {
                modifiers |= KeyModifiers::ALT;
                rest = r;
            } else {
                break;
            }
        }
        let code = match rest.to_ascii_lowercase().as_str() {
            "enter" => KeyCode::Enter,
            "esc" => KeyCode::Esc,
            "tab" => KeyCode::Tab,
            "space" => KeyCode::Char(' '),
            "backspace" => KeyCode::Backspace,
            "up" => KeyCode::Up,
            "down" => KeyCode::Down,
            "left" => KeyCode::Left,
            "right" => KeyCode::Right,
            "home" => KeyCode::Home,
            "end" => KeyCode::End,
            "pageup" => KeyCode::PageUp,
            "pagedown" => KeyCode::PageDown,
            lower => {
                let mut chars = rest.chars();
                match (chars.next(), chars.next()) {
                    (Some(c), None) => KeyCode::Char(c),
                    _ => {
                        let n: u8 = lower.strip_prefix('f')?.parse().ok()?;
                        if !(1..=12).contains(&n) {
                            return None;
                        }
                        KeyCode::F(n)
                    }
                }
            }
        };
        Some(KeySpec { code, modifiers })
    }

    /// Whether a pressed key is this one. Shift is part of the character
    /// ("L", "?"), so it is not compared for character keys.
    pub fn matches(&self, key: &KeyEvent) -> bool {
        let relevant = KeyModifiers::CONTROL | KeyModifiers::ALT;
        match (self.code, key.code) {
            (KeyCode::Char(a), KeyCode::Char(b)) => {
                let same = if self.modifiers.contains(KeyModifiers::CONTROL) {
                    a.eq_ignore_ascii_case(&b)
                } else {
                    a == b
                };
                same && (key.modifiers & relevant) == self.modifiers
            }
            (a, b) => a == b && (key.modifiers & relevant) == self.modifiers,
        }
    }

    /// A key a text field takes as typing.
    pub fn types_text(&self) -> bool {
        matches!(self.code, KeyCode::Char(_))
            && !self
                .modifiers
                .intersects(KeyModifiers::CONTROL | KeyModifiers::ALT)
    }

    /// The key as the help overlay shows it.
    pub fn label(&self) -> String {
        let mut out = String::new();
        if self.modifiers.contains(KeyModifiers::CONTROL) {
            out.push_str("Ctrl+");
        }
        if self.modifiers.contains(KeyModifiers::ALT) {
            out.push_str("Alt+");
        }
        match self.code {
            KeyCode::Char(' ') => out.push_str("Space"),
            KeyCode::Char(c) => out.push(c),
            KeyCode::Up => out.push('↑'),
            KeyCode::Down => out.push('↓'),
            KeyCode::Left => out.push('←'),
            KeyCode::Right => out.push('→'),
            KeyCode::F(n) => out.push_str(&format!("F{n}")),
            other => out.push_str(&format!("{other}")),
        }
        out
    }
}

fn strip_prefix_ci<'a>(text: &'a str, prefix: &str) -> Option<&'a str> {
    let head = text.get(..prefix.len())?;
    (head.eq_ignore_ascii_case(prefix) && text.len() > prefix.len()).then(|| &text[prefix.len()..])
}

/// Every bindable command with its keys.
#[derive(Debug, Clone, PartialEq)]
pub struct Keymap {
    bindings: Vec<(KeyCommand, Vec<KeySpec>)>,
}

impl Default for Keymap {
    fn default() -> Self {
        Keymap::from_toml(DEFAULT_KEYMAP, "assets/keymap.toml")
            .unwrap_or_else(|err| unreachable!("the shipped keymap parses: {err}"))
    }
}

impl Keymap {
    /// The shipped keys with `overrides` (command name to keys) on top.
    pub fn with_overrides(
        overrides: &BTreeMap<String, Vec<String>>,
    ) -> Result<Keymap, KeymapError> {
        let mut keymap = Keymap::default();
        keymap.apply(overrides, "[tui.keys] in the settings file")?;
        Ok(keymap)
    }

    fn from_toml(text: &str, source_name: &str) -> Result<Keymap, KeymapError> {
        let table: BTreeMap<String, Vec<String>> =
            toml::from_str(text).map_err(|err| KeymapError::Toml {
                source_name: source_name.to_string(),
                message: err.to_string(),
            })?;
        let mut keymap = Keymap {
            bindings: KeyCommand::ALL.iter().map(|&c| (c, Vec::new())).collect(),
        };
        keymap.apply(&table, source_name)?;
        Ok(keymap)
    }

    fn apply(
        &mut self,
        table: &BTreeMap<String, Vec<String>>,
        source_name: &str,
    ) -> Result<(), KeymapError> {
        for (name, keys) in table {
            let command =
                KeyCommand::from_name(name).ok_or_else(|| KeymapError::UnknownCommand {
                    source_name: source_name.to_string(),
                    name: name.clone(),
                })?;
            let specs = keys
                .iter()
                .map(|k| {
                    KeySpec::parse(k).ok_or_else(|| KeymapError::BadKey {
                        source_name: source_name.to_string(),
                        command: name.clone(),
                        key: k.clone(),
                    })
                })
                .collect::<Result<Vec<_>, _>>()?;
            if let Some(slot) = self.bindings.iter_mut().find(|(c, _)| *c == command) {
                slot.1 = specs;
            }
        }
        Ok(())
    }

    /// The command bound to a pressed key, if any. Key releases and repeats
    /// of release-reporting terminals are ignored.
    pub fn command(&self, key: &KeyEvent) -> Option<KeyCommand> {
        if key.kind == KeyEventKind::Release {
            return None;
        }
        self.bindings
            .iter()
            .find(|(_, specs)| specs.iter().any(|s| s.matches(key)))
            .map(|(c, _)| *c)
    }

    pub fn keys(&self, command: KeyCommand) -> &[KeySpec] {
        self.bindings
            .iter()
            .find(|(c, _)| *c == command)
            .map(|(_, specs)| specs.as_slice())
            .unwrap_or(&[])
    }

    /// The keys of a command as the screen shows them ("p/Space").
    pub fn label(&self, command: KeyCommand) -> String {
        let keys = self.keys(command);
        if keys.is_empty() {
            return "(unbound)".to_string();
        }
        keys.iter()
            .map(KeySpec::label)
            .collect::<Vec<_>>()
            .join("/")
    }
}

/// The action a pressed key means where the user is: dialogs and the text
/// fields take typing, the panels take commands.
pub fn translate(keymap: &Keymap, state: &State, key: KeyEvent) -> Option<Action> {
    if key.kind == KeyEventKind::Release {
        return None;
    }
    let ctrl_c = key.code == KeyCode::Char('c') && key.modifiers.contains(KeyModifiers::CONTROL);
    let plain = |code: KeyCode| key.code == code && key.modifiers.is_empty();
    if plain(KeyCode::Esc) {
        return Some(Action::Cancel);
    }
    match &state.overlay {
        Overlay::Help => Some(Action::Cancel),
        Overlay::ConfirmQuit => {
            if ctrl_c || key.code == KeyCode::Char('y') {
                return Some(Action::Confirm);
            }
            match keymap.command(&key) {
                Some(c @ (KeyCommand::Quit | KeyCommand::Save)) => Some(Action::Key(c)),
                _ => Some(Action::Cancel),
            }
        }
        Overlay::ConfirmOpen { .. } => match key.code {
            KeyCode::Enter | KeyCode::Char('y') => Some(Action::Confirm),
            _ => Some(Action::Cancel),
        },
        Overlay::Export(_) | Overlay::Edit { .. } => {
            if key.code == KeyCode::Enter {
                return Some(Action::Confirm);
            }
            let moves = matches!(key.code, KeyCode::Up | KeyCode::Down | KeyCode::Tab);
            match (moves, matches!(state.overlay, Overlay::Export(_))) {
                (true, true) => Some(Action::Key(match key.code {
                    KeyCode::Up => KeyCommand::Up,
                    KeyCode::Tab => KeyCommand::NextPanel,
                    _ => KeyCommand::Down,
                })),
                _ => Some(Action::Input(key.into())),
            }
        }
        Overlay::Open { .. } => match key.code {
            KeyCode::Enter => Some(Action::Confirm),
            KeyCode::Up => Some(Action::Key(KeyCommand::Up)),
            KeyCode::Down => Some(Action::Key(KeyCommand::Down)),
            _ => match keymap.command(&key) {
                Some(c @ (KeyCommand::Up | KeyCommand::Down)) => Some(Action::Key(c)),
                _ => None,
            },
        },
        Overlay::None if state.focus == Panel::Prompt => {
            if ctrl_c {
                return Some(Action::Key(KeyCommand::Quit));
            }
            if key.code == KeyCode::Enter && key.modifiers.contains(KeyModifiers::ALT) {
                return Some(Action::NewLine);
            }
            // Typing goes to the editor; only keys that type nothing can be
            // commands here (Enter, Tab, F1, Ctrl+...).
            let pressed = KeySpec {
                code: key.code,
                modifiers: key.modifiers,
            };
            let command = if pressed.types_text() {
                None
            } else {
                keymap.command(&key)
            };
            match command {
                Some(
                    c @ (KeyCommand::Run
                    | KeyCommand::NextPanel
                    | KeyCommand::Help
                    | KeyCommand::Quit),
                ) => Some(Action::Key(c)),
                _ => Some(Action::Input(key.into())),
            }
        }
        Overlay::None => {
            if ctrl_c {
                return Some(Action::Key(KeyCommand::Quit));
            }
            keymap.command(&key).map(Action::Key)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn press(code: KeyCode, modifiers: KeyModifiers) -> KeyEvent {
        KeyEvent::new(code, modifiers)
    }

    #[test]
    fn every_command_has_a_default_key() {
        let keymap = Keymap::default();
        for &command in KeyCommand::ALL {
            assert!(
                !keymap.keys(command).is_empty(),
                "{} unbound",
                command.name()
            );
        }
    }

    #[test]
    fn shifted_characters_and_modifiers_match() {
        let keymap = Keymap::default();
        assert_eq!(
            keymap.command(&press(KeyCode::Char('L'), KeyModifiers::SHIFT)),
            Some(KeyCommand::Log)
        );
        assert_eq!(
            keymap.command(&press(KeyCode::Char('?'), KeyModifiers::SHIFT)),
            Some(KeyCommand::Help)
        );
        assert_eq!(
            keymap.command(&press(KeyCode::Char('l'), KeyModifiers::NONE)),
            None
        );
        assert_eq!(
            keymap.command(&press(KeyCode::Char('a'), KeyModifiers::CONTROL)),
            None
        );
    }

    #[test]
    fn overrides_replace_a_commands_keys() {
        let mut overrides = BTreeMap::new();
        overrides.insert("accept".to_string(), vec!["Ctrl+y".to_string()]);
        let keymap = Keymap::with_overrides(&overrides).expect("valid");
        assert_eq!(
            keymap.command(&press(KeyCode::Char('y'), KeyModifiers::CONTROL)),
            Some(KeyCommand::Accept)
        );
        assert_eq!(
            keymap.command(&press(KeyCode::Char('a'), KeyModifiers::NONE)),
            None
        );
        assert_eq!(keymap.label(KeyCommand::Accept), "Ctrl+y");
    }

    #[test]
    fn bad_names_and_keys_say_what_to_fix() {
        let mut overrides = BTreeMap::new();
        overrides.insert("acept".to_string(), vec!["a".to_string()]);
        let err = Keymap::with_overrides(&overrides).unwrap_err().to_string();
        assert!(
            err.contains("unknown command `acept`") && err.contains("accept"),
            "{err}"
        );
        let mut overrides = BTreeMap::new();
        overrides.insert("accept".to_string(), vec!["Hyper+q".to_string()]);
        let err = Keymap::with_overrides(&overrides).unwrap_err().to_string();
        assert!(err.contains("`Hyper+q`"), "{err}");
    }

    #[test]
    fn key_specs_parse() {
        let alt_enter = KeySpec::parse("Alt+Enter").expect("parses");
        assert_eq!(alt_enter.code, KeyCode::Enter);
        assert_eq!(alt_enter.modifiers, KeyModifiers::ALT);
        assert_eq!(KeySpec::parse("F13"), None);
        assert_eq!(KeySpec::parse("F5").map(|k| k.code), Some(KeyCode::F(5)));
        assert_eq!(
            KeySpec::parse("+").map(|k| k.code),
            Some(KeyCode::Char('+'))
        );
        assert_eq!(KeySpec::parse("Ctrl+"), None);
    }
}
