//! Tracking rollouts: the humanoid follows a reference motion from a snapshot,
//! helped by a bounded, measured assist on its unactuated pelvis.

use super::PhysicsSettings;
use super::balance;
use super::body::{self, ANGULAR, Assist, BODY_MASS, Carriers, Handles, LINEAR, rotation_vector};
use super::reward::{TrackingError, frame_reward};
use crate::motion::{JOINTS, Motion, Pose, Skeleton, global_transforms, joint};
use glam::{Quat, Vec3};
use rapier3d::prelude::*;
use rayon::prelude::*;

const GRAVITY: f32 = 9.81;
/// Radius of gyration of the whole body about the pelvis, m.
const GYRATION_RADIUS: f32 = 0.35;
/// Height of the pelvis above the feet it pivots on when it tips, m.
const TIP_HEIGHT: f32 = 0.9;
/// Lever arm that turns an assist torque into a force-equivalent, m.
const ASSIST_LEVER: f32 = 1.0;
/// Frame rates a reference may have; the tool runs at 30.
const FPS_RANGE: std::ops::RangeInclusive<f32> = 10.0..=240.0;
/// A reference whose first root is farther than this from the body's pelvis
/// was not meant for this body, m.
const MAX_START_DISTANCE: f32 = 5.0;
/// No body moves its root faster than this, m/s (sprinters reach 12).
const MAX_ROOT_SPEED: f32 = 30.0;
/// No joint turns faster than this, rad/s (a pitcher's shoulder peaks near
/// 50 over a few milliseconds; 1000 rad/s sampled at 30 fps still reads 57).
const MAX_JOINT_SPEED: f32 = 50.0;
/// Unit quaternions drift; beyond this the number is not a rotation.
const MAX_QUAT_LENGTH_ERROR: f32 = 0.1;
/// A simulated body this fast has blown up, m/s.
const DIVERGED_SPEED: f32 = 100.0;
/// A body whose pelvis stays tipped more than this from the reference's
/// for `FALL_TILT_SECONDS` has fallen, whatever holds it, rad (30 degrees).
/// The joint distance alone misses a body the assist holds leaning like a
/// plank on planted feet: after a sprint that stops, the body leaned 36-39
/// degrees for four seconds with its joints 0.33 m from the reference.
const FALL_TILT: f32 = 0.52;
const FALL_TILT_SECONDS: f32 = 0.5;

/// A played-back body whose pelvis runs this far behind (or ahead of) the
/// motion's over the floor has lost it, however well it holds the pose, m.
const MAX_PLAYBACK_LAG: f32 = 1.5;

/// How a rollout follows its reference and when its body has fallen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Tracking {
    /// A candidate's rollout: the joint motors are fed the reference's joint
    /// velocities, and the body has fallen when its joints are on average
    /// `fall_distance` from the reference's.
    Rollout,
    /// The physics projection: no velocity feed-forward, and the joints are
    /// measured from the body's own place over the floor, so a body that
    /// holds the motion's pose but runs behind it (it cannot speed up as
    /// fast as a sprint's start) has not fallen, up to `MAX_PLAYBACK_LAG`.
    Playback,
}

/// Why a candidate was not simulated (or its simulation was thrown away).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RolloutRejected {
    #[error("the candidate has no frames: nothing to simulate")]
    Empty,
    #[error(
        "frame rate {0} fps is unusable: references must be 10 to 240 fps (the tool runs at 30)"
    )]
    FrameRate(f32),
    #[error("frame {frame}: {what} is not a finite number")]
    NotFinite { frame: usize, what: String },
    #[error("frame {frame}: the rotation of {joint} is not a unit quaternion (length {length})")]
    NotARotation {
        frame: usize,
        joint: &'static str,
        length: f32,
    },
    #[error(
        "the candidate starts {distance:.1} m from where the body stands (at most {MAX_START_DISTANCE} m): it was decoded from another state"
    )]
    StartsElsewhere { distance: f32 },
    #[error("frame {frame}: the root moves at {speed:.1} m/s (at most {MAX_ROOT_SPEED} m/s)")]
    RootTooFast { frame: usize, speed: f32 },
    #[error("frame {frame}: {joint} turns at {speed:.1} rad/s (at most {MAX_JOINT_SPEED} rad/s)")]
    SpinTooFast {
        frame: usize,
        joint: &'static str,
        speed: f32,
    },
    #[error("the simulation blew up at frame {frame}; the candidate is discarded")]
    Diverged { frame: usize },
}

