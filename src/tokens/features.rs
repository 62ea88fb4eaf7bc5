//! The root-relative form of a motion that tokens are cut from, and its flat
//! weighted vector, scaled so that squared distance between two windows is
//! close to the summed squared joint-position error (metres) between them.
//! k-means on these vectors therefore minimises something close to MPJPE.

use super::FRAMES_PER_TOKEN;
pub(crate) use crate::motion::heading;
use crate::motion::{JOINTS, Motion, Pose, Skeleton};
use glam::{Quat, Vec2, Vec3};
use std::sync::LazyLock;

/// Numbers per frame: 22 quaternions, root height, planar velocity, yaw rate.
pub(crate) const FRAME_DIM: usize = JOINTS * 4 + 1 + 2 + 1;
/// Numbers per token window.
pub(crate) const WINDOW_DIM: usize = FRAME_DIM * FRAMES_PER_TOKEN;

/// One frame in token form.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TokenFrame {
    /// Joint 0: pelvis orientation with its heading (yaw) removed; the others:
    /// local rotations as in `Motion`.
    pub pose: Pose,
    /// Pelvis height above the floor.
    pub height: f32,
    /// Planar pelvis displacement to the next frame (x, z), in the heading
    /// frame of the window's first frame.
    pub velocity: Vec2,
    /// Heading change to the next frame, radians.
    pub yaw_rate: f32,
}

/// An angle difference wrapped into (-pi, pi].
pub(crate) fn wrap_angle(a: f32) -> f32 {
    let tau = std::f32::consts::TAU;
    let w = (a + std::f32::consts::PI).rem_euclid(tau) - std::f32::consts::PI;
    if w <= -std::f32::consts::PI {
        w + tau
    } else {
        w
    }
}

/// A quaternion on the w >= 0 hemisphere, so that averages of nearby
/// rotations stay meaningful.
fn hemisphere(q: Quat) -> Quat {
    if q.w < 0.0 { -q } else { q }
}

/// A motion as per-frame token frames, with velocities still in the world
/// frame; `window` puts them into one window's heading frame.
pub(crate) struct RootRelative {
    frames: Vec<TokenFrame>,
    headings: Vec<f32>,
}

impl RootRelative {
    pub fn new(motion: &Motion) -> RootRelative {
        let n = motion.len();
        let headings: Vec<f32> = motion.rotations.iter().map(|p| heading(p[0])).collect();
        let mut frames = Vec::with_capacity(n);
        for f in 0..n {
            // The last frame repeats the step before it, so a clip's end keeps
            // moving the way it moved.
            let (a, b) = match n {
                1 => (0, 0),
                _ if f + 1 < n => (f, f + 1),
                _ => (f - 1, f),
            };
            let step = motion.root[b] - motion.root[a];
            let mut pose = motion.rotations[f];
            pose[0] = Quat::from_rotation_y(-headings[f]) * pose[0];
            for q in pose.iter_mut() {
                *q = hemisphere(q.normalize());
            }
            frames.push(TokenFrame {
                pose,
                height: motion.root[f].y,
                velocity: Vec2::new(step.x, step.z),
                yaw_rate: wrap_angle(headings[b] - headings[a]),
            });
        }
        RootRelative { frames, headings }
    }

    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// The window of `FRAMES_PER_TOKEN` frames from `start`, velocities in the
    /// heading frame of frame `start`; past the end the last pose is held still.
    pub fn window(&self, start: usize) -> [TokenFrame; FRAMES_PER_TOKEN] {
        let to_local = Quat::from_rotation_y(-self.headings[start]);
        let last = self.frames.len() - 1;
        std::array::from_fn(|i| {
            let f = start + i;
            if f > last {
                let mut held = self.frames[last];
                held.velocity = Vec2::ZERO;
                held.yaw_rate = 0.0;
                return held;
            }
            let mut frame = self.frames[f];
            let v = to_local * Vec3::new(frame.velocity.x, 0.0, frame.velocity.y);
            frame.velocity = Vec2::new(v.x, v.z);
            frame
        })
    }
}

/// Per-number weights of a frame's vector (see the module comment).
static WEIGHTS: LazyLock<[f32; FRAME_DIM]> = LazyLock::new(frame_weights);

fn frame_weights() -> [f32; FRAME_DIM] {
    let skeleton = Skeleton::smpl22();
    let rest = skeleton.rest_positions();
    // A small rotation by theta changes a quaternion's components by about
    // theta / 2 and moves a joint at distance d by theta * d, so a rotation's
    // weight is 2 * sqrt(sum of d^2 over the joints it moves).
    let mut lever = [0.0f32; JOINTS];
    for (j, l) in lever.iter_mut().enumerate() {
        let moved: f32 = (0..JOINTS)
            .filter(|&k| k != j && descends_from(skeleton, k, j))
            .map(|k| (rest[k] - rest[j]).length_squared())
            .sum();
        // Joints that move no other joint still carry a little weight, so the
        // codebook keeps their rotation and decoding can divide it back out.
        *l = (2.0 * moved.sqrt()).max(0.02);
    }
    let mut w = [0.0f32; FRAME_DIM];
    for j in 0..JOINTS {
        w[j * 4..j * 4 + 4].fill(lever[j]);
    }
    let all = (JOINTS as f32).sqrt();
    let spread: f32 = rest
        .iter()
        .map(|p| p.x * p.x + p.z * p.z)
        .sum::<f32>()
        .sqrt();
    // Height moves every joint; a velocity or yaw-rate error moves every
    // later frame of the window, about half of it on average, and beyond the
    // window it drifts the whole path and makes feet skate, so those count
    // several times more than their share of MPJPE (planar velocity 4.5x:
    // at 3x a rare gait's path drifted by a fifth of its length).
    let later = FRAMES_PER_TOKEN as f32 / 2.0;
    w[JOINTS * 4] = all;
    w[JOINTS * 4 + 1] = 4.5 * all * later;
    w[JOINTS * 4 + 2] = 4.5 * all * later;
    w[JOINTS * 4 + 3] = 5.0 * spread * later;
    w
}

