//! Embeddings remembered, per encoder: a plan or a step asks for the same
//! texts again, and a sentence model takes seconds to embed an action set and
//! a library's labels, the same texts every run. With a cache dir they are
//! kept on disk between runs, in a file under a hash of the encoder's
//! fingerprint; one that does not read back exactly is ignored and written
//! anew.
use super::TextEncoder;
use crate::io::sealed;
use sha2::{Digest, Sha256};
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

const MAGIC: &[u8; 8] = b"ICMPGTE\x01";

/// An encoder whose embeddings are remembered, and read from and saved to a
/// file when it has one.
pub struct RememberedEncoder {
    inner: Arc<dyn TextEncoder>,
    path: Option<PathBuf>,
    memory: Mutex<Memory>,
}

#[derive(Default)]
struct Memory {
    embeddings: HashMap<String, Vec<f32>>,
    /// Texts embedded since the file was read.
    fresh: usize,
}

impl RememberedEncoder {
    /// `inner` with the embeddings its file in `cache_dir` holds.
    pub fn new(inner: Arc<dyn TextEncoder>, cache_dir: &Path) -> RememberedEncoder {
        let path = file_for(cache_dir, inner.as_ref());
        let embeddings = std::fs::read(&path)
            .ok()
            .and_then(|bytes| from_bytes(&bytes, inner.dim()))
            .unwrap_or_default();
        RememberedEncoder {
            inner,
            path: Some(path),
            memory: Mutex::new(Memory {
                embeddings,
                fresh: 0,
            }),
        }
    }

    /// `inner` remembering in memory only (no cache dir to keep a file in).
    pub fn in_memory(inner: Arc<dyn TextEncoder>) -> RememberedEncoder {
        RememberedEncoder {
            inner,
            path: None,
            memory: Mutex::default(),
        }
    }

    /// How many embeddings it holds.
    pub fn len(&self) -> usize {
        self.memory().embeddings.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// Writes the file when texts were embedded since it was read.
    pub fn save(&self) -> Result<(), crate::io::IoError> {
        let Some(path) = &self.path else {
            return Ok(());
        };
        let bytes = {
            let mut memory = self.memory();
            if memory.fresh == 0 {
                return Ok(());
            }
            memory.fresh = 0;
            to_bytes(&memory.embeddings, self.inner.dim())
        };
        if let Some(folder) = path.parent() {
            std::fs::create_dir_all(folder).map_err(|source| crate::io::IoError::Write {
                path: folder.to_path_buf(),
                source,
            })?;
        }
        crate::io::atomic::write_atomic(path, &bytes)
    }

    fn memory(&self) -> std::sync::MutexGuard<'_, Memory> {
        self.memory.lock().unwrap_or_else(|p| p.into_inner())
    }
}

impl TextEncoder for RememberedEncoder {
    fn name(&self) -> String {
        self.inner.name()
    }

    fn fingerprint(&self) -> String {
        self.inner.fingerprint()
    }

    fn dim(&self) -> usize {
        self.inner.dim()
    }

    fn encode(&self, text: &str) -> Vec<f32> {
        self.encode_batch(&[text])
            .pop()
            .unwrap_or_else(|| vec![0.0; self.dim()])
    }

    /// Each text the memory lacks goes to the encoder once, all in one batch.
    fn encode_batch(&self, texts: &[&str]) -> Vec<Vec<f32>> {
        let missing: Vec<&str> = {
            let memory = self.memory();
            let mut asked = HashSet::new();
            texts
                .iter()
                .copied()
                .filter(|t| !memory.embeddings.contains_key(*t) && asked.insert(*t))
                .collect()
        };
        let memory = if missing.is_empty() {
            self.memory()
        } else {
            let embedded = self.inner.encode_batch(&missing);
            let mut memory = self.memory();
            for (text, v) in missing.iter().zip(embedded) {
                if memory.embeddings.insert(text.to_string(), v).is_none() {
                    memory.fresh += 1;
                }
            }
            memory
        };
        texts
            .iter()
            .map(|t| {
                memory
                    .embeddings
                    .get(*t)
                    .cloned()
                    .unwrap_or_else(|| vec![0.0; self.inner.dim()])
            })
            .collect()
    }
}

/// The file of an encoder in `cache_dir`, named by its fingerprint.
fn file_for(cache_dir: &Path, encoder: &dyn TextEncoder) -> PathBuf {
    let mut h = Sha256::new();
    h.update(MAGIC);
    h.update(encoder.fingerprint().as_bytes());
    h.update((encoder.dim() as u32).to_le_bytes());
    let key = hex::encode(&h.finalize()[..12]);
    cache_dir.join("text").join(format!("embeddings-{key}.bin"))
}

fn to_bytes(embeddings: &HashMap<String, Vec<f32>>, dim: usize) -> Vec<u8> {
    let mut texts: Vec<&String> = embeddings.keys().collect();
    texts.sort();
    let mut out = Vec::new();
    out.extend_from_slice(MAGIC);
    sealed::put_u32(&mut out, dim);
    sealed::put_u32(&mut out, texts.len());
    for text in texts {
        sealed::put_u32(&mut out, text.len());
        out.extend_from_slice(text.as_bytes());
        sealed::put_f32s(&mut out, &embeddings[text]);
    }
    sealed::seal(out)
}

