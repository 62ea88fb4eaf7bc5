//! Text encoders and SemAligner retrieval.
//!
//! A `TextEncoder` turns a sentence into an L2-normalised vector; the
//! built-in one needs no download, the sentence encoder runs a BERT-family
//! model (all-MiniLM-L6-v2) from its safetensors in Rust, the ONNX one runs
//! an exported sentence encoder through ONNX Runtime. `SemAligner` indexes the
//! demonstrations' texts so the generator's context holds the ones that fit a
//! planned segment best.
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::sync::Arc;

pub mod aligner;
pub mod bert;
pub mod builtin;
pub mod onnx;
pub mod remembered;
pub mod sentence;

pub use aligner::{Projection, SemAligner};
pub use builtin::{BuiltinEncoder, DEFAULT_HASH_DIM, Lexicon};
pub use remembered::RememberedEncoder;

/// Turns text into an L2-normalised embedding.
pub trait TextEncoder: Send + Sync {
    fn name(&self) -> String;
    /// What its embeddings depend on (the model's files, not only where they
    /// are), so remembered embeddings are never taken from another model.
    fn fingerprint(&self) -> String {
        self.name()
    }
    fn dim(&self) -> usize;
    /// L2-normalised; the zero vector only for text with nothing to embed.
    fn encode(&self, text: &str) -> Vec<f32>;
    fn encode_batch(&self, texts: &[&str]) -> Vec<Vec<f32>> {
        texts.iter().map(|t| self.encode(t)).collect()
    }
}

/// Cosine similarity; 0 when either vector is zero or the lengths differ.
pub fn cosine(a: &[f32], b: &[f32]) -> f32 {
    if a.len() != b.len() {
        return 0.0;
    }
    let (mut dot, mut na, mut nb) = (0.0f32, 0.0f32, 0.0f32);
    for (x, y) in a.iter().zip(b) {
        dot += x * y;
        na += x * x;
        nb += y * y;
    }
    if na <= f32::EPSILON || nb <= f32::EPSILON {
        return 0.0;
    }
    (dot / (na.sqrt() * nb.sqrt())).clamp(-1.0, 1.0)
}

/// Scales `v` to unit length in place (a zero vector stays zero).
pub fn normalize(v: &mut [f32]) {
    let n = v.iter().map(|x| x * x).sum::<f32>().sqrt();
    if n > f32::EPSILON {
        v.iter_mut().for_each(|x| *x /= n);
    }
}

/// Why the configured text encoder could not be built.
#[derive(Debug, thiserror::Error)]
pub enum TextError {
    #[error(transparent)]
    Onnx(#[from] onnx::OnnxError),
    #[error(transparent)]
    Projection(#[from] aligner::ProjectionError),
    #[error(transparent)]
    Sentence(#[from] sentence::SentenceError),
    #[error(
        "`[text] encoder = \"minilm\"` needs the model: run `icmpg models install minilm --from PATH` or `icmpg models fetch minilm`"
    )]
    NoCacheDir,
    #[error(
        "`[text] encoder = \"onnx\"` needs a model: set `[text] model_dir`, or run `icmpg models fetch minilm`"
    )]
    NoModelDir,
}

/// Where `icmpg models install minilm` and `icmpg models fetch minilm` put
/// the sentence encoder.
pub fn default_model_dir() -> Option<PathBuf> {
    crate::io::paths::cache_dir().map(|c| c.join("models").join("minilm"))
}

/// The encoder the settings ask for.
pub fn encoder_from_settings(
    settings: &TextSettings,
    actions: &crate::library::actions::ActionSet,
) -> Result<Arc<dyn TextEncoder>, TextError> {
    Ok(match &settings.encoder {
        EncoderKind::Builtin => Arc::new(BuiltinEncoder::with_lexicon(
            Lexicon::from_actions(actions),
            settings.hash_dim,
        )),
        EncoderKind::Onnx => {
            let dir = settings
                .model_dir
                .clone()
                .or_else(default_model_dir)
                .ok_or(TextError::NoModelDir)?;
            Arc::new(onnx::OnnxTextEncoder::load(
                &dir,
                settings.ort_library.as_deref(),
                settings.max_tokens,
            )?)
        }
        EncoderKind::Minilm => {
            let dir = default_model_dir().ok_or(TextError::NoCacheDir)?;
            Arc::new(sentence::SentenceEncoder::load(&dir, settings.max_tokens)?)
        }
        EncoderKind::Folder(dir) => {
            Arc::new(sentence::SentenceEncoder::load(dir, settings.max_tokens)?)
        }
    })
}

/// SemAligner over S_dem, through the fitted projection when one is set.
pub fn aligner_from_settings(
    settings: &TextSettings,
    encoder: Arc<dyn TextEncoder>,
    demonstrations: &crate::tokens::Demonstrations,
) -> Result<SemAligner, TextError> {
    let projection = match &settings.aligner_projection {
        Some(path) => Some(Projection::load(path, encoder.as_ref())?),
        None => None,
    };
    let aligner = SemAligner::new(encoder, demonstrations);
    Ok(match projection {
        Some(p) => aligner.with_projection(p),
        None => aligner,
    })
}

