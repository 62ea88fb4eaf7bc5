//! Kinematic physics metrics after PhysDiff (Yuan et al.), on joint positions.
//!
//! The floor is the plane y = 0, raised to the top of any prop (a box, a seat)
//! over the prop's footprint, and a joint "rests" at the height it has above
//! the floor in the standing rest pose (its sole height: 0 for the toe joints,
//! about 6 cm for the ankles). All three metrics are in millimetres, averaged
//! over frames, and ignore errors under `TOLERANCE_M` (5 mm):
//!
//! - **Penetrate**: how far the lowest joint, relative to its sole height, is
//!   below the floor, or a joint inside a prop's side from that side, if
//!   deeper.
//! - **Float**: how far the lowest joint, relative to its sole height, is
//!   above the floor in frames where nothing rests on the floor *and* the body
//!   is not in free fall. A foot joint rests within `CONTACT_M` of its sole
//!   height; any other joint within `CONTACT_M` of its `RESTING_HEIGHT`, the
//!   flesh between it and a floor that part lies on, so a body on its back,
//!   its seat, its knees or its hands with its feet in the air is carried,
//!   not floating (PhysDiff measures the body's surface, not its joints). A
//!   ballistic jump is airborne, not floating: a frame counts as free fall
//!   when the pelvis accelerates downward within `FREE_FALL_SLACK` of g, so
//!   only hovering (or rising without push-off) is charged.
//! - **Skate**: horizontal travel of a foot joint that is in contact in two
//!   consecutive frames, per 1/30 s (so clips at 120 fps measure like 30 fps).
//!   A foot joint is in contact when it is within `CONTACT_M` of its sole height.
//!
//! Phys-Err is their sum. Beside them, the **skate ratio** (GMD, OmniControl):
//! the share of frame pairs in which a foot joint within `SKATE_RATIO_HEIGHT_M`
//! of its sole level travels more than `SKATE_RATIO_STEP_M` over the floor per
//! 1/30 s.

use crate::llm::Prop;
use crate::motion::{FOOT_JOINTS, JOINTS, JointPositions, Skeleton};
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// Errors below this are measurement noise, not physics (PhysDiff's 5 mm).
pub const TOLERANCE_M: f32 = 0.005;
/// A foot joint within this height of its sole level touches the floor.
pub const CONTACT_M: f32 = 0.025;
/// Downward pelvis acceleration within this of g counts as free fall, m/s^2.
pub const FREE_FALL_SLACK: f32 = 3.0;
/// A foot joint this close to its sole level counts for the skate ratio.
pub const SKATE_RATIO_HEIGHT_M: f32 = 0.05;
/// Horizontal travel per 1/30 s above which such a foot skates.
pub const SKATE_RATIO_STEP_M: f32 = 0.025;
const GRAVITY: f32 = 9.81;

/// How high each joint's centre lies above a floor that its part of the body
/// rests on, m: about the half-thickness of an adult's body there (the
/// physics body's capsules, a little more for flesh). The feet rest on their
/// soles, measured from the rest pose instead (0 here).
const RESTING_HEIGHT: [f32; JOINTS] = [
    0.10, // pelvis
    0.08, 0.08, // hips
    0.10, // spine1
    0.05, 0.05, // knees
    0.10, // spine2
    0.0, 0.0,  // ankles
    0.10, // spine3
    0.0, 0.0,  // toes
    0.06, // neck
    0.07, 0.07, // collars
    0.10, // head
    0.05, 0.05, // shoulders
    0.04, 0.04, // elbows
    0.03, 0.03, // wrists
];

/// PhysDiff's kinematic metrics, millimetres.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct KinematicMetrics {
    pub penetrate: f32,
    pub float: f32,
    pub skate: f32,
    /// Phys-Err: the sum of the three.
    pub total: f32,
}