fn from_bytes(bytes: &[u8], dim: usize) -> Option<HashMap<String, Vec<f32>>> {
    let body = sealed::unseal(bytes)?.strip_prefix(MAGIC)?;
    let mut at: usize = 0;
    let mut take = |n: usize| {
        let slice = body.get(at..at.checked_add(n)?)?;
        at += n;
        Some(slice)
    };
    let int = |bytes: &[u8]| sealed::u32_at(bytes, 0);
    if int(take(4)?)? != dim {
        return None;
    }
    let count = int(take(4)?)?;
    let mut out = HashMap::with_capacity(count.min(1 << 16));
    for _ in 0..count {
        let len = int(take(4)?)?;
        let text = std::str::from_utf8(take(len)?).ok()?.to_string();
        out.insert(text, sealed::f32s(take(dim * 4)?)?);
    }
    (at == body.len()).then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// The built-in encoder, counting the texts it is asked to embed.
    struct Counting {
        inner: crate::text::BuiltinEncoder,
        asked: AtomicUsize,
    }

    impl TextEncoder for Counting {
        fn name(&self) -> String {
            "counting".into()
        }
        fn dim(&self) -> usize {
            self.inner.dim()
        }
        fn encode(&self, text: &str) -> Vec<f32> {
            self.asked.fetch_add(1, Ordering::SeqCst);
            self.inner.encode(text)
        }
    }

    fn counting() -> Arc<Counting> {
        Arc::new(Counting {
            inner: crate::text::BuiltinEncoder::new(crate::library::ActionSet::builtin()),
            asked: AtomicUsize::new(0),
        })
    }

    #[test]
    fn embeddings_come_back_from_the_file_in_the_next_run() {
        let dir = tempfile::tempdir().unwrap();
        let texts = ["he walks forward", "he waves", "he sits down"];
        let first = counting();
        let cached = RememberedEncoder::new(first.clone(), dir.path());
        let embedded = cached.encode_batch(&texts);
        assert_eq!(first.asked.load(Ordering::SeqCst), 3);
        cached.save().unwrap();
        assert!(cached.path().is_some_and(Path::is_file));

        let second = counting();
        let again = RememberedEncoder::new(second.clone(), dir.path());
        assert_eq!(again.len(), 3);
        assert_eq!(again.encode_batch(&texts), embedded);
        assert_eq!(again.encode("he waves"), embedded[1]);
        assert_eq!(second.asked.load(Ordering::SeqCst), 0, "all from the file");
        // A new text still goes to the encoder, in its place in the batch.
        let mixed = again.encode_batch(&["he waves", "he jumps"]);
        assert_eq!(second.asked.load(Ordering::SeqCst), 1);
        assert_eq!(mixed[0], embedded[1]);
        assert_eq!(mixed[1], second.inner.encode("he jumps"));
    }

    #[test]
    fn a_damaged_file_is_ignored_and_written_anew() {
        let dir = tempfile::tempdir().unwrap();
        let cached = RememberedEncoder::new(counting(), dir.path());
        cached.encode("he bows");
        cached.save().unwrap();
        let file = cached.path().unwrap();
        let mut bytes = std::fs::read(file).unwrap();
        let middle = bytes.len() / 2;
        bytes[middle] ^= 0x40;
        std::fs::write(file, &bytes).unwrap();

        let encoder = counting();
        let reread = RememberedEncoder::new(encoder.clone(), dir.path());
        assert!(reread.is_empty(), "a damaged file is not trusted");
        reread.encode("he bows");
        assert_eq!(encoder.asked.load(Ordering::SeqCst), 1);
        reread.save().unwrap();
        assert_eq!(RememberedEncoder::new(counting(), dir.path()).len(), 1);
    }

    #[test]
    fn another_model_does_not_read_the_file() {
        struct Other(Arc<Counting>);
        impl TextEncoder for Other {
            fn name(&self) -> String {
                "counting".into()
            }
            fn fingerprint(&self) -> String {
                "counting, retrained".into()
            }
            fn dim(&self) -> usize {
                self.0.dim()
            }
            fn encode(&self, text: &str) -> Vec<f32> {
                self.0.encode(text)
            }
        }
        let dir = tempfile::tempdir().unwrap();
        let cached = RememberedEncoder::new(counting(), dir.path());
        cached.encode("he bows");
        cached.save().unwrap();
        let other = RememberedEncoder::new(Arc::new(Other(counting())), dir.path());
        assert!(other.is_empty());
        assert_ne!(other.path(), cached.path());
    }

    #[test]
    fn without_a_cache_dir_texts_asked_again_are_remembered_in_memory() {
        let encoder = counting();
        let remembered = RememberedEncoder::in_memory(encoder.clone());
        let first = remembered.encode_batch(&["he waves", "he bows", "he waves"]);
        assert_eq!(
            encoder.asked.load(Ordering::SeqCst),
            2,
            "one text asked twice"
        );
        assert_eq!(first[0], first[2]);
        assert_eq!(remembered.encode("he bows"), first[1]);
        assert_eq!(encoder.asked.load(Ordering::SeqCst), 2);
        assert!(remembered.path().is_none());
        remembered.save().unwrap();
    }
}
