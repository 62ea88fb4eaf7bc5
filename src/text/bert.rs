//! A BERT-family encoder's forward pass on the CPU, over the weights of a
//! Hugging Face `model.safetensors` and its `config.json`: embeddings, then
//! post-norm transformer layers (multi-head self-attention, GELU feed
//! forward). It gives the last hidden state, one row per token; pooling is
//! the sentence encoder's business.
//!
//! Written over ndarray (whose products run on matrixmultiply) and a small
//! safetensors reader rather than a tensor framework: six layers of 384 need
//! nothing more, and it builds in seconds.
use ndarray::{Array1, Array2, Axis, s};
use serde::Deserialize;
use std::path::Path;

/// Why a model folder's config or weights do not make a BERT.
#[derive(Debug, thiserror::Error)]
pub enum BertError {
    #[error("cannot read {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("{path} is not a BERT config.json: {reason}")]
    Config { path: String, reason: String },
    #[error("{path} is not a readable safetensors file: {reason}")]
    Weights { path: String, reason: String },
    #[error("{path} lacks the tensor `{name}` that a BERT model needs")]
    MissingTensor { path: String, name: String },
    #[error("{path}: tensor `{name}` is {found:?} but the config says {expected:?}")]
    Shape {
        path: String,
        name: String,
        found: Vec<usize>,
        expected: Vec<usize>,
    },
    #[error("{path}: tensor `{name}` is {dtype}; only F32 weights are read")]
    Dtype {
        path: String,
        name: String,
        dtype: String,
    },
}

/// The parts of `config.json` the forward pass reads.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct BertConfig {
    pub vocab_size: usize,
    pub hidden_size: usize,
    pub num_hidden_layers: usize,
    pub num_attention_heads: usize,
    pub intermediate_size: usize,
    pub max_position_embeddings: usize,
    #[serde(default = "two")]
    pub type_vocab_size: usize,
    #[serde(default = "default_eps")]
    pub layer_norm_eps: f32,
    #[serde(default = "default_act")]
    pub hidden_act: String,
    #[serde(default = "default_position")]
    pub position_embedding_type: String,
}

fn two() -> usize {
    2
}
fn default_eps() -> f32 {
    1e-12
}
fn default_act() -> String {
    "gelu".into()
}
fn default_position() -> String {
    "absolute".into()
}

impl BertConfig {
    pub fn load(path: &Path) -> Result<BertConfig, BertError> {
        let shown = || path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| BertError::Read {
            path: shown(),
            source,
        })?;
        let config: BertConfig = serde_json::from_str(&text).map_err(|e| BertError::Config {
            path: shown(),
            reason: e.to_string(),
        })?;
        let bad = |reason: String| BertError::Config {
            path: shown(),
            reason,
        };
        if config.num_attention_heads == 0
            || !config
                .hidden_size
                .is_multiple_of(config.num_attention_heads)
        {
            return Err(bad(format!(
                "hidden_size {} does not split into {} attention heads",
                config.hidden_size, config.num_attention_heads
            )));
        }
        if config.position_embedding_type != "absolute" {
            return Err(bad(format!(
                "position_embedding_type \"{}\" is not supported (only \"absolute\")",
                config.position_embedding_type
            )));
        }
        if Activation::parse(&config.hidden_act).is_none() {
            return Err(bad(format!(
                "hidden_act \"{}\" is not supported (gelu, gelu_new, relu)",
                config.hidden_act
            )));
        }
        Ok(config)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Activation {
    /// The exact, erf-based GELU (`"gelu"` in transformers).
    Gelu,
    /// The tanh approximation (`"gelu_new"`, `"gelu_pytorch_tanh"`).
    GeluTanh,
    Relu,
}

impl Activation {
    fn parse(name: &str) -> Option<Activation> {
        match name {
            "gelu" => Some(Activation::Gelu),
            "gelu_new" | "gelu_pytorch_tanh" => Some(Activation::GeluTanh),
            "relu" => Some(Activation::Relu),
            _ => None,
        }
    }