impl std::fmt::Display for KinematicMetrics {
    /// "Phys-Err 2.4 mm (penetrate 0.1, float 0.3, skate 2.0)".
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Phys-Err {:.1} mm (penetrate {:.1}, float {:.1}, skate {:.1})",
            self.total, self.penetrate, self.float, self.skate
        )
    }
}

/// Measures joint positions sampled at `fps` over the bare floor.
pub fn kinematic_metrics(frames: &[JointPositions], fps: f32) -> KinematicMetrics {
    kinematic_metrics_on(frames, fps, &[])
}

/// What a point meets: the top of the highest of `props` it stands on or
/// would be pushed up out of, else the floor; and how deep it is inside the
/// side of a prop it would leave sideways sooner than upwards, m. A toe that
/// touches a box's side at floor level is beside the box, not 26 cm under
/// its top.
fn ground_under(at: Vec3, props: &[Prop]) -> (f32, f32) {
    let mut ground = 0.0_f32;
    let mut side = 0.0_f32;
    for p in props {
        let (centre, half) = (Vec3::from_array(p.position), Vec3::from_array(p.size) * 0.5);
        let inside = (half.x - (at.x - centre.x).abs()).min(half.z - (at.z - centre.z).abs());
        if inside < 0.0 {
            continue;
        }
        let top = centre.y + half.y;
        if top - at.y <= inside {
            ground = ground.max(top);
        } else {
            side = side.max(inside);
        }
    }
    (ground, side)
}

/// Measures joint positions sampled at `fps` in a world with `props` on the
/// floor: a foot standing on a box stands, it does not float.
pub fn kinematic_metrics_on(
    frames: &[JointPositions],
    fps: f32,
    props: &[Prop],
) -> KinematicMetrics {
    if frames.is_empty() || !fps.is_finite() || fps <= 0.0 {
        return KinematicMetrics::default();
    }
    let soles = Skeleton::smpl22().sole_heights();
    let height = |f: &JointPositions, j: usize| f[j].y - ground_under(f[j], props).0;
    // How deep the deepest joint is in a prop's side.
    let in_side = |f: &JointPositions| {
        (0..JOINTS)
            .map(|j| ground_under(f[j], props).1)
            .fold(0.0, f32::max)
    };
    // Height of a foot joint above its own resting level.
    let clearance = |f: &JointPositions, j: usize| height(f, j) - soles[j];
    let lowest = |f: &JointPositions| {
        FOOT_JOINTS
            .iter()
            .map(|&j| clearance(f, j))
            .chain((0..JOINTS).map(|j| height(f, j)))
            .fold(f32::INFINITY, f32::min)
    };
    let in_contact = |f: &JointPositions, j: usize| clearance(f, j) < CONTACT_M;
    let resting = |f: &JointPositions| {
        (0..JOINTS).any(|j| {
            if FOOT_JOINTS.contains(&j) {
                in_contact(f, j)
            } else {
                height(f, j) < RESTING_HEIGHT[j] + CONTACT_M
            }
        })
    };

    let n = frames.len();
    let mut penetrate = 0.0;
    let mut float = 0.0;
    for (i, f) in frames.iter().enumerate() {
        let low = lowest(f);
        penetrate += ((-low).max(in_side(f)) - TOLERANCE_M).max(0.0);
        if !resting(f) && !in_free_fall(frames, i, fps) {
            float += (low - TOLERANCE_M).max(0.0);
        }
    }

    let mut skate = 0.0;
    if n > 1 {
        let per_30fps = fps / 30.0;
        for w in frames.windows(2) {
            let worst = FOOT_JOINTS
                .iter()
                .filter(|&&j| in_contact(&w[0], j) && in_contact(&w[1], j))
                .map(|&j| {
                    let d = w[1][j] - w[0][j];
                    (d.x.hypot(d.z) * per_30fps - TOLERANCE_M).max(0.0)
                })
                .fold(0.0, f32::max);
            skate += worst;
        }
        skate /= (n - 1) as f32;
    }

    let to_mm = 1000.0 / n as f32;
    let penetrate = penetrate * to_mm;
    let float = float * to_mm;
    let skate = skate * 1000.0;
    KinematicMetrics {
        penetrate,
        float,
        skate,
        total: penetrate + float + skate,
    }
}

