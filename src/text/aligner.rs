//! SemAligner: which demonstrations fit a planned segment best, so the
//! generator's limited context holds the most useful ones.
//!
//! The index embeds every demonstration text once. A projection fitted with
//! the paper's contrastive loss
//! `L = 1/(2N) sum_i (y_i D_i^2 + alpha (1 - y_i) max(0, mu - D_i)^2)`
//! over text pairs (same action = positive) can sit on top of the frozen
//! encoder.
use super::{TextEncoder, cosine, normalize};
use crate::rng::Rng;
use crate::tokens::{Demonstration, Demonstrations};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Arc;

/// A linear map `out x in` (row-major) applied to embeddings before comparison.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Projection {
    pub input_dim: usize,
    pub output_dim: usize,
    pub weights: Vec<f32>,
    /// The encoder it was fitted on; a projection only fits that encoder.
    pub encoder: String,
}

#[derive(Debug, thiserror::Error)]
pub enum ProjectionError {
    #[error("cannot read the aligner projection {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error(
        "the aligner projection {path} is not valid JSON: {source}; re-run `icmpg library train-aligner`"
    )]
    Parse {
        path: String,
        source: serde_json::Error,
    },
    #[error(
        "the aligner projection {path} is {found} but the text encoder is {expected}; re-run `icmpg library train-aligner`"
    )]
    Mismatch {
        path: String,
        found: String,
        expected: String,
    },
}

impl Projection {
    pub fn identity(dim: usize, encoder: String) -> Projection {
        let mut weights = vec![0.0; dim * dim];
        (0..dim).for_each(|i| weights[i * dim + i] = 1.0);
        Projection {
            input_dim: dim,
            output_dim: dim,
            weights,
            encoder,
        }
    }

    /// `W x`, unnormalised.
    fn map(&self, x: &[f32]) -> Vec<f32> {
        let mut out = vec![0.0; self.output_dim];
        for (j, &xj) in x.iter().enumerate().filter(|(_, v)| **v != 0.0) {
            for (i, o) in out.iter_mut().enumerate() {
                *o += self.weights[i * self.input_dim + j] * xj;
            }
        }
        out
    }

    /// `W x`, L2-normalised.
    pub fn apply(&self, x: &[f32]) -> Vec<f32> {
        let mut out = self.map(x);
        normalize(&mut out);
        out
    }

    pub fn to_json(&self) -> String {
        // A struct of numbers and strings always serialises.
        serde_json::to_string(self).unwrap_or_default()
    }

    /// Reads a projection and checks it was fitted on `encoder`.
    pub fn load(path: &Path, encoder: &dyn TextEncoder) -> Result<Projection, ProjectionError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ProjectionError::Read {
            path: shown.clone(),
            source,
        })?;
        let p: Projection =
            serde_json::from_str(&text).map_err(|source| ProjectionError::Parse {
                path: shown.clone(),
                source,
            })?;
        let ok = p.encoder == encoder.name()
            && p.input_dim == encoder.dim()
            && p.weights.len() == p.input_dim * p.output_dim;
        if !ok {
            return Err(ProjectionError::Mismatch {
                path: shown,
                found: format!("{} ({} -> {})", p.encoder, p.input_dim, p.output_dim),
                expected: format!("{} ({})", encoder.name(), encoder.dim()),
            });
        }
        Ok(p)
    }
}

/// Knobs of the contrastive fit; the defaults are the paper's alpha and mu.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrainOptions {
    pub alpha: f32,
    pub margin: f32,
    pub epochs: usize,
    pub learning_rate: f32,
    /// Negatives drawn per positive each epoch (all positives are used).
    pub negatives_per_positive: usize,
    pub seed: u64,
}

impl Default for TrainOptions {
    fn default() -> Self {
        TrainOptions {
            alpha: 0.2,
            margin: 1.0,
            epochs: 60,
            learning_rate: 0.5,
            negatives_per_positive: 3,
            seed: 7,
        }
    }
}

/// What the fit did: the loss before and after each epoch's step.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainReport {
    pub pairs_positive: usize,
    pub losses: Vec<f32>,
}

/// Sparse difference of two embeddings: (index, value) where nonzero.
fn sparse_diff(a: &[f32], b: &[f32]) -> Vec<(usize, f32)> {
    a.iter()
        .zip(b)
        .enumerate()
        .map(|(i, (x, y))| (i, x - y))
        .filter(|(_, d)| *d != 0.0)
        .collect()
}

