//! Gaits: walking, running and turning, from one stepping model. Each foot is
//! planted where the pelvis path will be at mid-stance, so the root travels
//! exactly as fast as the strides carry it; running adds flight phases in
//! which the pelvis follows a ballistic parabola.

use super::pose::{Arm, Body, Foot, LEFT, RIGHT, Tilt, outward, yaw};
use super::steps::{FootTrack, Plant};
use super::{GRAVITY, Spec, animate};
use crate::motion::{Motion, TOOL_FPS};
use glam::Vec3;
use std::f32::consts::{FRAC_PI_2, PI};

pub(super) fn author(action: &str, spec: &Spec) -> Option<Motion> {
    let (a, s, e) = (spec.amp(), spec.speed(), spec.energy());
    let gait = match action {
        "walk_forward" => Gait::walk(Vec3::Z * 0.62 * a * s.sqrt(), 0.55 / s.sqrt(), e),
        "walk_backward" => Gait {
            lean: -0.04,
            arm_swing: 0.25 * e,
            ..Gait::walk(Vec3::NEG_Z * 0.42 * a * s.sqrt(), 0.6 / s.sqrt(), e)
        },
        "side_step" => Gait {
            lead: spec.side(),
            width: 0.13,
            arm_swing: 0.0,
            heel_off: 0.1,
            ..Gait::walk(Vec3::X * outward(spec.side()) * 0.19 * a, 0.5 / s, e)
        },
        "turn_left" | "turn_right" => {
            let turn = if action == "turn_left" { 1.0 } else { -1.0 };
            Gait {
                turn_rate: turn * FRAC_PI_2 * a * s / 2.0,
                lift: 0.07,
                heel_off: 0.1,
                arm_swing: 0.1,
                ..Gait::walk(Vec3::ZERO, 0.45 / s.sqrt(), e)
            }
        }
        "tiptoe" => Gait {
            tiptoe: 0.5,
            heel_off: 0.0,
            lift: 0.07,
            arm_swing: 0.15,
            elbow: 1.2,
            lean: 0.12,
            ..Gait::walk(Vec3::Z * 0.38 * a, 0.5 / s, e)
        },
        "shuffle" => Gait {
            lift: 0.045,
            heel_off: 0.05,
            arm_swing: 0.12,
            lean: 0.2,
            nod: 0.3,
            width: 0.11,
            ..Gait::walk(Vec3::Z * 0.28 * a, 0.42 / s, e)
        },
        "march" => Gait {
            lift: 0.28 * a,
            arm_swing: 0.9 * e,
            elbow: 0.1,
            lean: -0.02,
            ..Gait::walk(Vec3::Z * 0.6 * a, 0.55 / s, e)
        },
        "jog" => Gait::run(0.7 * a, 12, 7, s, e),
        "run" => Gait::run(0.85 * a, 11, 6, s, e),
        "sprint" => Gait {
            lean: 0.3,
            ..Gait::run(1.1 * a, 9, 4, s, e)
        },
        _ => return None,
    };
    Some(gait.author(spec.frames))
}

/// One stepping pattern, in the body frame (x left, z forward).
#[derive(Debug, Clone, Copy)]
pub(super) struct Gait {
    /// Distance the pelvis travels per step (half a cycle).
    pub step: Vec3,
    pub turn_rate: f32,
    /// Seconds per step.
    pub step_time: f32,
    /// Seconds each foot is on the floor per cycle.
    pub stance_time: f32,
    /// Half the distance between the feet.
    pub width: f32,
    pub lift: f32,
    pub heel_off: f32,
    pub tiptoe: f32,
    /// Arm swing, radians at full stride.
    pub arm_swing: f32,
    pub elbow: f32,
    /// Trunk forward lean, radians.
    pub lean: f32,
    pub nod: f32,
    /// Pelvis counter-rotation, radians at full stride.
    pub pelvis_turn: f32,
    /// Side-to-side pelvis sway toward the standing foot, metres.
    pub sway: f32,
    /// Whether each step ends in a flight phase.
    pub flight: bool,
    /// Hands reach up alternately, as on a ladder, instead of swinging.
    pub climb: bool,
    /// The foot whose stance begins the clip.
    pub lead: usize,
}

