//! The codebook: k-means centroids of 8-frame windows; encoding by nearest
//! entry, decoding by integrating the root path and blending token joins.

use super::features::{RootRelative, TokenFrame, WINDOW_DIM, read_window, write_window};
use super::foot_lock::{PlantedFeet, lock_feet};
use super::kmeans::{kmeans, nearest};
use super::{CodebookSettings, FRAMES_PER_TOKEN, Token};
use crate::motion::{FOOT_JOINTS, Motion, Pose, Skeleton, TOOL_FPS, global_transforms};
use glam::{Quat, Vec2, Vec3};
use rayon::prelude::*;

/// The largest planar acceleration of the decoded root, m/s^2: about what a
/// sprinter's first strides reach, and what the simulated body (its legs and
/// the assist of at most half its weight) can follow. Tokens cut from a
/// standing clip and from a sprint put 0 and 3.7 m/s back to back: played
/// as decoded, that is 11 g for one frame and the body falls.
const MAX_ROOT_ACCELERATION: f32 = 5.0;
/// The fastest the pelvis height offset between two tokens is blended away,
/// m/s (a brisk stand-up): a crouch followed by a walking token would
/// otherwise rise 0.4 m in the blend's four frames.
const MAX_JOIN_RISE_SPEED: f32 = 1.0;

/// A token's frame stands on the floor when a foot joint is within this of
/// its sole level, m (Phys-Err's contact height): only then can the legs
/// push the pelvis up or down.
const STANCE_HEIGHT: f32 = 0.025;

/// A trained codebook of motion tokens.
#[derive(Debug, Clone, PartialEq)]
pub struct Codebook {
    /// Weighted window vectors, `size * WINDOW_DIM`; encoding searches these.
    centroids: Vec<f32>,
    /// The same entries in token form; decoding plays these.
    clips: Vec<[TokenFrame; FRAMES_PER_TOKEN]>,
    /// Which frames of each entry stand on the floor (a foot joint within
    /// `STANCE_HEIGHT` of its sole level), for the joins' height blend.
    grounded: Vec<[bool; FRAMES_PER_TOKEN]>,
    /// Frames at the start of a token blended from the end of the one before.
    blend_frames: usize,
    /// Whether decoding pins planted feet (see `foot_lock`).
    foot_lock: bool,
}

/// Where decoding stands after the tokens decoded so far: the planar pelvis
/// position and heading the next token starts from, and the last frame, which
/// the next token blends away from. Decoding a continuation from a prefix's
/// end state gives the same frames as decoding prefix and continuation at once.
#[derive(Debug, Clone, PartialEq)]
pub struct DecodeState {
    /// Pelvis position on the floor (x, z), metres.
    pub position: Vec2,
    /// Facing direction as a yaw about +Y, radians (0 faces +Z).
    pub heading: f32,
    last: Option<TokenFrame>,
    /// Which feet are planted, and where, for the foot lock.
    feet: PlantedFeet,
    /// Planar pelvis displacement of the last decoded frame (x, z), metres
    /// per frame in the world frame: the speed the next token's root starts
    /// from.
    velocity: Vec2,
}

impl DecodeState {
    /// Nothing decoded yet: at the origin facing +Z.
    pub fn origin() -> DecodeState {
        DecodeState {
            position: Vec2::ZERO,
            heading: 0.0,
            last: None,
            feet: PlantedFeet::default(),
            velocity: Vec2::ZERO,
        }
    }

    /// The last decoded pose with its pelvis height (the pelvis orientation is
    /// world-space), or `None` before any token.
    pub fn last_pose(&self) -> Option<(Pose, f32)> {
        self.last.map(|f| {
            let mut pose = f.pose;
            pose[0] = Quat::from_rotation_y(self.last_heading()) * pose[0];
            (pose, f.height)
        })
    }

    fn last_heading(&self) -> f32 {
        // The stored heading is the one the next token starts from.
        self.heading - self.last.map_or(0.0, |f| f.yaw_rate)
    }
}

