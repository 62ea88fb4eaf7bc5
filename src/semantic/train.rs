//! Training the motion encoder against the text encoder on a library.
//!
//! Each example is a library clip, changed at random the way real motion
//! differs from it: mirrored (with left and right swapped in its text),
//! faster or slower, larger or smaller, jittered, and cropped to a step's
//! length or longer (or kept whole, as a segment or an imported clip is
//! scored). The step size decays along a half cosine. Its embedding
//! is pulled toward the text embedding of its own description and away from
//! every other description: a softmax over all descriptions (temperature
//! `TEMPERATURE`) plus the SemAligner hinge, `MU * max(0, ALPHA - cos(own) +
//! cos(hardest other))`. Descriptions of the same action naming the same side
//! count as the clip's own.
use super::encoder::MotionEncoder;
use super::features::{WINDOW_DIM, key_window_features};
use crate::library::authored::{Side, variations};
use crate::library::{ActionSet, Clip};
use crate::motion::skeleton::{MIRROR, joint};
use crate::motion::{JointPositions, TOOL_FPS};
use crate::rng::Rng;
use crate::text::TextEncoder;
use glam::Vec3;

pub const HIDDEN: usize = 96;
pub const EPOCHS: usize = 100;
pub const BATCH: usize = 32;
/// Adam's step size at the start; it falls to zero along a half cosine, so
/// the last epochs settle instead of ending wherever a noisy step left them.
pub const LEARNING_RATE: f32 = 3e-3;
pub const TEMPERATURE: f32 = 0.1;
/// Share of examples that are the whole clip rather than a crop: what a
/// segment or an imported clip is scored as.
pub const WHOLE_SHARE: f32 = 0.3;
/// Time stretch of an example, up to this factor either way.
pub const SPEED_RANGE: f32 = 1.15;
/// Range-of-motion change of an example, up to this share either way.
pub const AMPLITUDE_RANGE: f32 = 0.15;
/// Per-frame jitter of every joint, m. Kept small: the velocity features
/// are frame differences, and more jitter drowns the cadence that tells a
/// jog from a run.
pub const NOISE_M: f32 = 0.005;
pub const ALPHA: f32 = 0.2;
pub const MU: f32 = 1.0;
pub const SEED: u64 = 0x5e3a_71c0;
/// Shortest crop, in frames at 30 fps: one step's horizon of tokens.
const MIN_CROP: usize = 24;

/// The text a clip is trained against: its own, except that a built-in
/// variation of a sided action names the side it was authored on. (The
/// built-in library hands out an action's phrasings to its variations in
/// turn, so "with his right leg" can label the left-legged variation.)
pub fn description(clip: &Clip) -> String {
    let Some(action) = clip
        .action
        .as_deref()
        .and_then(|a| ActionSet::builtin().get(a))
    else {
        return clip.text.clone();
    };
    if !action.sided {
        return clip.text.clone();
    }
    let side = variations(action)
        .into_iter()
        .find(|v| clip.name == format!("{}_{}", action.name, v.label))
        .map(|v| v.params.side);
    match (side, sides_named(&clip.text)) {
        (Some(Side::Left), RIGHT) | (Some(Side::Right), LEFT) => swap_sides(&clip.text),
        _ => clip.text.clone(),
    }
}

/// The text with the words left and right swapped (what a mirror image of
/// the motion shows).
pub fn swap_sides(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut word = String::new();
    let flush = |word: &mut String, out: &mut String| {
        let swapped = match word.to_ascii_lowercase().as_str() {
            "left" => Some("right"),
            "right" => Some("left"),
            _ => None,
        };
        match swapped {
            Some(s) if word.starts_with(|c: char| c.is_uppercase()) => {
                out.push_str(&s[..1].to_uppercase());
                out.push_str(&s[1..]);
            }
            Some(s) => out.push_str(s),
            None => out.push_str(word),
        }
        word.clear();
    };
    for c in text.chars() {
        if c.is_alphanumeric() {
            word.push(c);
        } else {
            flush(&mut word, &mut out);
            out.push(c);
        }
    }
    flush(&mut word, &mut out);
    out
}

