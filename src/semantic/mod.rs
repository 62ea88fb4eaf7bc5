//! The semantic reward R_sem: how well a motion matches its words, as the
//! cosine between the text's embedding and the summed embedding of `N_G`
//! key frames of the motion.
use crate::library::Library;
use crate::motion::Motion;
use crate::tokens::Token;
use serde::{Deserialize, Serialize};

pub mod builtin;
pub mod cache;
pub mod encoder;
pub mod features;
pub mod onnx;
pub mod onnx_decoder;
pub mod train;

pub use builtin::BuiltinScorer;
pub use encoder::MotionEncoder;

/// Why the configured scorer could not be built.
#[derive(Debug, thiserror::Error)]
pub enum SemanticError {
    #[error(transparent)]
    Onnx(#[from] crate::text::onnx::OnnxError),
    #[error("storing the trained motion encoder: {0}")]
    CacheWrite(crate::io::IoError),
}

/// Scores a candidate against the text of its segment.
pub trait SemanticScorer: Send + Sync {
    fn name(&self) -> String;
    /// R_sem, a cosine in [-1, 1]. `tokens` and `motion` are the same
    /// candidate: the token ids and their decoded motion.
    fn score(&self, text: &str, tokens: &[Token], motion: &Motion) -> f32;
}

/// The scorer the settings ask for. The built-in one trains its motion
/// encoder on `library` against `encoder` (cached in `cache_dir`, trained
/// every time without one); the ONNX one brings its own text encoder.
pub fn scorer_from_settings(
    settings: &SemanticSettings,
    text: &crate::text::TextSettings,
    encoder: std::sync::Arc<dyn crate::text::TextEncoder>,
    library: &Library,
    cache_dir: Option<&std::path::Path>,
) -> Result<std::sync::Arc<dyn SemanticScorer>, SemanticError> {
    Ok(match settings.scorer {
        ScorerKind::Builtin => {
            let model = cache::load_or_train(
                cache_dir,
                &library.content_hash(),
                &library.clips,
                encoder.as_ref(),
                settings.key_frames,
            )?;
            std::sync::Arc::new(BuiltinScorer::new(encoder, model, settings.key_frames))
        }
        ScorerKind::Onnx => {
            let dir = settings.model_dir.clone().ok_or_else(|| {
                crate::text::onnx::OnnxError::Model {
                    path: "`[semantic] model_dir`".into(),
                    reason: "it is unset; point it at a folder with image.onnx, text.onnx and tokenizer.json".into(),
                }
            })?;
            std::sync::Arc::new(onnx::OnnxImageScorer::load(
                &dir,
                text.ort_library.as_deref(),
                settings,
                text.max_tokens,
            )?)
        }
    })
}

/// Key frames sampled from `frames` frames: the centres of `n` equal spans.
pub fn key_frames(frames: usize, n: usize) -> Vec<usize> {
    if frames == 0 || n == 0 {
        return Vec::new();
    }
    (0..n)
        .map(|j| (((2 * j + 1) * frames) / (2 * n)).min(frames - 1))
        .collect()
}

/// Which scorer runs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ScorerKind {
    /// A motion encoder over the decoded motion's kinematics, trained on the
    /// active library against the text encoder; no download.
    #[default]
    Builtin,
    /// A CLIP-style image and text encoder pair on rendered key frames.
    Onnx,
}

/// Which semantic scorer to use (the `[semantic]` table of the settings file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SemanticSettings {
    pub scorer: ScorerKind,
    /// Key frames per candidate (N_G).
    pub key_frames: usize,
    /// Folder with `image.onnx`, `text.onnx` and `tokenizer.json` for the ONNX scorer.
    pub model_dir: Option<std::path::PathBuf>,
    /// Side of the square image each key frame is rendered to.
    pub image_size: u32,
}

impl Default for SemanticSettings {
    fn default() -> Self {
        SemanticSettings {
            scorer: ScorerKind::Builtin,
            key_frames: 4,
            model_dir: None,
            image_size: 224,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_frames_spread_over_the_motion() {
        assert_eq!(key_frames(32, 4), vec![4, 12, 20, 28]);
        assert_eq!(key_frames(2, 4), vec![0, 0, 1, 1]);
        assert!(key_frames(0, 4).is_empty());
    }
}
