//! Plans through the whole engine (offline planner and generator, built-in
//! library, rapier3d): the body keeps its posture through waits, stands up
//! from it (and, from sitting, stays upright in physics); the limb a prompt
//! names does it.
use icmpg::config::Config;
use icmpg::motion::{Motion, joint};
use icmpg::mpg::headless::{Outcome, run_to_end};
use icmpg::mpg::session::new_session;
use icmpg::mpg::{MpgSettings, Parts, SaveTo};
use std::path::Path;
use std::sync::{Arc, OnceLock};

fn parts() -> Arc<Parts> {
    static PARTS: OnceLock<Arc<Parts>> = OnceLock::new();
    PARTS
        .get_or_init(|| {
            let cache = Path::new(env!("CARGO_TARGET_TMPDIR")).join("plan-engine-cache");
            Arc::new(Parts::build(&Config::default(), &cache).expect("parts build"))
        })
        .clone()
}

async fn run(prompt: &str, seed: u64) -> Outcome {
    let settings = MpgSettings {
        seed,
        ..MpgSettings::default()
    };
    let session = new_session(prompt, settings, parts().backends());
    run_to_end(parts(), session, false, SaveTo::Nowhere, |_| {})
        .await
        .unwrap_or_else(|e| panic!("{prompt}: {e}"))
}

/// The motion simulated from the start, which must not fall and must end
/// with the head at standing height.
fn assert_upright_in_physics(prompt: &str, motion: &Motion) {
    let parts = parts();
    let rollout = parts
        .simulator
        .rollout(&parts.initial_state(), motion)
        .unwrap();
    let kept = rollout.rewards.iter().take_while(|r| **r > 0.0).count();
    assert!(
        !rollout.fell,
        "{prompt}: the body fell in physics after {kept} of {} frames",
        motion.len()
    );
    let joints = rollout.simulated.joints();
    let head = joints.last().map(|j| j[joint::HEAD].y).unwrap_or(0.0);
    assert!(head > 1.3, "{prompt}: the head ends {head} m up");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn waits_are_spent_in_the_posture_the_body_is_in() {
    for (prompt, low) in [
        ("sit down, wait, then stand up", "sit_idle"),
        ("kneel, stay there, then get up and walk away", "kneel_idle"),
    ] {
        let out = run(prompt, 1).await;
        let segments = &out.session.segments;
        let at = segments
            .iter()
            .position(|s| s.action == low)
            .unwrap_or_else(|| panic!("{prompt}: no {low} in {segments:?}"));
        // The wait is spent low: the pelvis stays well under standing height.
        let start: usize = segments[..at].iter().map(|s| s.frames).sum();
        let joints = out.motion.joints();
        let mid = (start + segments[at].frames * 3 / 4).min(joints.len() - 1);
        let pelvis = joints[mid][joint::PELVIS].y;
        assert!(
            pelvis < 0.75,
            "{prompt}: the pelvis is {pelvis} m up in {low}"
        );
        let end = joints.last().map(|j| j[joint::HEAD].y).unwrap_or(0.0);
        assert!(
            end > 1.4,
            "{prompt}: the motion ends with the head {end} m up"
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sitting_down_waiting_and_standing_up_stays_upright_in_physics() {
    let prompt = "sit down, wait, then stand up";
    let out = run(prompt, 1).await;
    assert_upright_in_physics(prompt, &out.motion);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lying_down_and_getting_up_stays_upright_in_physics_at_several_seeds() {
    let prompt = "lie down, then get up";
    for seed in [1, 2, 3] {
        let out = run(prompt, seed).await;
        assert_upright_in_physics(&format!("{prompt} (seed {seed})"), &out.motion);
    }
}

/// Frames in which the wrist is above the head.
fn above(joints: &[icmpg::motion::JointPositions], wrist: usize) -> usize {
    joints
        .iter()
        .filter(|j| j[wrist].y > j[joint::HEAD].y)
        .count()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_named_limb_does_it_at_several_seeds() {
    for seed in [1, 2, 3] {
        let out = run("a person waves with the left hand", seed).await;
        let joints = out.motion.joints();
        let (left, right) = (
            above(&joints, joint::L_WRIST),
            above(&joints, joint::R_WRIST),
        );
        assert!(
            left > 5 && left > 3 * right,
            "seed {seed}: left hand above the head {left} frames, right {right}"
        );
        let out = run("raises the right arm", seed).await;
        let joints = out.motion.joints();
        let (left, right) = (
            above(&joints, joint::L_WRIST),
            above(&joints, joint::R_WRIST),
        );
        assert!(
            right > 5 && left == 0,
            "seed {seed}: right hand above the head {right} frames, left {left}"
        );
        let out = run("a person kicks with the left foot", seed).await;
        let joints = out.motion.joints();
        let ahead = |ankle: usize| {
            joints
                .iter()
                .map(|j| j[ankle].z - j[joint::PELVIS].z)
                .fold(f32::NEG_INFINITY, f32::max)
        };
        let (left, right) = (ahead(joint::L_ANKLE), ahead(joint::R_ANKLE));
        assert!(
            left > 0.08 && left > right + 0.08,
            "seed {seed}: left foot {left} m ahead of the pelvis, right {right}"
        );
    }
}