    fn apply(self, x: f32) -> f32 {
        match self {
            Activation::Gelu => 0.5 * x * (1.0 + erf(x / std::f32::consts::SQRT_2)),
            Activation::GeluTanh => {
                let c = (2.0 / std::f32::consts::PI).sqrt();
                0.5 * x * (1.0 + (c * (x + 0.044_715 * x * x * x)).tanh())
            }
            Activation::Relu => x.max(0.0),
        }
    }
}

/// erf to about 1e-7 (Abramowitz and Stegun 7.1.26 in f64), which the
/// forward pass's f32 arithmetic does not notice.
fn erf(x: f32) -> f32 {
    let x = f64::from(x);
    let t = 1.0 / (1.0 + 0.327_591_1 * x.abs());
    let poly = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let y = 1.0 - poly * (-x * x).exp();
    (if x < 0.0 { -y } else { y }) as f32
}

/// `y = x W^T + b`, W stored `[out, in]` as in the checkpoint.
struct Linear {
    weight: Array2<f32>,
    bias: Array1<f32>,
}

impl Linear {
    fn forward(&self, x: &Array2<f32>) -> Array2<f32> {
        x.dot(&self.weight.t()) + &self.bias
    }
}

struct LayerNorm {
    weight: Array1<f32>,
    bias: Array1<f32>,
    eps: f32,
}

impl LayerNorm {
    fn forward(&self, mut x: Array2<f32>) -> Array2<f32> {
        for mut row in x.rows_mut() {
            let n = row.len() as f32;
            let mean = row.sum() / n;
            let var = row.iter().map(|v| (v - mean) * (v - mean)).sum::<f32>() / n;
            let inv = 1.0 / (var + self.eps).sqrt();
            row.iter_mut()
                .zip(self.weight.iter().zip(&self.bias))
                .for_each(|(v, (w, b))| *v = (*v - mean) * inv * w + b);
        }
        x
    }
}

struct Layer {
    query: Linear,
    key: Linear,
    value: Linear,
    attention_out: Linear,
    attention_norm: LayerNorm,
    intermediate: Linear,
    output: Linear,
    output_norm: LayerNorm,
}

/// The weights of a BERT encoder.
pub struct Bert {
    config: BertConfig,
    activation: Activation,
    word: Array2<f32>,
    position: Array2<f32>,
    token_type: Array2<f32>,
    embedding_norm: LayerNorm,
    layers: Vec<Layer>,
}

/// One tensor's entry in a safetensors header.
#[derive(Deserialize)]
struct Entry {
    dtype: String,
    shape: Vec<usize>,
    data_offsets: [usize; 2],
}

/// Named tensors of one safetensors file (an 8-byte little-endian header
/// length, a JSON header of dtype, shape and byte range per name, then the
/// data), read with shapes checked.
struct Tensors {
    bytes: Vec<u8>,
    /// Where the data starts: past the length and the header.
    data: usize,
    entries: std::collections::HashMap<String, Entry>,
    path: String,
    /// "bert." when the checkpoint is a task model wrapping the encoder.
    prefix: &'static str,
}

impl Tensors {
    fn read(path: &Path) -> Result<Tensors, BertError> {
        let shown = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| BertError::Read {
            path: shown.clone(),
            source,
        })?;
        let bad = |reason: String| BertError::Weights {
            path: shown.clone(),
            reason,
        };
        let len = bytes
            .get(..8)
            .and_then(|b| <[u8; 8]>::try_from(b).ok())
            .map(u64::from_le_bytes)
            .ok_or_else(|| bad("shorter than its 8-byte header length".into()))?;
        let end = usize::try_from(len)
            .ok()
            .and_then(|l| l.checked_add(8))
            .filter(|&e| e <= bytes.len())
            .ok_or_else(|| bad(format!("its header length {len} runs past the file")))?;
        let mut header: serde_json::Map<String, serde_json::Value> =
            serde_json::from_slice(&bytes[8..end])
                .map_err(|e| bad(format!("its header is not JSON: {e}")))?;
        header.remove("__metadata__");
        let entries = header
            .into_iter()
            .map(|(name, v)| {
                let entry: Entry = serde_json::from_value(v)
                    .map_err(|e| bad(format!("the header entry `{name}`: {e}")))?;
                Ok((name, entry))
            })
            .collect::<Result<std::collections::HashMap<_, _>, BertError>>()?;
        let prefix = if !entries.contains_key("embeddings.word_embeddings.weight")
            && entries.contains_key("bert.embeddings.word_embeddings.weight")
        {
            "bert."
        } else {
            ""
        };
        Ok(Tensors {
            bytes,
            data: end,
            entries,
            path: shown,
            prefix,
        })
    }

