//! The ONNX motion decoder end to end through a real ONNX Runtime.

use glam::{Quat, Vec2, Vec3};
use icmpg::semantic::onnx_decoder::{DecoderStart, OnnxMotionDecoder};

#[test]
fn tokens_decode_to_the_fixture_frames() {
    let Some(dir) = crate::common::onnx::setup() else {
        return;
    };
    let d = OnnxMotionDecoder::load(&dir.path().join("decoder/decoder.onnx"), None).expect("loads");
    // Frames per token from the model's metadata, codebook size from decoder.json.
    assert_eq!((d.codebook_size(), d.frames_per_token()), (6, 8));
    let m = d.decode(&[1, 4]).expect("decodes");
    assert_eq!(m.len(), 16);
    assert!((m.root[3] - Vec3::new(0.0, 0.91, 0.3)).length() < 1e-5);
    assert!((m.root[8] - Vec3::new(0.0, 0.94, 0.0)).length() < 1e-5);
    let elbow = Quat::from_rotation_x(0.4);
    assert!(m.rotations[9][18].dot(elbow).abs() > 0.9999);
    assert!(m.rotations[0][0].dot(Quat::IDENTITY).abs() > 0.9999);
}

#[test]
fn decoding_from_a_start_turns_and_moves_the_piece() {
    let Some(dir) = crate::common::onnx::setup() else {
        return;
    };
    let d = OnnxMotionDecoder::load(&dir.path().join("decoder/decoder.onnx"), None).expect("loads");
    let start = DecoderStart {
        position: Vec2::new(1.0, 2.0),
        heading: std::f32::consts::FRAC_PI_2,
    };
    let (m, end) = d.decode_from(&start, &[0]).expect("decodes");
    // Facing +X now: the piece's +Z travel goes along +X.
    assert!(
        (m.root[7] - Vec3::new(1.7, 0.9, 2.0)).length() < 1e-4,
        "{:?}",
        m.root[7]
    );
    assert!((end.position - Vec2::new(1.7, 2.0)).length() < 1e-4);
    assert!((end.heading - std::f32::consts::FRAC_PI_2).abs() < 1e-4);
}

#[test]
fn bad_tokens_and_bad_models_get_clear_errors() {
    let Some(dir) = crate::common::onnx::setup() else {
        return;
    };
    let d = OnnxMotionDecoder::load(&dir.path().join("decoder/decoder.onnx"), None).expect("loads");
    let err = d.decode(&[1, 6]).expect_err("outside the codebook");
    assert!(err.to_string().contains("mt6"), "{err}");
    assert!(d.decode(&[]).expect("empty is fine").is_empty());
    let err = OnnxMotionDecoder::load(&dir.path().join("text/model.onnx"), None)
        .err()
        .expect("not a decoder");
    assert!(err.to_string().contains("tokens"), "{err}");
    std::fs::remove_file(dir.path().join("decoder/decoder.json")).expect("remove");
    let err = OnnxMotionDecoder::load(&dir.path().join("decoder/decoder.onnx"), None)
        .err()
        .expect("no codebook size");
    assert!(err.to_string().contains("codebook_size"), "{err}");
}
