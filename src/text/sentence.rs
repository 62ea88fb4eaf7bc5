//! Sentence encoders from a model folder as sentence-transformers saves it
//! (all-MiniLM-L6-v2 and its kin): `config.json`, `model.safetensors` and
//! `tokenizer.json`, with the pooling of `1_Pooling/config.json` (mean when
//! the folder has none). Each sentence runs unpadded through the BERT
//! forward pass; embeddings are L2-normalised. Remembering texts asked for
//! again is `RememberedEncoder`'s work, which wraps every sentence model.
use super::bert::{Bert, BertConfig, BertError, mean_rows};
use super::{TextEncoder, normalize};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// The files a model folder must hold.
pub const REQUIRED_FILES: [&str; 3] = ["config.json", "model.safetensors", "tokenizer.json"];

#[derive(Debug, thiserror::Error)]
pub enum SentenceError {
    #[error(
        "the sentence model folder {dir} has no {file}; it needs {}: install one with `icmpg models install minilm --from PATH`",
        REQUIRED_FILES.join(", ")
    )]
    Missing { dir: String, file: &'static str },
    #[error(transparent)]
    Bert(#[from] BertError),
    #[error("cannot load the tokenizer {path}: {reason}")]
    Tokenizer { path: String, reason: String },
    #[error("{path}: {reason}")]
    Pooling { path: String, reason: String },
    #[error("tokenizing {text:?} failed: {reason}")]
    Encode { text: String, reason: String },
}

/// How token states become one sentence vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pooling {
    Mean,
    Cls,
    Max,
}

impl Pooling {
    /// Reads sentence-transformers' pooling config (`1_Pooling/config.json`);
    /// mean pooling when the folder has none.
    pub fn from_folder(dir: &Path) -> Result<Pooling, SentenceError> {
        let path = dir.join("1_Pooling").join("config.json");
        let Ok(text) = std::fs::read_to_string(&path) else {
            return Ok(Pooling::Mean);
        };
        let bad = |reason: String| SentenceError::Pooling {
            path: path.display().to_string(),
            reason,
        };
        let v: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| bad(format!("not JSON: {e}")))?;
        let on = |key: &str| v[key].as_bool().unwrap_or(false);
        let modes = [
            ("pooling_mode_mean_tokens", Pooling::Mean),
            ("pooling_mode_cls_token", Pooling::Cls),
            ("pooling_mode_max_tokens", Pooling::Max),
        ];
        let chosen: Vec<Pooling> = modes
            .iter()
            .filter(|(k, _)| on(k))
            .map(|(_, p)| *p)
            .collect();
        let others = [
            "pooling_mode_mean_sqrt_len_tokens",
            "pooling_mode_weightedmean_tokens",
            "pooling_mode_lasttoken",
        ];
        if let Some(k) = others.iter().find(|k| on(k)) {
            return Err(bad(format!(
                "{k} is not supported (mean, cls or max pooling)"
            )));
        }
        match chosen.as_slice() {
            [one] => Ok(*one),
            [] => Err(bad("turns on no pooling mode".into())),
            _ => Err(bad("turns on more than one pooling mode".into())),
        }
    }

    fn pool(self, states: &ndarray::Array2<f32>) -> Vec<f32> {
        match self {
            Pooling::Mean => mean_rows(states),
            Pooling::Cls => states.row(0).to_vec(),
            Pooling::Max => states
                .columns()
                .into_iter()
                .map(|c| c.fold(f32::NEG_INFINITY, |m, &v| m.max(v)))
                .collect(),
        }
    }
}

/// The first of the required files a folder lacks.
pub fn missing_file(dir: &Path) -> Option<&'static str> {
    REQUIRED_FILES.into_iter().find(|f| !dir.join(f).is_file())
}

/// A BERT sentence encoder loaded from a model folder.
pub struct SentenceEncoder {
    dir: PathBuf,
    bert: Bert,
    tokenizer: tokenizers::Tokenizer,
    pooling: Pooling,
    fingerprint: String,
}