/// Which text encoder runs: `"builtin"`, `"minilm"` (the installed
/// all-MiniLM-L6-v2), `"onnx"`, or the path of a sentence model folder.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(from = "String", into = "String")]
pub enum EncoderKind {
    /// Hashed n-grams plus the action lexicon; no download.
    #[default]
    Builtin,
    /// all-MiniLM-L6-v2 from the cache's `models/minilm`.
    Minilm,
    /// A sentence encoder (`model.onnx` + `tokenizer.json`) through ONNX Runtime.
    Onnx,
    /// A sentence-transformers folder (config.json, model.safetensors, tokenizer.json).
    Folder(PathBuf),
}

impl From<String> for EncoderKind {
    fn from(s: String) -> EncoderKind {
        match s.as_str() {
            "builtin" => EncoderKind::Builtin,
            "minilm" => EncoderKind::Minilm,
            "onnx" => EncoderKind::Onnx,
            _ => EncoderKind::Folder(PathBuf::from(s)),
        }
    }
}

impl From<EncoderKind> for String {
    fn from(k: EncoderKind) -> String {
        match k {
            EncoderKind::Builtin => "builtin".into(),
            EncoderKind::Minilm => "minilm".into(),
            EncoderKind::Onnx => "onnx".into(),
            EncoderKind::Folder(p) => p.display().to_string(),
        }
    }
}

/// Which text encoder to use (the `[text]` table of the settings file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TextSettings {
    pub encoder: EncoderKind,
    /// Folder holding `model.onnx` and `tokenizer.json`; empty means the
    /// cache's `models/minilm` (what `icmpg models fetch minilm` fills).
    pub model_dir: Option<PathBuf>,
    /// ONNX Runtime's shared library; when unset, `ORT_DYLIB_PATH` and then
    /// the `onnxruntime` Python wheel are tried.
    pub ort_library: Option<PathBuf>,
    /// Hashed dimensions of the built-in encoder (the lexicon adds one per action).
    pub hash_dim: usize,
    /// Longest input the sentence and ONNX encoders see, in tokenizer tokens.
    pub max_tokens: usize,
    /// A projection fitted by `icmpg library train-aligner`, applied to
    /// every embedding SemAligner compares.
    pub aligner_projection: Option<PathBuf>,
}

impl Default for TextSettings {
    fn default() -> Self {
        TextSettings {
            encoder: EncoderKind::Builtin,
            model_dir: None,
            ort_library: None,
            hash_dim: DEFAULT_HASH_DIM,
            max_tokens: 128,
            aligner_projection: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_build_the_builtin_encoder_and_name_a_missing_model() {
        let actions = crate::library::actions::ActionSet::builtin();
        let enc = encoder_from_settings(&TextSettings::default(), actions).expect("builtin");
        assert_eq!(enc.dim(), DEFAULT_HASH_DIM + actions.len());
        let settings = TextSettings {
            encoder: EncoderKind::Onnx,
            model_dir: Some("/nonexistent/minilm".into()),
            ..TextSettings::default()
        };
        let err = encoder_from_settings(&settings, actions)
            .err()
            .expect("no model there");
        assert!(err.to_string().contains("/nonexistent/minilm"), "{err}");
        let settings = TextSettings {
            aligner_projection: Some("/nonexistent/p.json".into()),
            ..TextSettings::default()
        };
        let err = aligner_from_settings(&settings, enc, &Default::default())
            .err()
            .expect("no projection there");
        assert!(err.to_string().contains("/nonexistent/p.json"), "{err}");
    }

    #[test]
    fn the_encoder_setting_reads_names_and_paths() {
        let parse = |v: &str| -> EncoderKind {
            let t: TextSettings = toml::from_str(&format!("encoder = {v:?}")).expect("parses");
            t.encoder
        };
        assert_eq!(parse("builtin"), EncoderKind::Builtin);
        assert_eq!(parse("minilm"), EncoderKind::Minilm);
        assert_eq!(parse("onnx"), EncoderKind::Onnx);
        assert_eq!(parse("/m/x"), EncoderKind::Folder("/m/x".into()));
        let settings = TextSettings {
            encoder: EncoderKind::Folder("/nonexistent/bert".into()),
            ..TextSettings::default()
        };
        let back: TextSettings = toml::from_str(&toml::to_string(&settings).unwrap()).unwrap();
        assert_eq!(back, settings);
        let actions = crate::library::actions::ActionSet::builtin();
        let err = encoder_from_settings(&settings, actions)
            .err()
            .expect("no model there")
            .to_string();
        assert!(
            err.contains("/nonexistent/bert") && err.contains("config.json"),
            "{err}"
        );
    }

    #[test]
    fn cosine_of_parallel_opposite_and_degenerate_vectors() {
        assert!((cosine(&[1.0, 2.0], &[2.0, 4.0]) - 1.0).abs() < 1e-6);
        assert!((cosine(&[1.0, 0.0], &[-3.0, 0.0]) + 1.0).abs() < 1e-6);
        assert_eq!(cosine(&[0.0, 0.0], &[1.0, 0.0]), 0.0);
        assert_eq!(cosine(&[1.0], &[1.0, 0.0]), 0.0);
    }
}
