//! Colour themes: `themes/*.toml`, three shipped (dark, light,
//! high-contrast), more in `<config dir>/themes/`.

use ratatui::style::Color;
use serde::Deserialize;
use std::path::Path;
use std::str::FromStr;

const BUILTIN: &[(&str, &str)] = &[
    ("dark", include_str!("../../themes/dark.toml")),
    ("light", include_str!("../../themes/light.toml")),
    (
        "high-contrast",
        include_str!("../../themes/high-contrast.toml"),
    ),
];

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ThemeError {
    #[error("{source_name}: {message}")]
    Toml {
        source_name: String,
        message: String,
    },
    #[error(
        "{source_name}: `{key}` = \"{value}\" is not a colour; use a name like \"lightblue\" or \"#rrggbb\""
    )]
    BadColour {
        source_name: String,
        key: String,
        value: String,
    },
    #[error(
        "no theme `{name}`: the shipped ones are dark, light and high-contrast; others go in {dir}/<name>.toml"
    )]
    Unknown { name: String, dir: String },
    #[error("{path}: {message}")]
    Read { path: String, message: String },
}

/// The colours every panel draws with.
#[derive(Debug, Clone, PartialEq)]
pub struct Theme {
    pub name: String,
    pub text: Color,
    pub dim: Color,
    pub accent: Color,
    pub border: Color,
    pub border_focus: Color,
    pub selection: Color,
    /// Rewards: at or above 0.7, between 0.4 and 0.7, below 0.4.
    pub good: Color,
    pub fair: Color,
    pub poor: Color,
    pub warning: Color,
    pub error: Color,
    /// Segment states.
    pub planned: Color,
    pub generating: Color,
    pub chosen: Color,
    pub accepted: Color,
    pub rejected: Color,
    pub flagged: Color,
    /// The preview: the body (its left limbs in `skeleton_left`), the
    /// highlighted candidate, the simulated body.
    pub skeleton: Color,
    pub skeleton_left: Color,
    pub candidate: Color,
    pub physics: Color,
    pub shadow: Color,
    pub grid: Color,
    pub playhead: Color,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ThemeFile {
    name: String,
    text: String,
    dim: String,
    accent: String,
    border: String,
    border_focus: String,
    selection: String,
    good: String,
    fair: String,
    poor: String,
    warning: String,
    error: String,
    planned: String,
    generating: String,
    chosen: String,
    accepted: String,
    rejected: String,
    flagged: String,
    skeleton: String,
    /// Newer keys: themes written before them fall back to `accent` and
    /// `flagged`.
    #[serde(default)]
    skeleton_left: Option<String>,
    candidate: String,
    #[serde(default)]
    physics: Option<String>,
    shadow: String,
    grid: String,
    playhead: String,
}

impl Default for Theme {
    fn default() -> Self {
        Theme::builtin("dark").unwrap_or_else(|| unreachable!("the dark theme ships"))
    }
}

impl Theme {
    pub fn builtin(name: &str) -> Option<Theme> {
        let (_, text) = BUILTIN.iter().find(|(n, _)| *n == name)?;
        Theme::from_toml(text, &format!("themes/{name}.toml")).ok()
    }

    /// A shipped theme, or `<themes_dir>/<name>.toml`.
    pub fn load(name: &str, themes_dir: Option<&Path>) -> Result<Theme, ThemeError> {
        if let Some(theme) = Theme::builtin(name) {
            return Ok(theme);
        }
        let dir_label = themes_dir
            .map(|d| d.display().to_string())
            .unwrap_or_else(|| "<config dir>/themes".to_string());
        let unknown = || ThemeError::Unknown {
            name: name.to_string(),
            dir: dir_label.clone(),
        };
        let dir = themes_dir.ok_or_else(unknown)?;
        let path = dir.join(format!("{name}.toml"));
        match std::fs::read_to_string(&path) {
            Ok(text) => Theme::from_toml(&text, &path.display().to_string()),
            Err(err) if err.kind() == std::io::ErrorKind::NotFound => Err(unknown()),
            Err(err) => Err(ThemeError::Read {
                path: path.display().to_string(),
                message: err.to_string(),
            }),
        }
    }

