//! A seat fitted to a motion that sits above the floor carries the body, and
//! a box fitted to a step-up carries the feet that stand on it.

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

/// The built-in actions one after another, each starting where the one
/// before ended.
fn chained(actions: &[&str]) -> Motion {
    let mut out: Option<Motion> = None;
    for action in actions {
        let next = generate(action, &ActionParams::default()).unwrap();
        out = Some(match out {
            None => next,
            Some(m) => m.concat(&next, 0),
        });
    }
    out.expect("at least one action")
}

/// What a prop takes off the body over `window` of a motion: the mean
/// assist and the largest pelvis drop below the motion, rolled without and
/// with the prop.
struct Carried {
    with: Rollout,
    fell_without: bool,
    assist: (f32, f32),
    drop: (f32, f32),
}

fn carried(m: &Motion, prop: &icmpg::llm::Prop, window: std::ops::Range<usize>) -> Carried {
    let sim = Simulator::new(&PhysicsSettings::default());
    let without = roll(&sim, m, None);
    let with = roll(&sim, m, Some(prop));
    let assist = |r: &Rollout| mean(&r.assist[window.clone()]);
    let drop = |r: &Rollout| {
        window
            .clone()
            .map(|i| m.root[i].y - r.simulated.root[i].y)
            .fold(0.0f32, f32::max)
    };
    let c = Carried {
        assist: (assist(&without), assist(&with)),
        drop: (drop(&without), drop(&with)),
        fell_without: without.fell,
        with,
    };
    eprintln!(
        "{:?}: assist {:.3} -> {:.3} m g, pelvis drop {:.3} -> {:.3} m (without -> with it); fell without: {}",
        prop.kind, c.assist.0, c.assist.1, c.drop.0, c.drop.1, c.fell_without
    );
    c
}

#[test]
fn a_chair_carries_the_body_sitting_on_it_waiting_and_standing_up() {
    let m = chained(&["sit_chair", "sit_chair_idle", "rise_from_chair"]);
    let seat = props::fit(PropKind::Seat, &m).expect("the motion sits still");
    assert!(
        (0.4..0.5).contains(&seat.size[1]),
        "a chair's seat, not the floor: {} m",
        seat.size[1]
    );
    // The idle: after sitting down, before rising.
    let sit = generate("sit_chair", &ActionParams::default())
        .unwrap()
        .len();
    let idle = generate("sit_chair_idle", &ActionParams::default())
        .unwrap()
        .len();
    let c = carried(&m, &seat, sit..sit + idle);
    assert!(!c.with.fell, "the body fell sitting on the chair");
    assert_eq!(c.with.rewards.len(), m.len(), "every frame simulated");
    // Measured: assist 0.314 -> 0.242 m g, pelvis drop 0.024 -> 0.000 m; the
    // assist keeps working on the trunk's balance, the seat on the weight.
    assert!(
        c.fell_without || c.drop.1 < 0.5 * c.drop.0,
        "the seat holds the pelvis up: {:?} without and with",
        c.drop
    );
    assert!(
        c.fell_without || c.assist.1 < 0.85 * c.assist.0,
        "the seat takes work off the assist: {:?} without and with",
        c.assist
    );
    // Standing up leaves the seat behind: the body ends upright.
    let end = c.with.simulated.root.last().unwrap().y;
    assert!(end > 0.85, "the body stood up: pelvis at {end}");
}

#[test]
fn a_box_fitted_to_a_step_up_carries_the_feet_standing_on_it() {
    let m = generate("step_up", &ActionParams::default()).unwrap();
    let step = props::fit(PropKind::Box, &m).expect("the feet stand above the floor");
    assert!(
        (0.25..0.35).contains(&step.size[1]),
        "the box is {} m high",
        step.size[1]
    );
    // Both feet on the box: from the trailing foot's landing to the lead
    // foot's leaving (phases 0.47 to 0.6 of the clip).
    let n = m.len() as f32;
    let c = carried(&m, &step, (0.49 * n) as usize..(0.59 * n) as usize);
    assert!(!c.with.fell, "the body fell off the box");
    assert_eq!(c.with.rewards.len(), m.len(), "every frame simulated");
    assert!(c.drop.1 < 0.05, "the box holds the body up: {}", c.drop.1);
    assert!(
        c.fell_without || c.assist.1 < 0.5 * c.assist.0,
        "the box, not the assist, bears the weight: {:?} without and with",
        c.assist
    );
}
