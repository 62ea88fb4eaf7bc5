//! The settings file: one TOML file in the platform config dir.
//!
//! A missing file means the documented defaults; a file that is there but
//! wrong is an error naming the key and line, never a silent default.

use crate::io::{IoError, atomic::write_atomic, paths};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Every setting of the tool, one table per part.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    pub mpg: crate::mpg::MpgSettings,
    pub llm: crate::llm::LlmSettings,
    pub physics: crate::physics::PhysicsSettings,
    pub codebook: crate::tokens::CodebookSettings,
    pub library: crate::library::LibrarySettings,
    pub text: crate::text::TextSettings,
    pub semantic: crate::semantic::SemanticSettings,
    pub tui: crate::tui::TuiSettings,
    pub export: crate::io::ExportSettings,
    pub log: crate::logging::LogSettings,
}

/// File name of the settings file inside the config dir.
pub const FILE_NAME: &str = "config.toml";

#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("cannot read settings file {}: {source}", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error(
        "{}:{line}: {}{message}\n(fix the value, or run `icmpg config init --force` to write out the defaults)",
        path.display(),
        key.as_ref().map(|k| format!("key `{k}`: ")).unwrap_or_default()
    )]
    Invalid {
        path: PathBuf,
        line: usize,
        key: Option<String>,
        message: String,
    },
    #[error("no home directory to keep settings in; pass --config FILE or set ICMPG_HOME")]
    NoConfigDir,
    #[error("{} already exists; pass --force to overwrite it", .0.display())]
    Exists(PathBuf),
    #[error(transparent)]
    Write(#[from] IoError),
}

impl Config {
    /// Where the settings file lives when no path is given.
    pub fn default_path() -> Option<PathBuf> {
        paths::config_dir().map(|d| d.join(FILE_NAME))
    }

    /// Loads `path`, which must exist, or else the default file if it exists,
    /// or else the defaults.
    pub fn load(path: Option<&Path>) -> Result<Config, ConfigError> {
        let path = match path {
            Some(p) => p.to_path_buf(),
            None => match Config::default_path() {
                Some(p) if p.exists() => p,
                _ => return Ok(Config::default()),
            },
        };
        let text = std::fs::read_to_string(&path).map_err(|source| ConfigError::Read {
            path: path.clone(),
            source,
        })?;
        Config::parse(&text, &path)
    }

    /// Parses settings text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Config, ConfigError> {
        toml::from_str(text).map_err(|err| {
            let at = err.span().map_or(0, |s| s.start.min(text.len()));
            let (line, key) = locate(text, at);
            ConfigError::Invalid {
                path: path.to_path_buf(),
                line,
                key,
                message: err.message().trim().to_string(),
            }
        })
    }

    /// Every setting written out, defaults included.
    pub fn to_toml_string(&self) -> String {
        // Settings are plain tables of numbers, strings and lists: serialising
        // them cannot fail, and a failure would be a bug in a settings struct.
        toml::to_string_pretty(self).unwrap_or_else(|e| panic!("settings serialise to TOML: {e}"))
    }

    /// Writes the defaults to `path` (the default path when `None`) and
    /// returns where; an existing file is kept unless `force`.
    pub fn init(path: Option<&Path>, force: bool) -> Result<PathBuf, ConfigError> {
        let path = match path {
            Some(p) => p.to_path_buf(),
            None => Config::default_path().ok_or(ConfigError::NoConfigDir)?,
        };
        if path.exists() && !force {
            return Err(ConfigError::Exists(path));
        }
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| IoError::Write {
                path: path.clone(),
                source,
            })?;
        }
        let text = format!(
            "# icmpg settings: every default written out. Delete a line to follow\n\
             # future defaults; command-line flags override what is here.\n\n{}",
            Config::default().to_toml_string()
        );
        write_atomic(&path, text.as_bytes())?;
        Ok(path)
    }
}

