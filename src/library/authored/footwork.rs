//! Stomping: the working knee rises slowly and the foot comes down hard on
//! the spot it left, the weight held over the other foot.

use super::pose::{Arm, outward, smooth, window};
use super::{Spec, reps, stand};
use crate::motion::Motion;

pub(super) fn author(action: &str, spec: &Spec) -> Option<Motion> {
    match action {
        "stomp" => Some(stomp(spec)),
        _ => None,
    }
}

/// Height share of a stomp at phase `p`: up over most of it, down fast, then
/// a rest on the floor.
fn stomp_height(p: f32) -> f32 {
    if p < 0.55 {
        smooth(p / 0.55)
    } else {
        1.0 - ((p - 0.55) / 0.15).clamp(0.0, 1.0).powi(2)
    }
}

fn stomp(spec: &Spec) -> Motion {
    let (a, e, n, s) = (spec.amp(), spec.energy(), spec.count(), spec.side());
    let o = outward(s);
    stand(spec, |u, _, b| {
        let w = window(u, 0.0, 0.12, 0.88, 1.0);
        let hold = ((u - 0.12) / 0.76).clamp(0.0, 1.0);
        let (_, p) = reps(hold, n);
        let lift = if (0.12..0.88).contains(&u) {
            stomp_height(p)
        } else {
            0.0
        };
        // Over the standing foot, which is on the other side.
        b.pelvis.x = -0.06 * o * w;
        b.feet[s].ankle.y += 0.28 * a * lift;
        b.feet[s].ankle.z += 0.06 * lift;
        b.pelvis.y -= 0.03 * w;
        b.spine.bend = 0.06 * w + 0.08 * (1.0 - lift) * w * e.min(1.3);
        b.neck.bend = 0.2 * w;
        for side in 0..2 {
            b.arms[side] = Arm::angles(0.25 + 0.25 * lift * e.min(1.3), 0.3, 0.9 + 0.4 * lift);
        }
    })
}
