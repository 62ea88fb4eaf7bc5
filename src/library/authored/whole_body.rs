//! Whole-body actions: spinning, leaning, bending forward, dancing, idling,
//! looking around and climbing. Spins and climbing reuse the stepping model;
//! the rest stand on planted feet.

use super::locomotion::Gait;
use super::pose::{Arm, Body, LEFT, RIGHT, Tilt, lerp, outward, standing_height, window};
use super::steps::{FootTrack, Plant};
use super::{Spec, animate, keyed, stand};
use crate::motion::Motion;
use glam::Vec3;
use std::f32::consts::{PI, TAU};

pub(super) fn author(action: &str, spec: &Spec) -> Option<Motion> {
    Some(match action {
        "spin" => spin(spec),
        "lean_left" => lean(spec, LEFT),
        "lean_right" => lean(spec, RIGHT),
        "bend_forward" => bend_forward(spec),
        "dance" => dance(spec),
        "stand_idle" => idle(spec),
        "look_around" => look_around(spec),
        "climb" => climb(spec),
        _ => return None,
    })
}

/// Quick steps on the spot while turning full circles, arms held in.
fn spin(spec: &Spec) -> Motion {
    let turns = spec.count() as f32 * spec.amp().clamp(0.75, 1.0);
    let rate = TAU * turns / spec.duration();
    let gait = Gait {
        turn_rate: rate,
        lift: 0.06,
        heel_off: 0.3,
        arm_swing: 0.0,
        elbow: 1.6,
        ..Gait::walk(Vec3::ZERO, 0.24 / spec.speed().sqrt(), spec.energy())
    };
    gait.author(spec.frames)
}

fn lean(spec: &Spec, side: usize) -> Motion {
    let (a, e) = (spec.amp(), spec.energy());
    let o = outward(side);
    stand(spec, |u, _, b| {
        let w = window(u, 0.05, 0.4, 0.6, 0.95) * a;
        b.feet[LEFT].ankle.x += 0.05;
        b.feet[RIGHT].ankle.x -= 0.05;
        // The hips shift away so the weight stays over the feet.
        b.pelvis.x = -0.06 * w * o;
        b.spine.lean = 0.5 * w * o;
        b.pelvis_tilt.lean = 0.08 * w * o;
        b.neck.lean = 0.1 * w * o;
        b.arms[side] = Arm::angles(0.0, 0.05, 0.1);
        b.arms[1 - side] = Arm::angles(0.0, lerp(0.12, 2.6 * e.min(1.2), w.min(1.0)), 0.4 * w);
    })
}

fn bend_forward(spec: &Spec) -> Motion {
    let a = spec.amp();
    stand(spec, |u, _, b| {
        let w = window(u, 0.05, 0.45, 0.6, 0.95) * a.min(1.15);
        let bend = 1.15 * w;
        b.pelvis_tilt.bend = bend;
        b.pelvis.z = -0.16 * w;
        b.spine.bend = 0.45 * w;
        b.neck.bend = -0.1 * w;
        // Arms hang toward the floor.
        b.arms = [Arm::angles(bend + 0.45 * w, 0.1, 0.1); 2];
    })
}