const LEFT: u8 = 1;
const RIGHT: u8 = 2;

/// Which sides a text names: no bit, `LEFT`, `RIGHT` or both.
fn sides_named(text: &str) -> u8 {
    text.split(|c: char| !c.is_alphanumeric())
        .fold(0, |acc, w| match w.to_ascii_lowercase().as_str() {
            "left" => acc | LEFT,
            "right" => acc | RIGHT,
            _ => acc,
        })
}

/// One clip as training material: joint positions at 30 fps and the index of
/// its description (and of its mirror image's) among all descriptions.
struct Source {
    frames: Vec<JointPositions>,
    text: usize,
    mirrored_text: usize,
}

/// The training set: clips, all descriptions, their embeddings, and for each
/// description the descriptions that count as the same.
pub struct TrainingSet {
    sources: Vec<Source>,
    pub texts: Vec<String>,
    embeddings: Vec<Vec<f32>>,
    same: Vec<Vec<usize>>,
}

impl TrainingSet {
    pub fn new(clips: &[Clip], encoder: &dyn TextEncoder) -> TrainingSet {
        let mut texts: Vec<String> = Vec::new();
        let mut groups: Vec<(String, u8)> = Vec::new();
        let mut index = |text: String, group: (String, u8), texts: &mut Vec<String>| match texts
            .iter()
            .position(|t| *t == text)
        {
            Some(i) => i,
            None => {
                texts.push(text);
                groups.push(group);
                texts.len() - 1
            }
        };
        let mut sources = Vec::with_capacity(clips.len());
        for clip in clips.iter().filter(|c| c.motion.len() >= 2) {
            let own = description(clip);
            let mirrored = swap_sides(&own);
            let key = clip.action.clone().unwrap_or_else(|| own.clone());
            let text = index(own.clone(), (key.clone(), sides_named(&own)), &mut texts);
            let mirrored_text = index(mirrored.clone(), (key, sides_named(&mirrored)), &mut texts);
            let motion = clip.motion.resample(TOOL_FPS);
            sources.push(Source {
                frames: motion.joints(),
                text,
                mirrored_text,
            });
        }
        let refs: Vec<&str> = texts.iter().map(String::as_str).collect();
        let embeddings = encoder.encode_batch(&refs);
        let same = groups
            .iter()
            .map(|g| (0..groups.len()).filter(|&j| groups[j] == *g).collect())
            .collect();
        TrainingSet {
            sources,
            texts,
            embeddings,
            same,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.sources.is_empty()
    }

    /// The text embeddings the encoder is trained against (they key the cache).
    pub fn embeddings(&self) -> &[Vec<f32>] {
        &self.embeddings
    }

    /// An augmented copy of source `i`: key-window features and the index of
    /// its description.
    fn example(
        &self,
        i: usize,
        mirror: bool,
        key_frames: usize,
        rng: &mut Rng,
    ) -> (Vec<[f32; WINDOW_DIM]>, usize) {
        let s = &self.sources[i];
        let speed = rng.range(1.0 / SPEED_RANGE, SPEED_RANGE);
        let amplitude = rng.range(1.0 - AMPLITUDE_RANGE, 1.0 + AMPLITUDE_RANGE);
        let noise = NOISE_M;
        // Crop (in source frames), then resample by `speed`.
        let len = s.frames.len();
        let whole = rng.range(0.0, 1.0) < WHOLE_SHARE;
        let shortest = ((MIN_CROP as f32 * speed).round() as usize).clamp(2, len);
        let crop = if whole {
            len
        } else {
            shortest + rng.below(len - shortest + 1)
        };
        let start = rng.below(len - crop + 1);
        let span = &s.frames[start..start + crop];
        let out_len = ((crop as f32 / speed).round() as usize).max(2);
        let mean_rel = mean_pose(span);
        let frames: Vec<JointPositions> = (0..out_len)
            .map(|k| {
                let t = k as f32 * (crop - 1) as f32 / (out_len - 1) as f32;
                let (a, f) = (t.floor() as usize, t.fract());
                let b = (a + 1).min(crop - 1);
                let p: JointPositions = std::array::from_fn(|j| span[a][j].lerp(span[b][j], f));
                let pelvis = p[joint::PELVIS];
                std::array::from_fn(|j| {
                    let rel = p[j] - pelvis;
                    let scaled = if j == joint::PELVIS {
                        Vec3::ZERO
                    } else {
                        mean_rel[j] + (rel - mean_rel[j]) * amplitude
                    };
                    let jitter = Vec3::new(rng.normal(), rng.normal(), rng.normal()) * noise;
                    let q = pelvis + scaled + jitter;
                    if mirror { Vec3::new(-q.x, q.y, q.z) } else { q }
                })
            })
            .collect();
        let frames = if mirror {
            frames
                .iter()
                .map(|p| std::array::from_fn(|j| p[MIRROR[j]]))
                .collect()
        } else {
            frames
        };
        let windows = key_window_features(&frames, TOOL_FPS, key_frames);
        (windows, if mirror { s.mirrored_text } else { s.text })
    }
}

/// Mean pelvis-relative joint positions over a span.
fn mean_pose(span: &[JointPositions]) -> [Vec3; crate::motion::JOINTS] {
    let n = span.len().max(1) as f32;
    std::array::from_fn(|j| span.iter().map(|p| p[j] - p[joint::PELVIS]).sum::<Vec3>() / n)
}

/// Trains the encoder on `set` with `key_frames` (N_G) windows an example.
pub fn train(set: &TrainingSet, key_frames: usize) -> MotionEncoder {
    let dim = set.embeddings.first().map_or(0, Vec::len);
    let mut rng = Rng::new(SEED);
    // Standardise the features by those of the clips as they are.
    let plain: Vec<[f32; WINDOW_DIM]> = set
        .sources
        .iter()
        .flat_map(|s| key_window_features(&s.frames, TOOL_FPS, key_frames.max(1)))
        .collect();
    let n = plain.len().max(1) as f32;
    let mean: Vec<f32> = (0..WINDOW_DIM)
        .map(|i| plain.iter().map(|w| w[i]).sum::<f32>() / n)
        .collect();
    let scale: Vec<f32> = (0..WINDOW_DIM)
        .map(|i| {
            let var = plain.iter().map(|w| (w[i] - mean[i]).powi(2)).sum::<f32>() / n;
            var.sqrt().max(1e-3)
        })
        .collect();
    let mut model = MotionEncoder::init(HIDDEN, dim, mean, scale, SEED);
    if set.is_empty() || dim == 0 {
        return model;
    }
    let mut adam = Adam::new(model.param_count());
    let mut order: Vec<(usize, bool)> = (0..set.sources.len())
        .flat_map(|i| [(i, false), (i, true)])
        .collect();
    let mut grad = vec![0.0f32; model.param_count()];
    for epoch in 0..EPOCHS {
        let progress = epoch as f32 / EPOCHS as f32;
        adam.lr = LEARNING_RATE * 0.5 * (1.0 + (std::f32::consts::PI * progress).cos());
        for i in (1..order.len()).rev() {
            order.swap(i, rng.below(i + 1));
        }
        for batch in order.chunks(BATCH) {
            grad.iter_mut().for_each(|g| *g = 0.0);
            for &(i, mirror) in batch {
                let (windows, text) = set.example(i, mirror, key_frames.max(1), &mut rng);
                let trace = model.forward(&windows);
                let dz = loss_gradient(set, &trace.z, text);
                model.backward(&trace, &dz, &mut grad);
            }
            let scale = 1.0 / batch.len() as f32;
            grad.iter_mut().for_each(|g| *g *= scale);
            adam.step(&mut model, &grad);
        }
    }
    model
}

/// Gradient of the loss at the embedding `z` of an example described by
/// text `own`.
fn loss_gradient(set: &TrainingSet, z: &[f32], own: usize) -> Vec<f32> {
    let norm = z.iter().map(|x| x * x).sum::<f32>().sqrt().max(1e-6);
    let unit: Vec<f32> = z.iter().map(|x| x / norm).collect();
    let cos: Vec<f32> = set
        .embeddings
        .iter()
        .map(|t| t.iter().zip(&unit).map(|(a, b)| a * b).sum())
        .collect();
    let same = &set.same[own];
    // Softmax over all descriptions, the target spread over the same ones.
    let logits: Vec<f32> = cos.iter().map(|c| c / TEMPERATURE).collect();
    let top = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let exp: Vec<f32> = logits.iter().map(|l| (l - top).exp()).collect();
    let total: f32 = exp.iter().sum();
    let target = 1.0 / same.len() as f32;
    let mut weights: Vec<f32> = exp.iter().map(|e| e / total / TEMPERATURE).collect();
    for &k in same {
        weights[k] -= target / TEMPERATURE;
    }
    // The hinge against the hardest other description.
    let hardest = (0..cos.len())
        .filter(|k| !same.contains(k))
        .max_by(|&a, &b| cos[a].total_cmp(&cos[b]));
    if let Some(neg) = hardest
        && ALPHA - cos[own] + cos[neg] > 0.0
    {
        weights[own] -= MU;
        weights[neg] += MU;
    }
    let mut du = vec![0.0f32; z.len()];
    for (t, w) in set.embeddings.iter().zip(&weights) {
        if *w != 0.0 {
            du.iter_mut().zip(t).for_each(|(d, t)| *d += w * t);
        }
    }
    // Through the normalisation: only the part across the unit vector counts.
    let along: f32 = du.iter().zip(&unit).map(|(d, u)| d * u).sum();
    du.iter()
        .zip(&unit)
        .map(|(d, u)| (d - along * u) / norm)
        .collect()
}

struct Adam {
    m: Vec<f32>,
    v: Vec<f32>,
    t: i32,
    /// This epoch's step size.
    lr: f32,
}

impl Adam {
    fn new(n: usize) -> Adam {
        Adam {
            m: vec![0.0; n],
            v: vec![0.0; n],
            t: 0,
            lr: LEARNING_RATE,
        }
    }

