//! The built-in scorer: R_sem from the motion itself.
//!
//! The decoded motion's key windows go through the motion encoder (trained
//! on the active library against the text encoder, see `train`), and R_sem
//! is the cosine between that embedding and the text's. Token ids are never
//! looked at, so motion from anywhere (an LLM's tokens, an imported clip, a
//! BVH file) is judged the same way.
use super::SemanticScorer;
use super::encoder::MotionEncoder;
use super::features::key_window_features;
use crate::motion::Motion;
use crate::text::{TextEncoder, cosine};
use crate::tokens::Token;
use std::sync::{Arc, Mutex};

pub struct BuiltinScorer {
    text: Arc<dyn TextEncoder>,
    motion: MotionEncoder,
    key_frames: usize,
    /// The last segment text and its embedding: a step scores every
    /// candidate against the same text.
    last_text: Mutex<Option<(String, Arc<Vec<f32>>)>>,
}

impl BuiltinScorer {
    /// `key_frames` is N_G; the motion encoder must have been trained with it.
    pub fn new(
        text: Arc<dyn TextEncoder>,
        motion: MotionEncoder,
        key_frames: usize,
    ) -> BuiltinScorer {
        BuiltinScorer {
            text,
            motion,
            key_frames: key_frames.max(1),
            last_text: Mutex::new(None),
        }
    }

    /// The motion's embedding in the text encoder's space.
    pub fn motion_embedding(&self, motion: &Motion) -> Vec<f32> {
        let windows = key_window_features(&motion.joints(), motion.fps, self.key_frames);
        self.motion.embed(&windows)
    }

    fn text_embedding(&self, text: &str) -> Arc<Vec<f32>> {
        let mut last = self.last_text.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((t, e)) = last.as_ref()
            && t == text
        {
            return Arc::clone(e);
        }
        let e = Arc::new(self.text.encode(text));
        *last = Some((text.to_string(), Arc::clone(&e)));
        e
    }
}

impl SemanticScorer for BuiltinScorer {
    fn name(&self) -> String {
        format!(
            "builtin(motion encoder, N_G = {}, text {})",
            self.key_frames,
            self.text.name()
        )
    }

    /// The cosine of the text's and the motion's embeddings; `tokens` are
    /// not used.
    fn score(&self, text: &str, _tokens: &[Token], motion: &Motion) -> f32 {
        cosine(&self.text_embedding(text), &self.motion_embedding(motion))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::library::{ActionSet, Library};
    use crate::semantic::train::{TrainingSet, train};
    use crate::text::BuiltinEncoder;

    #[test]
    fn a_walk_scores_lower_for_waving_than_a_wave_whatever_its_tokens() {
        let library = Library::builtin();
        let clips: Vec<_> = library
            .clips
            .iter()
            .filter(|c| {
                matches!(
                    c.action.as_deref(),
                    Some("walk_forward" | "wave" | "squat" | "jump_in_place")
                )
            })
            .cloned()
            .collect();
        let text: Arc<dyn TextEncoder> = Arc::new(BuiltinEncoder::new(ActionSet::builtin()));
        let model = train(&TrainingSet::new(&clips, text.as_ref()), 4);
        let scorer = BuiltinScorer::new(text, model, 4);
        let motion = |action: &str| {
            let clip = clips
                .iter()
                .find(|c| c.action.as_deref() == Some(action))
                .expect("clip");
            clip.motion.slice(0..32.min(clip.motion.len()))
        };
        let (walk, wave) = (motion("walk_forward"), motion("wave"));
        for tokens in [&[][..], &[1, 2, 3, 4][..], &[7, 7, 7, 7][..]] {
            let on_walk = scorer.score("he waves", tokens, &walk);
            let on_wave = scorer.score("he waves", tokens, &wave);
            assert!(on_wave > on_walk + 0.2, "wave {on_wave} walk {on_walk}");
        }
        let on_walk = scorer.score("a person walks forward", &[], &walk);
        assert!((-1.0..=1.0).contains(&on_walk));
        assert!(on_walk > scorer.score("a person walks forward", &[], &wave));
    }
}
