//! A seat fitted to a motion that sits above the floor carries the body.

use crate::mean;
use icmpg::library::authored::{ActionParams, generate};
use icmpg::llm::PropKind;
use icmpg::motion::{Motion, joint};
use icmpg::physics::{PhysicsSettings, Rollout, Simulator, props};

/// The built-in sit-down (which goes on to the floor) up to where the hips
/// are 10 cm below the knees (a low stool's height), then held there for
/// two seconds.
fn stool_sit() -> Motion {
    let sit = generate("sit_down", &ActionParams::default()).unwrap();
    let joints = sit.joints();
    let level = joints
        .iter()
        .position(|f| f[joint::L_HIP].y < f[joint::L_KNEE].y - 0.1)
        .expect("the sit passes a chair's height");
    let mut m = sit.clone();
    m.root.truncate(level + 1);
    m.rotations.truncate(level + 1);
    for _ in 0..60 {
        m.root.push(sit.root[level]);
        m.rotations.push(sit.rotations[level]);
    }
    m
}

fn roll(sim: &Simulator, m: &Motion, seat: Option<&icmpg::llm::Prop>) -> Rollout {
    let mut start = sim.initial_state(m.root[0], &m.rotations[0]);
    if let Some(seat) = seat {
        props::place(&mut start, seat, sim.settings().friction);
    }
    sim.rollout(&start, m).expect("the rollout runs")
}

#[test]
fn a_seat_fitted_to_the_sitting_height_carries_the_body() {
    let m = stool_sit();
    let seat = props::fit(PropKind::Seat, &m).expect("the motion sits still");
    let hips = m.joints().last().unwrap()[joint::L_HIP];
    assert!(
        (0.2..0.5).contains(&seat.size[1]),
        "the seat's top is at {} m (hips at {} m)",
        seat.size[1],
        hips.y
    );
    assert!((seat.position[2] - hips.z).abs() < 0.05, "{seat:?}");
    let sim = Simulator::new(&PhysicsSettings::default());
    let without = roll(&sim, &m, None);
    let with = roll(&sim, &m, Some(&seat));
    assert!(!with.fell, "the body fell off its seat");
    // Over the held second half the seat, not the assist, holds the body up.
    let held = m.len() - 30..m.len();
    let assist = |r: &Rollout| mean(&r.assist[held.clone()]);
    let reward = |r: &Rollout| mean(&r.rewards[held.clone()]);
    eprintln!(
        "held: assist {:.3} -> {:.3} m g, R {:.3} -> {:.3} (without -> with the seat); fell without: {}",
        assist(&without),
        assist(&with),
        reward(&without),
        reward(&with),
        without.fell
    );
    assert!(
        without.fell || assist(&with) < 0.8 * assist(&without),
        "assist {} with the seat against {} without",
        assist(&with),
        assist(&without)
    );
    assert!(without.fell || reward(&with) > reward(&without));
    // The pelvis rests on the seat: its underside within 3 cm of the top.
    let pelvis = with.simulated.root.last().unwrap().y;
    let rest = m.root.last().unwrap().y;
    assert!(
        (pelvis - rest).abs() < 0.03,
        "pelvis at {pelvis}, seated at {rest}"
    );
}
