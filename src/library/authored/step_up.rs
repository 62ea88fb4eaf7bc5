//! Stepping up onto a box and back down: one foot then the other onto the
//! box ahead, standing on it, then stepping back down, the first foot first.
//! A foot going up rises before it travels and one coming down travels
//! before it drops, so neither catches the box's edge.

use super::pose::{Foot, bump, lerp, outward, smooth, smoother, standing_height, window};
use super::{Spec, keyed, stand};
use crate::motion::Motion;
use glam::Vec3;

/// Height of the box at amplitude 1, m.
const BOX_HEIGHT: f32 = 0.3;
/// How far ahead of the feet the ankles land on the box, m.
const ONTO: f32 = 0.42;
/// Extra height a foot clears the box's edge by, m.
const CLEARANCE: f32 = 0.06;

pub(super) fn author(action: &str, spec: &Spec) -> Option<Motion> {
    match action {
        "step_up" => Some(step_up(spec)),
        _ => None,
    }
}

/// A foot swinging from the floor up onto the box (`s` in [0, 1]).
fn climb(from: Vec3, to: Vec3, s: f32) -> Vec3 {
    let travel = smoother((s - 0.3) / 0.7);
    let mut at = from.lerp(to, travel);
    at.y = lerp(from.y, to.y, smooth(s / 0.55)) + CLEARANCE * bump(s);
    at
}

/// Where one foot's ankle is at phase `u`: planted at `home`, swung up onto
/// `top` over `up`, planted there, swung back down over `down`.
fn foot_at(home: Vec3, top: Vec3, up: [f32; 2], down: [f32; 2], u: f32) -> Foot {
    let phase = |[a, b]: [f32; 2]| ((u - a) / (b - a)).clamp(0.0, 1.0);
    let ankle = if u < down[0] {
        climb(home, top, phase(up))
    } else {
        // Coming down is going up played backwards.
        climb(home, top, 1.0 - phase(down))
    };
    let mut foot = Foot::flat(ankle, 0.0);
    foot.ankle.y += ankle.y;
    foot
}

fn step_up(spec: &Spec) -> Motion {
    let (a, e, s) = (spec.amp(), spec.energy(), spec.side());
    let o = 1 - s;
    let height = BOX_HEIGHT * a;
    let spot = |side: usize, z: f32, y: f32| Vec3::new(0.1 * outward(side), y, z);
    // The working side leads up and leads down.
    let lead_up = [0.05, 0.2];
    let trail_up = [0.32, 0.47];
    let lead_down = [0.6, 0.75];
    let trail_down = [0.82, 0.97];
    let on_top = standing_height() + height;
    stand(spec, |u, _, b| {
        b.feet[s] = foot_at(
            spot(s, 0.0, 0.0),
            spot(s, ONTO, height),
            lead_up,
            lead_down,
            u,
        );
        b.feet[o] = foot_at(
            spot(o, 0.0, 0.0),
            spot(o, ONTO, height),
            trail_up,
            trail_down,
            u,
        );
        // The weight goes over the foot that stands while the other swings.
        let over_trail = window(u, 0.0, 0.06, 0.18, 0.24) + window(u, 0.56, 0.6, 0.74, 0.8);
        let over_lead = window(u, 0.26, 0.32, 0.46, 0.52) + window(u, 0.78, 0.82, 0.96, 1.0);
        b.pelvis.x = 0.06 * (outward(s) * over_lead + outward(o) * over_trail);
        let path = keyed(
            &[
                (0.2, Vec3::new(0.0, standing_height(), 0.05)),
                (0.45, Vec3::new(0.0, on_top, ONTO)),
                (0.62, Vec3::new(0.0, on_top, ONTO)),
                (0.8, Vec3::new(0.0, standing_height(), 0.08)),
                (0.97, Vec3::new(0.0, standing_height(), 0.0)),
            ],
            u,
        );
        b.pelvis.y = path.y;
        b.pelvis.z = path.z;
        // A lean forward to push up onto the box; upright coming down.
        let push = window(u, 0.15, 0.28, 0.4, 0.5);
        b.pelvis_tilt.bend = 0.15 * push * e.min(1.2);
        b.spine.bend = 0.08 * push;
        b.neck.bend = -0.1 * push;
    })
}

#[cfg(test)]
mod tests {
    use super::super::{ActionParams, generate};
    use super::BOX_HEIGHT;
    use crate::motion::joint;

    #[test]
    fn both_feet_stand_on_the_box_and_come_back_down() {
        let m = generate("step_up", &ActionParams::default()).unwrap();
        let joints = m.joints();
        let soles =
            |f: &crate::motion::JointPositions| [joint::L_FOOT, joint::R_FOOT].map(|t| f[t].y);
        let on_box = joints
            .iter()
            .filter(|f| soles(f).iter().all(|y| (y - BOX_HEIGHT).abs() < 0.005))
            .count();
        assert!(on_box > 15, "both feet on the box for {on_box} frames");
        for f in [&joints[0], joints.last().unwrap()] {
            assert!(soles(f).iter().all(|y| y.abs() < 1e-3), "on the floor");
        }
        let top = joints
            .iter()
            .map(|f| f[joint::PELVIS].y)
            .fold(0.0, f32::max);
        assert!(
            top > joints[0][joint::PELVIS].y + 0.25,
            "the body rises onto it"
        );
        // A foot never passes through the box: over its front half, a toe
        // is on or above the box top.
        for (i, f) in joints.iter().enumerate() {
            for t in [joint::L_FOOT, joint::R_FOOT] {
                if f[t].z > super::ONTO - 0.1 {
                    assert!(
                        f[t].y > BOX_HEIGHT - 0.005,
                        "frame {i}: toe {} in the box",
                        f[t]
                    );
                }
            }
        }
    }
}
