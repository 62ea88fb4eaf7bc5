//! Kinematic features of a motion around its `N_G` key frames: what the
//! built-in motion encoder sees.
//!
//! Each key window is the span of `WINDOW_SECONDS` centred on a key frame, so
//! a 32-frame candidate and a ten-second clip are looked at on the same time
//! scale. Positions are taken relative to the pelvis and turned into the
//! body's heading frame at the window centre (x to the body's left, z
//! forward), so the features do not depend on where the body stands or which
//! way it faces, but do tell left from right and forward from backward.
//! The direction of travel and the facing in the motion's own frame are
//! kept as well: "walks to the left" is to the left of where the clip (or
//! the session) started facing, which a body that turned first and then
//! walked straight shows only there.
//!
//! A window holds the pelvis-relative joints (mean and spread), their speeds
//! and velocities, the root's velocity and turn, heights above the floor,
//! foot contacts, and its place in the motion: the time of its centre and
//! the pelvis height there against the motion's mean. The windows'
//! embeddings are summed, so only these last two keep their order.
use super::key_frames;
use crate::motion::JointPositions;
use crate::motion::skeleton::joint;
use glam::Vec3;

/// Length of a key window.
pub const WINDOW_SECONDS: f32 = 0.5;
/// Numbers per key window.
pub const WINDOW_DIM: usize =
    3 * 21 + 3 * 21 + 21 + 3 * 21 + 3 + 1 + 1 + 4 + HEIGHT_JOINTS.len() + 2 + 2;

/// Joints whose height above the floor is a feature: pelvis, head, wrists, feet.
const HEIGHT_JOINTS: [usize; 6] = [
    joint::PELVIS,
    joint::HEAD,
    joint::L_WRIST,
    joint::R_WRIST,
    joint::L_FOOT,
    joint::R_FOOT,
];
const FEET: [usize; 2] = [joint::L_FOOT, joint::R_FOOT];
/// A foot this close to the floor and this slow is in contact.
const CONTACT_HEIGHT_M: f32 = 0.08;
const CONTACT_SPEED_M_S: f32 = 0.4;

/// The body's heading at `frame`: unit vectors to its left and forward, on
/// the floor plane. The hips give it (the pelvis turns with the walk).
fn heading_axes(p: &JointPositions) -> (Vec3, Vec3) {
    let across = p[joint::L_HIP] - p[joint::R_HIP];
    let left = Vec3::new(across.x, 0.0, across.z);
    let left = if left.length_squared() > 1e-8 {
        left.normalize()
    } else {
        Vec3::X
    };
    (left, left.cross(Vec3::Y))
}

fn yaw(p: &JointPositions) -> f32 {
    let (_, forward) = heading_axes(p);
    forward.x.atan2(forward.z)
}

/// The features of the `n` key windows of `frames` (joint positions at
/// `fps`), one `WINDOW_DIM` row per window; empty for no frames.
pub fn key_window_features(
    frames: &[JointPositions],
    fps: f32,
    n: usize,
) -> Vec<[f32; WINDOW_DIM]> {
    if frames.is_empty() || !fps.is_finite() || fps <= 0.0 {
        return Vec::new();
    }
    let half = ((WINDOW_SECONDS * fps) / 2.0).round().max(1.0) as usize;
    let floor = frames
        .iter()
        .flat_map(|p| FEET.iter().map(move |&j| p[j].y))
        .fold(f32::INFINITY, f32::min);
    let pelvis_mean = frames.iter().map(|p| p[joint::PELVIS].y).sum::<f32>() / frames.len() as f32;
    let keys = key_frames(frames.len(), n);
    let count = keys.len() as f32;
    keys.into_iter()
        .enumerate()
        .map(|(k, centre)| {
            let lo = centre.saturating_sub(half);
            let hi = (centre + half).min(frames.len() - 1);
            let mut w = window(&frames[lo..=hi], &frames[centre], fps, floor);
            // Where the window sits in the motion and how high the pelvis is
            // against the motion's own mean: the windows' embeddings are
            // summed, so this is what keeps the order (kneeling down versus
            // kneeling still).
            w[WINDOW_DIM - 2] = (k as f32 + 0.5) / count - 0.5;
            w[WINDOW_DIM - 1] = frames[centre][joint::PELVIS].y - pelvis_mean;
            w
        })
        .collect()
}

