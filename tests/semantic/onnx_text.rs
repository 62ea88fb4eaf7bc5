//! The ONNX sentence encoder end to end through a real ONNX Runtime.

use icmpg::text::onnx::{OnnxError, OnnxTextEncoder, SENTENCE_OUTPUTS};
use icmpg::text::{TextEncoder, cosine};

#[test]
fn sentence_encoder_mean_pools_known_rows() {
    let Some(dir) = crate::common::onnx::setup() else {
        return;
    };
    let enc = OnnxTextEncoder::load(&dir.path().join("text"), None, 16).expect("loads");
    assert_eq!(enc.dim(), 4);
    let walk = enc.encode("walk");
    assert_eq!(walk, vec![1.0, 0.0, 0.0, 0.0]);
    // Mean of the walk and jump rows, normalised.
    let both = enc.encode("Walk jump");
    let r = 0.5f32.sqrt();
    for (got, want) in both.iter().zip([r, r, 0.0, 0.0]) {
        assert!((got - want).abs() < 1e-5, "{both:?}");
    }
    // A batch pads shorter sentences; padding must not change them.
    let batch = enc.encode_batch(&["walk", "jump wave wave", "wave"]);
    assert_eq!(batch[0], walk);
    assert_eq!(batch[2], vec![0.0, 0.0, 1.0, 0.0]);
    assert!(cosine(&batch[1], &enc.encode("wave")) > 0.8);
}

#[test]
fn pooled_output_and_truncation() {
    let Some(dir) = crate::common::onnx::setup() else {
        return;
    };
    let enc = OnnxTextEncoder::load(&dir.path().join("pooled"), None, 1).expect("loads");
    // Only the first token survives truncation to one.
    assert_eq!(enc.encode("jump walk walk"), vec![0.0, 1.0, 0.0, 0.0]);
}

#[test]
fn missing_and_wrong_models_say_what_and_where() {
    let Some(dir) = crate::common::onnx::setup() else {
        return;
    };
    let err = OnnxTextEncoder::load(&dir.path().join("nowhere"), None, 8)
        .err()
        .expect("no model there");
    assert!(matches!(err, OnnxError::Tokenizer { .. }), "{err}");
    assert!(err.to_string().contains("nowhere"), "{err}");
    // The image model is not a sentence encoder.
    let clip = dir.path().join("clip");
    let err = OnnxTextEncoder::load_files(
        &clip.join("image.onnx"),
        &clip.join("tokenizer.json"),
        None,
        8,
        SENTENCE_OUTPUTS,
    )
    .err()
    .expect("wrong inputs");
    assert!(err.to_string().contains("input_ids"), "{err}");
    let garbage = dir.path().join("garbage.onnx");
    std::fs::write(&garbage, b"not a model").expect("write");
    let err = OnnxTextEncoder::load_files(
        &garbage,
        &clip.join("tokenizer.json"),
        None,
        8,
        SENTENCE_OUTPUTS,
    )
    .err()
    .expect("garbage");
    assert!(err.to_string().contains("garbage.onnx"), "{err}");
}