/// A snapshot of the simulated world: the humanoid, the ground and the contact
/// state. Cloning copies the rapier sets (a few kilobytes), so every candidate
/// rolls from the state the accepted prefix really reached.
#[derive(Clone)]
pub struct SimState {
    bodies: RigidBodySet,
    colliders: ColliderSet,
    joints: ImpulseJointSet,
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    handles: Handles,
    /// The local rotations the joints without a body of their own (see
    /// `body::Humanoid`) were last turned to; the other entries are unused.
    riding: Pose,
    /// Frames in a row the pelvis has been tipped beyond `FALL_TILT` from
    /// the reference, carried across rollouts so a fall is seen whether the
    /// body is stepped one frame at a time or a whole step at once.
    tipped_frames: usize,
}

impl std::fmt::Debug for SimState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (root, _) = self.pose();
        f.debug_struct("SimState")
            .field("pelvis", &root)
            .field("bodies", &self.bodies.len())
            .finish()
    }
}

impl SimState {
    /// The body's pose: pelvis position and local joint rotations.
    pub fn pose(&self) -> (Vec3, Pose) {
        let (pos, rot) = self.world_transforms();
        (pos[joint::PELVIS], local_rotations(&rot))
    }

    /// Sets every segment moving as the joints of the motion move from
    /// `before` to `now` (root and local rotations) over `dt` seconds: a body
    /// stood again in a running motion runs on instead of starting from rest
    /// and being left behind.
    pub(super) fn set_moving(&mut self, before: (Vec3, &Pose), now: (Vec3, &Pose), dt: f32) {
        let skel = Skeleton::smpl22();
        let (p0, r0) = global_transforms(skel, before.0, before.1);
        let (p1, r1) = global_transforms(skel, now.0, now.1);
        for j in (0..JOINTS).filter(|&j| self.handles.carriers.has_body(j)) {
            let linvel = (p1[j] - p0[j]) / dt;
            let angvel = rotation_vector(r1[j] * r0[j].inverse()) / dt;
            if let Some(b) = self.bodies.get_mut(self.handles.bodies[j])
                && linvel.is_finite()
                && angvel.is_finite()
            {
                b.set_linvel(linvel, false);
                b.set_angvel(angvel, false);
            }
        }
    }

    /// Adds a static obstacle (a prop) to the world.
    pub(crate) fn add_obstacle(&mut self, shape: ColliderBuilder, friction: f32) {
        let fixed = self.bodies.insert(RigidBodyBuilder::fixed());
        self.colliders
            .insert_with_parent(body::obstacle(shape, friction), fixed, &mut self.bodies);
    }

    /// Whether any part of the body touches the ground or a prop, or the
    /// body has not been stepped yet (its contacts are found in its first
    /// step, and a body is built standing).
    pub(super) fn supported(&self) -> bool {
        let mut pairs = self.narrow_phase.contact_pairs().peekable();
        pairs.peek().is_none() || pairs.any(|pair| pair.has_any_active_contact())
    }

    fn body(&self, j: usize) -> &RigidBody {
        &self.bodies[self.handles.bodies[j]]
    }

    /// Every joint's world position and rotation: a body's own, or for a
    /// riding joint its carrier's turned by the riding rotation.
    fn world_transforms(&self) -> WorldTransforms {
        let skel = Skeleton::smpl22();
        let mut pos = [Vec3::ZERO; JOINTS];
        let mut rot = [Quat::IDENTITY; JOINTS];
        // Parents come before their children.
        for j in 0..JOINTS {
            let b = self.body(j);
            let carrier = self.handles.carriers.of(j);
            if carrier == j {
                pos[j] = b.translation();
                rot[j] = *b.rotation();
            } else {
                pos[j] = pos[carrier] + rot[carrier] * skel.offsets[j];
                rot[j] = rot[carrier] * self.riding[j];
            }
        }
        (pos, rot)
    }
}

