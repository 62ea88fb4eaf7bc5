//! The motion encoder cache: trained once per library, text encoder and
//! settings, stored in the user cache dir under a hash of all three. A file
//! that does not read back exactly (truncated, edited, another version) is
//! retrained, never trusted.
use super::SemanticError;
use super::encoder::MotionEncoder;
use super::features::WINDOW_DIM;
use super::train::{self, TrainingSet, description};
use crate::io::sealed;
use crate::library::Clip;
use crate::text::TextEncoder;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"ICMPGME\x02";
const HEADER: usize = MAGIC.len() + 4 * 3;

/// The encoder of the library given by its content hash and clips, from the
/// cache in `dir` when it holds one, else trained and stored there (`None`:
/// trained every time).
pub fn load_or_train(
    dir: Option<&Path>,
    library_hash: &str,
    clips: &[Clip],
    text: &dyn TextEncoder,
    key_frames: usize,
) -> Result<MotionEncoder, SemanticError> {
    let Some(dir) = dir else {
        return Ok(train::train(&TrainingSet::new(clips, text), key_frames));
    };
    let path = cache_path(dir, library_hash, clips, text, key_frames);
    if let Some(model) = std::fs::read(&path).ok().and_then(|b| from_bytes(&b)) {
        return Ok(model);
    }
    let model = train::train(&TrainingSet::new(clips, text), key_frames);
    let folder = path.parent().unwrap_or(dir);
    std::fs::create_dir_all(folder).map_err(|source| {
        SemanticError::CacheWrite(crate::io::IoError::Write {
            path: folder.to_path_buf(),
            source,
        })
    })?;
    crate::io::atomic::write_atomic(&path, &to_bytes(&model)).map_err(SemanticError::CacheWrite)?;
    Ok(model)
}

/// The cache file: keyed by the library, the text embeddings of its
/// descriptions (so another text encoder trains anew), N_G and the training
/// recipe.
pub fn cache_path(
    dir: &Path,
    library_hash: &str,
    clips: &[Clip],
    text: &dyn TextEncoder,
    key_frames: usize,
) -> PathBuf {
    let mut h = Sha256::new();
    h.update(MAGIC);
    h.update(library_hash.as_bytes());
    let recipe = format!(
        "{WINDOW_DIM} {} {} {} {} {} {} {} {} {} {} {} {} {key_frames}",
        train::HIDDEN,
        train::EPOCHS,
        train::BATCH,
        train::LEARNING_RATE,
        train::TEMPERATURE,
        train::ALPHA,
        train::MU,
        train::SEED,
        train::WHOLE_SHARE,
        train::SPEED_RANGE,
        train::AMPLITUDE_RANGE,
        train::NOISE_M
    );
    h.update(recipe.as_bytes());
    let descriptions: Vec<String> = clips.iter().map(description).collect();
    let refs: Vec<&str> = descriptions.iter().map(String::as_str).collect();
    for e in text.encode_batch(&refs) {
        for x in e {
            h.update(x.to_le_bytes());
        }
    }
    let key = hex::encode(&h.finalize()[..12]);
    dir.join("semantic")
        .join(format!("motion-encoder-{key}.bin"))
}

fn to_bytes(model: &MotionEncoder) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(MAGIC);
    for n in [WINDOW_DIM, model.hidden, model.out] {
        sealed::put_u32(&mut out, n);
    }
    for part in model.params() {
        sealed::put_f32s(&mut out, part);
    }
    sealed::seal(out)
}

fn from_bytes(bytes: &[u8]) -> Option<MotionEncoder> {
    let body = sealed::unseal(bytes)?.strip_prefix(MAGIC)?;
    let word = |i: usize| sealed::u32_at(body, 4 * i);
    let (dim, hidden, out) = (word(0)?, word(1)?, word(2)?);
    if dim != WINDOW_DIM || hidden == 0 || out == 0 {
        return None;
    }
    let sizes = [dim, dim, hidden * dim, hidden, out * hidden, out];
    let floats = sealed::f32s(body.get(HEADER - MAGIC.len()..)?)?;
    if floats.len() != sizes.iter().sum::<usize>() || !floats.iter().all(|x| x.is_finite()) {
        return None;
    }
    let mut rest = floats.as_slice();
    let mut take = |n: usize| {
        let (head, tail) = rest.split_at(n);
        rest = tail;
        head.to_vec()
    };
    Some(MotionEncoder {
        hidden,
        out,
        mean: take(sizes[0]),
        scale: take(sizes[1]),
        w1: take(sizes[2]),
        b1: take(sizes[3]),
        w2: take(sizes[4]),
        b2: take(sizes[5]),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::library::Library;
    use crate::text::BuiltinEncoder;

    fn few_clips() -> Vec<Clip> {
        let library = Library::builtin();
        ["walk_forward", "wave", "squat"]
            .iter()
            .filter_map(|a| {
                library
                    .clips
                    .iter()
                    .find(|c| c.action.as_deref() == Some(*a))
            })
            .cloned()
            .collect()
    }

    #[test]
    fn stored_encoder_reads_back_and_a_corrupt_one_is_retrained() {
        let dir = tempfile::tempdir().expect("temp dir");
        let clips = few_clips();
        let text = BuiltinEncoder::new(crate::library::ActionSet::builtin());
        let first = load_or_train(Some(dir.path()), "h", &clips, &text, 4).expect("trains");
        let path = cache_path(dir.path(), "h", &clips, &text, 4);
        assert_eq!(
            from_bytes(&std::fs::read(&path).expect("stored")),
            Some(first.clone())
        );
        let mut bytes = std::fs::read(&path).expect("stored");
        let mid = bytes.len() / 2;
        bytes[mid] ^= 0x55;
        std::fs::write(&path, &bytes).expect("corrupts");
        assert!(from_bytes(&bytes).is_none());
        let again = load_or_train(Some(dir.path()), "h", &clips, &text, 4).expect("retrains");
        assert_eq!(again, first, "training is seeded");
        assert!(from_bytes(&std::fs::read(&path).expect("rewritten")).is_some());
        assert_ne!(path, cache_path(dir.path(), "h", &clips, &text, 3));
        assert_ne!(path, cache_path(dir.path(), "other", &clips, &text, 4));
    }
}