fn descends_from(skeleton: &Skeleton, mut joint: usize, ancestor: usize) -> bool {
    while let Some(p) = skeleton.parent(joint) {
        if p == ancestor {
            return true;
        }
        joint = p;
    }
    false
}

/// Writes a window as its weighted vector into `out` (length `WINDOW_DIM`).
pub(crate) fn write_window(window: &[TokenFrame; FRAMES_PER_TOKEN], out: &mut [f32]) {
    let w = &*WEIGHTS;
    for (frame, chunk) in window.iter().zip(out.chunks_exact_mut(FRAME_DIM)) {
        for (j, q) in frame.pose.iter().enumerate() {
            chunk[j * 4..j * 4 + 4].copy_from_slice(&q.to_array());
        }
        chunk[JOINTS * 4] = frame.height;
        chunk[JOINTS * 4 + 1] = frame.velocity.x;
        chunk[JOINTS * 4 + 2] = frame.velocity.y;
        chunk[JOINTS * 4 + 3] = frame.yaw_rate;
        for (x, wi) in chunk.iter_mut().zip(w.iter()) {
            *x *= wi;
        }
    }
}

/// Reads a weighted vector (for example a k-means centroid) back as a window.
pub(crate) fn read_window(v: &[f32]) -> [TokenFrame; FRAMES_PER_TOKEN] {
    let w = &*WEIGHTS;
    std::array::from_fn(|i| {
        let chunk = &v[i * FRAME_DIM..(i + 1) * FRAME_DIM];
        let x = |d: usize| chunk[d] / w[d];
        let pose = std::array::from_fn(|j| {
            let q = Quat::from_xyzw(x(j * 4), x(j * 4 + 1), x(j * 4 + 2), x(j * 4 + 3));
            if q.length_squared() > 1e-12 {
                q.normalize()
            } else {
                Quat::IDENTITY
            }
        });
        TokenFrame {
            pose,
            height: x(JOINTS * 4),
            velocity: Vec2::new(x(JOINTS * 4 + 1), x(JOINTS * 4 + 2)),
            yaw_rate: x(JOINTS * 4 + 3),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heading_of_a_yaw_is_that_yaw() {
        for a in [-3.0f32, -1.0, 0.0, 0.5, 2.9] {
            assert!((heading(Quat::from_rotation_y(a)) - a).abs() < 1e-5);
        }
        assert!((wrap_angle(3.0 * std::f32::consts::PI) - std::f32::consts::PI).abs() < 1e-5);
        assert!((wrap_angle(-0.1) + 0.1).abs() < 1e-6);
    }

    #[test]
    fn a_window_survives_its_weighted_vector() {
        let mut m = Motion::standing(12);
        for f in 0..12 {
            m.root[f] += Vec3::new(0.01 * f as f32, 0.0, 0.03 * f as f32);
            m.rotations[f][0] = Quat::from_rotation_y(0.2 + 0.05 * f as f32);
            m.rotations[f][4] = Quat::from_rotation_x(0.1 * f as f32);
        }
        let rr = RootRelative::new(&m);
        let window = rr.window(2);
        let mut v = vec![0.0; WINDOW_DIM];
        write_window(&window, &mut v);
        let back = read_window(&v);
        for (a, b) in window.iter().zip(back.iter()) {
            assert!((a.height - b.height).abs() < 1e-5);
            assert!((a.velocity - b.velocity).length() < 1e-5);
            assert!((a.yaw_rate - b.yaw_rate).abs() < 1e-5);
            for (qa, qb) in a.pose.iter().zip(b.pose.iter()) {
                assert!(qa.dot(*qb).abs() > 0.99999);
            }
        }
        // Heading removed from the pelvis; velocity seen from the window's heading.
        assert!(heading(window[0].pose[0]).abs() < 1e-5);
        assert!(window[0].yaw_rate > 0.04 && window[0].yaw_rate < 0.06);
        let speed = Vec2::new(0.01, 0.03).length();
        assert!((window[0].velocity.length() - speed).abs() < 1e-5);
    }

    #[test]
    fn past_the_end_the_pose_is_held_still() {
        let rr = RootRelative::new(&Motion::standing(3));
        let w = rr.window(0);
        assert_eq!(w[7].velocity, Vec2::ZERO);
        assert_eq!(w[7].pose, w[2].pose);
    }
}
