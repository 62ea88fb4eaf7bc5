//! The CLIP-style scorer end to end: key frames rendered, run through a real
//! ONNX Runtime, compared with the text encoder's embedding.

use icmpg::motion::Motion;
use icmpg::semantic::onnx::{OnnxImageScorer, pixel_values};
use icmpg::semantic::{SemanticScorer, SemanticSettings};
use icmpg::text::{cosine, normalize};

fn scorer(dir: &std::path::Path) -> OnnxImageScorer {
    let settings = SemanticSettings {
        image_size: 32,
        ..SemanticSettings::default()
    };
    OnnxImageScorer::load(&dir.join("clip"), None, &settings, 16).expect("loads")
}

#[test]
fn score_is_the_cosine_with_summed_key_frame_embeddings() {
    let Some(dir) = crate::common::onnx::setup() else {
        return;
    };
    let s = scorer(dir.path());
    let mut motion = Motion::standing(24);
    for (f, r) in motion.rotations.iter_mut().enumerate() {
        r[18] = glam::Quat::from_rotation_x(f as f32 * 0.1);
    }
    let images = s.render_key_frames(&motion);
    assert_eq!(images.len(), 4);
    assert_eq!(images[0].dimensions(), (32, 32));
    // The fixture's image encoder is the per-channel mean of the pixels.
    let px = pixel_values(&images);
    let per = 32 * 32;
    let mut sum = [0.0f32; 3];
    for i in 0..4 {
        let mut mean: Vec<f32> = (0..3)
            .map(|c| {
                px[(i * 3 + c) * per..(i * 3 + c + 1) * per]
                    .iter()
                    .sum::<f32>()
                    / per as f32
            })
            .collect();
        normalize(&mut mean);
        (0..3).for_each(|c| sum[c] += mean[c]);
    }
    for (word, axis) in [("red", [1.0, 0.0, 0.0]), ("blue", [0.0, 0.0, 1.0])] {
        let want = cosine(&axis, &sum);
        let got = s.score(word, &[], &motion);
        assert!((got - want).abs() < 1e-4, "{word}: {got} vs {want}");
    }
    assert_ne!(s.score("red", &[], &motion), s.score("green", &[], &motion));
}

#[test]
fn broken_motion_scores_zero_and_a_missing_model_is_named() {
    let Some(dir) = crate::common::onnx::setup() else {
        return;
    };
    let s = scorer(dir.path());
    let mut motion = Motion::standing(8);
    motion.root[3].x = f32::NAN;
    assert_eq!(s.score("red", &[], &motion), 0.0);
    assert_eq!(s.score("red", &[], &Motion::standing(0)), 0.0);
    let err = OnnxImageScorer::load(
        &dir.path().join("text"),
        None,
        &SemanticSettings::default(),
        8,
    )
    .err()
    .expect("no image.onnx there");
    assert!(err.to_string().contains("image.onnx"), "{err}");
}
