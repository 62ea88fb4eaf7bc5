//! Arm actions of everyday life and sport on planted feet: wiping, a golf
//! swing, playing the violin and the guitar, drinking, a phone call, an
//! overhand throw, catching, pushing and pulling, swimming strokes, saluting
//! and clapping above the head. Hands follow keyed paths in the body frame
//! from and back to the hanging arm, and the trunk turns and bends with them.

use super::pose::{Arm, LEFT, RIGHT, hanging_hand, lerp, outward, smooth, window};
use super::steps::{FootTrack, Plant};
use super::upper_body::{elbow_out, hand_to};
use super::{Spec, keyed, reps, stand};
use crate::motion::Motion;
use glam::Vec3;
use std::f32::consts::TAU;

pub(super) fn author(action: &str, spec: &Spec) -> Option<Motion> {
    Some(match action {
        "wipe" => wipe(spec),
        "golf_swing" => golf_swing(spec),
        "play_violin" => play_violin(spec),
        "play_guitar" => play_guitar(spec),
        "drink" => drink(spec),
        "phone_call" => phone_call(spec),
        "throw_overhand" => throw_overhand(spec),
        "catch" => catch(spec),
        "push" => push_pull(spec, false),
        "pull" => push_pull(spec, true),
        "swim" => swim(spec),
        "salute" => salute(spec),
        "clap_overhead" => clap_overhead(spec),
        _ => return None,
    })
}

/// Up over the first and down over the last `ramp` seconds of a clip that
/// holds in between, at `t` of `dur` seconds.
fn held(t: f32, dur: f32, ramp: f32) -> f32 {
    let ramp = ramp.min(dur / 3.0);
    smooth(t / ramp) * (1.0 - smooth((t - (dur - ramp)) / ramp))
}

/// Repetitions of a cyclic action that fill `dur` seconds at `rate` a second.
fn cycles(dur: f32, rate: f32) -> f32 {
    (dur * rate).round().max(1.0)
}

/// The hand circles flat over a table in front, the trunk bent over it.
fn wipe(spec: &Spec) -> Motion {
    let (a, e, n, s) = (spec.amp(), spec.energy(), spec.count(), spec.side());
    let o = outward(s);
    stand(spec, |u, _, b| {
        let w = window(u, 0.0, 0.15, 0.85, 1.0);
        let hold = ((u - 0.15) / 0.7).clamp(0.0, 1.0);
        let k = TAU * (n + 1) as f32 * hold;
        let circle = Vec3::new(0.17 * a * o * k.sin(), 0.0, 0.07 * a * k.cos()) * w;
        let on_table = Vec3::new(0.05 * o, 0.92, 0.5) + circle;
        b.arms[s] = hand_to(s, on_table, w, elbow_out(s));
        b.pelvis_tilt.bend = 0.22 * w;
        b.spine.bend = 0.12 * w;
        b.spine.turn = (-0.08 + 0.05 * k.sin() * e.min(1.3)) * w * o;
        b.pelvis.z = -0.04 * w;
        b.neck.bend = 0.25 * w;
    })
}

/// Address over the ball, backswing over the trailing shoulder (the working
/// side), downswing through the ball and a high follow-through.
fn golf_swing(spec: &Spec) -> Motion {
    let (a, e, n, s) = (spec.amp(), spec.energy(), spec.count(), spec.side());
    let o = outward(s);
    let grip = [
        (0.0, Vec3::new(0.0, 0.8, 0.32)),
        (0.15, Vec3::new(0.0, 0.8, 0.32)),
        (0.45, Vec3::new(0.33 * o * a.min(1.2), 1.42, 0.08)),
        (0.62, Vec3::new(0.02 * o, 0.8, 0.33)),
        (0.8, Vec3::new(-0.33 * o * a.min(1.2), 1.45, 0.08)),
        (0.9, Vec3::new(-0.3 * o, 1.38, 0.12)),
        (1.0, Vec3::new(0.0, 0.8, 0.32)),
    ];
    let turn = [
        (0.0, Vec3::ZERO),
        (0.15, Vec3::ZERO),
        (0.45, Vec3::X * 0.85 * o),
        (0.62, Vec3::X * -0.1 * o),
        (0.8, Vec3::X * -0.95 * o),
        (0.9, Vec3::X * -0.8 * o),
        (1.0, Vec3::ZERO),
    ];
    stand(spec, |u, _, b| {
        let address = window(u, 0.0, 0.12, 0.88, 1.0);
        let hold = ((u - 0.1) / 0.78).clamp(0.0, 1.0);
        let (_, p) = reps(hold, n);
        let swing = p;
        let hands = keyed(&grip, swing);
        let twist = keyed(&turn, swing).x * e.min(1.2);
        for side in [LEFT, RIGHT] {
            // The trailing hand sits below the lead hand on the club.
            let on_club = hands - Vec3::new(0.0, if side == s { 0.07 } else { 0.0 }, 0.0);
            b.arms[side] = hand_to(
                side,
                on_club,
                address,
                Vec3::new(0.3 * outward(side), -1.0, 0.0),
            );
            b.feet[side].ankle.x += 0.08 * outward(side);
        }
        b.pelvis.y -= 0.05 * address;
        b.pelvis.z = -0.05 * address;
        b.pelvis_tilt.bend = 0.35 * address;
        b.pelvis_tilt.turn = 0.35 * twist;
        b.spine.turn = 0.65 * twist;
        b.spine.bend = 0.1 * address;
        // Eyes stay on the ball until the follow-through.
        b.neck.bend = 0.35 * address;
        b.neck.turn = -0.5 * twist * (1.0 - smooth((swing - 0.62) / 0.2));
    })
}