/// The 1-based line of byte offset `at`, and the dotted key defined there
/// (`table.key`), if the line holds one.
fn locate(text: &str, at: usize) -> (usize, Option<String>) {
    let before = &text[..at];
    let line_no = before.matches('\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    let line = text[start..].lines().next().unwrap_or("");
    let table = before[..start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('[') && l.ends_with(']'))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string());
    let key = line
        .split_once('=')
        .map(|(k, _)| k.trim().trim_matches('"').to_string())
        .filter(|k| !k.is_empty() && !k.starts_with('#'))
        .map(|k| match &table {
            Some(t) => format!("{t}.{k}"),
            None => k,
        });
    let key = key.or_else(|| {
        let header = line.trim();
        (header.starts_with('[') && header.ends_with(']')).then(|| {
            header
                .trim_matches(|c| c == '[' || c == ']')
                .trim()
                .to_string()
        })
    });
    (line_no, key)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_written_defaults_parse_back_to_the_defaults() {
        let text = Config::default().to_toml_string();
        assert!(
            text.contains("[export]") && text.contains("bvh_units = \"m\""),
            "{text}"
        );
        let back = Config::parse(&text, Path::new("c.toml")).unwrap();
        assert_eq!(back, Config::default());
    }

    #[test]
    fn a_set_value_is_read() {
        let c = Config::parse("[export]\nbvh_units = \"cm\"\n", Path::new("c.toml")).unwrap();
        assert_eq!(c.export.bvh_units, crate::io::LengthUnit::Cm);
        assert_eq!(
            c.export.fps,
            crate::motion::TOOL_FPS,
            "the rest stays default"
        );
    }

    #[test]
    fn the_humanoid_is_read_and_a_wrong_one_named() {
        let c = Config::parse("[physics]\nhumanoid = \"light\"\n", Path::new("c.toml")).unwrap();
        assert_eq!(c.physics.humanoid, crate::physics::Humanoid::Light);
        assert_eq!(
            Config::default().physics.humanoid,
            crate::physics::Humanoid::Full
        );
        let err = Config::parse("[physics]\nhumanoid = \"thin\"\n", Path::new("c.toml"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("c.toml:2: key `physics.humanoid`"), "{err}");
        assert!(err.contains("full") && err.contains("light"), "{err}");
    }

    #[test]
    fn a_wrong_value_names_the_key_and_line() {
        let text = "# mine\n[export]\nbvh_units = \"cm\"\nfps = \"fast\"\n";
        let err = Config::parse(text, Path::new("/x/config.toml")).unwrap_err();
        let ConfigError::Invalid { line, key, .. } = &err else {
            panic!("{err}")
        };
        assert_eq!((*line, key.as_deref()), (4, Some("export.fps")));
        let shown = err.to_string();
        assert!(
            shown.starts_with("/x/config.toml:4: key `export.fps`:"),
            "{shown}"
        );
    }

    #[test]
    fn an_unknown_key_or_table_is_an_error_not_ignored() {
        let err = Config::parse("[export]\nbvh_unit = \"cm\"\n", Path::new("c.toml"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("c.toml:2: key `export.bvh_unit`"), "{err}");
        assert!(err.contains("unknown field"), "{err}");
        let err = Config::parse("[exports]\n", Path::new("c.toml"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("c.toml:1: key `exports`"), "{err}");
        let err = Config::parse("[export\n", Path::new("c.toml"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("c.toml:1:"), "{err}");
    }

    #[test]
    fn init_writes_the_defaults_and_keeps_an_existing_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sub/config.toml");
        assert_eq!(Config::init(Some(&path), false).unwrap(), path);
        assert_eq!(Config::load(Some(&path)).unwrap(), Config::default());
        std::fs::write(&path, "[export]\nbvh_units = \"cm\"\n").unwrap();
        let err = Config::init(Some(&path), false).unwrap_err().to_string();
        assert!(err.contains("already exists"), "{err}");
        assert_eq!(
            Config::load(Some(&path)).unwrap().export.bvh_units,
            crate::io::LengthUnit::Cm
        );
        Config::init(Some(&path), true).unwrap();
        assert_eq!(Config::load(Some(&path)).unwrap(), Config::default());
        let missing = Config::load(Some(&dir.path().join("none.toml"))).unwrap_err();
        assert!(missing.to_string().contains("none.toml"), "{missing}");
    }
}
