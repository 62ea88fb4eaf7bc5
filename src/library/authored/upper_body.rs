//! Upper-body actions on planted feet: waves, raised arms, claps, punches,
//! throws, reaches, picking up and lifting, stretches, bows and pointing.
//! Hands move along keyed paths from and back to the hanging arm, and the
//! trunk turns and leans with them.

use super::pose::{
    Arm, Body, LEFT, RIGHT, hanging_hand, lerp, outward, smooth, standing_height, window,
};
use super::{Spec, keyed, reps, stand};
use crate::motion::Motion;
use glam::Vec3;
use std::f32::consts::TAU;

pub(super) fn author(action: &str, spec: &Spec) -> Option<Motion> {
    Some(match action {
        "wave" => wave(spec, false),
        "wave_both_hands" => wave(spec, true),
        "raise_arms" => raise_arms(spec, true),
        "raise_arm" => raise_arms(spec, false),
        "clap" => clap(spec),
        "punch" => punch(spec),
        "jab_cross" => jab_cross(spec),
        "throw" => throw(spec),
        "reach" => reach(spec),
        "pick_up" => pick_up(spec, false),
        "lift" => pick_up(spec, true),
        "arm_stretch" => arm_stretch(spec),
        "bow" => bow(spec),
        "point" => point(spec),
        _ => return None,
    })
}

/// A hand moved from hanging to `target` by `w` in [0, 1], elbow toward `pole`.
pub(super) fn hand_to(side: usize, target: Vec3, w: f32, pole: Vec3) -> Arm {
    Arm::Reach {
        hand: hanging_hand(side).lerp(target, w),
        pole,
    }
}

/// The elbow pointing down and out to its own side.
pub(super) fn elbow_out(side: usize) -> Vec3 {
    Vec3::new(0.6 * outward(side), -1.0, -0.3)
}

fn wave(spec: &Spec, both: bool) -> Motion {
    let (a, e, n, side) = (spec.amp(), spec.energy(), spec.count(), spec.side());
    stand(spec, |u, _, b| {
        let up = window(u, 0.0, 0.18, 0.85, 1.0);
        let hold = ((u - 0.18) / 0.67).clamp(0.0, 1.0);
        let swing = (TAU * (n + 1) as f32 * hold).sin() * window(u, 0.16, 0.22, 0.8, 0.86);
        let high = if both { 2.6 } else { 1.75 };
        let wave_arm = Arm::Angles {
            flex: 0.25 * up,
            abduct: lerp(0.12, high * a.min(1.15), up),
            elbow: lerp(0.2, if both { 0.5 } else { 1.5 }, up),
            twist: up * 1.4 + 0.35 * swing * e.min(1.3),
        };
        for s in [LEFT, RIGHT] {
            if both || s == side {
                b.arms[s] = wave_arm;
            }
        }
        b.spine.turn = if both {
            0.0
        } else {
            -0.06 * swing * outward(side)
        };
        b.spine.lean = if both {
            0.0
        } else {
            -0.05 * up * outward(side)
        };
        b.neck.bend = -0.1 * up;
        // The weight settles on the other foot and rocks with the hand, as a
        // standing person's does.
        let o = outward(side);
        b.pelvis.x -= (0.015 * up + 0.006 * swing * e.min(1.3)) * if both { 0.0 } else { o };
        b.pelvis.z += 0.006 * swing * if both { 1.0 } else { 0.0 };
    })
}

/// Both arms, or the working side's alone, raised straight overhead.
fn raise_arms(spec: &Spec, both: bool) -> Motion {
    let (a, e, side) = (spec.amp(), spec.energy(), spec.side());
    stand(spec, |u, _, b| {
        let up = window(u, 0.05, 0.4, 0.7, 0.98);
        let arm = Arm::Angles {
            flex: lerp(0.05, 2.85 * a.min(1.1), up),
            abduct: 0.15 + 0.25 * up * e.min(1.2),
            elbow: 0.2 - 0.1 * up,
            twist: 0.0,
        };
        if both {
            b.arms = [arm; 2];
        } else {
            b.arms[side] = arm;
            // The trunk gives a little toward the other side.
            b.spine.lean = -0.05 * up * outward(side);
        }
        b.spine.bend = -0.08 * up;
        b.neck.bend = -0.2 * up;
    })
}