impl Gait {
    pub fn walk(step: Vec3, step_time: f32, energy: f32) -> Gait {
        Gait {
            step,
            turn_rate: 0.0,
            step_time,
            stance_time: 1.2 * step_time,
            width: 0.09,
            lift: 0.09,
            heel_off: 0.35,
            tiptoe: 0.0,
            arm_swing: 0.45 * energy,
            elbow: 0.3,
            lean: 0.04,
            nod: 0.0,
            pelvis_turn: 0.12,
            sway: 0.025,
            flight: false,
            climb: false,
            lead: LEFT,
        }
    }

    /// A running gait: `frames` per step of which `stance` on the floor, so
    /// that take-off and landing fall on frames and the flight in between is
    /// exactly ballistic.
    pub fn run(step_len: f32, frames: usize, stance: usize, speed: f32, energy: f32) -> Gait {
        let frames = ((frames as f32 / speed).round() as usize).max(stance + 2);
        let step_time = frames as f32 / TOOL_FPS;
        Gait {
            step: Vec3::Z * step_len * speed,
            step_time,
            stance_time: stance as f32 / TOOL_FPS,
            width: 0.07,
            lift: 0.1 + 0.12 * step_len,
            heel_off: 0.5,
            arm_swing: 0.7 * energy,
            elbow: 1.4,
            lean: 0.12,
            pelvis_turn: 0.1,
            sway: 0.0,
            flight: true,
            ..Gait::walk(Vec3::ZERO, step_time, energy)
        }
    }

    fn velocity(&self) -> Vec3 {
        self.step / self.step_time
    }

    /// Pelvis floor point and heading at time `t` (constant velocity in the
    /// turning body frame, integrated exactly).
    fn path(&self, t: f32) -> (Vec3, f32) {
        let v = self.velocity();
        let w = self.turn_rate;
        let heading = w * t;
        let (s, c) = if w.abs() < 1e-6 {
            (t, 0.0)
        } else {
            (heading.sin() / w, (1.0 - heading.cos()) / w)
        };
        (
            Vec3::new(v.x * s + v.z * c, 0.0, -v.x * c + v.z * s),
            heading,
        )
    }

    fn track(&self, side: usize, frames: usize) -> FootTrack {
        let cycle = 2.0 * self.step_time;
        let offset = if side == self.lead {
            0.0
        } else {
            self.step_time
        };
        let end = frames as f32 / TOOL_FPS;
        let plants = (-2..)
            .map(|k| k as f32 * cycle + offset)
            .take_while(|start| *start < end + cycle)
            .map(|start| {
                let middle = start + self.stance_time / 2.0;
                let (spot, heading) = self.path(middle);
                Plant {
                    start,
                    end: start + self.stance_time,
                    spot: spot + yaw(heading) * Vec3::new(self.width * outward(side), 0.0, -0.03),
                    heading,
                    pitch: self.tiptoe,
                }
            })
            .collect();
        let mut track = FootTrack::new(plants, self.lift);
        track.heel_off = self.heel_off;
        track.heel_off_time = 0.4 * self.stance_time;
        track
    }

    /// Running: the pelvis height at take-off and landing, the most the
    /// stance leg can reach when the foot is furthest from under the hip.
    fn take_off_height(&self, feet: &[FootTrack; 2]) -> f32 {
        [0.0, self.stance_time]
            .into_iter()
            .map(|t| {
                let (spot, heading) = self.path(t);
                let mut body = Body::standing(spot, heading);
                body.pelvis_tilt.bend = self.lean * 0.5;
                body.feet[self.lead] = feet[self.lead].at(t);
                body.leg_reach_height(self.lead) - 0.01
            })
            .fold(f32::INFINITY, f32::min)
    }