/// The violin on the shoulder of the free side, the head leaning onto it,
/// the working hand drawing the bow across the strings and back.
fn play_violin(spec: &Spec) -> Motion {
    let (a, e, s) = (spec.amp(), spec.energy(), spec.side());
    let f = 1 - s;
    let (os, of) = (outward(s), outward(f));
    let dur = spec.duration();
    let strokes = cycles(dur, 0.9 * spec.speed());
    let strings = Vec3::new(0.06 * of, 1.38, 0.24);
    let bow = Vec3::new(0.85 * os, -0.3, 0.3).normalize();
    stand(spec, |u, t, b| {
        let w = held(t, dur, 0.7);
        let stroke = 0.08 + 0.26 * a * (0.5 - 0.5 * (TAU * strokes * u).cos());
        b.arms[f] = hand_to(
            f,
            Vec3::new(0.3 * of, 1.36, 0.4),
            w,
            Vec3::new(0.2 * of, -1.0, 0.0),
        );
        b.arms[s] = hand_to(s, strings + bow * stroke * w, w, Vec3::new(os, -0.5, -0.3));
        b.neck.lean = 0.25 * of * w;
        b.neck.turn = 0.25 * of * w;
        b.neck.bend = 0.12 * w;
        b.spine.lean = 0.03 * of * w * (TAU * strokes * u).sin() * e.min(1.3);
    })
}

/// The guitar across the body: the free hand on the neck out to its side,
/// the working hand strumming over the sound hole, the head looking down.
fn play_guitar(spec: &Spec) -> Motion {
    let (a, e, s) = (spec.amp(), spec.energy(), spec.side());
    let f = 1 - s;
    let (os, of) = (outward(s), outward(f));
    let dur = spec.duration();
    let strums = cycles(dur, 2.5 * spec.speed());
    stand(spec, |u, t, b| {
        let w = held(t, dur, 0.7);
        let strum = (TAU * strums * u).sin();
        let chord = 0.03 * (TAU * strums * u / 4.0).sin();
        b.arms[f] = hand_to(
            f,
            Vec3::new(0.42 * of, 1.12 + chord, 0.3),
            w,
            Vec3::new(0.2 * of, -1.0, -0.3),
        );
        b.arms[s] = hand_to(
            s,
            Vec3::new(0.06 * os, 1.0 + 0.07 * a * strum, 0.27),
            w,
            elbow_out(s),
        );
        b.neck.bend = 0.35 * w;
        b.neck.turn = 0.15 * of * w;
        // The body keeps time.
        b.pelvis.y -= 0.012 * w * e.min(1.3) * (0.5 + 0.5 * (TAU * strums * u / 2.0).cos());
    })
}

/// A cup lifted from the chest to the lips, a sip with the head tipped
/// back, and down again.
fn drink(spec: &Spec) -> Motion {
    let (a, n, s) = (spec.amp(), spec.count(), spec.side());
    let o = outward(s);
    let cup = Vec3::new(0.1 * o, 1.12, 0.3);
    let lips = Vec3::new(0.05 * o, 1.42, 0.18);
    let path = [
        (0.0, hanging_hand(s)),
        (0.2, cup),
        (0.35, lips),
        (0.65, lips),
        (0.8, cup),
        (1.0, hanging_hand(s)),
    ];
    stand(spec, |u, _, b| {
        let (_, p) = reps(u, n);
        b.arms[s] = Arm::Reach {
            hand: keyed(&path, p),
            pole: elbow_out(s),
        };
        let sip = window(p, 0.35, 0.45, 0.6, 0.7);
        b.neck.bend = -0.35 * a * sip;
        b.spine.bend = -0.05 * sip;
    })
}

