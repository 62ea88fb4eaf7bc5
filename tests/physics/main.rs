//! Rollouts in rapier3d: candidates, tracking, real mocap.
#[path = "../common/mod.rs"]
mod common;

mod balance;
mod candidates;
mod mocap;
mod props;
mod tracking;

use icmpg::motion::Motion;
use icmpg::physics::{Humanoid, PhysicsSettings, Rollout, Simulator};

/// `m` tracked from its own first frame; a rejected rollout fails the test.
fn roll(sim: &Simulator, m: &Motion) -> Rollout {
    let start = sim.initial_state(m.root[0], &m.rotations[0]);
    match sim.rollout(&start, m) {
        Ok(r) => r,
        Err(e) => panic!("rollout rejected: {e}"),
    }
}

fn mean(v: &[f32]) -> f32 {
    v.iter().sum::<f32>() / v.len().max(1) as f32
}

/// `[physics] humanoid = "light"` at the substeps it is meant for.
fn light() -> PhysicsSettings {
    PhysicsSettings {
        humanoid: Humanoid::Light,
        substeps: 3,
        ..PhysicsSettings::default()
    }
}
