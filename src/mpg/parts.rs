//! Every part the loop runs against, built once from the settings.

use super::fsm::Proposed;
use super::types::Backends;
use crate::config::Config;
use crate::library::{ActionSet, Library};
use crate::llm::offline::ActionIndex;
use crate::llm::{Demonstration, Generator, LlmError, Planner, Proposals};
use crate::motion::{Motion, Pose, Skeleton};
use crate::physics::{SimState, Simulator};
use crate::semantic::{SemanticScorer, SemanticSettings};
use crate::text::onnx::OnnxError;
use crate::text::{SemAligner, TextError};
use crate::tokens::{Codebook, Demonstrations, Token, TokensError};
use glam::{Quat, Vec3};
use std::path::Path;
use std::sync::Arc;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum PartsError {
    #[error(transparent)]
    Codebook(#[from] TokensError),
    #[error(transparent)]
    Text(#[from] TextError),
    #[error(transparent)]
    Scorer(#[from] OnnxError),
    #[error(transparent)]
    Backend(#[from] LlmError),
}

/// The library, codebook, demonstrations, retrieval index, scorer, planner,
/// generator and simulator of one configuration.
pub struct Parts {
    /// Name and content hash of the active library.
    pub library: String,
    pub codebook: Codebook,
    pub demonstrations: Demonstrations,
    /// Retrieval over `demonstrations.s_dem` (S_dem for each segment).
    pub aligner: SemAligner,
    pub scorer: Arc<dyn SemanticScorer>,
    pub planner: Arc<dyn Planner>,
    pub generator: Arc<dyn Generator>,
    pub simulator: Simulator,
}

impl Parts {
    /// Every part as the settings ask: the built-in library, its codebook
    /// (cached in the user cache dir), demonstrations, text encoder,
    /// retrieval, semantic scorer, planner, generator and simulator.
    pub fn from_config(config: &Config) -> Result<Parts, PartsError> {
        let library = Library::builtin();
        let codebook = crate::tokens::cache::load_or_build(&library, &config.codebook)?;
        Parts::assemble(config, library, codebook)
    }

    /// As `from_config`, with the codebook cached in `cache_dir`.
    pub fn build(config: &Config, cache_dir: &Path) -> Result<Parts, PartsError> {
        let library = Library::builtin();
        let motions = || library.clips.iter().map(|c| c.motion.clone()).collect();
        let codebook = crate::tokens::cache::load_or_train(
            cache_dir,
            &library.content_hash(),
            &config.codebook,
            motions,
        )?;
        Parts::assemble(config, library, codebook)
    }

    fn assemble(
        config: &Config,
        library: Library,
        codebook: Codebook,
    ) -> Result<Parts, PartsError> {
        let demonstrations = Demonstrations::build(&library, &codebook);
        let actions = ActionSet::builtin();
        let encoder = crate::text::encoder_from_settings(&config.text, actions)?;
        let aligner =
            crate::text::aligner_from_settings(&config.text, encoder.clone(), &demonstrations)?;
        // N_G is a loop setting: the scorer looks at `mpg.key_frames`.
        let semantic = SemanticSettings {
            key_frames: config.mpg.key_frames,
            ..config.semantic.clone()
        };
        let scorer = crate::semantic::scorer_from_settings(
            &semantic,
            &config.text,
            encoder,
            &demonstrations,
        )?;
        let prompt_dir = crate::io::paths::config_dir().map(|d| d.join("prompts"));
        let (planner, generator) = crate::llm::backend::from_settings(
            &config.llm,
            // The built-in encoder knows only the word lists' words: nothing to add.
            match config.text.encoder {
                crate::text::EncoderKind::Builtin => ActionIndex::from_action_set(actions),
                _ => ActionIndex::from_action_set(actions).with_encoder(aligner.encoder()),
            },
            prompt_dir.as_deref().filter(|d| d.is_dir()),
        )?;
        let hash = library.content_hash();
        Ok(Parts {
            library: format!("{} ({})", library.name, &hash[..hash.len().min(12)]),
            codebook,
            demonstrations,
            aligner,
            scorer,
            planner,
            generator,
            simulator: Simulator::new(&config.physics),
        })
    }

    pub fn backends(&self) -> Backends {
        Backends {
            planner: self.planner.name(),
            generator: self.generator.name(),
            scorer: self.scorer.name(),
            library: self.library.clone(),
        }
    }

    /// The body standing at rest on the floor at the origin, where decoding
    /// starts.
    pub fn initial_state(&self) -> SimState {
        let root = Vec3::new(0.0, Skeleton::smpl22().standing_pelvis_height(), 0.0);
        let pose: Pose = [Quat::IDENTITY; crate::motion::JOINTS];
        self.simulator.initial_state(root, &pose)
    }

    /// The body at rest in the last pose of `motion` (the origin's rest
    /// pose for an empty one).
    pub fn state_at_end_of(&self, motion: &Motion) -> SimState {
        match (motion.root.last(), motion.rotations.last()) {
            (Some(root), Some(pose)) => self.simulator.initial_state(*root, pose),
            _ => self.initial_state(),
        }
    }

    /// The `k` demonstrations most like `text` (S_dem).
    pub fn retrieve(&self, text: &str, k: usize) -> Vec<Demonstration> {
        self.aligner
            .retrieve(text, k)
            .into_iter()
            .map(|d| Demonstration {
                text: d.text.clone(),
                action: d.action.clone(),
                tokens: d.tokens.clone(),
            })
            .collect()
    }

    /// Proposals with every token outside the codebook removed and reported.
    pub fn checked(&self, proposals: Proposals) -> Proposed {
        let mut warnings = proposals.warnings;
        let mut dropped = proposals.dropped_tokens;
        let candidates = proposals
            .candidates
            .into_iter()
            .map(|c| {
                let before = c.len();
                let kept: Vec<Token> = c
                    .into_iter()
                    .filter(|&t| self.codebook.contains(t))
                    .collect();
                dropped += before - kept.len();
                kept
            })
            .collect();
        if dropped > 0 {
            warnings.push(format!(
                "{dropped} proposed tokens are not in the codebook (size {}) and were dropped",
                self.codebook.size()
            ));
        }
        Proposed {
            candidates,
            warnings,
        }
    }

    /// Tokens to motion from the origin (the final motion of a session).
    pub fn decode(&self, tokens: &[Token]) -> Motion {
        self.codebook.decode(tokens)
    }
}