impl Codebook {
    /// Trains on sliding windows of the motions (30 fps). With fewer windows
    /// than `settings.size`, every window becomes an entry; with none, the
    /// codebook holds one entry, standing still.
    pub fn train(motions: &[Motion], settings: &CodebookSettings) -> Codebook {
        Codebook::train_growing(motions, &[], settings)
    }

    /// Trains on `base` as `train` does, then gives the windows of `added`
    /// that those entries reconstruct worse than all but `NOVEL_QUANTILE` of
    /// the base's own windows entries of their own (as many per window as
    /// the base has), appended after the base's. Adding motions this way
    /// keeps every entry the base was trained to, so a new action does not
    /// re-roll how every other action decodes.
    pub fn train_growing(
        base: &[Motion],
        added: &[Motion],
        settings: &CodebookSettings,
    ) -> Codebook {
        let mut points = windows(base, settings.stride);
        if points.is_empty() {
            let standing = RootRelative::new(&Motion::standing(1));
            points = vec![0.0; WINDOW_DIM];
            write_window(&standing.window(0), &mut points);
        }
        let most = Token::MAX as usize + 1;
        let size = settings.size.clamp(1, most);
        let mut centroids = kmeans(
            &points,
            WINDOW_DIM,
            size,
            settings.iterations,
            settings.seed,
        );
        let novel = novel_windows(&points, &centroids, &windows(added, settings.stride));
        let base_entries = centroids.len() / WINDOW_DIM;
        let room = most.saturating_sub(base_entries);
        if !novel.is_empty() && room > 0 {
            let base_windows = points.len() / WINDOW_DIM;
            let wanted = (novel.len() / WINDOW_DIM * base_entries).div_ceil(base_windows);
            centroids.extend(kmeans(
                &novel,
                WINDOW_DIM,
                wanted.clamp(1, room),
                settings.iterations,
                settings.seed,
            ));
        }
        Codebook::from_centroids(centroids, settings.blend_frames)
    }

    /// A codebook from stored centroids (the cache).
    pub(crate) fn from_centroids(centroids: Vec<f32>, blend_frames: usize) -> Codebook {
        let clips: Vec<[TokenFrame; FRAMES_PER_TOKEN]> = centroids
            .chunks_exact(WINDOW_DIM)
            .map(read_window)
            .collect();
        let grounded = clips.iter().map(stands).collect();
        Codebook {
            centroids,
            clips,
            grounded,
            blend_frames: blend_frames.min(FRAMES_PER_TOKEN),
            foot_lock: false,
        }
    }

    /// The same codebook, decoding with planted feet pinned (`on`) or as
    /// the entries play.
    pub fn with_foot_lock(mut self, on: bool) -> Codebook {
        self.foot_lock = on;
        self
    }

    pub(crate) fn centroids(&self) -> &[f32] {
        &self.centroids
    }

    pub(crate) fn blend_frames(&self) -> usize {
        self.blend_frames
    }

    /// Number of entries; tokens are `0..size()`.
    pub fn size(&self) -> usize {
        self.clips.len()
    }

    /// Whether `token` names an entry of this codebook.
    pub fn contains(&self, token: Token) -> bool {
        (token as usize) < self.size()
    }

    /// Motion (30 fps) to tokens: the nearest entry for each run of 8 frames;
    /// a last, shorter run is padded by holding its final pose.
    pub fn encode(&self, motion: &Motion) -> Vec<Token> {
        if motion.is_empty() {
            return Vec::new();
        }
        let relative = RootRelative::new(motion);
        let windows = relative.len().div_ceil(FRAMES_PER_TOKEN);
        (0..windows)
            .into_par_iter()
            .map(|w| {
                let mut v = vec![0.0f32; WINDOW_DIM];
                write_window(&relative.window(w * FRAMES_PER_TOKEN), &mut v);
                nearest(&v, &self.centroids, WINDOW_DIM).0 as Token
            })
            .collect()
    }

    /// Tokens to motion, starting at the origin facing +Z. Tokens not in the
    /// codebook are skipped (check with `contains` first to report them).
    pub fn decode(&self, tokens: &[Token]) -> Motion {
        self.decode_from(&DecodeState::origin(), tokens).0
    }