/// Fits `W` (starting from identity) by full-batch gradient descent on the
/// contrastive loss. Since `u = W d`, the gradient is `2 W M` with
/// `M = 1/(2N) sum_p c_p d_p d_p^T`, and `D_p^2 = d_p^T (W^T W) d_p`, so
/// one epoch costs a few `dim^3` products however many pairs there are.
pub fn train_projection(
    embeddings: &[Vec<f32>],
    labels: &[usize],
    encoder: String,
    opts: &TrainOptions,
) -> (Projection, TrainReport) {
    let dim = embeddings.first().map_or(0, Vec::len);
    let mut proj = Projection::identity(dim, encoder);
    let n = embeddings.len().min(labels.len());
    let mut positives = Vec::new();
    let mut negatives = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            if labels[i] == labels[j] {
                positives.push((i, j));
            } else {
                negatives.push((i, j));
            }
        }
    }
    let mut rng = Rng::new(opts.seed);
    let mut losses = Vec::with_capacity(opts.epochs);
    let mut gram = vec![0.0f32; dim * dim];
    let mut m = vec![0.0f32; dim * dim];
    for _ in 0..opts.epochs {
        let want = (positives.len() * opts.negatives_per_positive).min(negatives.len());
        let pairs: Vec<(usize, usize, bool)> = positives
            .iter()
            .map(|&(i, j)| (i, j, true))
            .chain((0..want).map(|_| {
                let (i, j) = negatives[rng.below(negatives.len())];
                (i, j, false)
            }))
            .collect();
        if pairs.is_empty() {
            break;
        }
        gram_of(&proj, &mut gram);
        m.iter_mut().for_each(|x| *x = 0.0);
        let scale = 1.0 / (2.0 * pairs.len() as f32);
        let mut loss = 0.0;
        for (i, j, positive) in pairs {
            let d = sparse_diff(&embeddings[i], &embeddings[j]);
            let mut d2 = 0.0;
            for &(a, va) in &d {
                for &(b, vb) in &d {
                    d2 += va * gram[a * dim + b] * vb;
                }
            }
            let dist = d2.max(0.0).sqrt();
            let c = if positive {
                loss += d2;
                1.0
            } else if dist < opts.margin {
                loss += opts.alpha * (opts.margin - dist).powi(2);
                -opts.alpha * (opts.margin - dist) / dist.max(1e-6)
            } else {
                0.0
            };
            if c != 0.0 {
                for &(a, va) in &d {
                    for &(b, vb) in &d {
                        m[a * dim + b] += c * scale * va * vb;
                    }
                }
            }
        }
        losses.push(loss * scale);
        // W <- W - lr * 2 W M
        let w = proj.weights.clone();
        for r in 0..proj.output_dim {
            let row = &w[r * dim..(r + 1) * dim];
            for (k, &wk) in row.iter().enumerate().filter(|(_, v)| **v != 0.0) {
                let mk = &m[k * dim..(k + 1) * dim];
                let out = &mut proj.weights[r * dim..(r + 1) * dim];
                for (o, &mv) in out.iter_mut().zip(mk) {
                    *o -= opts.learning_rate * 2.0 * wk * mv;
                }
            }
        }
    }
    let report = TrainReport {
        pairs_positive: positives.len(),
        losses,
    };
    (proj, report)
}

/// `W^T W` into `out` (`dim x dim`).
fn gram_of(p: &Projection, out: &mut [f32]) {
    let dim = p.input_dim;
    out.iter_mut().for_each(|x| *x = 0.0);
    for r in 0..p.output_dim {
        let row = &p.weights[r * dim..(r + 1) * dim];
        for (a, &wa) in row.iter().enumerate().filter(|(_, v)| **v != 0.0) {
            for (b, &wb) in row.iter().enumerate() {
                out[a * dim + b] += wa * wb;
            }
        }
    }
}

/// An index over demonstration texts with top-k retrieval.
pub struct SemAligner {
    encoder: Arc<dyn TextEncoder>,
    projection: Option<Projection>,
    demonstrations: Vec<Demonstration>,
    embeddings: Vec<Vec<f32>>,
}

impl SemAligner {
    /// Indexes S_dem: every demonstration's text is embedded once.
    pub fn new(encoder: Arc<dyn TextEncoder>, demonstrations: &Demonstrations) -> SemAligner {
        SemAligner::from_demonstrations(encoder, demonstrations.s_dem.clone())
    }

    /// The encoder it compares with (shared with whatever else matches text).
    pub fn encoder(&self) -> Arc<dyn TextEncoder> {
        Arc::clone(&self.encoder)
    }

    pub fn from_demonstrations(
        encoder: Arc<dyn TextEncoder>,
        demonstrations: Vec<Demonstration>,
    ) -> SemAligner {
        let texts: Vec<&str> = demonstrations.iter().map(|d| d.text.as_str()).collect();
        let embeddings = encoder.encode_batch(&texts);
        SemAligner {
            encoder,
            projection: None,
            demonstrations,
            embeddings,
        }
    }

    /// Compares through a fitted projection from now on.
    pub fn with_projection(mut self, projection: Projection) -> SemAligner {
        self.embeddings = self
            .embeddings
            .iter()
            .map(|e| projection.apply(e))
            .collect();
        self.projection = Some(projection);
        self
    }

