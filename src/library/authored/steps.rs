//! Foot plants and the swings between them: a planted foot does not move (no
//! skate), a swinging foot leaves and lands with zero horizontal speed.

use super::pose::{Foot, bump, lerp, smooth, smoother};
use glam::{Quat, Vec3};

/// A foot standing still on the floor from `start` to `end` (seconds).
#[derive(Debug, Clone, Copy)]
pub struct Plant {
    pub start: f32,
    pub end: f32,
    /// Floor point under the ankle.
    pub spot: Vec3,
    pub heading: f32,
    /// Heel raise held during the stance (tiptoe), radians.
    pub pitch: f32,
}

impl Plant {
    /// A flat foot facing +Z.
    pub fn flat(start: f32, end: f32, spot: Vec3) -> Plant {
        Plant {
            start,
            end,
            spot,
            heading: 0.0,
            pitch: 0.0,
        }
    }
}

/// Where one foot is over time.
#[derive(Debug, Clone)]
pub struct FootTrack {
    /// In time order, not overlapping.
    pub plants: Vec<Plant>,
    /// Peak height of a swing above the straight line between plants, metres.
    pub lift: f32,
    /// Heel raise reached at the end of each stance (push-off), radians.
    pub heel_off: f32,
    /// How long before lift-off the heel starts to rise, seconds.
    pub heel_off_time: f32,
}

impl FootTrack {
    pub fn new(plants: Vec<Plant>, lift: f32) -> FootTrack {
        FootTrack {
            plants,
            lift,
            heel_off: 0.0,
            heel_off_time: 0.2,
        }
    }

    fn stance(&self, p: &Plant, t: f32) -> Foot {
        let push = if p.end.is_finite() {
            self.heel_off * smooth((t - (p.end - self.heel_off_time)) / self.heel_off_time)
        } else {
            0.0
        };
        let pitch = p.pitch + push;
        if pitch.abs() < 1e-5 {
            Foot::flat(p.spot, p.heading)
        } else {
            Foot::on_toe(Foot::flat_toe(p.spot, p.heading), p.heading, pitch)
        }
    }

    pub fn at(&self, t: f32) -> Foot {
        let Some(first) = self.plants.first() else {
            return Foot::flat(Vec3::ZERO, 0.0);
        };
        if t <= first.start {
            return self.stance(first, first.start);
        }
        for (k, p) in self.plants.iter().enumerate() {
            if t <= p.end {
                return self.stance(p, t);
            }
            if let Some(next) = self.plants.get(k + 1)
                && t < next.start
            {
                let s = (t - p.end) / (next.start - p.end);
                return swing(
                    self.stance(p, p.end),
                    self.stance(next, next.start),
                    p.heading,
                    next.heading,
                    s,
                    self.lift,
                );
            }
        }
        let last = &self.plants[self.plants.len() - 1];
        self.stance(last, last.end)
    }
}

/// Between two foot placements: horizontal travel eased at both ends, a lift
/// in the middle, heading and heel raise blended.
fn swing(from: Foot, to: Foot, h0: f32, h1: f32, s: f32, lift: f32) -> Foot {
    let travel = smoother(s);
    let mut ankle = from.ankle.lerp(to.ankle, travel);
    ankle.y = lerp(from.ankle.y, to.ankle.y, smooth(s)) + lift * bump(s).powf(0.7);
    let pitch = |f: &Foot, h: f32| {
        let (_, x, _) = (Quat::from_rotation_y(-h) * f.rotation).to_euler(glam::EulerRot::YXZ);
        x
    };
    let heading = lerp(h0, h1, smooth(s));
    let tilt = lerp(pitch(&from, h0), pitch(&to, h1), smooth(s));
    Foot {
        ankle,
        rotation: Quat::from_rotation_y(heading) * Quat::from_rotation_x(tilt),
    }
    .above_floor()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planted_feet_hold_still_and_swings_lift_off() {
        let plant = |start, end, z| Plant::flat(start, end, Vec3::new(0.1, 0.0, z));
        let mut track = FootTrack::new(vec![plant(0.0, 0.5, 0.0), plant(1.0, 1.5, 0.7)], 0.1);
        track.heel_off = 0.3;
        let a = track.at(0.1).ankle;
        assert!((track.at(0.2).ankle - a).length() < 1e-6);
        let mid = track.at(0.75);
        assert!(mid.ankle.y > 0.12, "{mid:?}");
        assert!((track.at(1.2).ankle - Vec3::new(0.1, a.y, 0.7)).length() < 1e-5);
        // Heel-off pivots on the toe: the toe stays put while the heel rises.
        let (early, late) = (track.at(0.25), track.at(0.5));
        assert!((early.toe() - late.toe()).length() < 1e-5);
        assert!(late.ankle.y > early.ankle.y + 0.02);
        for i in 0..=40 {
            let f = track.at(i as f32 * 0.05);
            assert!(f.toe().y > -1e-5 && f.ankle.y > 0.0);
        }
    }
}