fn clap(spec: &Spec) -> Motion {
    let (a, e, n) = (spec.amp(), spec.energy(), spec.count());
    stand(spec, |u, _, b| {
        let w = window(u, 0.0, 0.15, 0.85, 1.0);
        let hold = ((u - 0.15) / 0.7).clamp(0.0, 1.0);
        let open = 0.5 + 0.5 * (TAU * n as f32 * hold).cos();
        let gap = 0.025 + 0.17 * a * open * w;
        for s in [LEFT, RIGHT] {
            let target = Vec3::new(gap * outward(s), 1.2 + 0.05 * e, 0.33);
            b.arms[s] = hand_to(s, target, w, elbow_out(s));
        }
        b.neck.bend = 0.15 * w;
    })
}

/// Both fists up in front of the face.
fn guard(side: usize) -> Vec3 {
    Vec3::new(0.13 * outward(side), 1.33, 0.24)
}

/// A straight punch of the `side` hand with phase `p` in [0, 1] (0 and 1 in guard).
fn strike(b: &mut Body, side: usize, p: f32, amp: f32, energy: f32) {
    let out = (std::f32::consts::PI * p).sin().powf(1.5);
    let target = Vec3::new(0.02 * -outward(side), 1.38, 0.3 + 0.32 * amp);
    b.arms[side] = Arm::Reach {
        hand: guard(side).lerp(target, out),
        pole: elbow_out(side),
    };
    // The trunk turns into the punch and the weight goes with it, over the
    // staggered feet.
    b.spine.turn += -0.3 * out * outward(side) * energy.min(1.2);
    b.pelvis_tilt.turn += -0.12 * out * outward(side);
    b.pelvis.z += 0.15 * amp.min(1.2) * out;
}

/// Fists up, the `lead` foot forward and the other back.
fn boxing_stance(b: &mut Body, w: f32, lead: usize) {
    for s in [LEFT, RIGHT] {
        b.arms[s] = hand_to(s, guard(s), w, elbow_out(s));
    }
    b.feet[lead].ankle.z += 0.12;
    b.feet[1 - lead].ankle.z -= 0.12;
    b.pelvis.y = standing_height() - 0.05 * w;
    // On guard the weight sits back a little.
    b.pelvis.z -= 0.05 * w;
    b.neck.bend = 0.1 * w;
}

fn punch(spec: &Spec) -> Motion {
    let (a, e, n, side) = (spec.amp(), spec.energy(), spec.count(), spec.side());
    stand(spec, |u, _, b| {
        let w = window(u, 0.0, 0.2, 0.8, 1.0);
        boxing_stance(b, w, 1 - side);
        let hold = ((u - 0.2) / 0.6).clamp(0.0, 1.0);
        let (_, p) = reps(hold, n);
        if (0.2..0.8).contains(&u) {
            strike(b, side, p, a, e);
        }
    })
}

fn jab_cross(spec: &Spec) -> Motion {
    let (a, e, n) = (spec.amp(), spec.energy(), spec.count());
    stand(spec, |u, _, b| {
        let w = window(u, 0.0, 0.15, 0.85, 1.0);
        boxing_stance(b, w, LEFT);
        if (0.15..0.85).contains(&u) {
            let (_, p) = reps((u - 0.15) / 0.7, n);
            if p < 0.4 {
                strike(b, LEFT, p / 0.4, 0.8 * a, e);
            } else {
                strike(b, RIGHT, (p - 0.4) / 0.6, a, e);
            }
        }
    })
}

fn throw(spec: &Spec) -> Motion {
    let (a, e, n, s) = (spec.amp(), spec.energy(), spec.count(), spec.side());
    let o = outward(s);
    let path = [
        (0.0, hanging_hand(s)),
        (0.35, Vec3::new(0.3 * o, 1.55, -0.32 * a)),
        (0.55, Vec3::new(0.15 * o, 1.62, 0.1)),
        (0.68, Vec3::new(-0.05 * o, 1.35, 0.55)),
        (0.85, Vec3::new(-0.2 * o, 0.85, 0.35)),
        (1.0, hanging_hand(s)),
    ];
    stand(spec, |u, _, b| {
        let (_, p) = reps(u, n);
        let wind = window(p, 0.05, 0.35, 0.4, 0.55);
        let release = window(p, 0.5, 0.68, 0.75, 0.95);
        b.feet[1 - s].ankle.z += 0.15;
        b.arms[s] = Arm::Reach {
            hand: keyed(&path, p),
            pole: Vec3::new(o, -0.4 + 0.8 * wind, -0.4),
        };
        // The other arm points ahead during the wind-up and pulls in on release.
        b.arms[1 - s] = Arm::angles(1.4 * wind + 0.3 * release, 0.2, 0.3 + 0.8 * release);
        b.spine.turn = (0.45 * wind - 0.45 * release) * o * e.min(1.2);
        b.spine.bend = -0.1 * wind + 0.25 * release;
        b.pelvis_tilt.turn = (0.15 * wind - 0.15 * release) * o;
        b.pelvis.z = -0.05 * wind + 0.08 * release;
    })
}

