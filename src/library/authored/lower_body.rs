//! Lower-body actions: squats, lunges, kneeling, sitting, crouching, kicks,
//! balancing and stretching. Standing feet stay planted; a stepping foot
//! swings between plants; the pelvis is kept within reach of both feet.

use super::pose::{
    Arm, Body, Foot, LEFT, ankle_height, bump, lerp, outward, smooth, standing_height, window,
};
use super::steps::{FootTrack, Plant};
use super::{Spec, keyed, reps, stand};
use crate::motion::Motion;
use glam::{Quat, Vec3};

pub(super) fn author(action: &str, spec: &Spec) -> Option<Motion> {
    Some(match action {
        "squat" => squat(spec),
        "lunge" => lunge(spec),
        "kneel" => kneel(spec),
        "sit_down" => sit_down(spec, false),
        "stand_up" => sit_down(spec, true),
        "crouch" => crouch(spec),
        "kick" => kick(spec),
        "balance_one_leg" => balance(spec),
        "leg_stretch" => leg_stretch(spec),
        _ => return None,
    })
}

/// Feet a little wider than the hips, toes turned out, knees following them.
fn wide_stance(body: &mut Body, half: f32, toe_out: f32) {
    for s in 0..2 {
        let heading = toe_out * outward(s);
        body.feet[s] = Foot::flat(Vec3::new(half * outward(s), 0.0, 0.0), heading);
        body.knee_pole[s] = Vec3::new(0.35 * outward(s), 0.0, 1.0);
    }
}

fn squat(spec: &Spec) -> Motion {
    let (a, e, n) = (spec.amp(), spec.energy(), spec.count());
    stand(spec, |u, _, b| {
        let (_, p) = reps(u, n);
        let d = window(p, 0.05, 0.45, 0.55, 0.95) * a;
        wide_stance(b, 0.15, 0.25);
        b.pelvis.y = standing_height() - 0.42 * d;
        b.pelvis.z = -0.14 * d;
        b.pelvis_tilt.bend = 0.55 * d;
        b.spine.bend = 0.1 * d;
        b.neck.bend = -0.55 * d;
        let arms = Arm::angles(1.5 * d * e.min(1.2), 0.15, 0.15 + 0.3 * d);
        b.arms = [arms; 2];
    })
}

/// A foot that steps from `home` to `away` and back (`back` false: stays).
fn step_out(home: Vec3, away: Vec3, times: [f32; 4], back: bool, heading: f32) -> FootTrack {
    let plant = |start, end, spot| Plant {
        heading,
        ..Plant::flat(start, end, spot)
    };
    let mut plants = vec![
        plant(f32::NEG_INFINITY, times[0], home),
        plant(times[1], times[2], away),
    ];
    if back {
        plants.push(plant(times[3], f32::INFINITY, home));
    } else {
        plants[1].end = f32::INFINITY;
    }
    FootTrack::new(plants, 0.08)
}

fn lunge(spec: &Spec) -> Motion {
    let (a, n, s) = (spec.amp(), spec.count(), spec.side());
    let home = Vec3::new(0.1 * outward(s), 0.0, 0.0);
    let reach = 0.75 * a;
    let back_toe = Foot::flat_toe(Vec3::new(0.1 * outward(1 - s), 0.0, 0.0), 0.0);
    let per = spec.duration() / n as f32;
    let tracks: Vec<FootTrack> = (0..n)
        .map(|k| {
            let t0 = k as f32 * per;
            let times = [0.1, 0.3, 0.7, 0.9].map(|f| t0 + f * per);
            step_out(home, home + Vec3::Z * reach, times, true, 0.0)
        })
        .collect();
    stand(spec, |u, t, b| {
        let (k, p) = reps(u, n);
        let d = window(p, 0.3, 0.45, 0.55, 0.7) * a;
        let forward = window(p, 0.1, 0.3, 0.7, 0.9);
        b.feet[s] = tracks[k].at(t);
        b.feet[1 - s] = Foot::on_toe(back_toe, 0.0, 0.9 * d);
        b.pelvis.z = 0.45 * reach * forward;
        b.pelvis.y = standing_height() - 0.38 * d;
        b.spine.bend = -0.05 * d;
        b.arms = [Arm::angles(0.2 * d, 0.2, 0.6 * d); 2];
    })
}