/// Local joint rotations from world ones.
/// Every joint's world position and rotation, as the body has them.
type WorldTransforms = ([Vec3; JOINTS], [Quat; JOINTS]);

fn local_rotations(rot: &[Quat; JOINTS]) -> Pose {
    let skel = Skeleton::smpl22();
    std::array::from_fn(|j| match skel.parent(j) {
        Some(p) => (rot[p].inverse() * rot[j]).normalize(),
        None => rot[j],
    })
}

/// What tracking one reference did.
#[derive(Debug, Clone)]
pub struct Rollout {
    /// Reward per reference frame, in [0, 1]; 0 for the frames after a fall.
    pub rewards: Vec<f32>,
    /// Whether the body fell (its joints ended up on average farther than
    /// `fall_distance` from the reference, or its pelvis stayed tipped more
    /// than 30 degrees from the reference's for half a second); simulation
    /// stops there.
    pub fell: bool,
    /// Assist wrench per simulated frame, in units of body weight (force / m g
    /// plus torque / (m g x 1 m)).
    pub assist: Vec<f32>,
    /// The force part of `assist` (force / m g), which moves the pelvis; the
    /// rest is the torque that turns it. Balance work reads where the help goes.
    pub assist_force: Vec<f32>,
    /// The state after the last simulated frame.
    pub end: SimState,
    /// What the body really did, one frame per simulated frame.
    pub simulated: Motion,
}

/// The humanoid's settings and gains; rolls references out from snapshots.
#[derive(Debug, Clone)]
pub struct Simulator {
    settings: PhysicsSettings,
    /// Motor (stiffness, damping) per joint, scaled by the mass it carries.
    gains: [(f32, f32); JOINTS],
    assist: Assist,
}

impl Simulator {
    pub fn new(settings: &PhysicsSettings) -> Simulator {
        let gains = body::carried_mass()
            .map(|m| (settings.joint_stiffness * m, settings.joint_damping * m));
        // A critically damped pull at `assist_frequency` on the whole body.
        let w = std::f32::consts::TAU * settings.assist_frequency.max(0.0);
        let weight = BODY_MASS * GRAVITY;
        // A grounded body tips about its feet, not its pelvis: the angular
        // pull acts on the inertia about the feet and first cancels the
        // toppling torque of an inverted pendulum (m g h per radian). With the
        // inertia about the pelvis alone it was weaker than gravity's pull and
        // let a leaning body topple (the tired walk pitched 0.9 rad forward).
        let inertia = BODY_MASS * (GYRATION_RADIUS * GYRATION_RADIUS + TIP_HEIGHT * TIP_HEIGHT);
        let toppling = weight * TIP_HEIGHT;
        let assist = Assist {
            linear: (
                BODY_MASS * w * w,
                BODY_MASS * 2.0 * w,
                settings.assist_max_force.max(0.0) * weight,
            ),
            angular: (
                inertia * w * w + toppling,
                inertia * 2.0 * w,
                settings.assist_max_torque.max(0.0) * weight * ASSIST_LEVER,
            ),
        };
        Simulator {
            settings: settings.clone(),
            gains,
            assist,
        }
    }

    pub fn settings(&self) -> &PhysicsSettings {
        &self.settings
    }

    /// The body standing at rest in `pose` with its pelvis at `root`.
    pub fn initial_state(&self, root: Vec3, pose: &Pose) -> SimState {
        let pose = pose.map(|q| {
            let q = q.normalize();
            if q.is_finite() { q } else { Quat::IDENTITY }
        });
        let root = if root.is_finite() {
            root
        } else {
            Vec3::new(0.0, Skeleton::smpl22().standing_pelvis_height(), 0.0)
        };
        let built = body::build(
            self.settings.friction,
            &self.gains,
            &self.assist,
            self.settings.humanoid.carriers(),
            root,
            &pose,
        );
        SimState {
            bodies: built.bodies,
            colliders: built.colliders,
            joints: built.joints,
            handles: built.handles,
            riding: pose,
            islands: IslandManager::new(),
            broad_phase: BroadPhaseBvh::default(),
            narrow_phase: NarrowPhase::new(),
            tipped_frames: 0,
        }
    }

