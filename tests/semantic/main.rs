//! Scoring motion against words: the built-in scorer and the ONNX models.
#[path = "../common/mod.rs"]
mod common;

mod bandai;
mod check;
mod library;
mod minilm_reference;
mod onnx_decoder;
mod onnx_image;
mod onnx_models_fetch;
mod onnx_text;
mod train_aligner;
