//! User libraries on disk: one folder per library under the data dir,
//! holding `library.json`; the built-in library is always there as well.

use super::Library;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The name of the library authored in code.
pub const BUILTIN: &str = "builtin";

/// What can go wrong storing or loading a library.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("no data dir for user libraries (set ICMPG_HOME to a writable folder)")]
    NoDataDir,
    #[error(
        "`{0}` is not a usable library name: use letters, digits, `-` and `_` (and not `builtin`)"
    )]
    BadName(String),
    #[error(
        "no library named `{name}` (have: {}); import one with `icmpg library import PATH --name {name}` or set `[library] active` to one of those",
        available.join(", ")
    )]
    NotFound {
        name: String,
        available: Vec<String>,
    },
    #[error("library file {}: {message} (import the library again to rewrite it)", path.display())]
    Corrupt { path: PathBuf, message: String },
    #[error(
        "library `{0}` has no clips: import mocap into it with `icmpg library import PATH --name {0}`"
    )]
    Empty(String),
    #[error(
        "`[library] active` names no library: give one, e.g. `active = \"builtin\"` or `active = [\"builtin\", \"studio\"]`"
    )]
    NoneActive,
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
}

/// One line of `icmpg library list`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LibraryInfo {
    pub name: String,
    pub clips: usize,
    pub frames: usize,
    /// Where it is stored; `None` for the built-in library.
    pub path: Option<PathBuf>,
}

/// The file a stored library is kept in, with a format number so an older
/// tool reading a newer file says so instead of misreading it.
#[derive(Serialize, Deserialize)]
struct Stored {
    format: u32,
    library: Library,
}

const FORMAT: u32 = 1;

/// The folder holding user libraries.
pub fn libraries_dir() -> Result<PathBuf, StoreError> {
    Ok(crate::io::paths::data_dir()
        .ok_or(StoreError::NoDataDir)?
        .join("libraries"))
}

fn check_name(name: &str) -> Result<(), StoreError> {
    let ok = !name.is_empty()
        && name != BUILTIN
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if ok {
        Ok(())
    } else {
        Err(StoreError::BadName(name.to_string()))
    }
}

/// Saves `library` under its name in `dir` (replacing one of that name) and
/// returns the file written.
pub fn save_library_in(dir: &Path, library: &Library) -> Result<PathBuf, StoreError> {
    check_name(&library.name)?;
    let path = dir.join(&library.name).join("library.json");
    let stored = Stored {
        format: FORMAT,
        library: library.clone(),
    };
    let bytes = serde_json::to_vec(&stored).map_err(|e| StoreError::Corrupt {
        path: path.clone(),
        message: e.to_string(),
    })?;
    let folder = dir.join(&library.name);
    std::fs::create_dir_all(&folder).map_err(|source| crate::io::IoError::Write {
        path: folder.clone(),
        source,
    })?;
    crate::io::atomic::write_atomic(&path, &bytes)?;
    Ok(path)
}

/// Saves a user library in the data dir.
pub fn save_user_library(library: &Library) -> Result<PathBuf, StoreError> {
    save_library_in(&libraries_dir()?, library)
}

/// Loads the library named `name` from `dir`.
pub fn load_library_in(dir: &Path, name: &str) -> Result<Library, StoreError> {
    let path = dir.join(name).join("library.json");
    if check_name(name).is_err() || !path.is_file() {
        return Err(StoreError::NotFound {
            name: name.to_string(),
            available: names_in(dir),
        });
    }
    let corrupt = |message: String| StoreError::Corrupt {
        path: path.clone(),
        message,
    };
    let bytes = std::fs::read(&path).map_err(|e| corrupt(e.to_string()))?;
    let stored: Stored = serde_json::from_slice(&bytes).map_err(|e| corrupt(e.to_string()))?;
    if stored.format != FORMAT {
        return Err(corrupt(format!(
            "format {} is not the {FORMAT} this version reads",
            stored.format
        )));
    }
    if let Some(bad) = stored
        .library
        .clips
        .iter()
        .find(|c| !c.motion.is_finite() || c.motion.is_empty())
    {
        return Err(corrupt(format!(
            "clip `{}` has no frames or non-finite numbers",
            bad.name
        )));
    }
    Ok(stored.library)
}

/// Names of the libraries the tool can use, the built-in one first.
fn names_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.path().join("library.json").is_file())
        .filter_map(|e| e.file_name().to_str().map(str::to_string))
        .collect();
    names.sort();
    names.insert(0, BUILTIN.to_string());
    names
}

/// The built-in library and every user library in `dir`, with their sizes.
/// A stored library that does not load is listed with its error.
pub fn list_libraries_in(dir: &Path) -> Vec<Result<LibraryInfo, StoreError>> {
    names_in(dir)
        .into_iter()
        .map(|name| {
            let (library, path) = if name == BUILTIN {
                (Library::builtin(), None)
            } else {
                (load_library_in(dir, &name)?, Some(dir.join(&name)))
            };
            Ok(LibraryInfo {
                name,
                clips: library.clips.len(),
                frames: library.clips.iter().map(|c| c.motion.len()).sum(),
                path,
            })
        })
        .collect()
}

/// `list_libraries_in` the data dir.
pub fn list_libraries() -> Result<Vec<Result<LibraryInfo, StoreError>>, StoreError> {
    Ok(list_libraries_in(&libraries_dir()?))
}

/// The library named `name`: the built-in one, or a stored one in the data dir.
pub fn load_named(name: &str) -> Result<Library, StoreError> {
    match name {
        BUILTIN => Ok(Library::builtin()),
        name => load_library_in(&libraries_dir()?, name),
    }
}