impl SentenceEncoder {
    /// Loads and checks `dir`; `max_tokens` bounds each sentence (and the
    /// model's position table bounds it too).
    pub fn load(dir: &Path, max_tokens: usize) -> Result<SentenceEncoder, SentenceError> {
        if let Some(file) = missing_file(dir) {
            return Err(SentenceError::Missing {
                dir: dir.display().to_string(),
                file,
            });
        }
        let config = BertConfig::load(&dir.join("config.json"))?;
        let pooling = Pooling::from_folder(dir)?;
        let tokenizer_path = dir.join("tokenizer.json");
        let tok_err = |reason: String| SentenceError::Tokenizer {
            path: tokenizer_path.display().to_string(),
            reason,
        };
        let mut tokenizer = tokenizers::Tokenizer::from_file(&tokenizer_path)
            .map_err(|e| tok_err(e.to_string()))?;
        if tokenizer.get_vocab_size(true) > config.vocab_size {
            return Err(tok_err(format!(
                "it knows {} tokens but config.json's vocab_size is {}",
                tokenizer.get_vocab_size(true),
                config.vocab_size
            )));
        }
        // Saved tokenizers often pad every input to a fixed length; each
        // sentence runs alone here, so padding would only add work.
        tokenizer.with_padding(None);
        let limit = max_tokens.clamp(2, config.max_position_embeddings);
        tokenizer
            .with_truncation(Some(tokenizers::TruncationParams {
                max_length: limit,
                ..Default::default()
            }))
            .map_err(|e| tok_err(e.to_string()))?;
        let bert = Bert::load(config, &dir.join("model.safetensors"))?;
        Ok(SentenceEncoder {
            fingerprint: fingerprint(dir, limit, &pooling),
            dir: dir.to_path_buf(),
            bert,
            tokenizer,
            pooling,
        })
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Token ids and type ids as the model sees them (with [CLS] and [SEP]).
    pub fn tokenize(&self, text: &str) -> Result<(Vec<u32>, Vec<u32>), SentenceError> {
        let enc = self
            .tokenizer
            .encode(text, true)
            .map_err(|e| SentenceError::Encode {
                text: text.to_string(),
                reason: e.to_string(),
            })?;
        Ok((enc.get_ids().to_vec(), enc.get_type_ids().to_vec()))
    }

    /// One sentence through the model.
    pub fn try_encode(&self, text: &str) -> Result<Vec<f32>, SentenceError> {
        let (ids, types) = self.tokenize(text)?;
        if ids.is_empty() {
            return Ok(vec![0.0; self.dim()]);
        }
        let mut v = self.pooling.pool(&self.bert.forward(&ids, &types));
        normalize(&mut v);
        Ok(v)
    }
}

/// The model's config and tokenizer, its weights' size, the pooling and the
/// token limit: what a sentence's embedding depends on, read in milliseconds.
fn fingerprint(dir: &Path, limit: usize, pooling: &Pooling) -> String {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    for file in ["config.json", "tokenizer.json"] {
        h.update(std::fs::read(dir.join(file)).unwrap_or_default());
    }
    let weights = std::fs::metadata(dir.join("model.safetensors")).map_or(0, |m| m.len());
    h.update(weights.to_le_bytes());
    h.update(format!("{pooling:?} {limit}").as_bytes());
    format!("bert {}", hex::encode(&h.finalize()[..16]))
}

impl TextEncoder for SentenceEncoder {
    fn name(&self) -> String {
        format!("bert({})", self.dir.display())
    }

    fn fingerprint(&self) -> String {
        self.fingerprint.clone()
    }

    fn dim(&self) -> usize {
        self.bert.config().hidden_size
    }

    fn encode(&self, text: &str) -> Vec<f32> {
        self.encode_batch(&[text])
            .pop()
            .unwrap_or_else(|| vec![0.0; self.dim()])
    }

    /// The texts run in parallel. A text the tokenizer refuses embeds as
    /// zeros with a warning.
    fn encode_batch(&self, texts: &[&str]) -> Vec<Vec<f32>> {
        texts
            .par_iter()
            .map(|text| {
                self.try_encode(text).unwrap_or_else(|e| {
                    tracing::warn!("{e}");
                    vec![0.0; self.dim()]
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_folder_without_weights_is_named_with_the_missing_file() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("config.json"), "{}").unwrap();
        let err = SentenceEncoder::load(dir.path(), 128)
            .err()
            .expect("incomplete");
        let msg = err.to_string();
        assert!(msg.contains("model.safetensors"), "{msg}");
        assert!(msg.contains(&dir.path().display().to_string()), "{msg}");
    }

    #[test]
    fn pooling_follows_the_sentence_transformers_config() {
        let dir = tempfile::tempdir().unwrap();
        assert_eq!(Pooling::from_folder(dir.path()).unwrap(), Pooling::Mean);
        std::fs::create_dir(dir.path().join("1_Pooling")).unwrap();
        let cfg = dir.path().join("1_Pooling/config.json");
        std::fs::write(&cfg, r#"{"pooling_mode_cls_token": true}"#).unwrap();
        assert_eq!(Pooling::from_folder(dir.path()).unwrap(), Pooling::Cls);
        std::fs::write(&cfg, r#"{"pooling_mode_mean_sqrt_len_tokens": true}"#).unwrap();
        let err = Pooling::from_folder(dir.path()).unwrap_err().to_string();
        assert!(err.contains("mean_sqrt_len"), "{err}");
        let states = ndarray::Array2::from_shape_vec((2, 2), vec![1.0, 4.0, 3.0, 0.0]).unwrap();
        assert_eq!(Pooling::Mean.pool(&states), vec![2.0, 2.0]);
        assert_eq!(Pooling::Max.pool(&states), vec![3.0, 4.0]);
        assert_eq!(Pooling::Cls.pool(&states), vec![1.0, 4.0]);
    }
}
