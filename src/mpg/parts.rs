//! Every part the loop runs against, built once from the settings.

use super::fsm::Proposed;
use super::types::{Backends, SegmentState};
use crate::config::Config;
use crate::io::export::FootLock;
use crate::library::labels::ActiveLibrary;
use crate::library::labels::load_active;
use crate::library::store::StoreError;
use crate::llm::offline::ActionIndex;
use crate::llm::{Demonstration, Generator, LlmError, Planner, Proposals};
use crate::motion::{Motion, Pose, Skeleton};
use crate::physics::{SimState, Simulator};
use crate::semantic::{SemanticScorer, SemanticSettings};
use crate::text::{SemAligner, TextError};
use crate::tokens::cache::{cache_path, load_or_train, train_for};
use crate::tokens::foot_lock::grounded_share;
use crate::tokens::{Codebook, Demonstrations, LabelledClip, Token, TokensError, teaches};
use glam::{Quat, Vec3};
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};
use thiserror::Error;

#[derive(Debug, Error)]
pub enum PartsError {
    #[error(transparent)]
    Library(#[from] StoreError),
    #[error(transparent)]
    Codebook(#[from] TokensError),
    #[error(transparent)]
    Text(#[from] TextError),
    #[error(transparent)]
    Scorer(#[from] crate::semantic::SemanticError),
    #[error(transparent)]
    Backend(#[from] LlmError),
    #[error(transparent)]
    Lexicon(#[from] crate::llm::offline::LexiconError),
}

/// How the parts came to be: trained now, or the codebook read from the cache.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuildReport {
    pub from_cache: bool,
    pub elapsed: Duration,
}

/// The library, codebook, demonstrations, retrieval index, scorer, planner,
/// generator and simulator of one configuration.
pub struct Parts {
    /// Name and content hash of the active libraries.
    pub library: String,
    /// The active libraries' clips, their sources and the action set.
    pub active: ActiveLibrary,
    pub codebook: Codebook,
    pub demonstrations: Demonstrations,
    /// `library/clip` of each of `demonstrations.s_dem`, in order.
    pub demo_clips: Vec<String>,
    /// Retrieval over `demonstrations.s_dem` (S_dem for each segment).
    pub aligner: SemAligner,
    pub scorer: Arc<dyn SemanticScorer>,
    pub planner: Arc<dyn Planner>,
    pub generator: Arc<dyn Generator>,
    pub simulator: Simulator,
    pub build: BuildReport,
}

impl Parts {
    /// Every part as the settings ask: the active libraries (`[library]
    /// active`), their codebook (cached in the user cache dir by the
    /// libraries' content hash), demonstrations, action set, text encoder,
    /// retrieval, semantic scorer, planner, generator and simulator.
    pub fn from_config(config: &Config) -> Result<Parts, PartsError> {
        Parts::build_in(config, crate::io::paths::cache_dir().as_deref())
    }

    /// As `from_config`, with the codebook and the motion encoder cached in `cache_dir`.
    pub fn build(config: &Config, cache_dir: &Path) -> Result<Parts, PartsError> {
        Parts::build_in(config, Some(cache_dir))
    }

    /// How the parts were had, for a person: from the cache or built, and
    /// how long it took.
    pub fn build_summary(&self) -> String {
        let name = &self.active.name;
        let secs = self.build.elapsed.as_secs_f64();
        if self.build.from_cache {
            format!("library `{name}`: loaded from the cache in {secs:.2} s")
        } else {
            format!(
                "library `{name}`: built its codebook and index in {secs:.2} s (cached for next time)"
            )
        }
    }

    fn build_in(config: &Config, cache_dir: Option<&Path>) -> Result<Parts, PartsError> {
        let started = Instant::now();
        let active = load_active(&config.library)?;
        let library = &active.library;
        let hash = library.content_hash();
        let train = || train_for(library, &config.codebook);
        let (codebook, from_cache) = match cache_dir {
            Some(dir) => {
                let cached = cache_path(dir, &hash, &config.codebook).is_file();
                let book = load_or_train(dir, &hash, &config.codebook, train)?;
                (book, cached)
            }
            None => (train(), false),
        };
        let foot_lock = config
            .export
            .foot_lock
            .applies(match config.export.foot_lock {
                FootLock::Auto => grounded_share(library.clips.iter().map(|c| &c.motion)),
                FootLock::Always | FootLock::Never => 0.0,
            });
        let codebook = codebook.with_foot_lock(foot_lock);
        let mut parts = Parts::assemble(config, active, codebook, cache_dir)?;
        parts.build = BuildReport {
            from_cache,
            elapsed: started.elapsed(),
        };
        Ok(parts)
    }

    fn assemble(
        config: &Config,
        active: ActiveLibrary,
        codebook: Codebook,
        cache_dir: Option<&Path>,
    ) -> Result<Parts, PartsError> {
        let clips = active.tagged.iter().map(|c| LabelledClip {
            text: &c.text,
            action: c.action.as_deref(),
            side: crate::tokens::side_of(c),
            motion: &c.motion,
        });
        let demonstrations = Demonstrations::from_clips(clips, &codebook);
        let demo_clips = (0..active.tagged.len())
            .filter(|&i| teaches(&active.tagged[i].text, &active.tagged[i].motion))
            .map(|i| active.clip_id(i))
            .collect();
        let actions = &active.actions;
        let encoder = crate::text::encoder_from_settings(&config.text, actions)?;
        // A sentence model's embeddings of the action set and the labels are
        // the same every run: kept on disk, they cost a read, not seconds.
        let remembered = match (&config.text.encoder, cache_dir) {
            (crate::text::EncoderKind::Builtin, _) => None,
            (_, Some(dir)) => Some(Arc::new(crate::text::RememberedEncoder::new(
                encoder.clone(),
                dir,
            ))),
            (_, None) => Some(Arc::new(crate::text::RememberedEncoder::in_memory(
                encoder.clone(),
            ))),
        };
        let encoder: Arc<dyn crate::text::TextEncoder> = match &remembered {
            Some(r) => r.clone(),
            None => encoder,
        };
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
            &active.library,
            cache_dir,
        )?;
        let config_dir = crate::io::paths::config_dir();
        let prompt_dir = config_dir.as_ref().map(|d| d.join("prompts"));
        let lexicon = crate::llm::offline::Lexicon::load(config_dir.as_deref())?;
        let (planner, generator) = crate::llm::backend::from_settings(
            &config.llm,
            // The built-in encoder knows only the word lists' words, so its
            // cosines are no match; it still finds the closest action for a
            // word nothing knows.
            match config.text.encoder {
                crate::text::EncoderKind::Builtin => {
                    ActionIndex::from_action_set_with(actions, lexicon)?
                        .with_closest_encoder(aligner.encoder())
                }
                _ => ActionIndex::from_action_set_with(actions, lexicon)?
                    .with_encoder(aligner.encoder()),
            },
            prompt_dir.as_deref().filter(|d| d.is_dir()),
        )?;
        if let Some(Err(e)) = remembered.map(|r| r.save()) {
            tracing::warn!("the text embeddings could not be kept for the next run: {e}");
        }
        let hash = active.library.content_hash();
        Ok(Parts {
            library: format!("{} ({})", active.name, &hash[..hash.len().min(12)]),
            active,
            codebook,
            demonstrations,
            demo_clips,
            aligner,
            scorer,
            planner,
            generator,
            simulator: Simulator::new(&config.physics),
            build: BuildReport {
                from_cache: false,
                elapsed: Duration::ZERO,
            },
        })
    }

    /// Where a planned segment's motion comes from: the library its action
    /// came from and the clips of its `k` demonstrations (S_dem).
    pub fn provenance(&self, segment: &mut SegmentState, k: usize) {
        segment.detail.library = Some(self.active.action_source(&segment.action).to_string());
        segment.detail.demo_clips = self
            .aligner
            .retrieve(&segment.text, k)
            .into_iter()
            .filter_map(|d| {
                let i = self.demonstrations.s_dem.iter().position(|x| x == d)?;
                self.demo_clips.get(i).cloned()
            })
            .collect();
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
            .cloned()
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