    /// Tracks `reference` from the snapshot `from` (left untouched), the
    /// joint motors fed the reference's joint velocities.
    pub fn rollout(&self, from: &SimState, reference: &Motion) -> Result<Rollout, RolloutRejected> {
        self.rollout_after(from, reference, 0, Tracking::Rollout)
    }

    /// Tracks the frames of `reference` from frame `first` on, from the
    /// snapshot `from`, as `tracking` says: the frames before `first` lend
    /// the velocities that the balance feedback (and in a rollout the joint
    /// motors) read there.
    pub(super) fn rollout_after(
        &self,
        from: &SimState,
        reference: &Motion,
        first: usize,
        tracking: Tracking,
    ) -> Result<Rollout, RolloutRejected> {
        let (start_root, _) = from.pose();
        let targets = Reference::new(reference, start_root, tracking == Tracking::Rollout)?;
        let fps = reference.fps;
        let n = reference.len().saturating_sub(first);

        let mut state = from.clone();
        let params = IntegrationParameters {
            dt: 1.0 / fps,
            num_solver_iterations: self.settings.substeps.max(1),
            num_internal_pgs_iterations: self.settings.solver_iterations.max(1),
            // Without warm-starting, every substep rebuilds the joint impulses
            // from zero and a few iterations cannot hold the body up.
            warmstart_joints: true,
            // The obstacles are a half-space, which nothing tunnels through,
            // and props the body meets slowly; CCD sweeps cost 3% of the step
            // for nothing.
            max_ccd_substeps: 0,
            ..IntegrationParameters::default()
        };
        let mut pipeline = PhysicsPipeline::new();
        let mut multibody = MultibodyJointSet::new();
        let mut soft = SoftBodySet::new();
        let mut ccd = CCDSolver::new();
        let gravity = Vector::new(0.0, -GRAVITY, 0.0);

        let mut rewards = vec![0.0; n];
        let mut assist = Vec::with_capacity(n);
        let mut assist_force = Vec::with_capacity(n);
        let mut simulated = Motion {
            fps,
            root: Vec::with_capacity(n),
            rotations: Vec::with_capacity(n),
        };
        let mut fell = false;
        // Read once a frame: the joints are driven from where the last step
        // left the body, which is what that frame measured.
        let mut world = state.world_transforms();
        for (k, i) in (first..first + n).enumerate() {
            self.drive_joints(&mut state, &world, &targets, i);
            move_anchor(&mut state, &targets, i);
            pipeline.step(
                gravity,
                &params,
                &mut state.islands,
                &mut state.broad_phase,
                &mut state.narrow_phase,
                &mut state.bodies,
                &mut state.colliders,
                &mut state.joints,
                &mut multibody,
                &mut soft,
                &mut ccd,
                &(),
                &(),
            );
            let (force, torque) = measured_assist(&state, &params);
            assist.push(force + torque);
            assist_force.push(force);
            world = state.world_transforms();
            let error = measure(&state, &world, &targets, i)
                .ok_or(RolloutRejected::Diverged { frame: i })?;
            simulated.root.push(world.0[joint::PELVIS]);
            simulated.rotations.push(local_rotations(&world.1));
            if pelvis_tilt(&state, &targets, i) > FALL_TILT {
                state.tipped_frames += 1;
            } else {
                state.tipped_frames = 0;
            }
            let off = match tracking {
                Tracking::Rollout => error.pos,
                Tracking::Playback => playback_distance(&world.0, &targets, i),
            };
            if off > self.settings.fall_distance
                || state.tipped_frames as f32 >= FALL_TILT_SECONDS * fps
            {
                fell = true;
                break;
            }
            rewards[k] = frame_reward(&error, assist[k], self.settings.assist_penalty);
        }
        Ok(Rollout {
            rewards,
            fell,
            assist,
            assist_force,
            end: state,
            simulated,
        })
    }

