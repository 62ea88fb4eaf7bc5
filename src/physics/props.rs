//! Props in the physics world: a seat or a box fitted to the motion that
//! needs it, placed as a static collider the body can rest on.
//!
//! The planner only says a segment needs a seat or a box; where it stands
//! and how high it is come from the decoded motion, so the seat is under the
//! pelvis at the height the motion sits at, and the box under the feet at
//! the height they stand at.

use super::body::PELVIS_RADIUS;
use super::sim::SimState;
use crate::llm::{Prop, PropKind};
use crate::motion::{JointPositions, Motion, Skeleton, joint};
use glam::Vec3;
use rapier3d::prelude::ColliderBuilder;

/// Side of a seat's square top, m: it reaches under the buttocks and the
/// back of the thighs but stops short of the knees (0.38 m ahead of the
/// hips when seated), so the shanks hang free at any heading.
const SEAT_WIDTH: f32 = 0.36;
/// The pelvis moving slower than this is resting, m/s.
const RESTING_SPEED: f32 = 0.1;
/// Hips at most this far above the knees are sitting, m (thighs level on a
/// chair, sloping up on the floor).
const HIPS_OVER_KNEES: f32 = 0.1;
/// A foot this far above where it rests on the floor stands on something, m.
const RAISED: f32 = 0.03;
/// A planted foot moves slower than this, m/s.
const PLANTED_SPEED: f32 = 0.2;
/// A box reaches this far around the feet that stand on it, m.
const BOX_MARGIN: f32 = 0.15;
/// Thinner than this, a prop is the floor itself and takes no collider, m.
const THINNEST: f32 = 0.01;

/// The prop of `kind` that `motion` needs, fitted to it: `None` when the
/// motion never uses one (it never sits still, or never stands above the
/// floor). A seat the motion sits on at floor level is flush with the floor.
pub fn fit(kind: PropKind, motion: &Motion) -> Option<Prop> {
    let joints = motion.joints();
    match kind {
        PropKind::Seat => fit_seat(&joints, motion.fps),
        PropKind::Box => fit_box(&joints, motion.fps),
        // A wall's place is not in the motion's joints; it stays as planned.
        PropKind::Wall => None,
    }
}

/// A seat under the hips of the frames the body sits still in, its top at
/// the lowest the pelvis reaches there.
fn fit_seat(joints: &[JointPositions], fps: f32) -> Option<Prop> {
    let mut lowest: Option<(f32, Vec3)> = None;
    for i in 1..joints.len() {
        let f = &joints[i];
        let speed = f[joint::PELVIS].distance(joints[i - 1][joint::PELVIS]) * fps;
        let sitting = f[joint::L_HIP].y < f[joint::L_KNEE].y + HIPS_OVER_KNEES
            && f[joint::R_HIP].y < f[joint::R_KNEE].y + HIPS_OVER_KNEES;
        if speed > RESTING_SPEED || !sitting {
            continue;
        }
        let hips = (f[joint::L_HIP] + f[joint::R_HIP]) * 0.5;
        let bottom = f[joint::L_HIP].y.min(f[joint::R_HIP].y) - PELVIS_RADIUS;
        if lowest.is_none_or(|(b, _)| bottom < b) {
            lowest = Some((bottom, hips));
        }
    }
    let (bottom, hips) = lowest?;
    let top = bottom.max(0.0);
    Some(Prop {
        kind: PropKind::Seat,
        position: [hips.x, 0.5 * top, hips.z],
        size: [SEAT_WIDTH, top, SEAT_WIDTH],
    })
}

/// A box under the feet planted above the floor, its top at the lowest of
/// them, reaching `BOX_MARGIN` around them.
fn fit_box(joints: &[JointPositions], fps: f32) -> Option<Prop> {
    let skel = Skeleton::smpl22();
    let rest = skel.rest_positions();
    let floor = -skel.standing_pelvis_height();
    let mut top = f32::INFINITY;
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for i in 1..joints.len() {
        for ankle in [joint::L_ANKLE, joint::R_ANKLE] {
            let at = joints[i][ankle];
            let lift = at.y - (rest[ankle].y - floor);
            let speed = at.distance(joints[i - 1][ankle]) * fps;
            if lift > RAISED && speed < PLANTED_SPEED {
                top = top.min(lift);
                lo = lo.min(at);
                hi = hi.max(at);
            }
        }
    }
    if !top.is_finite() {
        return None;
    }
    let centre = (lo + hi) * 0.5;
    let extent = hi - lo + Vec3::splat(2.0 * BOX_MARGIN);
    Some(Prop {
        kind: PropKind::Box,
        position: [centre.x, 0.5 * top, centre.z],
        size: [extent.x, top, extent.z],
    })
}

/// Puts `prop` in `state`'s world as a static box the body can rest on (a
/// prop flush with the floor needs none).
pub fn place(state: &mut SimState, prop: &Prop, friction: f32) {
    let size = Vec3::from_array(prop.size);
    if size.min_element() < THINNEST {
        return;
    }
    let half = size * 0.5;
    let shape = ColliderBuilder::cuboid(half.x, half.y, half.z)
        .translation(Vec3::from_array(prop.position));
    state.add_obstacle(shape, friction);
}

/// Puts every one of `props` in `state`'s world (see `place`).
pub fn place_all<'a>(
    state: &mut SimState,
    props: impl IntoIterator<Item = &'a Prop>,
    friction: f32,
) {
    for prop in props {
        place(state, prop, friction);
    }
}