fn reach(spec: &Spec) -> Motion {
    let (a, s) = (spec.amp(), spec.side());
    let target = Vec3::new(0.05 * -outward(s), 1.2, 0.55 + 0.15 * a);
    stand(spec, |u, _, b| {
        let w = window(u, 0.05, 0.4, 0.65, 0.95);
        b.arms[s] = hand_to(s, target, w, elbow_out(s));
        b.pelvis_tilt.bend = 0.12 * w * a;
        b.spine.bend = 0.1 * w * a;
        b.spine.turn = -0.2 * w * outward(s);
        b.pelvis.z = -0.03 * w;
    })
}

/// Bending and squatting down to the floor in front, then back up: empty
/// handed (one hand picks up something small) or with both hands on a box.
fn pick_up(spec: &Spec, box_lift: bool) -> Motion {
    let (a, e) = (spec.amp(), spec.energy());
    stand(spec, |u, _, b| {
        let d = window(u, 0.05, 0.4, 0.5, 0.85);
        let up = smooth((u - 0.5) / 0.35);
        b.pelvis.y = standing_height() - if box_lift { 0.4 } else { 0.3 } * d * a.min(1.1);
        b.pelvis.z = -0.12 * d;
        b.pelvis_tilt.bend = if box_lift { 0.55 } else { 0.85 } * d;
        b.spine.bend = 0.3 * d;
        b.neck.bend = -0.3 * d;
        for s in [LEFT, RIGHT] {
            b.knee_pole[s] = Vec3::new(0.3 * outward(s), 0.0, 1.0);
            b.feet[s].ankle.x += 0.04 * outward(s);
            let (low, carry) = if box_lift {
                (
                    Vec3::new(0.2 * outward(s), 0.3, 0.42),
                    Vec3::new(0.2 * outward(s), 1.0, 0.33),
                )
            } else {
                (
                    Vec3::new(0.08 * outward(s), 0.12, 0.42),
                    Vec3::new(0.12 * outward(s), 1.05, 0.3),
                )
            };
            let held = if box_lift || s == RIGHT {
                window(u, 0.05, 0.4, 0.9, 1.0)
            } else {
                d
            };
            let target = low.lerp(carry, up);
            b.arms[s] = hand_to(s, target, held, elbow_out(s));
        }
        b.spine.bend -= 0.05 * up * e;
    })
}

fn arm_stretch(spec: &Spec) -> Motion {
    let (a, e) = (spec.amp(), spec.energy());
    stand(spec, |u, t, b| {
        let up = window(u, 0.0, 0.25, 0.55, 0.7);
        let wide = window(u, 0.55, 0.7, 0.85, 1.0);
        let arm = Arm::Angles {
            flex: 2.9 * up * a.min(1.1) + 0.1,
            abduct: 0.2 + 1.35 * wide,
            elbow: 0.15,
            twist: 0.0,
        };
        b.arms = [arm; 2];
        b.spine.lean = 0.18 * up * (TAU * t / 2.4).sin() * e.min(1.2);
        b.spine.bend = -0.12 * up - 0.1 * wide;
        b.neck.bend = -0.25 * up;
        b.shrug = [0.25 * up; 2];
    })
}

fn bow(spec: &Spec) -> Motion {
    let (a, n) = (spec.amp(), spec.count());
    stand(spec, |u, _, b| {
        let (_, p) = reps(u, n);
        let d = window(p, 0.1, 0.4, 0.6, 0.9) * a;
        let bend = 0.7 * d;
        b.pelvis_tilt.bend = bend;
        b.pelvis.z = -0.1 * d;
        b.spine.bend = 0.25 * d;
        b.neck.bend = 0.25 * d;
        b.arms = [Arm::angles(bend + 0.25 * d, 0.1, 0.15); 2];
    })
}

fn point(spec: &Spec) -> Motion {
    let (a, n, s) = (spec.amp(), spec.count(), spec.side());
    stand(spec, |u, _, b| {
        let (_, p) = reps(u, n);
        let w = window(p, 0.05, 0.3, 0.7, 0.95);
        b.arms[s] = Arm::Angles {
            flex: lerp(0.05, 1.45 + 0.1 * a, w),
            abduct: lerp(0.12, 0.3, w),
            elbow: lerp(0.2, 0.05, w),
            twist: 0.0,
        };
        b.spine.turn = -0.15 * w * outward(s);
        b.neck.turn = -0.2 * w * outward(s);
        b.neck.bend = 0.05 * w;
    })
}