    /// Lets the assist act on the pelvis with its full bounds while the body
    /// is `supported`; in the air it lets go of the vertical force only, so
    /// the body rises and falls at g while its heading, lean and travel are
    /// still held. Let go of altogether in the air, the body of a run or
    /// sprint pitched over in its flight phases and fell: 43 times in 13 of
    /// tests/data/prompts_physics.txt's motions (seed 1), against 6 in 3.
    pub(super) fn hold_assist(&self, state: &mut SimState, supported: bool) {
        let Some(spring) = state.joints.get_mut(state.handles.assist, false) else {
            return;
        };
        for (axes, (_, _, max)) in [(LINEAR, self.assist.linear), (ANGULAR, self.assist.angular)] {
            for axis in axes {
                let held = supported || axis != JointAxis::LinY;
                spring
                    .data
                    .set_motor_max_force(axis, if held { max } else { 0.0 });
            }
        }
    }

    /// Sets every joint motor to the reference local rotation of frame `i`,
    /// with the reference's joint velocity as feed-forward, for the body's
    /// joints at `pos` and `rot`.
    fn drive_joints(
        &self,
        state: &mut SimState,
        (pos, rot): &WorldTransforms,
        targets: &Reference,
        i: usize,
    ) {
        let current = local_rotations(rot);
        let mut local = targets.local[i];
        balance::balanced_targets(
            self.settings.balance,
            self.settings.swing_clearance,
            &balance::Frame { pos, rot },
            &balance::Frame {
                pos: &targets.pos[i],
                rot: &targets.rot[i],
            },
            &balance::Velocities {
                vel: &targets.vel[i],
                angvel: &targets.angvel[i],
            },
            &mut local,
        );
        let carriers = state.handles.carriers;
        for j in (0..JOINTS).filter(|&j| !carriers.has_body(j)) {
            local[j] = body::within_limits(j, local[j]);
            state.riding[j] = local[j];
        }
        for j in 1..JOINTS {
            let Some(h) = state.handles.joints[j] else {
                continue;
            };
            let (Some((anchor, target)), Some((_, now))) = (
                carriers.attachment(j, &local),
                carriers.attachment(j, &current),
            ) else {
                continue;
            };
            let Some(link) = state.joints.get_mut(h, false) else {
                continue;
            };
            // Below a riding joint the body hangs where that joint's turn
            // puts it; elsewhere the anchor is the fixed bone offset.
            if let Some(parent) = Skeleton::smpl22().parent(j)
                && !carriers.has_body(parent)
            {
                link.data.set_local_anchor1(anchor);
            }
            body::drive_joint(
                &mut link.data,
                carriers.limits(j),
                target,
                now,
                targets.local_angvel(i, j, &carriers),
                self.gains[j],
            );
        }
    }
}

/// Moves the assist anchor to the reference root pose of frame `i` over the
/// coming step (the spring then pulls the pelvis after it).
fn move_anchor(state: &mut SimState, targets: &Reference, i: usize) {
    if let Some(anchor) = state.bodies.get_mut(state.handles.anchor) {
        anchor.set_next_kinematic_position(Pose3::from_parts(
            targets.pos[i][joint::PELVIS],
            targets.rot[i][joint::PELVIS],
        ));
    }
}

/// The assist the last step needed, in units of body weight: force / m g and
/// torque / (m g x 1 m), from the spring's motor impulses of the last substep.
fn measured_assist(state: &SimState, params: &IntegrationParameters) -> (f32, f32) {
    let Some(spring) = state.joints.get(state.handles.assist) else {
        return (0.0, 0.0);
    };
    let substep = params.dt / params.num_solver_iterations as f32;
    let impulse = |axes: [JointAxis; 3]| {
        Vec3::from_array(axes.map(|a| spring.data.motors[a as usize].impulse)).length()
    };
    let weight = BODY_MASS * GRAVITY;
    (
        impulse(LINEAR) / (weight * substep),
        impulse(ANGULAR) / (weight * ASSIST_LEVER * substep),
    )
}

