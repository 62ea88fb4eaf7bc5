//! PhysDiff's physics projection: what the humanoid does playing a motion
//! back from rest in its first pose.

use super::PhysicsSettings;
use super::props;
use super::sim::{RolloutRejected, SimState, Simulator, Tracking};
use crate::llm::Prop;
use crate::motion::Motion;

/// A motion as the physics body played it back.
#[derive(Debug, Clone)]
pub struct Projection {
    /// What the body did, one frame per frame of the motion.
    pub motion: Motion,
    /// Frames where the body had fallen and was stood again in the motion's pose.
    pub resets: Vec<usize>,
}

impl Simulator {
    /// What the body does playing `motion` back from rest in its first pose
    /// (PhysDiff's physics projection): its rigid-body poses, as local joint
    /// rotations and root, one frame per frame of the motion.
    ///
    /// The body is stepped one frame at a time, each a one-frame rollout
    /// from the state the last one reached, so the assist can let go of the
    /// pelvis's height while no part of the body touches anything: nothing
    /// holds a body up in the air, so a jump flies as the body took off and
    /// falls at g, where the assist would hold it toward the motion's
    /// (higher) arc; its heading, lean and travel stay held, or a run's
    /// flight phases pitch the body over. Each frame is rolled with the one
    /// before it, so the balance feedback reads the motion's velocities
    /// there, but the joint motors get no velocity feed-forward: they follow
    /// the motion softer and a little later than a rollout of the whole
    /// motion does, and with it the knees fold faster than a crouching body
    /// can fall and pull the feet into a hop (tests/data/prompts_physics.txt
    /// at seed 1: Phys-Err 5.7 mm without, 8.7 with, 7.0 at half of it).
    /// Where the body falls it is stood again in the motion's pose of that
    /// frame and goes on, as PhysDiff resets its humanoid; a body that only
    /// runs behind the motion has not fallen (see `Tracking::Playback`).
    /// The body steps at `playback_substeps` per frame, in a world with
    /// `props` in it: a body that sat on a chair or stepped onto a box in the
    /// loop finds them again when it plays the motion back.
    pub fn project(&self, motion: &Motion, props: &[Prop]) -> Result<Projection, RolloutRejected> {
        if motion.is_empty() || motion.rotations.len() != motion.len() {
            return Err(RolloutRejected::Empty);
        }
        let playback = Simulator::new(&PhysicsSettings {
            substeps: self.settings().playback_substeps,
            ..self.settings().clone()
        });
        playback.play_back(motion, props)
    }

    fn play_back(&self, motion: &Motion, props: &[Prop]) -> Result<Projection, RolloutRejected> {
        let n = motion.len();
        let mut simulated = Motion {
            fps: motion.fps,
            root: Vec::with_capacity(n),
            rotations: Vec::with_capacity(n),
        };
        let mut resets = Vec::new();
        // The body starts at rest: a motion the loop made starts standing
        // (started with the motion's velocity from frame 0 to 1 as well, the
        // motions of tests/data/prompts.txt played back 0.5 to 0.9 mm worse).
        let mut state = self.stood_in(motion, 0, props);
        // Whether the body was just stood up: a fall in its first frame is
        // kept, so every reset moves on.
        let mut fresh = true;
        let mut i = 0;
        while i < n {
            let supported = state.supported();
            self.hold_assist(&mut state, supported);
            let before = i.saturating_sub(1);
            let reference = motion.slice(before..i + 1);
            let run = self.rollout_after(&state, &reference, i - before, Tracking::Playback)?;
            if run.fell && !fresh {
                resets.push(i);
                state = self.stood_in(motion, i, props);
                fresh = true;
                continue;
            }
            simulated.root.extend_from_slice(&run.simulated.root);
            simulated
                .rotations
                .extend_from_slice(&run.simulated.rotations);
            state = run.end;
            fresh = false;
            i += 1;
        }
        Ok(Projection {
            motion: simulated,
            resets,
        })
    }

    /// The body stood in `motion`'s pose of frame `i` among `props`, moving
    /// as the motion moves into it (at rest at frame 0): stood again at rest
    /// in a run, it would be left behind at once.
    fn stood_in(&self, motion: &Motion, i: usize, props: &[Prop]) -> SimState {
        let mut state = self.initial_state(motion.root[i], &motion.rotations[i]);
        props::place_all(&mut state, props, self.settings().friction);
        if i > 0 {
            let pose = |k: usize| (motion.root[k], &motion.rotations[k]);
            state.set_moving(pose(i - 1), pose(i), 1.0 / motion.fps);
        }
        state
    }
}