fn kneel(spec: &Spec) -> Motion {
    let (a, s) = (spec.amp(), spec.side());
    // The other foot steps forward; the working side's knee goes down to the
    // floor as its foot rolls onto the toes.
    let front = 1 - s;
    let home = Vec3::new(0.1 * outward(front), 0.0, 0.0);
    let dur = spec.duration();
    let track = step_out(
        home,
        home + Vec3::Z * 0.5,
        [0.05 * dur, 0.3 * dur, 0.0, 0.0],
        false,
        0.0,
    );
    let toe = Foot::flat_toe(Vec3::new(0.1 * outward(s), 0.0, 0.0), 0.0);
    let knee_floor = 0.06 + 0.04 * (1.0 - a.min(1.0));
    stand(spec, |u, t, b| {
        let d = smooth((u - 0.3) / 0.45);
        b.feet[front] = track.at(t);
        b.feet[s] = Foot::on_toe(toe, 0.0, 1.15 * d);
        b.knee_pole[s] = Vec3::new(0.0, -0.3, 1.0);
        b.pelvis.z = 0.26 * smooth(u / 0.4);
        b.pelvis_tilt.bend = 0.08 * d;
        b.neck.bend = 0.1 * d;
        b.arms = [Arm::angles(0.4 * d, 0.15, 0.9 * d); 2];
        // Lower the pelvis until the knee rests on the floor.
        let knee = |b: &Body| b.within_reach().joints()[if s == LEFT { 4 } else { 5 }].y;
        let (mut lo, mut hi) = (0.3, standing_height());
        let goal = lerp(knee(b), knee_floor, d);
        for _ in 0..24 {
            b.pelvis.y = (lo + hi) / 2.0;
            if knee(b) > goal {
                hi = b.pelvis.y
            } else {
                lo = b.pelvis.y
            }
        }
        b.pelvis.y = hi;
    })
}

/// Lowering to sit on the floor, knees up (or, reversed in time, standing up).
fn sit_down(spec: &Spec, reverse: bool) -> Motion {
    let (a, e) = (spec.amp(), spec.energy());
    stand(spec, |u, _, b| {
        let u = if reverse { 1.0 - u } else { u };
        let half = 0.12 + 0.04 * a;
        wide_stance(b, half, 0.2);
        for side in 0..2 {
            b.knee_pole[side].y = 1.5 * smooth(u / 0.6);
        }
        let path = keyed(
            &[
                (0.0, Vec3::new(0.0, standing_height(), 0.0)),
                (0.45, Vec3::new(0.0, 0.5, -0.2)),
                (0.8, Vec3::new(0.0, 0.14, -0.45)),
                (1.0, Vec3::new(0.0, 0.14, -0.47)),
            ],
            u,
        );
        b.pelvis = path;
        let lower = window(u, 0.1, 0.45, 0.55, 0.85);
        let seated = smooth((u - 0.7) / 0.3);
        b.pelvis_tilt.bend = 0.6 * lower - 0.3 * seated;
        b.spine.bend = 0.3 * lower + 0.35 * seated;
        b.neck.bend = -0.3 * lower;
        let reach = Arm::angles(
            1.3 * lower * e.min(1.2) + 0.8 * seated,
            0.2,
            0.3 + 0.5 * seated,
        );
        b.arms = [reach; 2];
    })
}

fn crouch(spec: &Spec) -> Motion {
    let (a, e) = (spec.amp(), spec.energy());
    stand(spec, |u, t, b| {
        let d = window(u, 0.0, 0.35, 2.0, 3.0) * a.min(1.15);
        wide_stance(b, 0.13, 0.2);
        for s in 0..2 {
            let toe = b.feet[s].toe();
            b.feet[s] = Foot::on_toe(toe, b.feet[s].heading(), 0.5 * d);
        }
        let breath = 0.01 * (t * 2.2).sin() * d;
        b.pelvis.y = standing_height() - 0.4 * d + breath;
        b.pelvis.z = -0.05 * d;
        b.pelvis_tilt.bend = 0.65 * d;
        b.spine.bend = 0.25 * d;
        b.neck.bend = -0.7 * d;
        b.arms = [Arm::angles(0.9 * d * e.min(1.2), 0.25, 0.8 * d); 2];
    })
}

