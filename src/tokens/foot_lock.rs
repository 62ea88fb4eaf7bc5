//! Foot contacts of decoded motion and the pass that keeps planted feet planted.
//!
//! A foot is planted when its ankle comes down near its resting height and
//! slows; from then until it lifts again, its ankle is pinned where it came
//! down (at its resting height, so it neither floats nor sinks) and keeps the
//! orientation it landed with, so the toes stay put too (it pivots only with
//! a body that turns on it). The leg reaches the pin by two-bone IK from the
//! hip (the pelvis, spine and arms are left as they are). The IK leg is
//! blended in over `BLEND_IN_FRAMES` after touch-down.
//! After lift-off the pin first catches up with the decoded ankle, rising as
//! it rises but slower than a skating foot while it is still on the floor (a
//! foot sliding back to where the decoded leg went is skating too), and the
//! IK leg fades out over `BLEND_OUT_FRAMES` once it has caught up. A foot
//! left far from the decoded one while the other foot stands steps there:
//! it lifts clear of the floor and catches up through the air.
//!
//! The pass is causal: each frame depends only on frames before it, carried
//! in `PlantedFeet`, so locking a motion in pieces gives the frames of
//! locking it at once (the decoder locks each candidate from the state its
//! prefix ended in).

use crate::library::authored::ik::{aim, two_bone};
use crate::motion::{Motion, Skeleton, global_transforms, joint};
use glam::{Quat, Vec3};

/// An ankle within this of its resting height can plant, m.
const PLANT_HEIGHT: f32 = 0.035;
/// ... when it moves over the floor slower than this, m/s (a swing foot near
/// the floor moves at 2-5 m/s; a planted foot that skates after a token join
/// at well under 1).
const PLANT_SPEED: f32 = 1.0;
/// A planted ankle lifted this far above its resting height has left the
/// floor, m.
const LIFT_HEIGHT: f32 = 0.06;
/// A planted foot whose decoded ankle moves faster than this has pushed off,
/// m/s: letting go then, not once it is high, keeps the catch-up short.
const RELEASE_SPEED: f32 = 1.5;
/// A planted foot whose decoded ankle has wandered this far from its pin has
/// stepped somewhere else, m.
const RELEASE_DRIFT: f32 = 0.15;
/// Frames over which the IK leg fades in after touch-down (the pin starts
/// where the foot is, so only the little the foot would still slide is
/// taken up, and fast), and over which a released pin rises to the decoded
/// ankle's height.
const BLEND_IN_FRAMES: f32 = 2.0;
/// Frames over which the IK leg fades out once the released pin has caught
/// up.
const BLEND_OUT_FRAMES: f32 = 4.0;
/// A released pin with its ankle or toes this close to their resting height
/// is still on the floor, m: the skate ratio's contact height.
const FLOOR_BAND: f32 = 0.05;
/// A released pin on the floor moves toward the decoded ankle no faster than
/// this, m/s: under the speed at which a foot on the floor skates (0.5 m/s
/// in GMD's skate ratio, 0.75 in ours).
const FLOOR_CATCH_UP_SPEED: f32 = 0.45;
/// Share of the gap to the decoded ankle a released pin off the floor closes
/// each frame (a swing foot moves fast; this keeps it from popping).
const AIR_CATCH_UP: f32 = 0.6;
/// A released pin farther than this from the decoded ankle steps there
/// instead of sliding, m.
const STEP_GAP: f32 = 0.05;
/// How high above its floor height a released pin that steps lifts the
/// ankle: beyond the floor band, so it catches up as a foot in the air, m.
const STEP_LIFT: f32 = 0.08;
/// A released pin this close to the decoded ankle has caught up, m.
const CAUGHT_UP: f32 = 0.01;
/// A released pin this far behind the decoded ankle cannot follow it (the
/// decoded foot slides away on the floor faster than the pin may): the leg
/// fades out from where it is, m.
const GIVE_UP: f32 = 0.3;
/// The pinned ankle may lie this much beyond the straight leg from the hip
/// (the leg then stops just short of it); farther, the body has walked away
/// from the foot, m.
const REACH_SLACK: f32 = 0.02;

/// A planted foot keeps the heading it landed with through swivels up to
/// this (token joins); the decoded foot turning farther is the body turning
/// on it, and the foot pivots along, radians.
const PIVOT_ANGLE: f32 = 0.35;