    fn get(&self, name: &str, shape: &[usize]) -> Result<Vec<f32>, BertError> {
        let full = format!("{}{name}", self.prefix);
        let entry = self
            .entries
            .get(&full)
            .ok_or_else(|| BertError::MissingTensor {
                path: self.path.clone(),
                name: full.clone(),
            })?;
        if entry.shape != shape {
            return Err(BertError::Shape {
                path: self.path.clone(),
                name: full,
                found: entry.shape.clone(),
                expected: shape.to_vec(),
            });
        }
        if entry.dtype != "F32" {
            return Err(BertError::Dtype {
                path: self.path.clone(),
                name: full,
                dtype: entry.dtype.clone(),
            });
        }
        let [from, to] = entry.data_offsets;
        let want = shape.iter().product::<usize>() * 4;
        let data = self
            .data
            .checked_add(from)
            .zip(self.data.checked_add(to))
            .and_then(|(a, b)| self.bytes.get(a..b))
            .filter(|d| d.len() == want)
            .ok_or_else(|| BertError::Weights {
                path: self.path.clone(),
                reason: format!(
                    "tensor `{full}` has byte range {from}..{to}, not the {want} bytes its shape needs inside the file"
                ),
            })?;
        Ok(data
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect())
    }

    fn matrix(&self, name: &str, rows: usize, cols: usize) -> Result<Array2<f32>, BertError> {
        let data = self.get(name, &[rows, cols])?;
        // The length matches: `get` checked the shape and the dtype.
        Array2::from_shape_vec((rows, cols), data).map_err(|e| BertError::Weights {
            path: self.path.clone(),
            reason: format!("`{name}`: {e}"),
        })
    }

    fn vector(&self, name: &str, len: usize) -> Result<Array1<f32>, BertError> {
        Ok(Array1::from(self.get(name, &[len])?))
    }

    fn linear(&self, name: &str, out: usize, inp: usize) -> Result<Linear, BertError> {
        Ok(Linear {
            weight: self.matrix(&format!("{name}.weight"), out, inp)?,
            bias: self.vector(&format!("{name}.bias"), out)?,
        })
    }

    fn norm(&self, name: &str, len: usize, eps: f32) -> Result<LayerNorm, BertError> {
        Ok(LayerNorm {
            weight: self.vector(&format!("{name}.weight"), len)?,
            bias: self.vector(&format!("{name}.bias"), len)?,
            eps,
        })
    }
}

impl Bert {
    /// Reads `weights` (safetensors) and checks every tensor against `config`.
    pub fn load(config: BertConfig, weights: &Path) -> Result<Bert, BertError> {
        let t = Tensors::read(weights)?;
        let (h, i, eps) = (
            config.hidden_size,
            config.intermediate_size,
            config.layer_norm_eps,
        );
        let layers = (0..config.num_hidden_layers)
            .map(|n| {
                let p = format!("encoder.layer.{n}");
                Ok(Layer {
                    query: t.linear(&format!("{p}.attention.self.query"), h, h)?,
                    key: t.linear(&format!("{p}.attention.self.key"), h, h)?,
                    value: t.linear(&format!("{p}.attention.self.value"), h, h)?,
                    attention_out: t.linear(&format!("{p}.attention.output.dense"), h, h)?,
                    attention_norm: t.norm(&format!("{p}.attention.output.LayerNorm"), h, eps)?,
                    intermediate: t.linear(&format!("{p}.intermediate.dense"), i, h)?,
                    output: t.linear(&format!("{p}.output.dense"), h, i)?,
                    output_norm: t.norm(&format!("{p}.output.LayerNorm"), h, eps)?,
                })
            })
            .collect::<Result<Vec<_>, BertError>>()?;
        Ok(Bert {
            word: t.matrix("embeddings.word_embeddings.weight", config.vocab_size, h)?,
            position: t.matrix(
                "embeddings.position_embeddings.weight",
                config.max_position_embeddings,
                h,
            )?,
            token_type: t.matrix(
                "embeddings.token_type_embeddings.weight",
                config.type_vocab_size,
                h,
            )?,
            embedding_norm: t.norm("embeddings.LayerNorm", h, eps)?,
            layers,
            // `BertConfig::load` checked the name.
            activation: Activation::parse(&config.hidden_act).unwrap_or(Activation::Gelu),
            config,
        })
    }

