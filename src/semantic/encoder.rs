//! The motion encoder: a small MLP from key-window features into the text
//! encoder's embedding space.
//!
//! Every key window goes through the same hidden layer; the hidden states are
//! summed over the windows (the summed key-frame embedding of the method) and
//! projected to the text space, so `embed` is linear in the windows' hidden
//! states and the output layer runs once per candidate.
use super::features::WINDOW_DIM;
use crate::rng::Rng;

/// Weights and the feature standardisation learned with them.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionEncoder {
    pub(super) hidden: usize,
    pub(super) out: usize,
    /// Per-feature mean and spread of the training windows.
    pub(super) mean: Vec<f32>,
    pub(super) scale: Vec<f32>,
    /// `hidden x WINDOW_DIM`, row-major.
    pub(super) w1: Vec<f32>,
    pub(super) b1: Vec<f32>,
    /// `out x hidden`, row-major.
    pub(super) w2: Vec<f32>,
    pub(super) b2: Vec<f32>,
}

/// What one forward pass keeps for the backward pass.
pub(super) struct Trace {
    pub inputs: Vec<[f32; WINDOW_DIM]>,
    pub hidden: Vec<Vec<f32>>,
    pub summed: Vec<f32>,
    pub z: Vec<f32>,
}

impl MotionEncoder {
    /// Random weights (seeded) for `out`-dimensional embeddings; the
    /// standardisation comes from `mean` and `scale`.
    pub(super) fn init(
        hidden: usize,
        out: usize,
        mean: Vec<f32>,
        scale: Vec<f32>,
        seed: u64,
    ) -> MotionEncoder {
        let mut rng = Rng::new(seed);
        let mut draw = |n: usize, fan_in: usize| -> Vec<f32> {
            let s = 1.0 / (fan_in as f32).sqrt();
            (0..n).map(|_| rng.normal() * s).collect()
        };
        MotionEncoder {
            hidden,
            out,
            w1: draw(hidden * WINDOW_DIM, WINDOW_DIM),
            b1: vec![0.0; hidden],
            w2: draw(out * hidden, hidden),
            b2: vec![0.0; out],
            mean,
            scale,
        }
    }

    /// Embedding size (the text encoder's).
    pub fn dim(&self) -> usize {
        self.out
    }

    /// The embedding of a motion given by its key windows (zero for none).
    pub fn embed(&self, windows: &[[f32; WINDOW_DIM]]) -> Vec<f32> {
        if windows.is_empty() {
            return vec![0.0; self.out];
        }
        self.forward(windows).z
    }

    pub(super) fn forward(&self, windows: &[[f32; WINDOW_DIM]]) -> Trace {
        let inputs: Vec<[f32; WINDOW_DIM]> = windows
            .iter()
            .map(|w| std::array::from_fn(|i| (w[i] - self.mean[i]) / self.scale[i]))
            .collect();
        let mut summed = vec![0.0f32; self.hidden];
        let hidden: Vec<Vec<f32>> = inputs
            .iter()
            .map(|x| {
                let h: Vec<f32> = (0..self.hidden)
                    .map(|r| {
                        let row = &self.w1[r * WINDOW_DIM..(r + 1) * WINDOW_DIM];
                        let a: f32 = row.iter().zip(x).map(|(w, x)| w * x).sum();
                        (a + self.b1[r]).tanh()
                    })
                    .collect();
                summed.iter_mut().zip(&h).for_each(|(s, h)| *s += h);
                h
            })
            .collect();
        let z = (0..self.out)
            .map(|r| {
                let row = &self.w2[r * self.hidden..(r + 1) * self.hidden];
                row.iter().zip(&summed).map(|(w, h)| w * h).sum::<f32>() + self.b2[r]
            })
            .collect();
        Trace {
            inputs,
            hidden,
            summed,
            z,
        }
    }

    /// Adds the gradient of the loss to `grad` (laid out as `params_mut`)
    /// given its gradient `dz` at the embedding.
    pub(super) fn backward(&self, trace: &Trace, dz: &[f32], grad: &mut [f32]) {
        let (w1, rest) = grad.split_at_mut(self.w1.len());
        let (b1, rest) = rest.split_at_mut(self.b1.len());
        let (w2, b2) = rest.split_at_mut(self.w2.len());
        let mut dh = vec![0.0f32; self.hidden];
        for (r, &g) in dz.iter().enumerate() {
            b2[r] += g;
            let row = &self.w2[r * self.hidden..(r + 1) * self.hidden];
            let grow = &mut w2[r * self.hidden..(r + 1) * self.hidden];
            for c in 0..self.hidden {
                grow[c] += g * trace.summed[c];
                dh[c] += g * row[c];
            }
        }
        for (x, h) in trace.inputs.iter().zip(&trace.hidden) {
            for r in 0..self.hidden {
                let da = dh[r] * (1.0 - h[r] * h[r]);
                b1[r] += da;
                let grow = &mut w1[r * WINDOW_DIM..(r + 1) * WINDOW_DIM];
                grow.iter_mut().zip(x).for_each(|(g, x)| *g += da * x);
            }
        }
    }

    pub(super) fn param_count(&self) -> usize {
        self.w1.len() + self.b1.len() + self.w2.len() + self.b2.len()
    }

    /// Every trained weight, in the order `backward` lays gradients out.
    pub(super) fn params_mut(&mut self) -> [&mut Vec<f32>; 4] {
        [&mut self.w1, &mut self.b1, &mut self.w2, &mut self.b2]
    }

    pub(super) fn params(&self) -> [&Vec<f32>; 6] {
        [
            &self.mean,
            &self.scale,
            &self.w1,
            &self.b1,
            &self.w2,
            &self.b2,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> MotionEncoder {
        MotionEncoder::init(5, 3, vec![0.1; WINDOW_DIM], vec![2.0; WINDOW_DIM], 7)
    }

    fn windows() -> Vec<[f32; WINDOW_DIM]> {
        (0..2)
            .map(|k| std::array::from_fn(|i| ((i * 7 + k * 3) % 11) as f32 / 5.0 - 1.0))
            .collect()
    }

    #[test]
    fn backward_matches_finite_differences() {
        let enc = tiny();
        let w = windows();
        // Loss = dz . z for a fixed dz, so its gradient is what backward adds.
        let dz = [0.3f32, -0.7, 0.5];
        let loss =
            |e: &MotionEncoder| -> f32 { e.embed(&w).iter().zip(&dz).map(|(z, d)| z * d).sum() };
        let mut grad = vec![0.0f32; enc.param_count()];
        enc.backward(&enc.forward(&w), &dz, &mut grad);
        let mut offset = 0;
        for part in 0..4 {
            let len = tiny().params_mut()[part].len();
            for i in [0, len / 2, len - 1] {
                let mut plus = enc.clone();
                plus.params_mut()[part][i] += 1e-2;
                let mut minus = enc.clone();
                minus.params_mut()[part][i] -= 1e-2;
                let numeric = (loss(&plus) - loss(&minus)) / 2e-2;
                let analytic = grad[offset + i];
                assert!(
                    (numeric - analytic).abs() < 2e-3 + 1e-2 * analytic.abs(),
                    "part {part} index {i}: {numeric} vs {analytic}"
                );
            }
            offset += len;
        }
    }

    #[test]
    fn no_windows_embed_to_zero() {
        assert_eq!(tiny().embed(&[]), vec![0.0; 3]);
    }
}