/// Rolls every candidate from the same snapshot, in parallel. Each rollout has
/// a world of its own, so the results do not depend on the thread count.
pub fn roll_candidates(
    simulator: &Simulator,
    from: &SimState,
    candidates: &[Motion],
) -> Vec<Result<Rollout, RolloutRejected>> {
    candidates
        .par_iter()
        .map(|m| simulator.rollout(from, m))
        .collect()
}

/// The reference's world kinematics, checked and precomputed once per rollout.
struct Reference {
    fps: f32,
    local: Vec<Pose>,
    pos: Vec<[Vec3; JOINTS]>,
    rot: Vec<[Quat; JOINTS]>,
    vel: Vec<[Vec3; JOINTS]>,
    angvel: Vec<[Vec3; JOINTS]>,
    /// Whether `local_angvel` gives the motors the reference's joint
    /// velocities (else zero).
    motor_feed_forward: bool,
}

impl Reference {
    /// `m` checked and its kinematics precomputed for a body whose pelvis
    /// is at `start_root`; `motor_feed_forward` as the field says.
    fn new(
        m: &Motion,
        start_root: Vec3,
        motor_feed_forward: bool,
    ) -> Result<Reference, RolloutRejected> {
        let names = Skeleton::smpl22().names();
        if m.is_empty() || m.rotations.len() != m.len() {
            return Err(RolloutRejected::Empty);
        }
        if !m.fps.is_finite() || !FPS_RANGE.contains(&m.fps) {
            return Err(RolloutRejected::FrameRate(m.fps));
        }
        let mut local = Vec::with_capacity(m.len());
        for (i, (root, pose)) in m.root.iter().zip(&m.rotations).enumerate() {
            if !root.is_finite() {
                return Err(RolloutRejected::NotFinite {
                    frame: i,
                    what: "the root position".into(),
                });
            }
            let mut unit = *pose;
            for (j, q) in pose.iter().enumerate() {
                if !q.is_finite() {
                    return Err(RolloutRejected::NotFinite {
                        frame: i,
                        what: format!("the rotation of {}", names[j]),
                    });
                }
                let length = q.length();
                if (length - 1.0).abs() > MAX_QUAT_LENGTH_ERROR {
                    return Err(RolloutRejected::NotARotation {
                        frame: i,
                        joint: names[j],
                        length,
                    });
                }
                unit[j] = *q / length;
            }
            local.push(unit);
        }
        let distance = m.root[0].distance(start_root);
        if distance > MAX_START_DISTANCE {
            return Err(RolloutRejected::StartsElsewhere { distance });
        }
        for i in 1..m.len() {
            let speed = m.root[i].distance(m.root[i - 1]) * m.fps;
            if speed > MAX_ROOT_SPEED {
                return Err(RolloutRejected::RootTooFast { frame: i, speed });
            }
            for j in 0..JOINTS {
                let speed = local[i][j].angle_between(local[i - 1][j]) * m.fps;
                if speed > MAX_JOINT_SPEED {
                    return Err(RolloutRejected::SpinTooFast {
                        frame: i,
                        joint: names[j],
                        speed,
                    });
                }
            }
        }

        let skel = Skeleton::smpl22();
        let (pos, rot): (Vec<_>, Vec<_>) = m
            .root
            .iter()
            .zip(&local)
            .map(|(r, p)| global_transforms(skel, *r, p))
            .unzip();
        // Velocities over the interval that ends at each frame (the first
        // frame borrows the next interval).
        let interval = |i: usize| {
            if i == 0 {
                (0, 1.min(m.len() - 1))
            } else {
                (i - 1, i)
            }
        };
        let vel = (0..m.len())
            .map(|i| {
                let (a, b) = interval(i);
                std::array::from_fn(|j| (pos[b][j] - pos[a][j]) * m.fps)
            })
            .collect();
        let angvel = (0..m.len())
            .map(|i| {
                let (a, b) = interval(i);
                std::array::from_fn(|j| rotation_vector(rot[b][j] * rot[a][j].inverse()) * m.fps)
            })
            .collect();
        Ok(Reference {
            fps: m.fps,
            local,
            pos,
            rot,
            vel,
            angvel,
            motor_feed_forward,
        })
    }