    /// Tokens to motion continuing from `state`; returns the frames of these
    /// tokens only and the state after them.
    pub fn decode_from(&self, state: &DecodeState, tokens: &[Token]) -> (Motion, DecodeState) {
        let mut out = Motion {
            fps: TOOL_FPS,
            root: Vec::with_capacity(tokens.len() * FRAMES_PER_TOKEN),
            rotations: Vec::with_capacity(tokens.len() * FRAMES_PER_TOKEN),
        };
        let mut state = state.clone();
        let entries = tokens.iter().filter_map(|&t| {
            let t = t as usize;
            self.clips.get(t).zip(self.grounded.get(t))
        });
        for (clip, grounded) in entries {
            self.play(clip, grounded, &mut state, &mut out);
        }
        if self.foot_lock {
            lock_feet(&mut out, &mut state.feet);
        }
        (out, state)
    }

    /// Appends one token's frames. The token is extrapolated one frame back
    /// (to where it would have come from); the offset between that and the
    /// frame decoded last fades out over `blend_frames` (a large height
    /// offset more slowly, and in the air at one rate that lets the token's
    /// arc fall at g). The join so keeps its speed instead of pausing and
    /// does not pop (rotations, height). The root path is integrated
    /// from the token's velocities and turning rates; at a join the
    /// velocity moves from the one decoded last no faster than a body can
    /// change it, so standing into a sprint speeds up over a few tokens
    /// instead of in one frame.
    fn play(
        &self,
        clip: &[TokenFrame; FRAMES_PER_TOKEN],
        grounded: &[bool; FRAMES_PER_TOKEN],
        state: &mut DecodeState,
        out: &mut Motion,
    ) {
        let start_heading = Quat::from_rotation_y(state.heading);
        let max_velocity_change = MAX_ROOT_ACCELERATION / (TOOL_FPS * TOOL_FPS);
        // What the token's root velocity differs by from the one decoded
        // last, shrunk at a body's pace: only the join is ramped, the
        // token's own changes of speed play as captured. The first token of
        // a motion has nothing to continue. (The turning rate is not ramped:
        // upside down in a cartwheel the heading is not a direction the body
        // turns to, and holding its rate back sends the path astray.)
        let mut velocity_offset = match state.last {
            Some(_) => {
                let first = start_heading * Vec3::new(clip[0].velocity.x, 0.0, clip[0].velocity.y);
                state.velocity - Vec2::new(first.x, first.z)
            }
            None => Vec2::ZERO,
        };
        let offset = state.last.map(|last| {
            let pose: Pose = std::array::from_fn(|j| {
                let (q0, q1) = (clip[0].pose[j], clip[1].pose[j]);
                let before = q0 * q1.inverse() * q0;
                let q = last.pose[j] * before.inverse();
                if q.w < 0.0 { -q } else { q }
            });
            let before = 2.0 * clip[0].height - clip[1].height;
            (pose, last.height - before)
        });
        // The share of the offset blended away each frame: over
        // `blend_frames`, the height more slowly when its offset is large;
        // what is left at the token's end is in its last frame, so the next
        // join's offset carries it on.
        let pose_fade = 1.0 / (self.blend_frames + 1) as f32;
        let height_fade = offset.as_ref().map_or(1.0, |(_, height)| {
            pose_fade.min(MAX_JOIN_RISE_SPEED / TOOL_FPS / height.abs().max(1e-6))
        });
        // In the air nothing pushes the pelvis, so there the height offset
        // changes at one rate, which keeps the token's own arc falling at g:
        // it is gone by the frame the token lands on (no faster than on the
        // floor), or held when the token stays in the air and carried on into
        // the next join. Faded over the first frames as on the floor, the
        // offset stopped changing in mid-air and a run's flight hovered.
        let faded = 1.0 / height_fade;
        let mut progress = 0.0f32;
        let mut frame = TokenFrame {
            pose: clip[0].pose,
            height: 0.0,
            velocity: Vec2::ZERO,
            yaw_rate: 0.0,
        };
        for (i, source) in clip.iter().enumerate() {
            frame = *source;
            if let Some((pose_offset, height_offset)) = &offset
                && self.blend_frames > 0
            {
                let w = 1.0 - (i + 1) as f32 * pose_fade;
                if w > 0.0 {
                    for (q, off) in frame.pose.iter_mut().zip(pose_offset) {
                        *q = (Quat::IDENTITY.slerp(*off, w) * *q).normalize();
                    }
                }
                progress += if grounded[i] {
                    1.0
                } else {
                    match (i..FRAMES_PER_TOKEN).find(|&k| grounded[k]) {
                        Some(landing) => {
                            ((faded - progress) / (landing - i + 1) as f32).clamp(0.0, 1.0)
                        }
                        None => 0.0,
                    }
                };
                frame.height += height_offset * (1.0 - progress * height_fade).max(0.0);
            }
            let mut pose = frame.pose;
            pose[0] = Quat::from_rotation_y(state.heading) * pose[0];
            out.root
                .push(Vec3::new(state.position.x, frame.height, state.position.y));
            out.rotations.push(pose);
            let step = start_heading * Vec3::new(frame.velocity.x, 0.0, frame.velocity.y);
            velocity_offset *=
                (1.0 - max_velocity_change / velocity_offset.length().max(1e-9)).max(0.0);
            state.velocity = Vec2::new(step.x, step.z) + velocity_offset;
            state.position += state.velocity;
            state.heading = super::features::wrap_angle(state.heading + frame.yaw_rate);
        }
        state.last = Some(frame);
    }