    pub fn config(&self) -> &BertConfig {
        &self.config
    }

    /// The last hidden state `[tokens, hidden]` of one unpadded sequence.
    /// Ids past the vocabulary and sequences past the position table are cut
    /// to what the model holds (the tokenizer truncates before this).
    pub fn forward(&self, ids: &[u32], type_ids: &[u32]) -> Array2<f32> {
        let n = ids.len().min(self.config.max_position_embeddings);
        let h = self.config.hidden_size;
        let mut x = Array2::<f32>::zeros((n, h));
        for (k, mut row) in x.rows_mut().into_iter().enumerate() {
            let id = (ids[k] as usize).min(self.config.vocab_size - 1);
            let ty = (type_ids.get(k).copied().unwrap_or(0) as usize)
                .min(self.config.type_vocab_size.saturating_sub(1));
            row.assign(&self.word.row(id));
            row += &self.position.row(k);
            row += &self.token_type.row(ty);
        }
        let mut x = self.embedding_norm.forward(x);
        for layer in &self.layers {
            x = self.layer(layer, x);
        }
        x
    }

    fn layer(&self, layer: &Layer, x: Array2<f32>) -> Array2<f32> {
        let heads = self.config.num_attention_heads;
        let d = self.config.hidden_size / heads;
        let scale = 1.0 / (d as f32).sqrt();
        let (q, k, v) = (
            layer.query.forward(&x),
            layer.key.forward(&x),
            layer.value.forward(&x),
        );
        let mut context = Array2::<f32>::zeros(x.raw_dim());
        for head in 0..heads {
            let cols = s![.., head * d..(head + 1) * d];
            let mut scores = q.slice(cols).dot(&k.slice(cols).t()) * scale;
            for mut row in scores.rows_mut() {
                let max = row.fold(f32::NEG_INFINITY, |m, &v| m.max(v));
                row.mapv_inplace(|v| (v - max).exp());
                let sum = row.sum();
                row /= sum;
            }
            context.slice_mut(cols).assign(&scores.dot(&v.slice(cols)));
        }
        let attended = layer
            .attention_norm
            .forward(layer.attention_out.forward(&context) + &x);
        let activation = self.activation;
        let inner = layer
            .intermediate
            .forward(&attended)
            .mapv_into(|v| activation.apply(v));
        layer
            .output_norm
            .forward(layer.output.forward(&inner) + &attended)
    }
}

/// Mean of the rows (tokens) of a hidden state.
pub fn mean_rows(x: &Array2<f32>) -> Vec<f32> {
    x.mean_axis(Axis(0))
        .map(|m| m.to_vec())
        .unwrap_or_else(|| vec![0.0; x.ncols()])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erf_and_gelu_match_known_values() {
        for (x, want) in [
            (0.0f32, 0.0f32),
            (0.5, 0.520_499_9),
            (1.0, 0.842_700_8),
            (-2.0, -0.995_322_3),
        ] {
            assert!((erf(x) - want).abs() < 1e-6, "erf({x}) = {}", erf(x));
        }
        // GELU(1) = 1 * Phi(1) = 0.841345.
        assert!((Activation::Gelu.apply(1.0) - 0.841_344_7).abs() < 1e-6);
        assert!((Activation::GeluTanh.apply(1.0) - 0.841_192).abs() < 1e-5);
        assert_eq!(Activation::Relu.apply(-3.0), 0.0);
    }

    #[test]
    fn layer_norm_centres_and_scales_each_row() {
        let norm = LayerNorm {
            weight: Array1::from(vec![1.0, 1.0, 2.0]),
            bias: Array1::from(vec![0.0, 1.0, 0.0]),
            eps: 0.0,
        };
        let out = norm.forward(Array2::from_shape_vec((1, 3), vec![1.0, 2.0, 3.0]).unwrap());
        let z = (1.5f32).sqrt();
        let want = [-z, 1.0, 2.0 * z];
        for (a, b) in out.iter().zip(want) {
            assert!((a - b).abs() < 1e-5, "{out}");
        }
    }
}