/// A kick from a stance, as people kick: the kicking foot steps back, swings
/// through a chamber up to the strike and lands ahead, and the standing foot
/// steps up beside it, so each kick ends a step forward of where it began.
fn kick(spec: &Spec) -> Motion {
    let (a, e, n, s) = (spec.amp(), spec.energy(), spec.count(), spec.side());
    let o = 1 - s;
    let standing = Body::standing(Vec3::ZERO, 0.0);
    let (home, other) = (standing.feet[s].ankle, standing.feet[o].ankle);
    let advance = 0.35 * a;
    let stance = Vec3::new(home.x, home.y, home.z - 0.3 * a);
    let per = spec.duration() / n as f32;
    let forward = |k: usize| Vec3::Z * advance * k as f32;
    let kicking: Vec<FootTrack> = (0..n)
        .map(|k| {
            let t = |f: f32| (k as f32 + f) * per;
            FootTrack::new(
                vec![
                    Plant::flat(f32::NEG_INFINITY, t(0.08), home + forward(k)),
                    Plant::flat(t(0.18), t(0.26), stance + forward(k)),
                    Plant::flat(t(0.78), f32::INFINITY, home + forward(k + 1)),
                ],
                0.06,
            )
        })
        .collect();
    let standing_foot: Vec<FootTrack> = (0..n)
        .map(|k| {
            let t = |f: f32| (k as f32 + f) * per;
            FootTrack::new(
                vec![
                    Plant::flat(f32::NEG_INFINITY, t(0.8), other + forward(k)),
                    Plant::flat(t(0.95), f32::INFINITY, other + forward(k + 1)),
                ],
                0.06,
            )
        })
        .collect();
    let x = home.x;
    let strike = Vec3::new(0.2 * x, 0.8 + 0.6 * a, 0.65 + 0.25 * a);
    stand(spec, |u, t, b| {
        let (k, p) = reps(u, n);
        let base = forward(k);
        b.feet[o] = standing_foot[k].at(t);
        b.feet[s] = if (0.26..0.78).contains(&p) {
            let arc = [
                (0.0, stance),
                (0.25, Vec3::new(2.4 * x, 0.42, 0.0)),
                (0.5, strike),
                (0.72, Vec3::new(0.8 * x, 0.45, 0.1)),
                (1.0, home + Vec3::Z * advance),
            ];
            let q = (p - 0.26) / 0.52;
            Foot {
                ankle: base + keyed(&arc, q),
                rotation: Quat::from_rotation_x(0.7 * bump(q)),
            }
            .above_floor()
        } else {
            kicking[k].at(t)
        };
        let guard = window(p, 0.0, 0.15, 0.9, 1.0);
        let snap = window(p, 0.44, 0.54, 0.58, 0.68);
        let lift = window(p, 0.26, 0.4, 0.68, 0.78);
        let z = keyed(
            &[
                (0.08, Vec3::ZERO),
                (0.26, Vec3::Z * -0.12 * a),
                (0.5, Vec3::Z * 0.02),
                (0.8, Vec3::Z * 0.6 * advance),
                (0.97, Vec3::Z * advance),
            ],
            p,
        );
        b.pelvis.z = base.z + z.z;
        b.pelvis.x = -0.08 * outward(s) * lift;
        b.pelvis.y = standing_height() - 0.03 * guard;
        b.pelvis_tilt.bend = -(0.3 + 0.1 * a) * snap * e;
        b.spine.bend = 0.1 * guard - 0.15 * snap;
        b.spine.turn = 0.2 * outward(s) * (guard - snap);
        // The knee bends in the leg's swing plane, on its front-upper side: a
        // fixed pole would lie along the leg at some point of the arc and
        // twist the thigh about it.
        let reach = b.feet[s].ankle - b.pelvis;
        let along = glam::Vec2::new(reach.y, reach.z).normalize_or(glam::Vec2::NEG_X);
        b.knee_pole[s] = Vec3::new(0.0, along.y, -along.x);
        let on_guard = Arm::angles(0.5 * guard, 0.25, 1.9 * guard);
        b.arms[s] = on_guard;
        b.arms[o] = Arm::angles(0.5 * guard + 0.4 * snap * e, 0.25 + 0.3 * snap, 1.9 * guard);
    })
}

fn balance(spec: &Spec) -> Motion {
    let (a, e, s) = (spec.amp(), spec.energy(), spec.side());
    // The working side lifts; the other leg stands.
    let home = Body::standing(Vec3::ZERO, 0.0).feet[s].ankle;
    stand(spec, |u, t, b| {
        let shift = window(u, 0.0, 0.15, 0.85, 1.0);
        let up = window(u, 0.15, 0.3, 0.75, 0.85);
        let wobble = 0.012 * (t * 2.7).sin() * up;
        b.pelvis.x = (-0.085 * shift + wobble) * outward(s);
        let lifted = Vec3::new(home.x, home.y + (0.3 + 0.15 * a) * up, home.z + 0.18 * up);
        b.feet[s] = Foot {
            ankle: lifted,
            rotation: Quat::from_rotation_x(0.4 * up),
        };
        b.knee_pole[s] = Vec3::new(0.0, up, 1.0);
        b.spine.lean = (0.08 * shift + 2.0 * wobble) * outward(s);
        let arm = Arm::angles(0.1, lerp(0.12, 1.1 * e.min(1.2), up), 0.3);
        b.arms = [arm; 2];
    })
}

fn leg_stretch(spec: &Spec) -> Motion {
    let (a, s) = (spec.amp(), spec.side());
    let home = Vec3::new(0.1 * outward(s), 0.0, 0.0);
    let away = home + Vec3::Z * 0.45;
    let dur = spec.duration();
    let track = step_out(
        home,
        away,
        [0.08, 0.22, 0.78, 0.92].map(|f| f * dur),
        true,
        0.0,
    );
    stand(spec, |u, t, b| {
        let d = window(u, 0.25, 0.42, 0.62, 0.76) * a;
        let forward = window(u, 0.08, 0.22, 0.78, 0.92);
        let mut foot = track.at(t);
        if d > 0.0 {
            // Heel on the floor, toes pulled up.
            foot = Foot {
                ankle: Vec3::new(away.x, ankle_height(), away.z),
                rotation: Quat::from_rotation_x(-0.45 * d),
            };
        }
        b.feet[s] = foot;
        b.pelvis.z = 0.1 * forward - 0.12 * d;
        b.pelvis.y = standing_height() - 0.16 * d;
        b.pelvis_tilt.bend = 0.75 * d;
        b.spine.bend = 0.35 * d;
        b.neck.bend = -0.2 * d;
        let hand = Arm::angles(1.1 * d, 0.12, 0.2);
        b.arms = [hand; 2];
    })
}