    /// Mean per-joint position error (metres) of `motion` against its own
    /// encode-decode round trip, both seen from the pelvis with the heading
    /// removed.
    pub fn reconstruction_error(&self, motion: &Motion) -> f32 {
        let decoded = self.decode(&self.encode(motion));
        local_mpjpe(motion, &decoded)
    }
}

/// Which frames of a codebook entry stand on the floor.
fn stands(clip: &[TokenFrame; FRAMES_PER_TOKEN]) -> [bool; FRAMES_PER_TOKEN] {
    let skeleton = Skeleton::smpl22();
    let soles = skeleton.sole_heights();
    std::array::from_fn(|i| {
        let (at, _) =
            global_transforms(skeleton, Vec3::new(0.0, clip[i].height, 0.0), &clip[i].pose);
        FOOT_JOINTS
            .iter()
            .any(|&j| at[j].y - soles[j] < STANCE_HEIGHT)
    })
}

/// The share of the base's own windows an added window must reconstruct
/// worse than to get an entry of its own: the rest play well enough on the
/// entries there are.
const NOVEL_QUANTILE: f32 = 0.95;

/// Weighted window vectors of every `stride`-th 8-frame window of the
/// motions, `count * WINDOW_DIM`.
fn windows(motions: &[Motion], stride: usize) -> Vec<f32> {
    let stride = stride.max(1);
    let starts: Vec<(usize, usize)> = motions
        .iter()
        .enumerate()
        .flat_map(|(m, motion)| {
            let last_start = motion.len().saturating_sub(FRAMES_PER_TOKEN);
            let count = if motion.is_empty() {
                0
            } else {
                last_start / stride + 1
            };
            (0..count).map(move |s| (m, s * stride))
        })
        .collect();
    let relative: Vec<RootRelative> = motions.par_iter().map(RootRelative::new).collect();
    let mut points = vec![0.0f32; starts.len() * WINDOW_DIM];
    points
        .par_chunks_exact_mut(WINDOW_DIM)
        .zip(starts.par_iter())
        .for_each(|(out, &(m, s))| write_window(&relative[m].window(s), out));
    points
}

/// The windows of `added` farther from their nearest centroid than
/// `NOVEL_QUANTILE` of the `base` windows are from theirs.
fn novel_windows(base: &[f32], centroids: &[f32], added: &[f32]) -> Vec<f32> {
    if added.is_empty() {
        return Vec::new();
    }
    let distance = |w: &[f32]| nearest(w, centroids, WINDOW_DIM).1;
    let mut base_distances: Vec<f32> = base.par_chunks_exact(WINDOW_DIM).map(distance).collect();
    base_distances.sort_by(f32::total_cmp);
    let at = ((base_distances.len() as f32 * NOVEL_QUANTILE) as usize)
        .min(base_distances.len().saturating_sub(1));
    let bound = base_distances.get(at).copied().unwrap_or(0.0);
    added
        .par_chunks_exact(WINDOW_DIM)
        .filter(|w| distance(w) > bound)
        .flat_map_iter(|w| w.iter().copied())
        .collect()
}