    pub fn len(&self) -> usize {
        self.demonstrations.len()
    }

    pub fn is_empty(&self) -> bool {
        self.demonstrations.is_empty()
    }

    fn query(&self, text: &str) -> Vec<f32> {
        let e = self.encoder.encode(text);
        match &self.projection {
            Some(p) => p.apply(&e),
            None => e,
        }
    }

    /// The `k` most similar demonstrations, best first, with their cosine;
    /// ties keep library order so retrieval is deterministic.
    pub fn retrieve_scored(&self, text: &str, k: usize) -> Vec<(&Demonstration, f32)> {
        let q = self.query(text);
        let mut scored: Vec<(usize, f32)> = self
            .embeddings
            .iter()
            .enumerate()
            .map(|(i, e)| (i, cosine(&q, e)))
            .collect();
        scored.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        scored
            .into_iter()
            .take(k)
            .map(|(i, c)| (&self.demonstrations[i], c))
            .collect()
    }

    /// The `k` most similar demonstrations, best first.
    pub fn retrieve(&self, text: &str, k: usize) -> Vec<&Demonstration> {
        self.retrieve_scored(text, k)
            .into_iter()
            .map(|(d, _)| d)
            .collect()
    }
}

/// How many demonstrations fit the generator's context: what is left of
/// `context_tokens` after the fixed part of the prompt, divided by the
/// prompt tokens one demonstration costs, at least one and at most `max_k`.
pub fn demonstration_budget(
    context_tokens: usize,
    reserved_tokens: usize,
    tokens_per_demonstration: usize,
    max_k: usize,
) -> usize {
    let free = context_tokens.saturating_sub(reserved_tokens);
    (free / tokens_per_demonstration.max(1)).clamp(1, max_k.max(1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::text::{BuiltinEncoder, Lexicon};

    fn encoder() -> Arc<dyn TextEncoder> {
        let lex = Lexicon::from_groups([
            ("walk_forward".to_string(), vec!["walk forward"]),
            ("jump".to_string(), vec!["jump"]),
            ("wave".to_string(), vec!["wave"]),
        ]);
        Arc::new(BuiltinEncoder::with_lexicon(lex, 128))
    }

    fn demo(text: &str, action: &str) -> Demonstration {
        Demonstration {
            text: text.to_string(),
            action: Some(action.to_string()),
            side: None,
            tokens: vec![1, 2],
        }
    }

    #[test]
    fn a_stroll_retrieves_walking_first() {
        let demos = vec![
            demo("he jumps high", "jump"),
            demo("a person waves hello", "wave"),
            demo("he walks forward slowly", "walk_forward"),
            demo("a person walks ahead", "walk_forward"),
        ];
        let aligner = SemAligner::from_demonstrations(encoder(), demos);
        let top = aligner.retrieve("a person strolls", 2);
        assert_eq!(top.len(), 2);
        assert!(
            top.iter()
                .all(|d| d.action.as_deref() == Some("walk_forward")),
            "{top:?}"
        );
        assert_eq!(aligner.retrieve("he jumps", 10).len(), 4);
    }

    #[test]
    fn contrastive_fit_lowers_the_loss_and_pulls_positives_together() {
        let enc = encoder();
        let texts = [
            "he walks forward",
            "a person marches on",
            "he jumps",
            "a person springs into the air",
            "he waves",
            "a person greets someone",
        ];
        let labels = [0, 0, 1, 1, 2, 2];
        let emb = enc.encode_batch(&texts);
        let opts = TrainOptions::default();
        let (proj, report) = train_projection(&emb, &labels, enc.name(), &opts);
        let first = report.losses[0];
        let last = *report.losses.last().expect("epochs ran");
        assert!(last < first * 0.8, "loss {first} -> {last}");
        let before = cosine(&emb[0], &emb[1]);
        let after = cosine(&proj.apply(&emb[0]), &proj.apply(&emb[1]));
        assert!(after > before, "{before} -> {after}");
    }

    #[test]
    fn projection_round_trips_and_rejects_another_encoder() {
        let enc = encoder();
        let p = Projection::identity(enc.dim(), enc.name());
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("p.json");
        std::fs::write(&path, p.to_json()).expect("write");
        assert_eq!(Projection::load(&path, enc.as_ref()).expect("load"), p);
        let other = BuiltinEncoder::with_lexicon(Lexicon::default(), 64);
        let err = Projection::load(&path, &other).expect_err("mismatch");
        assert!(err.to_string().contains("train-aligner"), "{err}");
    }

    #[test]
    fn budget_fits_the_context() {
        assert_eq!(demonstration_budget(4096, 1096, 300, 16), 10);
        assert_eq!(demonstration_budget(100, 1000, 300, 16), 1);
        assert_eq!(demonstration_budget(1 << 20, 0, 10, 16), 16);
    }
}
