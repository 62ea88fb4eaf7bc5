//! The codebook cache: trained once per library and settings, stored in the
//! user cache dir under a hash of both. A file that does not read back
//! exactly (truncated, edited, another version) is rebuilt, never trusted.

use super::features::WINDOW_DIM;
use super::{Codebook, CodebookSettings, TokensError};
use crate::io::sealed;
use crate::library::{ActionSet, Clip, Library};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"ICMPGCB\x03";
const HEADER: usize = MAGIC.len() + 4 * 3;

/// The codebook of `library` under `settings`, from the user cache dir when
/// it holds one, else trained and stored there. Without a cache dir (no home
/// folder and no ICMPG_HOME) it is trained every time.
pub fn load_or_build(
    library: &Library,
    settings: &CodebookSettings,
) -> Result<Codebook, TokensError> {
    match crate::io::paths::cache_dir() {
        Some(dir) => load_or_train(&dir, &library.content_hash(), settings, || {
            train_for(library, settings)
        }),
        None => Ok(train_for(library, settings)),
    }
}

/// Trains the codebook of `library`: on its clips, the clips of actions
/// that extend the codebook adding entries of their own after the others'
/// (`Codebook::train_growing`).
pub fn train_for(library: &Library, settings: &CodebookSettings) -> Codebook {
    let actions = ActionSet::builtin();
    let (added, base): (Vec<&Clip>, Vec<&Clip>) = library.clips.iter().partition(|c| {
        c.action
            .as_deref()
            .and_then(|a| actions.get(a))
            .is_some_and(|a| a.extends_codebook)
    });
    let motions = |clips: Vec<&Clip>| {
        clips
            .into_iter()
            .map(|c| c.motion.clone())
            .collect::<Vec<_>>()
    };
    Codebook::train_growing(&motions(base), &motions(added), settings)
}

/// The codebook of a library under `settings`, from the cache in `dir` when
/// it holds one, else made by `train` and stored there. The library is given
/// by its content hash.
pub fn load_or_train(
    dir: &Path,
    library_hash: &str,
    settings: &CodebookSettings,
    train: impl FnOnce() -> Codebook,
) -> Result<Codebook, TokensError> {
    let path = cache_path(dir, library_hash, settings);
    if let Some(book) = std::fs::read(&path).ok().and_then(|b| from_bytes(&b)) {
        return Ok(book);
    }
    let book = train();
    let folder = path.parent().unwrap_or(dir);
    std::fs::create_dir_all(folder).map_err(|source| {
        TokensError::CacheWrite(crate::io::IoError::Write {
            path: folder.to_path_buf(),
            source,
        })
    })?;
    crate::io::atomic::write_atomic(&path, &to_bytes(&book)).map_err(TokensError::CacheWrite)?;
    Ok(book)
}

/// The cache file for a library hash and settings.
pub fn cache_path(dir: &Path, library_hash: &str, settings: &CodebookSettings) -> PathBuf {
    let mut h = Sha256::new();
    h.update(MAGIC);
    h.update((WINDOW_DIM as u32).to_le_bytes());
    h.update(library_hash.as_bytes());
    h.update(format!("{settings:?}").as_bytes());
    let key = hex::encode(&h.finalize()[..12]);
    dir.join("codebooks").join(format!("codebook-{key}.bin"))
}

fn to_bytes(book: &Codebook) -> Vec<u8> {
    let centroids = book.centroids();
    let mut out = Vec::with_capacity(HEADER + centroids.len() * 4 + 32);
    out.extend_from_slice(MAGIC);
    for n in [book.size(), WINDOW_DIM, book.blend_frames()] {
        sealed::put_u32(&mut out, n);
    }
    sealed::put_f32s(&mut out, centroids);
    sealed::seal(out)
}

fn from_bytes(bytes: &[u8]) -> Option<Codebook> {
    let body = sealed::unseal(bytes)?.strip_prefix(MAGIC)?;
    let word = |i: usize| sealed::u32_at(body, 4 * i);
    let (size, dim, blend) = (word(0)?, word(1)?, word(2)?);
    let centroids = sealed::f32s(body.get(HEADER - MAGIC.len()..)?)?;
    if dim != WINDOW_DIM || size == 0 || centroids.len() != size * dim {
        return None;
    }
    if !centroids.iter().all(|x| x.is_finite()) {
        return None;
    }
    Some(Codebook::from_centroids(centroids, blend))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tokens::test_motions::training_set;

    fn trained() -> Codebook {
        Codebook::train(&training_set(), &settings())
    }

    fn settings() -> CodebookSettings {
        CodebookSettings {
            size: 16,
            ..CodebookSettings::default()
        }
    }

    #[test]
    fn second_load_comes_from_the_cache() {
        let dir = tempfile::tempdir().expect("temp dir");
        let first = load_or_train(dir.path(), "lib-a", &settings(), trained).expect("build");
        let path = cache_path(dir.path(), "lib-a", &settings());
        assert!(path.is_file());
        let second = load_or_train(dir.path(), "lib-a", &settings(), || {
            panic!("a cached codebook must not be retrained")
        })
        .expect("load");
        assert_eq!(first, second);
    }

    #[test]
    fn other_library_or_settings_get_other_files() {
        let dir = Path::new("/cache");
        let a = cache_path(dir, "lib-a", &settings());
        assert_ne!(a, cache_path(dir, "lib-b", &settings()));
        let mut other = settings();
        other.seed = 1;
        assert_ne!(a, cache_path(dir, "lib-a", &other));
    }

    #[test]
    fn a_corrupt_cache_is_rebuilt() {
        let dir = tempfile::tempdir().expect("temp dir");
        let good = load_or_train(dir.path(), "lib", &settings(), trained).expect("build");
        let path = cache_path(dir.path(), "lib", &settings());
        let bytes = std::fs::read(&path).expect("cache file");
        for broken in [
            bytes[..bytes.len() / 2].to_vec(),
            Vec::new(),
            b"not a codebook".to_vec(),
            {
                let mut b = bytes.clone();
                b[HEADER + 5] ^= 0xff;
                b
            },
        ] {
            std::fs::write(&path, &broken).expect("write");
            let rebuilt = load_or_train(dir.path(), "lib", &settings(), trained).expect("rebuild");
            assert_eq!(rebuilt, good);
            assert_eq!(std::fs::read(&path).expect("rewritten"), bytes);
        }
    }

    #[test]
    fn an_unwritable_cache_dir_is_a_clear_error() {
        let dir = tempfile::tempdir().expect("temp dir");
        let blocker = dir.path().join("file");
        std::fs::write(&blocker, b"x").expect("write");
        let err = load_or_train(&blocker, "lib", &settings(), trained).unwrap_err();
        assert!(err.to_string().contains("file"), "{err}");
    }
}