/// The legs as (hip, knee, ankle, toe).
const LEGS: [(usize, usize, usize, usize); 2] = [
    (joint::L_HIP, joint::L_KNEE, joint::L_ANKLE, joint::L_FOOT),
    (joint::R_HIP, joint::R_KNEE, joint::R_ANKLE, joint::R_FOOT),
];

/// One foot's contact state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Foot {
    /// Where the ankle is pinned on the floor and the heading (a turn
    /// about +Y) the foot keeps.
    pin: Option<(Vec3, Quat)>,
    /// Whether the foot is on the floor now (the pin fades out once not).
    planted: bool,
    /// Frames since the foot lifted off, while its pin catches up.
    released: f32,
    /// How much of the IK leg is used, 0..=1.
    weight: f32,
    /// The decoded ankle of the frame before, for its speed.
    last_ankle: Option<Vec3>,
}

/// The contact state of both feet after the frames locked so far.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantedFeet {
    feet: [Foot; 2],
}

impl PlantedFeet {
    /// Which feet (left, right) are planted after the last frame.
    pub fn planted(&self) -> [bool; 2] {
        self.feet.map(|f| f.planted)
    }
}

/// Pins the planted feet of `motion`, continuing from `feet` (the state after
/// the frames before `motion`), and leaves `feet` at the state after it.
/// Returns which feet (left, right) are planted in each frame.
pub fn lock_feet(motion: &mut Motion, feet: &mut PlantedFeet) -> Vec<[bool; 2]> {
    let mut contacts = Vec::with_capacity(motion.len());
    let skel = Skeleton::smpl22();
    let rest_ankle = skel.sole_heights()[joint::L_ANKLE];
    let rest_toe = skel.sole_heights()[joint::L_FOOT];
    let dt = 1.0 / motion.fps.max(1.0);
    for (root, pose) in motion.root.iter().zip(motion.rotations.iter_mut()) {
        let (pos, rot) = global_transforms(skel, *root, pose);
        let planted_before = feet.planted();
        for (k, (foot, &(hip, knee, ankle, toe))) in feet.feet.iter_mut().zip(&LEGS).enumerate() {
            let here = pos[ankle];
            let speed = foot
                .last_ankle
                .map_or(0.0, |last| planar(here - last).length() / dt);
            foot.last_ankle = Some(here);
            let thigh = skel.bone_length(knee);
            let shin = skel.bone_length(ankle);
            let reachable = |pin: Vec3| pin.distance(pos[hip]) <= thigh + shin + REACH_SLACK;
            let lift = here.y - rest_ankle;
            let down = Vec3::new(here.x, rest_ankle, here.z);
            let lands = lift < PLANT_HEIGHT && speed < PLANT_SPEED && reachable(down);
            let was_planted = foot.planted;
            foot.planted = match foot.pin {
                Some((pin, _)) if foot.planted => {
                    lift < LIFT_HEIGHT
                        && speed < RELEASE_SPEED
                        && planar(here - pin).length() < RELEASE_DRIFT
                        && reachable(pin)
                }
                // Catching up: the foot plants again once its pin is where
                // the decoded ankle is, so the pin never jumps while the IK
                // leg is in use.
                Some((pin, _)) => lands && planar(here - pin).length() < CAUGHT_UP,
                None => lands,
            };
            if foot.planted && !(was_planted && foot.pin.is_some()) {
                foot.pin = Some((down, yaw_of(rot[ankle])));
            }
            let Some((pin, mut pin_yaw)) = foot.pin else {
                foot.weight = 0.0;
                continue;
            };
            // A pinned foot pivots with a body that turns on it (a spin, a
            // turn on the spot): held at the heading it landed with, the
            // IK leg would wind up and snap round once it lets go.
            let decoded_yaw = yaw_of(rot[ankle]);
            let swivel = pin_yaw.angle_between(decoded_yaw);
            if swivel > PIVOT_ANGLE {
                pin_yaw = decoded_yaw.slerp(pin_yaw, PIVOT_ANGLE / swivel);
                foot.pin = Some((pin, pin_yaw));
            }
            // The foot keeps its pinned heading (so its toes do not swivel)
            // and rolls heel to toe as decoded; its ankle rises as
            // far as that roll needs to keep the toes on the floor.
            let foot_rot = pin_yaw * decoded_yaw.inverse() * rot[ankle];
            let toe_drop = (foot_rot * skel.offsets[toe]).y;
            let floor = rest_ankle.max(rest_toe - toe_drop);
            let pin = if foot.planted {
                foot.released = 0.0;
                foot.weight = (foot.weight + 1.0 / BLEND_IN_FRAMES).min(1.0);
                Vec3::new(pin.x, floor, pin.z)
            } else {
                foot.released += 1.0;
                let rise = smoothstep((foot.released / BLEND_IN_FRAMES).min(1.0));
                let gap = planar(here - pin);
                // A foot left far from the decoded one steps there while the
                // other foot stands: it lifts clear of the floor first, as
                // sliding that far would skate (and fading the leg out from
                // there would sweep the foot over the floor).
                let steps = gap.length() > STEP_GAP && planted_before[1 - k];
                let step_lift = if steps { STEP_LIFT * rise } else { 0.0 };
                let y = floor + ((here.y - floor).max(0.0) * rise).max(step_lift);
                let on_floor = y - rest_ankle < FLOOR_BAND || y + toe_drop - rest_toe < FLOOR_BAND;
                let step = if on_floor {
                    gap.clamp_length_max(FLOOR_CATCH_UP_SPEED * dt)
                } else {
                    gap * AIR_CATCH_UP
                };
                let caught_up = (gap - step).length() < CAUGHT_UP;
                let moved = if caught_up { here } else { pin + step };
                if caught_up || gap.length() > GIVE_UP {
                    foot.weight -= 1.0 / BLEND_OUT_FRAMES;
                }
                if foot.weight <= 0.0 {
                    foot.weight = 0.0;
                    foot.pin = None;
                    continue;
                }
                foot.pin = Some((Vec3::new(moved.x, rest_ankle, moved.z), pin_yaw));
                Vec3::new(moved.x, y, moved.z)
            };
            // The knee bends the way it bends in the decoded frame.
            let bend = pos[knee] - (pos[hip] + here) * 0.5;
            let pole = if bend.length_squared() > 1e-6 {
                bend
            } else {
                rot[ankle] * Vec3::Z
            };
            let leg = two_bone(pos[hip], pin, thigh, shin, pole);
            let upper = aim(skel.offsets[knee], Vec3::X, leg.mid - pos[hip], leg.axis);
            let lower = aim(skel.offsets[ankle], Vec3::X, leg.end - leg.mid, leg.axis);
            let solved = [
                (hip, rot[joint::PELVIS].inverse() * upper),
                (knee, upper.inverse() * lower),
                (ankle, lower.inverse() * foot_rot),
            ];
            let w = smoothstep(foot.weight);
            for (j, q) in solved {
                let q = if q.dot(pose[j]) < 0.0 { -q } else { q };
                pose[j] = pose[j].slerp(q, w).normalize();
            }
        }
        contacts.push(feet.planted());
    }
    contacts
}

