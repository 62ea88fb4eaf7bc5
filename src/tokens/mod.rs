//! Motion tokens: the codebook of 8-frame clips the planner, generator and
//! engine speak, and the demonstrations that show them how.
use serde::{Deserialize, Serialize};

pub mod cache;
mod codebook;
mod demos;
mod features;
pub mod foot_lock;
mod kmeans;
#[cfg(test)]
pub(crate) mod test_motions;

pub use codebook::{Codebook, DecodeState, join_and_inner_jumps, local_mpjpe};
pub use demos::{Demonstration, Demonstrations, LabelledClip, side_of, teaches};

/// What can go wrong around the codebook.
#[derive(Debug, thiserror::Error)]
pub enum TokensError {
    #[error(
        "codebook cache: {0} (make the cache folder writable, or set ICMPG_HOME to a writable folder)"
    )]
    CacheWrite(crate::io::IoError),
}

/// A codebook index; spelled `mt<N>` in prompts and replies.
pub type Token = u16;

/// Frames in one token's clip, at the tool's 30 fps.
pub const FRAMES_PER_TOKEN: usize = 8;

/// How the codebook is trained (the `[codebook]` table of the settings file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CodebookSettings {
    /// Number of tokens (k of k-means).
    pub size: usize,
    /// Frames between the starts of training windows.
    pub stride: usize,
    /// Most Lloyd iterations; training stops earlier once assignments settle.
    pub iterations: usize,
    /// Seed of the k-means++ start.
    pub seed: u64,
    /// Frames at the start of each token blended from the token before.
    pub blend_frames: usize,
}

impl Default for CodebookSettings {
    fn default() -> CodebookSettings {
        CodebookSettings {
            size: 512,
            stride: 4,
            iterations: 15,
            seed: 0,
            blend_frames: 3,
        }
    }
}