/// Mean per-joint position error between two motions over their common
/// frames, each frame seen from its own pelvis with the heading removed.
pub fn local_mpjpe(a: &Motion, b: &Motion) -> f32 {
    let skeleton = Skeleton::smpl22();
    let n = a.len().min(b.len());
    if n == 0 {
        return 0.0;
    }
    let local = |m: &Motion, f: usize| {
        let mut pose = m.rotations[f];
        pose[0] = Quat::from_rotation_y(-super::features::heading(pose[0])) * pose[0];
        let height = Vec3::new(0.0, m.root[f].y, 0.0);
        crate::motion::forward_kinematics(skeleton, height, &pose)
    };
    let total: f32 = (0..n)
        .map(|f| {
            let (ja, jb) = (local(a, f), local(b, f));
            ja.iter()
                .zip(jb.iter())
                .map(|(x, y)| (*x - *y).length())
                .sum::<f32>()
        })
        .sum();
    total / (n * crate::motion::JOINTS) as f32
}

/// Largest frame-to-frame joint movement (metres) at token joins and inside
/// tokens of a decoded motion: joins that pop show as the first far above the
/// second.
pub fn join_and_inner_jumps(m: &Motion) -> (f32, f32) {
    let joints = m.joints();
    let (mut join, mut inner) = (0.0f32, 0.0f32);
    for f in 1..joints.len() {
        let jump = joints[f]
            .iter()
            .zip(joints[f - 1].iter())
            .map(|(a, b)| (*a - *b).length())
            .fold(0.0, f32::max);
        if f % FRAMES_PER_TOKEN == 0 {
            join = join.max(jump);
        } else {
            inner = inner.max(jump);
        }
    }
    (join, inner)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tokens::test_motions::training_set;

    fn small_settings() -> CodebookSettings {
        CodebookSettings {
            size: 128,
            ..CodebookSettings::default()
        }
    }

    #[test]
    fn round_trip_keeps_length_and_reconstructs_closely() {
        let set = training_set();
        let book = Codebook::train(&set, &small_settings());
        assert_eq!(book.size(), 128);
        for m in &set {
            let tokens = book.encode(m);
            assert_eq!(tokens.len(), m.len().div_ceil(FRAMES_PER_TOKEN));
            assert!(tokens.iter().all(|&t| book.contains(t)));
            let decoded = book.decode(&tokens);
            assert_eq!(decoded.len(), tokens.len() * FRAMES_PER_TOKEN);
            assert!(decoded.is_finite());
            let e = local_mpjpe(m, &decoded);
            assert!(e < 0.02, "MPJPE {:.1} mm", e * 1000.0);
        }
    }

    #[test]
    fn root_path_is_integrated_from_velocities() {
        let set = training_set();
        let book = Codebook::train(&set, &small_settings());
        let walk = &set[4];
        let decoded = book.decode(&book.encode(walk));
        let travelled = |m: &Motion| (m.root[m.len() - 1] - m.root[0]).length();
        let last = walk.len() - 1;
        let drift = (decoded.root[last] - walk.root[last]) * Vec3::new(1.0, 0.0, 1.0);
        assert!(travelled(&decoded) > 0.8 * travelled(walk));
        assert!(drift.length() < 0.1 * travelled(walk), "drift {drift}");
    }

    #[test]
    fn decoding_in_pieces_equals_decoding_at_once() {
        let set = training_set();
        let book = Codebook::train(&set, &small_settings()).with_foot_lock(true);
        let tokens = book.encode(&set[2]);
        let whole = book.decode(&tokens);
        let (head, state) = book.decode_from(&DecodeState::origin(), &tokens[..5]);
        let (tail, end) = book.decode_from(&state, &tokens[5..]);
        assert_eq!(head.len() + tail.len(), whole.len());
        for (f, (r, q)) in tail.root.iter().zip(&tail.rotations).enumerate() {
            assert!((*r - whole.root[head.len() + f]).length() < 1e-4);
            assert!(q[3].dot(whole.rotations[head.len() + f][3]).abs() > 0.9999);
        }
        let (pose, height) = end.last_pose().expect("decoded something");
        let last = whole.len() - 1;
        assert!((height - whole.root[last].y).abs() < 1e-5);
        assert!(pose[0].dot(whole.rotations[last][0]).abs() > 0.9999);
    }

    #[test]
    fn joins_are_no_rougher_than_the_inside_of_tokens() {
        let set = training_set();
        let book = Codebook::train(&set, &small_settings());
        for m in &set[..9] {
            let decoded = book.decode(&book.encode(m));
            let (join, inner) = join_and_inner_jumps(&decoded);
            assert!(join <= 2.0 * inner, "join {join} vs inner {inner}");
        }
        // Two unrelated tokens back to back still join smoothly.
        let squat = book.encode(&set[9]);
        let walk = book.encode(&set[4]);
        let mixed: Vec<Token> = walk[..6].iter().chain(&squat[4..10]).copied().collect();
        let (join, inner) = join_and_inner_jumps(&book.decode(&mixed));
        assert!(join <= 2.0 * inner, "join {join} vs inner {inner}");
    }

    #[test]
    fn the_root_speeds_up_and_slows_down_across_joins_as_fast_as_a_body_can() {
        use crate::tokens::test_motions::walking;
        let mut set = training_set();
        set.push(walking(120, 1.0, 3.0, 0.0));
        let book = Codebook::train(&set, &small_settings());
        let still = book.encode(&Motion::standing(24));
        let (walk, spin) = (book.encode(&set[4]), book.encode(&set[12]));
        // Standing, walking at 1.2 m/s, standing, turning at 3 rad/s,
        // standing: as the tokens play, each start and stop is one frame.
        let tokens: Vec<Token> = [&still, &walk, &still, &spin, &still]
            .into_iter()
            .flatten()
            .copied()
            .collect();
        let m = book.decode(&tokens);
        let velocity: Vec<Vec2> = m
            .root
            .windows(2)
            .map(|w| Vec2::new(w[1].x - w[0].x, w[1].z - w[0].z) * TOOL_FPS)
            .collect();
        // At each join (a token's first frame); inside a token the speed
        // changes as the token was captured.
        let acceleration = velocity
            .windows(2)
            .enumerate()
            .filter(|(i, _)| (i + 1) % FRAMES_PER_TOKEN == 0)
            .map(|(_, w)| (w[1] - w[0]).length() * TOOL_FPS)
            .fold(0.0, f32::max);
        assert!(
            acceleration <= MAX_ROOT_ACCELERATION * 1.001,
            "{acceleration} m/s^2"
        );
        let top_speed = velocity.iter().map(|v| v.length()).fold(0.0, f32::max);
        assert!(
            top_speed > 1.1,
            "the walk still gets going: {top_speed} m/s"
        );
    }

    #[test]
    fn a_deep_pose_rises_into_the_next_token_no_faster_than_a_stand_up() {
        let set = training_set();
        let book = Codebook::train(&set, &small_settings());
        // Frames 16-23 of the deep squat are its bottom, 0.35 m down.
        let bottom = book.encode(&set[9])[2];
        let still = book.encode(&Motion::standing(8))[0];
        let m = book.decode(&[bottom, still, still, still]);
        let rise = m
            .root
            .windows(2)
            .map(|w| (w[1].y - w[0].y).abs() * TOOL_FPS)
            .fold(0.0, f32::max);
        // The squat's own token still moves a little; blending 0.35 m away
        // over the three blend frames alone would rise at 2.6 m/s.
        assert!(rise <= MAX_JOIN_RISE_SPEED + 0.1, "{rise} m/s");
        let end = m.root[m.len() - 1].y;
        assert!((end - set[11].root[0].y).abs() < 0.01, "stood up: {end}");
    }

    #[test]
    fn a_join_into_a_flight_keeps_the_pelvis_falling_at_g() {
        const G: f32 = 9.81;
        let fall = |i: usize| 0.5 * G * (i as f32 / TOOL_FPS).powi(2);
        let standing = Motion::standing(FRAMES_PER_TOKEN);
        let stand = standing.root[0].y;
        // In the air all through: thrown up at 1 m/s from 15 cm up.
        let mut flight = Motion::standing(FRAMES_PER_TOKEN);
        for (i, root) in flight.root.iter_mut().enumerate() {
            root.y += 0.15 + i as f32 / TOOL_FPS - fall(i);
        }
        // Falling from 14 cm up onto the floor at frame 5, then standing.
        let mut landing = Motion::standing(FRAMES_PER_TOKEN);
        for (i, root) in landing.root.iter_mut().enumerate().take(5) {
            root.y += fall(5) - fall(i);
        }
        let set = [standing.clone(), flight.clone(), landing.clone()];
        let book = Codebook::train(&set, &small_settings());
        let token = |m: &Motion| book.encode(m)[0];
        let accel = |h: &[f32], i: usize| (h[i + 1] - 2.0 * h[i] + h[i - 1]) * TOOL_FPS * TOOL_FPS;
        let start = FRAMES_PER_TOKEN;
        for (into, airborne) in [
            (&flight, start + 1..2 * start - 1),
            (&landing, start + 1..start + 5),
        ] {
            let m = book.decode(&[token(&standing), token(into)]);
            let height: Vec<f32> = m.root.iter().map(|r| r.y).collect();
            // The join blends away from standing, 12-14 cm below the
            // token's arc, and inside the flight the pelvis falls at g.
            assert!((height[start] - into.root[0].y).abs() > 0.1);
            for i in airborne {
                assert!(
                    (accel(&height, i) + G).abs() < 0.5,
                    "frame {i}: {} m/s^2",
                    accel(&height, i)
                );
            }
        }
        // Landing, the offset is gone: the pelvis stands at its height.
        let m = book.decode(&[token(&standing), token(&landing)]);
        for i in start + 5..2 * start {
            assert!(
                (m.root[i].y - stand).abs() < 0.002,
                "frame {i}: {}",
                m.root[i].y
            );
        }
    }

    #[test]
    fn added_motions_get_entries_of_their_own_and_leave_the_base_as_it_was() {
        let set = training_set();
        let (walks, squats) = (&set[..9], &set[9..11]);
        let settings = small_settings();
        let base = Codebook::train(walks, &settings);
        assert_eq!(Codebook::train_growing(walks, &[], &settings), base);

        let grown = Codebook::train_growing(walks, squats, &settings);
        let dim = WINDOW_DIM * base.size();
        assert_eq!(grown.centroids()[..dim], base.centroids()[..dim]);
        assert!(grown.size() > base.size(), "no entry for the squats");
        // The base motions still encode to the tokens they did.
        for walk in walks {
            assert_eq!(grown.encode(walk), base.encode(walk));
        }
        for squat in squats {
            let (before, after) = (
                base.reconstruction_error(squat),
                grown.reconstruction_error(squat),
            );
            assert!(after < 0.5 * before, "squat error {before} -> {after} m");
        }
        // A motion the base already plays well adds next to nothing.
        let again = Codebook::train_growing(walks, &walks[4..5], &settings);
        assert!(again.size() <= base.size() + 1, "{} entries", again.size());
    }

    #[test]
    fn training_is_deterministic_and_degenerate_input_is_handled() {
        let set = training_set();
        let a = Codebook::train(&set, &small_settings());
        let b = Codebook::train(&set, &small_settings());
        assert_eq!(a, b);
        let empty = Codebook::train(&[], &small_settings());
        assert_eq!(empty.size(), 1);
        assert!(empty.encode(&Motion::standing(0)).is_empty());
        assert_eq!(empty.decode(&[0, 0]).len(), 16);
        assert!(empty.decode(&[7]).is_empty(), "unknown tokens are skipped");
        assert!(!empty.contains(1));
        let tiny = Codebook::train(&[Motion::standing(3)], &small_settings());
        assert_eq!(tiny.size(), 1);
        assert_eq!(tiny.encode(&Motion::standing(9)), vec![0, 0]);
    }
}