/// The skate ratio of joint positions sampled at `fps`, in [0, 1].
pub fn skate_ratio(frames: &[JointPositions], fps: f32) -> f32 {
    if frames.len() < 2 || !fps.is_finite() || fps <= 0.0 {
        return 0.0;
    }
    let soles = Skeleton::smpl22().sole_heights();
    let per_30fps = fps / 30.0;
    let skating = frames
        .windows(2)
        .filter(|w| {
            FOOT_JOINTS.iter().any(|&j| {
                let low = (w[0][j].y - soles[j]).max(w[1][j].y - soles[j]);
                let d = w[1][j] - w[0][j];
                low < SKATE_RATIO_HEIGHT_M && d.x.hypot(d.z) * per_30fps > SKATE_RATIO_STEP_M
            })
        })
        .count();
    skating as f32 / (frames.len() - 1) as f32
}

/// Whether the pelvis accelerates downward at about g around frame `i`.
fn in_free_fall(frames: &[JointPositions], i: usize, fps: f32) -> bool {
    if i == 0 || i + 1 >= frames.len() {
        return false;
    }
    let y = |k: usize| frames[k][0].y;
    let accel = (y(i + 1) - 2.0 * y(i) + y(i - 1)) * fps * fps;
    (accel + GRAVITY).abs() < FREE_FALL_SLACK
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::{Motion, joint};
    use glam::Vec3;

    fn shifted(m: &Motion, f: impl Fn(usize) -> Vec3) -> Motion {
        let mut out = m.clone();
        for (i, r) in out.root.iter_mut().enumerate() {
            *r += f(i);
        }
        out
    }

    #[test]
    fn standing_still_is_clean() {
        let m = Motion::standing(60);
        let k = kinematic_metrics(&m.joints(), 30.0);
        assert!(k.total < 1e-3, "{k:?}");
    }

    #[test]
    fn sinking_floating_and_sliding_are_charged() {
        let m = Motion::standing(60);
        let sunk = kinematic_metrics(&shifted(&m, |_| Vec3::new(0.0, -0.1, 0.0)).joints(), 30.0);
        assert!((sunk.penetrate - 95.0).abs() < 1.0, "{sunk:?}");
        let up = kinematic_metrics(&shifted(&m, |_| Vec3::new(0.0, 0.2, 0.0)).joints(), 30.0);
        assert!((up.float - 195.0).abs() < 1.0, "{up:?}");
        let slide = shifted(&m, |i| Vec3::new(0.0, 0.0, i as f32 / 30.0));
        let s = kinematic_metrics(&slide.joints(), 30.0);
        assert!((s.skate - (1000.0 / 30.0 - 5.0)).abs() < 0.5, "{s:?}");
    }

    #[test]
    fn skate_ratio_counts_frames_where_a_low_foot_slides() {
        let m = Motion::standing(61);
        assert_eq!(skate_ratio(&m.joints(), 30.0), 0.0);
        // Sliding 3 cm a frame for the first half, standing still after.
        let half = shifted(&m, |i| Vec3::new(0.03 * i.min(30) as f32, 0.0, 0.0));
        assert!((skate_ratio(&half.joints(), 30.0) - 0.5).abs() < 1e-6);
        // The same slide 10 cm up is flying, not skating.
        let high = shifted(&half, |_| Vec3::new(0.0, 0.1, 0.0));
        assert_eq!(skate_ratio(&high.joints(), 30.0), 0.0);
        // 2 cm a frame is under the threshold; at 120 fps 3 cm per 1/30 s is over.
        let slow = shifted(&m, |i| Vec3::new(0.02 * i as f32, 0.0, 0.0));
        assert_eq!(skate_ratio(&slow.joints(), 30.0), 0.0);
        let fine = Motion::standing(121);
        let fine = shifted(&fine, |i| Vec3::new(0.03 * i as f32 / 4.0, 0.0, 0.0));
        assert!((skate_ratio(&fine.joints(), 120.0) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn a_body_lying_on_its_back_with_its_feet_up_rests_on_the_floor() {
        // Lying flat with the trunk's joints at its half-thickness and the
        // legs raised: carried by its back, not floating.
        let lying: JointPositions = std::array::from_fn(|j| {
            let up = if FOOT_JOINTS.contains(&j) { 0.3 } else { 0.0 };
            Vec3::new(0.0, RESTING_HEIGHT[j].max(0.05) + up, j as f32 * 0.08)
        });
        let frames = vec![lying; 30];
        let k = kinematic_metrics(&frames, 30.0);
        assert!(k.total < 1e-3, "{k:?}");
        // The same body 20 cm higher floats by its lowest joint (the knees
        // and arms, 25 cm up).
        let raised: Vec<JointPositions> = frames
            .iter()
            .map(|f| f.map(|p| p + Vec3::new(0.0, 0.2, 0.0)))
            .collect();
        let k = kinematic_metrics(&raised, 30.0);
        assert!((k.float - 245.0).abs() < 1.0, "{k:?}");
    }

    #[test]
    fn a_ballistic_flight_is_not_floating() {
        let m = Motion::standing(31);
        // Take off at 1.5 m/s and land 0.306 s later, like a jump in place.
        let v0 = 1.5;
        let flight = shifted(&m, |i| {
            let t = i as f32 / 30.0;
            Vec3::new(0.0, (v0 * t - 0.5 * GRAVITY * t * t).max(0.0), 0.0)
        });
        let k = kinematic_metrics(&flight.joints(), 30.0);
        assert!(k.float < 5.0, "{k:?}");
        assert!(flight.frame_joints(5)[joint::L_FOOT].y > 0.05);
    }

    #[test]
    fn skate_is_measured_per_thirtieth_of_a_second() {
        let slow = Motion::standing(121);
        let slide = shifted(&slow, |i| Vec3::new(0.0, 0.0, i as f32 / 120.0));
        let at_120 = kinematic_metrics(&slide.joints(), 120.0);
        assert!(
            (at_120.skate - (1000.0 / 30.0 - 5.0)).abs() < 0.5,
            "{at_120:?}"
        );
    }

    #[test]
    fn a_box_charges_what_sinks_into_its_top_or_its_side() {
        use crate::llm::{Prop, PropKind};
        let m = Motion::standing(30);
        let toe_z = m.frame_joints(0)[joint::L_FOOT].z;
        // A box 26 cm high whose near side is 1 cm behind the toes.
        let beside = Prop {
            kind: PropKind::Box,
            position: [0.0, 0.13, toe_z - 0.01 + 0.5],
            size: [1.0, 0.26, 1.0],
        };
        let k = kinematic_metrics_on(&m.joints(), 30.0, std::slice::from_ref(&beside));
        assert!((k.penetrate - 5.0).abs() < 0.5, "{k:?}");
        // Standing on a box under the whole body, and 10 cm into it.
        let under = Prop {
            position: [0.0, 0.13, 0.0],
            ..beside
        };
        let on = shifted(&m, |_| Vec3::new(0.0, 0.26, 0.0));
        let k = kinematic_metrics_on(&on.joints(), 30.0, std::slice::from_ref(&under));
        assert!(k.total < 1e-3, "{k:?}");
        let sunk = shifted(&m, |_| Vec3::new(0.0, 0.16, 0.0));
        let k = kinematic_metrics_on(&sunk.joints(), 30.0, &[under]);
        assert!((k.penetrate - 95.0).abs() < 1.0, "{k:?}");
    }
}