/// Step-touch side to side to a beat, bouncing, arms pumping.
fn dance(spec: &Spec) -> Motion {
    let (a, e) = (spec.amp(), spec.energy());
    let beat = 0.5 / spec.speed();
    let step = 0.3 * a;
    let beats = (spec.duration() / beat).ceil() as usize + 2;
    // Beat k moves one foot: right out, left in, left out, right in.
    let mut spots = [Vec3::X * 0.1, Vec3::X * -0.1];
    let mut plants: [Vec<Plant>; 2] = [Vec::new(), Vec::new()];
    let mut since = [f32::NEG_INFINITY; 2];
    for k in 0..beats {
        let (foot, shift) = match k % 4 {
            0 => (RIGHT, -step),
            1 => (LEFT, -step),
            2 => (LEFT, step),
            _ => (RIGHT, step),
        };
        let t = k as f32 * beat;
        plants[foot].push(Plant::flat(since[foot], t, spots[foot]));
        spots[foot].x += shift;
        since[foot] = t + 0.6 * beat;
    }
    for s in 0..2 {
        plants[s].push(Plant::flat(since[s], f32::INFINITY, spots[s]));
    }
    let tracks = [
        FootTrack::new(plants[LEFT].clone(), 0.07),
        FootTrack::new(plants[RIGHT].clone(), 0.07),
    ];
    animate(spec.frames, |t| {
        let mut b = Body::standing(Vec3::ZERO, 0.0);
        b.feet = [tracks[LEFT].at(t), tracks[RIGHT].at(t)];
        let mid = (b.feet[LEFT].ankle + b.feet[RIGHT].ankle) / 2.0;
        let pulse = (PI * t / beat).sin().abs();
        b.pelvis.x = mid.x;
        b.pelvis.y = standing_height() - 0.03 - 0.05 * (1.0 - pulse) * e.min(1.3);
        let sway = (PI * t / (2.0 * beat)).sin();
        b.pelvis_tilt.lean = -0.08 * sway;
        b.spine.lean = -0.12 * sway * e.min(1.3);
        b.neck.lean = 0.08 * sway;
        for s in [LEFT, RIGHT] {
            let pump = (PI * t / beat + if s == LEFT { 0.0 } else { PI }).sin();
            b.arms[s] = Arm::angles(0.6 + 0.35 * pump * e.min(1.3), 0.3, 1.5);
        }
        b.within_reach()
    })
}

fn idle(spec: &Spec) -> Motion {
    let (a, e) = (spec.amp(), spec.energy());
    let pace = spec.speed();
    stand(spec, |_, t, b| {
        let breath = (TAU * t * pace / 4.0).sin();
        let weight = (TAU * t * pace / 7.0).sin();
        b.pelvis.x = 0.025 * a * weight;
        b.pelvis_tilt.lean = -0.03 * weight;
        b.spine.bend = 0.015 * breath - 0.02 * (e - 1.0);
        b.spine.lean = -0.03 * weight;
        b.shrug = [0.02 * breath; 2];
        b.neck.turn = 0.05 * (TAU * t * pace / 9.0).sin();
        for s in [LEFT, RIGHT] {
            b.arms[s] = Arm::angles(0.05 + 0.02 * breath, 0.12, 0.2);
        }
    })
}

fn look_around(spec: &Spec) -> Motion {
    let (a, e) = (spec.amp(), spec.energy());
    let turn = 1.0 * a.min(1.2);
    let keys = [
        (0.0, Vec3::ZERO),
        (0.1, Vec3::ZERO),
        (0.3, Vec3::new(turn, -0.05, 0.0)),
        (0.45, Vec3::new(turn, 0.1, 0.0)),
        (0.7, Vec3::new(-turn, 0.0, 0.0)),
        (0.85, Vec3::new(-turn, -0.1, 0.0)),
        (1.0, Vec3::ZERO),
    ];
    stand(spec, |u, _, b| {
        let look = keyed(&keys, u);
        b.neck = Tilt::new(look.y, 0.0, 0.7 * look.x);
        b.spine.turn = 0.3 * look.x * e.min(1.2);
        b.pelvis_tilt.turn = 0.08 * look.x;
    })
}

/// Climbing a ladder on the spot: knees lift as if to the next rung while
/// the hands reach up alternately.
fn climb(spec: &Spec) -> Motion {
    let s = spec.speed();
    let gait = Gait {
        lift: 0.3 * spec.amp(),
        arm_swing: 0.0,
        lean: 0.1,
        heel_off: 0.15,
        climb: true,
        ..Gait::walk(Vec3::ZERO, 0.6 / s, spec.energy())
    };
    gait.author(spec.frames)
}