/// The turn about +Y in `q` (the twist of its swing-twist split).
fn yaw_of(q: Quat) -> Quat {
    let twist = Quat::from_xyzw(0.0, q.y, 0.0, q.w);
    if twist.length_squared() > 1e-8 {
        twist.normalize()
    } else {
        Quat::IDENTITY
    }
}

/// The floor-plane part of `v`.
fn planar(v: Vec3) -> Vec3 {
    Vec3::new(v.x, 0.0, v.z)
}

/// 0 at 0, 1 at 1, with zero slope at both ends (no kick at a blend edge).
fn smoothstep(t: f32) -> f32 {
    t * t * (3.0 - 2.0 * t)
}

/// Share of the motions' frames in which some foot is planted by the rule the
/// pass uses: how much of them stands on the floor.
pub fn grounded_share<'a>(motions: impl IntoIterator<Item = &'a Motion>) -> f32 {
    let (mut grounded, mut frames) = (0, 0);
    for m in motions {
        let contacts = lock_feet(&mut m.clone(), &mut PlantedFeet::default());
        grounded += contacts.iter().filter(|c| c.contains(&true)).count();
        frames += m.len();
    }
    if frames == 0 {
        return 0.0;
    }
    grounded as f32 / frames as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::{JOINTS, TOOL_FPS};
    use crate::physics::metrics::{SKATE_RATIO_HEIGHT_M, SKATE_RATIO_STEP_M};

    /// Standing on the right leg while the pelvis glides `slide` m a frame
    /// along +Z (the decoded planted foot skates with it), the left foot
    /// swinging forward 10 cm above the floor.
    fn gliding(frames: usize, slide: f32) -> Motion {
        let mut m = Motion::standing(frames);
        for (i, (root, pose)) in m.root.iter_mut().zip(m.rotations.iter_mut()).enumerate() {
            root.z += slide * i as f32;
            // Knees soft, so the pinned leg can reach back and forth.
            root.y -= 0.03;
            pose[joint::R_HIP] = Quat::from_rotation_x(-0.25);
            pose[joint::R_KNEE] = Quat::from_rotation_x(0.5);
            pose[joint::R_ANKLE] = Quat::from_rotation_x(-0.25);
            let swing = -0.6 + 0.04 * i as f32;
            pose[joint::L_HIP] = Quat::from_rotation_x(swing - 0.5);
            pose[joint::L_KNEE] = Quat::from_rotation_x(1.0);
        }
        m
    }

    fn foot_path(m: &Motion, j: usize) -> Vec<Vec3> {
        m.joints().iter().map(|f| f[j]).collect()
    }

    #[test]
    fn a_sliding_planted_foot_is_pinned() {
        let raw = gliding(30, 0.01);
        let slid = foot_path(&raw, joint::R_ANKLE);
        assert!(slid[14].distance(slid[0]) > 0.13, "the decoded foot skates");
        let mut locked = raw.clone();
        lock_feet(&mut locked, &mut PlantedFeet::default());
        for j in [joint::R_ANKLE, joint::R_FOOT] {
            let path = foot_path(&locked, j);
            for p in &path[4..14] {
                assert!(
                    planar(*p - path[4]).length() < 0.005,
                    "joint {j} stays put: {p} vs {}",
                    path[4]
                );
            }
        }
        let ankle = foot_path(&locked, joint::R_ANKLE);
        assert!(
            (ankle[10].y - Skeleton::smpl22().sole_heights()[joint::R_ANKLE]).abs() < 0.002,
            "on the floor"
        );
    }

    #[test]
    fn a_swing_foot_is_untouched() {
        let raw = gliding(30, 0.01);
        let mut locked = raw.clone();
        lock_feet(&mut locked, &mut PlantedFeet::default());
        for (a, b) in raw.rotations.iter().zip(&locked.rotations) {
            for j in [joint::L_HIP, joint::L_KNEE, joint::L_ANKLE, joint::PELVIS] {
                assert_eq!(a[j], b[j], "joint {j}");
            }
        }
        assert_eq!(raw.root, locked.root);
    }

    #[test]
    fn a_planted_foot_pivots_with_a_body_that_spins_on_it() {
        // Standing, the whole body turning on the spot at 3 rad/s.
        let mut raw = Motion::standing(40);
        for (i, pose) in raw.rotations.iter_mut().enumerate() {
            pose[joint::PELVIS] = Quat::from_rotation_y(3.0 * i as f32 / TOOL_FPS);
        }
        let mut locked = raw.clone();
        let contacts = lock_feet(&mut locked, &mut PlantedFeet::default());
        let skel = Skeleton::smpl22();
        let mut turned_on_it = 0.0f32;
        for (f, planted) in contacts.iter().enumerate() {
            let (_, decoded) = global_transforms(skel, raw.root[f], &raw.rotations[f]);
            let (_, kept) = global_transforms(skel, locked.root[f], &locked.rotations[f]);
            for (side, &(_, _, ankle, _)) in LEGS.iter().enumerate() {
                if !planted[side] {
                    continue;
                }
                let swivel = yaw_of(kept[ankle]).angle_between(yaw_of(decoded[ankle]));
                assert!(
                    swivel < PIVOT_ANGLE + 0.05,
                    "frame {f}: foot {side} held {swivel} rad off the turning leg"
                );
                turned_on_it = turned_on_it.max(3.0 * f as f32 / TOOL_FPS);
            }
        }
        assert!(
            turned_on_it > 2.0 * PIVOT_ANGLE,
            "the body turned {turned_on_it} rad on a planted foot"
        );
        // Held at its landing heading, the leg wound up and snapped round
        // faster than the simulator takes (50 rad/s).
        for j in 0..JOINTS {
            for w in locked.rotations.windows(2) {
                let speed = w[0][j].angle_between(w[1][j]) * TOOL_FPS;
                assert!(speed < 25.0, "joint {j} turns at {speed} rad/s");
            }
        }
    }

    #[test]
    fn blending_in_and_out_does_not_pop() {
        // The pelvis glides until the pinned leg runs out of reach: the foot
        // releases and fades back onto the decoded leg.
        let raw = gliding(60, 0.012);
        let mut locked = raw.clone();
        let contacts = lock_feet(&mut locked, &mut PlantedFeet::default());
        let released = contacts.iter().skip_while(|c| !c[1]).any(|c| !c[1]);
        assert!(released, "the foot lets go once the hip has moved on");
        let top = |m: &Motion| {
            let path = foot_path(m, joint::R_ANKLE);
            path.windows(2)
                .map(|w| w[0].distance(w[1]) * TOOL_FPS)
                .fold(0.0, f32::max)
        };
        // The decoded foot moves 0.36 m/s; catching up 15 cm after release
        // is faster, but a swing foot's speed: a pop (the 15 cm in one
        // frame) would be 4.5 m/s.
        assert!(top(&locked) < 2.5, "ankle peaks at {} m/s", top(&locked));
        for j in 0..JOINTS {
            for w in locked.rotations.windows(2) {
                let speed = w[0][j].angle_between(w[1][j]) * TOOL_FPS;
                assert!(speed < 6.0, "joint {j} turns at {speed} rad/s");
            }
        }
    }

    #[test]
    fn a_released_foot_does_not_skate_back_along_the_floor() {
        // The hip walks away from the pinned right foot until it lets go;
        // the decoded foot is far ahead by then, on the floor.
        let raw = gliding(60, 0.012);
        let mut locked = raw.clone();
        let contacts = lock_feet(&mut locked, &mut PlantedFeet::default());
        assert!(contacts.iter().skip_while(|c| !c[1]).any(|c| !c[1]));
        let soles = Skeleton::smpl22().sole_heights();
        let skating = SKATE_RATIO_STEP_M * 30.0;
        for j in [joint::R_ANKLE, joint::R_FOOT] {
            let path = foot_path(&locked, j);
            for (i, w) in path.windows(2).enumerate() {
                let low = w[0].y.max(w[1].y) - soles[j] < SKATE_RATIO_HEIGHT_M;
                let speed = planar(w[1] - w[0]).length() * TOOL_FPS;
                assert!(
                    !low || speed < skating,
                    "joint {j} skates at {speed} m/s in frame {i}"
                );
            }
        }
    }

    #[test]
    fn a_foot_left_behind_steps_while_the_other_stands() {
        // Standing on the left foot, the right leg swings out sideways over
        // two seconds, its decoded foot moving 28 cm out and 5 cm up: the
        // pinned foot is left behind until it has drifted too far, then
        // steps to where the decoded foot is instead of sliding there (the
        // slide skated 1.07 mm).
        let mut raw = Motion::standing(60);
        for (i, pose) in raw.rotations.iter_mut().enumerate() {
            pose[joint::R_HIP] = Quat::from_rotation_z(-0.006 * i as f32);
        }
        let mut locked = raw.clone();
        let contacts = lock_feet(&mut locked, &mut PlantedFeet::default());
        let lifted_at = contacts.iter().position(|c| !c[1]);
        assert!(contacts.iter().all(|c| c[0]), "the left foot stands");
        let Some(lifted_at) = lifted_at else {
            panic!("the right foot never lets go");
        };
        let soles = Skeleton::smpl22().sole_heights();
        let toe = foot_path(&locked, joint::R_FOOT);
        let clearance = toe[lifted_at..]
            .iter()
            .map(|p| p.y - soles[joint::R_FOOT])
            .fold(0.0, f32::max);
        assert!(clearance > FLOOR_BAND, "the toes rise {clearance} m");
        let decoded = crate::physics::kinematic_metrics(&raw.joints(), raw.fps).skate;
        let skate = crate::physics::kinematic_metrics(&locked.joints(), locked.fps).skate;
        assert!(skate < 0.5, "skate {skate} mm (decoded {decoded} mm)");
    }

    #[test]
    fn locking_in_pieces_equals_locking_at_once() {
        let raw = gliding(40, 0.01);
        let mut whole = raw.clone();
        lock_feet(&mut whole, &mut PlantedFeet::default());
        let mut feet = PlantedFeet::default();
        let mut head = raw.slice(0..13);
        let mut tail = raw.slice(13..40);
        lock_feet(&mut head, &mut feet);
        lock_feet(&mut tail, &mut feet);
        assert_eq!(&whole.rotations[..13], &head.rotations[..]);
        assert_eq!(&whole.rotations[13..], &tail.rotations[..]);
    }

    #[test]
    fn standing_is_grounded_and_hovering_is_not() {
        let standing = Motion::standing(10);
        assert_eq!(grounded_share([&standing]), 1.0);
        let mut hover = Motion::standing(30);
        hover.root.iter_mut().for_each(|r| r.y += 0.2);
        assert_eq!(grounded_share([&hover]), 0.0);
        assert_eq!(grounded_share([&standing, &hover]), 0.25);
    }
}
