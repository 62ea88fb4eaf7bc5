//! The physical reward R_phy: a rapier3d humanoid tracks every candidate.
//!
//! The humanoid (`body`) has one rigid body per SMPL-22 joint (or 15 for the
//! light humanoid, whose toes, collars, neck and wrists ride on their
//! parents), joined by impulse joints whose position motors track the
//! reference local rotations.
//! The pelvis is not actuated: a bounded assist wrench pulls it toward the
//! reference root pose and is charged in the reward (`sim`). Per-frame rewards
//! follow PHC's imitation reward (`reward`), and the candidates of one step
//! roll in parallel from the state the accepted prefix really reached.
use serde::{Deserialize, Serialize};

mod balance;
mod body;
pub mod gait;
pub mod metrics;
mod projection;
pub mod props;
mod reward;
mod sim;

pub use body::Humanoid;
pub use metrics::{KinematicMetrics, kinematic_metrics, kinematic_metrics_on, skate_ratio};
pub use projection::Projection;
pub use reward::{r_phy, token_rewards};
pub use sim::{Rollout, RolloutRejected, SimState, Simulator, roll_candidates};

/// Simulation settings (the `[physics]` table of the settings file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhysicsSettings {
    /// Coulomb friction of the ground (and of the body against it).
    pub friction: f32,
    /// Which segments have a rigid body of their own: "full" (22 bodies) or
    /// "light" (15: the toes, collars, neck and wrists ride on their parent's
    /// body, and the joint solver has a third fewer rows).
    pub humanoid: Humanoid,
    /// Solver substeps per reference frame (rapier solver iterations; each
    /// one integrates), so the step rate is fps x substeps.
    pub substeps: usize,
    /// Solver substeps per frame when the body plays a whole motion back for
    /// the simulated export (`--motion simulated`): that runs once per
    /// export, not once per candidate, and at twice the loop's rate the
    /// stance feet slip and jitter less.
    pub playback_substeps: usize,
    /// Constraint solver iterations per substep: the 1 kg feet between the
    /// floor and 70 kg of body need more than rapier's default of one.
    pub solver_iterations: usize,
    /// Joint motor stiffness per kilogram the joint carries, N m / rad / kg.
    pub joint_stiffness: f32,
    /// Joint motor damping per kilogram the joint carries, N m s / rad / kg.
    pub joint_damping: f32,
    /// Largest assist force on the pelvis along each axis, as a fraction of
    /// body weight m g.
    pub assist_max_force: f32,
    /// Largest assist torque on the pelvis about each axis, as a fraction of
    /// m g x 1 m.
    pub assist_max_torque: f32,
    /// Natural frequency of the assist's pull toward the reference root, Hz.
    pub assist_frequency: f32,
    /// Gain of the balance feedback on the stance hip targets (the hip
    /// strategy; 0 turns it off and leaves balance to the assist).
    pub balance: f32,
    /// Height a reference sole that slides over the floor while the other
    /// foot stands is lifted to, m, measured from the simulated hip (0
    /// tracks it where it is, and the sole catches the floor it skims).
    pub swing_clearance: f32,
    /// k in the reward's assist penalty exp(-k * assist / (m g)).
    pub assist_penalty: f32,
    /// The body has fallen when its joints are on average this far from the
    /// reference, metres.
    pub fall_distance: f32,
}

impl Default for PhysicsSettings {
    fn default() -> Self {
        PhysicsSettings {
            friction: 0.9,
            humanoid: Humanoid::Full,
            // 3 x 4 would take 0.61 of the instructions per frame and, with
            // the balance feedback, track the walks better, but standing
            // then settles below R_phy 0.95 (mean R 0.952; 0.971 here).
            // Every cheaper pair fails a tracking test (instructions per
            // frame relative to 4 x 8; Bandai falls, 8 here): 4 x 6 (0.88)
            // 13; 4 x 4 (0.76) 13; 3 x 8 (0.79) 8 but a built-in walk
            // falls; 3 x 6 (0.70) 13; 2 x 12 (0.71) 6 but the seat no longer
            // carries the body; 2 x 8 (0.59) 9 and standing 0.947. Without
            // rapier's stabilization iteration (0.95) 14 fall. Measured again
            // with the swing clearance (4 x 8: no Bandai falls, `bench
            // physics` 393x on one thread): 3 x 8 runs at 502x and tracks
            // the fixed walk at mean R 0.639 (0.629 here), but dash_old_001
            // and run_happy_001 fall and the run family's mean R drops from
            // 0.406 to 0.353.
            // Fewer substeps with more iterations track the walks better but
            // not the runs (fixed walk mean R / Bandai grounded mean R / run
            // family mean R / Bandai falls; 4 x 8: 0.622 / 0.635 / 0.393 / 8):
            // 1 x 32 (0.73) 0.718 / 0.644 / 0.222 / 2, and jog_energetic falls
            // and the seat no longer carries the body; 1 x 24 (0.61) 0.702 /
            // 0.618 / 0.203 / 2; 2 x 16 (0.82) 0.638 / 0.644 / 0.238 / 3;
            // 2 x 20 (0.94) 0.646 / 0.658 / 0.325 / 1, but
            // walk_forward_energetic falls and the seat no longer carries
            // the body.
            substeps: 4,
            playback_substeps: 8,
            solver_iterations: 8,
            joint_stiffness: 1000.0,
            joint_damping: 50.0,
            assist_max_force: 0.5,
            assist_max_torque: 0.5,
            assist_frequency: 1.0,
            balance: 1.0,
            swing_clearance: 0.035,
            assist_penalty: 1.0,
            fall_distance: 0.5,
        }
    }
}