    /// Angular velocity at frame `i` of the relative rotation `turn` takes
    /// from a pose of the reference, in the frame it is relative to.
    fn rate_of(&self, i: usize, turn: impl Fn(&Pose) -> Option<Quat>) -> Vec3 {
        if self.local.len() < 2 {
            return Vec3::ZERO;
        }
        let (a, b) = if i == 0 { (0, 1) } else { (i - 1, i) };
        match (turn(&self.local[a]), turn(&self.local[b])) {
            (Some(from), Some(to)) => rotation_vector(to * from.inverse()) * self.fps,
            _ => Vec3::ZERO,
        }
    }

    /// Angular velocity of joint `j` relative to its parent joint at frame
    /// `i`, in the parent's frame.
    fn joint_rate(&self, i: usize, j: usize) -> Vec3 {
        self.rate_of(i, |pose| Some(pose[j]))
    }

    /// Angular velocity of joint `j`'s body relative to its parent body at
    /// frame `i`, in the parent's frame (the axes rapier's motors act on).
    fn local_angvel(&self, i: usize, j: usize, carriers: &Carriers) -> Vec3 {
        if !self.motor_feed_forward {
            return Vec3::ZERO;
        }
        self.rate_of(i, |pose| carriers.attachment(j, pose).map(|(_, turn)| turn))
    }
}

/// The angle between the simulated pelvis's up axis and the reference's at
/// frame `i`, rad (a turn about the vertical does not count).
fn pelvis_tilt(state: &SimState, targets: &Reference, i: usize) -> f32 {
    let up = |q: Quat| q * Vec3::Y;
    up(*state.body(joint::PELVIS).rotation()).angle_between(up(targets.rot[i][joint::PELVIS]))
}

/// How far the played-back body's joints are on average from frame `i`'s,
/// with the reference moved to the body's place over the floor (its
/// pelvis's horizontal offset taken out); infinite once that offset passes
/// `MAX_PLAYBACK_LAG`.
fn playback_distance(pos: &[Vec3; JOINTS], targets: &Reference, i: usize) -> f32 {
    let lag = pos[joint::PELVIS] - targets.pos[i][joint::PELVIS];
    let lag = Vec3::new(lag.x, 0.0, lag.z);
    if lag.length() > MAX_PLAYBACK_LAG {
        return f32::INFINITY;
    }
    (0..JOINTS)
        .map(|j| pos[j].distance(targets.pos[i][j] + lag))
        .sum::<f32>()
        / JOINTS as f32
}

/// Tracking error of the simulated body, its joints at `pos` and `rot`,
/// against frame `i`; `None` when the simulation has produced non-finite or absurd
/// numbers.
fn measure(
    state: &SimState,
    (pos, rot): &WorldTransforms,
    targets: &Reference,
    i: usize,
) -> Option<TrackingError> {
    let mut e = TrackingError::default();
    for j in 0..JOINTS {
        // A riding joint moves with its carrier and turns on it as the
        // reference turns it.
        let b = state.body(j);
        let p = pos[j];
        let v = b.velocity_at_point(p);
        let carrier = state.handles.carriers.of(j);
        let w = if carrier == j {
            b.angvel()
        } else {
            b.angvel() + rot[carrier] * targets.joint_rate(i, j)
        };
        if !(p.is_finite() && v.is_finite() && w.is_finite()) || v.length() > DIVERGED_SPEED {
            return None;
        }
        e.pos += p.distance(targets.pos[i][j]);
        e.rot += rot[j].angle_between(targets.rot[i][j]);
        e.vel += v.distance(targets.vel[i][j]);
        e.angvel += w.distance(targets.angvel[i][j]);
    }
    let n = JOINTS as f32;
    Some(TrackingError {
        pos: e.pos / n,
        rot: e.rot / n,
        vel: e.vel / n,
        angvel: e.angvel / n,
    })
}