/// The hand held to the ear, the head tipped toward it, the weight shifting
/// and the look wandering while talking.
fn phone_call(spec: &Spec) -> Motion {
    let (a, e, s) = (spec.amp(), spec.energy(), spec.side());
    let o = outward(s);
    let dur = spec.duration();
    let pace = spec.speed();
    stand(spec, |_, t, b| {
        let w = held(t, dur, 0.8);
        let ear = Vec3::new(0.12 * o, 1.5, 0.06);
        b.arms[s] = hand_to(s, ear, w, Vec3::new(0.5 * o, -1.0, 0.7));
        b.arms[1 - s] = Arm::angles(0.15 + 0.2 * w * e.min(1.3), 0.15, 0.3 + 0.6 * w);
        b.neck.lean = 0.12 * o * w;
        b.neck.turn = 0.25 * a * w * o * (TAU * t * pace / 5.0).sin();
        b.pelvis.x = 0.02 * a * w * o * (TAU * t * pace / 6.0).sin();
    })
}

/// A step toward the target with the other foot, the ball taken back high
/// behind the head, thrown over the top and followed through across the body.
fn throw_overhand(spec: &Spec) -> Motion {
    let (a, e, n, s) = (spec.amp(), spec.energy(), spec.count(), spec.side());
    let o = outward(s);
    let lead = 1 - s;
    let dur = spec.duration();
    let home = Vec3::new(0.1 * outward(lead), 0.0, 0.0);
    let ahead = home + Vec3::Z * 0.32 * a.min(1.2);
    let step = FootTrack::new(
        vec![
            Plant::flat(f32::NEG_INFINITY, 0.05 * dur, home),
            Plant::flat(0.2 * dur, 0.85 * dur, ahead),
            Plant::flat(0.97 * dur, f32::INFINITY, home),
        ],
        0.08,
    );
    let path = [
        (0.0, hanging_hand(s)),
        (0.3, Vec3::new(0.3 * o, 1.62, -0.35 * a)),
        (0.5, Vec3::new(0.22 * o, 1.8, -0.08)),
        (0.62, Vec3::new(0.08 * o, 1.72, 0.36)),
        (0.8, Vec3::new(-0.2 * o, 0.95, 0.42)),
        (1.0, hanging_hand(s)),
    ];
    stand(spec, |u, t, b| {
        let (_, p) = reps(u, n);
        let wind = window(p, 0.05, 0.35, 0.45, 0.58);
        let release = window(p, 0.5, 0.65, 0.75, 0.95);
        b.feet[lead] = step.at(t);
        let forward = smooth((u - 0.05) / 0.15) * (1.0 - smooth((u - 0.85) / 0.12));
        b.pelvis.z = 0.14 * forward * a.min(1.2) + 0.06 * release;
        b.pelvis.x = 0.5 * b.feet[lead].ankle.x * forward;
        b.arms[s] = Arm::Reach {
            hand: keyed(&path, p),
            pole: Vec3::new(o, -0.2 + 0.9 * wind, -0.4),
        };
        b.arms[lead] = Arm::angles(1.5 * wind + 0.2 * release, 0.2, 0.2 + 0.9 * release);
        b.spine.turn = (0.6 * wind - 0.6 * release) * o * e.min(1.2);
        b.spine.bend = -0.15 * wind + 0.35 * release;
        b.pelvis_tilt.turn = (0.2 * wind - 0.2 * release) * o;
    })
}

/// Both hands reach up and forward for a ball and draw it in to the chest,
/// the knees giving a little.
fn catch(spec: &Spec) -> Motion {
    let (a, e, n) = (spec.amp(), spec.energy(), spec.count());
    stand(spec, |u, _, b| {
        let (_, p) = reps(u, n);
        let give = window(p, 0.4, 0.55, 0.7, 0.9);
        for s in [LEFT, RIGHT] {
            let o = outward(s);
            let path = [
                (0.0, hanging_hand(s)),
                (0.35, Vec3::new(0.12 * o, 1.3 + 0.1 * a, 0.5)),
                (0.42, Vec3::new(0.1 * o, 1.3 + 0.1 * a, 0.48)),
                (0.6, Vec3::new(0.09 * o, 1.15, 0.24)),
                (0.75, Vec3::new(0.09 * o, 1.15, 0.24)),
                (1.0, hanging_hand(s)),
            ];
            b.arms[s] = Arm::Reach {
                hand: keyed(&path, p),
                pole: elbow_out(s),
            };
        }
        b.pelvis.y -= 0.05 * give * e.min(1.3);
        b.spine.bend = 0.1 * give;
        b.neck.bend = -0.1 * window(p, 0.1, 0.3, 0.4, 0.5);
    })
}

