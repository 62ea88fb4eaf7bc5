//! The tool's log file: what every part reports through `tracing` (a failed
//! ONNX run, a server that answered badly) lands in one file in the data dir,
//! so it can be read after a TUI run that had no terminal to print on.

use crate::io::paths;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::str::FromStr;
use tracing::level_filters::LevelFilter;

/// The log file's name inside the data dir.
pub const FILE_NAME: &str = "icmpg.log";

/// The `[log]` table of the settings file.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LogSettings {
    /// The least severe events written to the log file.
    pub level: LogLevel,
}

/// How much goes to the log file, from nothing to everything.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LogLevel {
    Off,
    Error,
    #[default]
    Warn,
    Info,
    Debug,
    Trace,
}

const LEVELS: [(&str, LogLevel); 6] = [
    ("off", LogLevel::Off),
    ("error", LogLevel::Error),
    ("warn", LogLevel::Warn),
    ("info", LogLevel::Info),
    ("debug", LogLevel::Debug),
    ("trace", LogLevel::Trace),
];

impl FromStr for LogLevel {
    type Err = String;

    fn from_str(s: &str) -> Result<LogLevel, String> {
        LEVELS
            .iter()
            .find(|(name, _)| name.eq_ignore_ascii_case(s.trim()))
            .map(|(_, level)| *level)
            .ok_or_else(|| {
                let names: Vec<&str> = LEVELS.iter().map(|(name, _)| *name).collect();
                format!("unknown log level \"{s}\"; use one of {}", names.join(", "))
            })
    }
}

impl LogLevel {
    fn filter(self) -> LevelFilter {
        match self {
            LogLevel::Off => LevelFilter::OFF,
            LogLevel::Error => LevelFilter::ERROR,
            LogLevel::Warn => LevelFilter::WARN,
            LogLevel::Info => LevelFilter::INFO,
            LogLevel::Debug => LevelFilter::DEBUG,
            LogLevel::Trace => LevelFilter::TRACE,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum LogError {
    #[error("no data directory to keep the log in; set ICMPG_HOME")]
    NoDataDir,
    #[error("cannot open the log file {}: {source}", path.display())]
    Open {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("a log is already installed in this process")]
    AlreadyInstalled,
}

/// Where the log file is: `icmpg.log` in the data dir.
pub fn log_file() -> Option<PathBuf> {
    paths::data_dir().map(|d| d.join(FILE_NAME))
}

/// Appends every event at `level` or more severe to the log file for the
/// rest of the process; returns the file, or `None` when the level is off.
pub fn install(level: LogLevel) -> Result<Option<PathBuf>, LogError> {
    if level == LogLevel::Off {
        return Ok(None);
    }
    let path = log_file().ok_or(LogError::NoDataDir)?;
    let open = |source| LogError::Open {
        path: path.clone(),
        source,
    };
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(open)?;
    }
    let file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .map_err(open)?;
    tracing_subscriber::fmt()
        .with_writer(std::sync::Mutex::new(file))
        .with_ansi(false)
        .with_max_level(level.filter())
        .try_init()
        .map_err(|_| LogError::AlreadyInstalled)?;
    Ok(Some(path))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_parse_by_name_and_name_the_choices_when_wrong() {
        assert_eq!("WARN".parse::<LogLevel>(), Ok(LogLevel::Warn));
        assert_eq!(" debug".parse::<LogLevel>(), Ok(LogLevel::Debug));
        let err = "loud".parse::<LogLevel>().unwrap_err();
        assert!(
            err.contains("loud") && err.contains("off, error, warn"),
            "{err}"
        );
    }

    #[test]
    fn the_settings_table_reads_the_level() {
        let s: LogSettings = toml::from_str("level = \"info\"").expect("parses");
        assert_eq!(s.level, LogLevel::Info);
        assert_eq!(LogSettings::default().level, LogLevel::Warn);
        assert!(toml::from_str::<LogSettings>("level = \"loud\"").is_err());
    }
}