fn window(
    span: &[JointPositions],
    centre: &JointPositions,
    fps: f32,
    floor: f32,
) -> [f32; WINDOW_DIM] {
    let (left, forward) = heading_axes(centre);
    let local = |d: Vec3| Vec3::new(d.dot(left), d.y, d.dot(forward));
    let n = span.len() as f32;
    let mut out = [0.0f32; WINDOW_DIM];
    // Pelvis-relative joints: mean and spread over the window.
    let rel: Vec<[Vec3; 21]> = span
        .iter()
        .map(|p| std::array::from_fn(|j| local(p[j + 1] - p[joint::PELVIS])))
        .collect();
    let mean: [Vec3; 21] = std::array::from_fn(|j| rel.iter().map(|r| r[j]).sum::<Vec3>() / n);
    let mut at = 0;
    for m in &mean {
        out[at..at + 3].copy_from_slice(&m.to_array());
        at += 3;
    }
    for (j, m) in mean.iter().enumerate() {
        let var = rel.iter().map(|r| (r[j] - *m) * (r[j] - *m)).sum::<Vec3>() / n;
        out[at..at + 3].copy_from_slice(&[var.x.sqrt(), var.y.sqrt(), var.z.sqrt()]);
        at += 3;
    }
    // Pelvis-relative joint speeds (m/s), mean over the window.
    let steps = (span.len().saturating_sub(1)).max(1) as f32;
    for j in 0..21 {
        let path: f32 = rel.windows(2).map(|w| (w[1][j] - w[0][j]).length()).sum();
        out[at] = path * fps / steps;
        at += 1;
    }
    // Pelvis-relative joint velocities (m/s) over the window: which way the
    // hands and feet move (a punch goes forward, a wave goes sideways).
    let seconds = steps / fps;
    for (a, b) in rel[0].iter().zip(&rel[rel.len() - 1]) {
        let d = (*b - *a) / seconds;
        out[at..at + 3].copy_from_slice(&d.to_array());
        at += 3;
    }
    // Root velocity in the heading frame, its planar speed and turn rate.
    let (first, last) = (&span[0], &span[span.len() - 1]);
    let v = local(last[joint::PELVIS] - first[joint::PELVIS]) / seconds;
    out[at..at + 3].copy_from_slice(&v.to_array());
    out[at + 3] = v.x.hypot(v.z);
    let mut turn = yaw(last) - yaw(first);
    turn = (turn + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI;
    out[at + 4] = turn / seconds;
    let travel = last[joint::PELVIS] - first[joint::PELVIS];
    let facing = yaw(centre);
    out[at + 5] = travel.x / seconds;
    out[at + 6] = travel.z / seconds;
    out[at + 7] = facing.sin();
    out[at + 8] = facing.cos();
    at += 9;
    for &j in &HEIGHT_JOINTS {
        out[at] = span.iter().map(|p| p[j].y).sum::<f32>() / n - floor;
        at += 1;
    }
    // Foot contacts: the share of frames each foot is down and still.
    for &j in &FEET {
        let down = span
            .windows(2)
            .filter(|w| {
                let d = w[1][j] - w[0][j];
                w[0][j].y - floor < CONTACT_HEIGHT_M && d.x.hypot(d.z) * fps < CONTACT_SPEED_M_S
            })
            .count();
        out[at] = down as f32 / steps;
        at += 1;
    }
    // The last two are the window's place in the motion, set by the caller.
    debug_assert_eq!(at + 2, WINDOW_DIM);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::Motion;

    /// Where the root velocity starts in a window.
    const ROOT: usize = 3 * 21 + 3 * 21 + 21 + 3 * 21;

    #[test]
    fn standing_still_has_no_speed_and_both_feet_down() {
        let m = Motion::standing(40);
        let f = key_window_features(&m.joints(), m.fps, 4);
        assert_eq!(f.len(), 4);
        for w in &f {
            assert!(w.iter().all(|x| x.is_finite()));
            let root = ROOT;
            assert!(
                w[root..root + 5].iter().all(|x| x.abs() < 1e-4),
                "{:?}",
                &w[root..root + 5]
            );
            assert_eq!(&w[WINDOW_DIM - 4..WINDOW_DIM - 2], &[1.0, 1.0]);
        }
        assert!(key_window_features(&[], 30.0, 4).is_empty());
    }

    #[test]
    fn moving_to_the_left_shows_in_the_heading_frame() {
        // The standing body faces +Z, so its left is +X.
        let mut m = Motion::standing(30);
        for (i, r) in m.root.iter_mut().enumerate() {
            r.x += 0.02 * i as f32;
        }
        let f = key_window_features(&m.joints(), m.fps, 2);
        let root = ROOT;
        assert!((f[0][root] - 0.6).abs() < 0.05, "{}", f[0][root]);
        assert!(f[0][root + 2].abs() < 0.05);
        let mirrored = key_window_features(&m.mirrored().joints(), m.fps, 2);
        assert!(
            (mirrored[0][root] + 0.6).abs() < 0.05,
            "{}",
            mirrored[0][root]
        );
    }
}