/// Both hands against something at chest height, the weight going into it:
/// pushing drives them out from the chest, pulling draws them in from arm's
/// length, leaning back. The feet stand staggered throughout.
fn push_pull(spec: &Spec, pull: bool) -> Motion {
    let (a, e, n) = (spec.amp(), spec.energy(), spec.count());
    stand(spec, |u, _, b| {
        let w = window(u, 0.0, 0.15, 0.85, 1.0);
        let hold = ((u - 0.15) / 0.7).clamp(0.0, 1.0);
        let (_, p) = reps(hold, n);
        let effort = if (0.15..0.85).contains(&u) {
            window(p, 0.1, 0.5, 0.7, 0.95)
        } else {
            0.0
        };
        let out = if pull { 1.0 - effort } else { effort };
        for s in [LEFT, RIGHT] {
            let o = outward(s);
            let near = Vec3::new(0.17 * o, 1.22, 0.2);
            let far = Vec3::new(0.16 * o, 1.25, 0.5 + 0.1 * a);
            b.arms[s] = hand_to(s, near.lerp(far, out), w, elbow_out(s));
        }
        b.feet[LEFT].ankle.z += 0.18;
        b.feet[RIGHT].ankle.z -= 0.08;
        let lean = if pull { -effort } else { effort } * e.min(1.3);
        b.pelvis.z = 0.04 * w + 0.07 * lean;
        b.pelvis_tilt.bend = 0.1 * w + 0.1 * lean;
        b.spine.bend = 0.08 * lean;
        b.pelvis.y -= 0.03 * w;
    })
}

/// Breaststroke arms standing: hands together before the chest glide
/// forward, sweep out and round, and come back in under the chin.
fn swim(spec: &Spec) -> Motion {
    let (a, e) = (spec.amp(), spec.energy());
    let dur = spec.duration();
    let strokes = cycles(dur, 0.7 * spec.speed());
    stand(spec, |u, t, b| {
        let w = held(t, dur, 0.6);
        let p = (strokes * u).fract();
        for s in [LEFT, RIGHT] {
            let o = outward(s);
            let path = [
                (0.0, Vec3::new(0.07 * o, 1.28, 0.28)),
                (0.3, Vec3::new(0.08 * o, 1.36, 0.6)),
                (0.55, Vec3::new(0.45 * o * a.min(1.2), 1.3, 0.42)),
                (0.8, Vec3::new(0.2 * o, 1.12, 0.2)),
                (1.0, Vec3::new(0.07 * o, 1.28, 0.28)),
            ];
            b.arms[s] = hand_to(s, keyed(&path, p), w, elbow_out(s));
        }
        let pull = window(p, 0.3, 0.55, 0.7, 0.95);
        b.spine.bend = (0.12 + 0.06 * pull * e.min(1.3)) * w;
        b.neck.bend = -0.15 * pull * w;
        b.pelvis.y -= 0.015 * pull * w;
    })
}

/// The working hand snaps to the brow, elbow out, the body standing tall.
fn salute(spec: &Spec) -> Motion {
    let (a, n, s) = (spec.amp(), spec.count(), spec.side());
    let o = outward(s);
    let brow = Vec3::new(0.15 * o, 1.52, 0.13);
    stand(spec, |u, _, b| {
        let (_, p) = reps(u, n);
        let w = window(p, 0.05, 0.25, 0.75, 0.95);
        b.arms[s] = hand_to(s, brow, w, Vec3::new(o, 0.2 * a, 0.3));
        b.spine.bend = -0.04 * w;
        b.neck.bend = -0.05 * w;
        b.arms[1 - s] = Arm::angles(0.02, lerp(0.12, 0.05, w), 0.1);
    })
}

/// Clapping with both hands up over the head.
fn clap_overhead(spec: &Spec) -> Motion {
    let (a, e, n) = (spec.amp(), spec.energy(), spec.count());
    stand(spec, |u, _, b| {
        let w = window(u, 0.0, 0.18, 0.82, 1.0);
        let hold = ((u - 0.18) / 0.64).clamp(0.0, 1.0);
        let open = 0.5 + 0.5 * (TAU * n as f32 * hold).cos();
        let gap = 0.03 + 0.2 * a.min(1.2) * open * w;
        for s in [LEFT, RIGHT] {
            let o = outward(s);
            let target = Vec3::new(gap * o, 1.8 + 0.02 * e, 0.1);
            b.arms[s] = hand_to(s, target, w, Vec3::new(o, 0.3, 0.0));
        }
        b.neck.bend = -0.15 * w;
        b.spine.bend = -0.04 * w;
    })
}