    pub fn from_toml(text: &str, source_name: &str) -> Result<Theme, ThemeError> {
        let file: ThemeFile = toml::from_str(text).map_err(|err| ThemeError::Toml {
            source_name: source_name.to_string(),
            message: err.to_string(),
        })?;
        let colour = |key: &str, value: &str| {
            Color::from_str(value).map_err(|_| ThemeError::BadColour {
                source_name: source_name.to_string(),
                key: key.to_string(),
                value: value.to_string(),
            })
        };
        Ok(Theme {
            name: file.name,
            text: colour("text", &file.text)?,
            dim: colour("dim", &file.dim)?,
            accent: colour("accent", &file.accent)?,
            border: colour("border", &file.border)?,
            border_focus: colour("border_focus", &file.border_focus)?,
            selection: colour("selection", &file.selection)?,
            good: colour("good", &file.good)?,
            fair: colour("fair", &file.fair)?,
            poor: colour("poor", &file.poor)?,
            warning: colour("warning", &file.warning)?,
            error: colour("error", &file.error)?,
            planned: colour("planned", &file.planned)?,
            generating: colour("generating", &file.generating)?,
            chosen: colour("chosen", &file.chosen)?,
            accepted: colour("accepted", &file.accepted)?,
            rejected: colour("rejected", &file.rejected)?,
            flagged: colour("flagged", &file.flagged)?,
            skeleton: colour("skeleton", &file.skeleton)?,
            skeleton_left: match &file.skeleton_left {
                Some(v) => colour("skeleton_left", v)?,
                None => colour("accent", &file.accent)?,
            },
            candidate: colour("candidate", &file.candidate)?,
            physics: match &file.physics {
                Some(v) => colour("physics", v)?,
                None => colour("flagged", &file.flagged)?,
            },
            shadow: colour("shadow", &file.shadow)?,
            grid: colour("grid", &file.grid)?,
            playhead: colour("playhead", &file.playhead)?,
        })
    }

    /// The colour of a reward in [0, 1].
    pub fn reward(&self, value: f32) -> Color {
        if value >= 0.7 {
            self.good
        } else if value >= 0.4 {
            self.fair
        } else {
            self.poor
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_themes_parse_and_differ() {
        let themes: Vec<Theme> = BUILTIN
            .iter()
            .map(|(name, text)| Theme::from_toml(text, name).expect("shipped theme parses"))
            .collect();
        assert_eq!(themes.len(), 3);
        assert_ne!(themes[0].skeleton, themes[1].skeleton);
        assert_eq!(Theme::default().name, "dark");
    }

    #[test]
    fn bad_colour_names_the_key() {
        let text =
            include_str!("../../themes/dark.toml").replace("good = \"green\"", "good = \"grean\"");
        let err = Theme::from_toml(&text, "mine.toml")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("mine.toml") && err.contains("`good`") && err.contains("grean"),
            "{err}"
        );
    }

    #[test]
    fn user_themes_load_from_the_directory() {
        let dir = tempfile::tempdir().expect("temp dir");
        let text =
            include_str!("../../themes/light.toml").replace("name = \"light\"", "name = \"mine\"");
        std::fs::write(dir.path().join("mine.toml"), text).expect("write");
        assert_eq!(
            Theme::load("mine", Some(dir.path())).expect("loads").name,
            "mine"
        );
        let err = Theme::load("nope", Some(dir.path()))
            .unwrap_err()
            .to_string();
        assert!(err.contains("no theme `nope`"), "{err}");
    }

    #[test]
    fn rewards_map_to_three_colours() {
        let theme = Theme::default();
        assert_eq!(theme.reward(0.9), theme.good);
        assert_eq!(theme.reward(0.5), theme.fair);
        assert_eq!(theme.reward(0.1), theme.poor);
    }
}
