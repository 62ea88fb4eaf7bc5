//! Candidates of one step: parallel rollouts that match sequential ones, and
//! bad numbers that reject a candidate with a reason, never a panic or a
//! poisoned world.

use glam::{Quat, Vec3};
use icmpg::motion::{Motion, joint};
use icmpg::physics::{PhysicsSettings, RolloutRejected, Simulator, gait, roll_candidates};

fn candidates() -> Vec<Motion> {
    let walk = gait::reference_walk(1.0);
    let standing = Motion::standing(walk.len());
    let mut nan = walk.clone();
    nan.root[10].y = f32::NAN;
    let mut far = walk.clone();
    far.root[12] += Vec3::new(1000.0, 0.0, 0.0);
    let mut spinning = walk.clone();
    for (i, pose) in spinning.rotations.iter_mut().enumerate() {
        // 1000 rad/s about the forearm.
        pose[joint::L_ELBOW] = Quat::from_rotation_x(1000.0 * i as f32 / walk.fps);
    }
    let mut infinite = walk.clone();
    infinite.rotations[5][joint::HEAD] = Quat::from_xyzw(f32::INFINITY, 0.0, 0.0, 1.0);
    let mut elsewhere = walk.clone();
    for r in &mut elsewhere.root {
        r.x += 1000.0;
    }
    vec![walk, standing, nan, far, spinning, infinite, elsewhere]
}

#[test]
fn bad_numbers_reject_the_candidate_and_leave_the_rest_alone() {
    let sim = Simulator::new(&PhysicsSettings::default());
    let walk = gait::reference_walk(1.0);
    let start = sim.initial_state(walk.root[0], &walk.rotations[0]);
    let results = roll_candidates(&sim, &start, &candidates());
    assert!(results[0].is_ok() && results[1].is_ok());
    let reasons: Vec<String> = results[2..]
        .iter()
        .map(|r| match r {
            Err(e) => e.to_string(),
            Ok(_) => panic!("a broken candidate was simulated"),
        })
        .collect();
    eprintln!("{reasons:#?}");
    assert!(matches!(
        results[2],
        Err(RolloutRejected::NotFinite { frame: 10, .. })
    ));
    assert!(matches!(
        results[3],
        Err(RolloutRejected::RootTooFast { frame: 12, .. })
    ));
    assert!(matches!(
        results[4],
        Err(RolloutRejected::SpinTooFast {
            joint: "l_elbow",
            ..
        })
    ));
    assert!(matches!(
        results[5],
        Err(RolloutRejected::NotFinite { frame: 5, .. })
    ));
    assert!(matches!(
        results[6],
        Err(RolloutRejected::StartsElsewhere { .. })
    ));
    assert!(reasons[0].contains("frame 10"), "{}", reasons[0]);

    // The snapshot is untouched: rolling the clean walk again gives the same.
    let again = sim.rollout(&start, &walk).map(|r| r.rewards);
    let first = results[0].as_ref().map(|r| r.rewards.clone());
    assert_eq!(again.ok(), first.ok());
}

#[test]
fn empty_and_odd_frame_rates_are_rejected() {
    let sim = Simulator::new(&PhysicsSettings::default());
    let start = sim.initial_state(
        Motion::standing(1).root[0],
        &Motion::standing(1).rotations[0],
    );
    let empty = Motion::standing(0);
    assert_eq!(
        sim.rollout(&start, &empty).err(),
        Some(RolloutRejected::Empty)
    );
    let mut slow = Motion::standing(10);
    slow.fps = 0.0;
    assert_eq!(
        sim.rollout(&start, &slow).err(),
        Some(RolloutRejected::FrameRate(0.0))
    );
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let sim = Simulator::new(&PhysicsSettings::default());
    let walk = gait::reference_walk(1.0);
    let start = sim.initial_state(walk.root[0], &walk.rotations[0]);
    let batch = candidates();
    let run = |threads: usize| {
        let pool = match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
            Ok(p) => p,
            Err(e) => panic!("thread pool: {e}"),
        };
        pool.install(|| roll_candidates(&sim, &start, &batch))
            .into_iter()
            .map(|r| r.map(|r| (r.rewards, r.assist, r.simulated.root)))
            .collect::<Vec<_>>()
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(4));
}

#[test]
fn rollouts_continue_from_where_the_prefix_ended() {
    let sim = Simulator::new(&PhysicsSettings::default());
    let walk = gait::reference_walk(2.0);
    let start = sim.initial_state(walk.root[0], &walk.rotations[0]);
    let whole = match sim.rollout(&start, &walk) {
        Ok(r) => r,
        Err(e) => panic!("{e}"),
    };
    let half = walk.len() / 2;
    let first = match sim.rollout(&start, &walk.slice(0..half)) {
        Ok(r) => r,
        Err(e) => panic!("{e}"),
    };
    let second = match sim.rollout(&first.end, &walk.slice(half..walk.len())) {
        Ok(r) => r,
        Err(e) => panic!("{e}"),
    };
    // The second half starts where the first ended, not from a fresh stance:
    // the body's pose after the split matches the uninterrupted run closely.
    let (joined, _) = second.end.pose();
    let (straight, _) = whole.end.pose();
    assert!(joined.distance(straight) < 0.05, "{joined} vs {straight}");
    assert_eq!(first.simulated.len() + second.simulated.len(), walk.len());
}