    /// Pelvis height of a running gait: a dip while a foot is down that meets
    /// the flight parabola with the same vertical speed.
    fn run_height(&self, t: f32, take_off: f32) -> f32 {
        let flight = self.step_time - self.stance_time;
        let up = GRAVITY * flight / 2.0;
        let u = t.rem_euclid(self.step_time);
        if u < self.stance_time {
            take_off - up * self.stance_time / PI * (PI * u / self.stance_time).sin()
        } else {
            let f = u - self.stance_time;
            take_off + up * f - 0.5 * GRAVITY * f * f
        }
    }

    /// Seconds into the cycle the clip starts: at the leading foot's
    /// mid-stance, where the feet are level and the pelvis faces the way the
    /// path goes (so the clip's heading is its direction of travel); a running
    /// clip starts on a frame that also lets it end with a foot on the floor.
    fn start_time(&self, frames: usize) -> f32 {
        let middle = self.stance_time / 2.0;
        let period = (self.step_time * TOOL_FPS).round() as usize;
        let stance = (self.stance_time * TOOL_FPS).round() as usize;
        if !self.flight || period == 0 {
            return middle;
        }
        let last = (frames.max(1) - 1) % period;
        let mut starts: Vec<usize> = (0..stance).collect();
        starts.sort_by(|a, b| {
            (*a as f32 - middle * TOOL_FPS)
                .abs()
                .total_cmp(&(*b as f32 - middle * TOOL_FPS).abs())
        });
        let start = starts
            .into_iter()
            .find(|s| (last + s) % period < stance)
            .unwrap_or(0);
        start as f32 / TOOL_FPS
    }

    pub fn author(&self, frames: usize) -> Motion {
        let start = self.start_time(frames);
        let feet = [self.track(LEFT, frames + 1), self.track(RIGHT, frames + 1)];
        let take_off = self.take_off_height(&feet);
        let stride = (2.0 * self.step.length()).max(0.3);
        animate(frames, |t| {
            let t = t + start;
            let (spot, heading) = self.path(t);
            let mut body = Body::standing(spot, heading);
            body.feet = [feet[LEFT].at(t), feet[RIGHT].at(t)];
            let turn = yaw(-heading);
            let local = |f: &Foot| turn * (f.ankle - spot);
            let (l, r) = (local(&body.feet[LEFT]), local(&body.feet[RIGHT]));
            // How far the left foot is ahead of the right, -1..1 at full stride.
            let ahead = ((l.z - r.z) / stride * 2.0).clamp(-1.0, 1.0);
            let phase = 2.0 * PI * (t - self.stance_time / 2.0) / (2.0 * self.step_time);
            body.pelvis += yaw(heading) * Vec3::X * outward(self.lead) * self.sway * phase.cos();
            // The pelvis turns with the leading leg, the chest against it.
            body.pelvis_tilt = Tilt::new(self.lean * 0.5, 0.0, -self.pelvis_turn * ahead);
            body.spine = Tilt::new(self.lean * 0.5, 0.0, 1.6 * self.pelvis_turn * ahead);
            body.neck = Tilt::new(
                self.nod - self.lean * 0.7,
                0.0,
                -0.6 * self.pelvis_turn * ahead,
            );
            // Which knee is higher, -1..1 (left up is positive).
            let raised = ((body.feet[LEFT].ankle.y - body.feet[RIGHT].ankle.y)
                / self.lift.max(0.05))
            .clamp(-1.0, 1.0);
            for (side, sign) in [(LEFT, -1.0), (RIGHT, 1.0)] {
                body.arms[side] = if self.climb {
                    // The hand opposite the raised knee reaches for the next rung.
                    let reach = -sign * raised;
                    Arm::angles(2.5 + 0.35 * reach, 0.3, 0.8 - 0.6 * reach)
                } else {
                    let swing = sign * self.arm_swing * ahead;
                    Arm::angles(swing + 0.05, 0.12, self.elbow + 0.25 * swing.max(0.0))
                };
            }
            if self.flight {
                body.pelvis.y = self.run_height(t, take_off);
                body
            } else {
                body.within_reach()
            }
        })
    }
}