    fn step(&mut self, model: &mut MotionEncoder, grad: &[f32]) {
        const B1: f32 = 0.9;
        const B2: f32 = 0.999;
        self.t += 1;
        let (c1, c2) = (1.0 - B1.powi(self.t), 1.0 - B2.powi(self.t));
        let mut k = 0;
        for params in model.params_mut() {
            for p in params.iter_mut() {
                self.m[k] = B1 * self.m[k] + (1.0 - B1) * grad[k];
                self.v[k] = B2 * self.v[k] + (1.0 - B2) * grad[k] * grad[k];
                *p -= self.lr * (self.m[k] / c1) / ((self.v[k] / c2).sqrt() + 1e-8);
                k += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sides_swap_as_whole_words() {
        assert_eq!(swap_sides("he steps to the left"), "he steps to the right");
        assert_eq!(swap_sides("Right hand, left foot"), "Left hand, right foot");
        assert_eq!(swap_sides("he leftovers rights"), "he leftovers rights");
    }

    #[test]
    fn a_sided_variation_names_its_own_side() {
        let library = crate::library::Library::builtin();
        let kicks: Vec<&Clip> = library
            .clips
            .iter()
            .filter(|c| c.action.as_deref() == Some("kick"))
            .collect();
        let left = kicks
            .iter()
            .find(|c| c.name == "kick_neutral_left")
            .expect("a left kick");
        let d = description(left);
        assert!(!d.split_whitespace().any(|w| w == "right"), "{d}");
        let plain = library
            .clips
            .iter()
            .find(|c| c.action.as_deref() == Some("walk_forward"))
            .expect("a walk");
        assert_eq!(description(plain), plain.text);
    }
}
