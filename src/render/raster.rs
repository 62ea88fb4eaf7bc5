//! Rasterises a skeleton pose to a small RGB image: for image protocols in
//! the terminal and for image encoders scoring key frames.
use super::camera::Camera;
use crate::llm::Prop;
use crate::motion::{JOINTS, JointPositions, skeleton::PARENTS};
use image::{Rgb, RgbImage};

const BACKGROUND: Rgb<u8> = Rgb([0, 0, 0]);
/// Body's left, right and centre line in distinct colours so an image
/// encoder can tell the sides apart.
const LEFT: Rgb<u8> = Rgb([80, 160, 255]);
const RIGHT: Rgb<u8> = Rgb([255, 120, 80]);
const CENTRE: Rgb<u8> = Rgb([235, 235, 235]);
const GROUND: Rgb<u8> = Rgb([60, 60, 60]);

fn colour(joint: usize) -> Rgb<u8> {
    match crate::motion::Skeleton::smpl22().names()[joint] {
        n if n.starts_with("l_") => LEFT,
        n if n.starts_with("r_") => RIGHT,
        _ => CENTRE,
    }
}

/// Draws the bones of `joints` seen through `camera` on a `width x height`
/// image; bone thickness scales with the image so small renders stay legible.
pub fn render_pose(joints: &JointPositions, camera: &Camera, width: u32, height: u32) -> RgbImage {
    let mut img = RgbImage::from_pixel(width.max(1), height.max(1), BACKGROUND);
    let radius = bone_radius(&img);
    // A ground line under the body so height above the floor shows.
    let foot = glam::Vec3::new(joints[0].x, 0.0, joints[0].z);
    let (ga, gb) = (foot - glam::Vec3::X * 0.6, foot + glam::Vec3::X * 0.6);
    if let (Some(a), Some(b)) = (to_pixel(&img, camera, ga), to_pixel(&img, camera, gb)) {
        draw_segment(&mut img, a, b, radius * 0.5, GROUND);
    }
    draw_bones(&mut img, joints, camera, radius, colour);
    img
}

/// Draws a second pose over an image from `render_pose`, thinner and in
/// one colour (the simulated body over the kinematic target).
pub fn overlay_pose(img: &mut RgbImage, joints: &JointPositions, camera: &Camera, c: Rgb<u8>) {
    let radius = bone_radius(img) * 0.6;
    draw_bones(img, joints, camera, radius, |_| c);
}

/// The edges of each prop's box over the image, thin, in `c`.
pub fn overlay_props(img: &mut RgbImage, props: &[Prop], camera: &Camera, c: Rgb<u8>) {
    let radius = bone_radius(img) * 0.3;
    for (a, b) in props.iter().flat_map(crate::render::props::edges) {
        if let (Some(a), Some(b)) = (to_pixel(img, camera, a), to_pixel(img, camera, b)) {
            draw_segment(img, a, b, radius, c);
        }
    }
}

fn bone_radius(img: &RgbImage) -> f32 {
    (img.height() as f32 / 64.0).max(0.5)
}

fn to_pixel(img: &RgbImage, camera: &Camera, p: glam::Vec3) -> Option<(f32, f32)> {
    let (w, h) = (img.width() as f32, img.height() as f32);
    camera
        .project(p)
        .map(|q| (w * 0.5 + q.x * h * 0.5, h * 0.5 - q.y * h * 0.5))
}

fn draw_bones(
    img: &mut RgbImage,
    joints: &JointPositions,
    camera: &Camera,
    radius: f32,
    colour: impl Fn(usize) -> Rgb<u8>,
) {
    for j in 1..JOINTS {
        let Some(parent) = PARENTS[j] else { continue };
        let ends = (
            to_pixel(img, camera, joints[parent]),
            to_pixel(img, camera, joints[j]),
        );
        if let (Some(a), Some(b)) = ends {
            draw_segment(img, a, b, radius, colour(j));
        }
    }
}

/// A thick line: every pixel within `radius` of the segment.
fn draw_segment(img: &mut RgbImage, a: (f32, f32), b: (f32, f32), radius: f32, c: Rgb<u8>) {
    if !(a.0.is_finite() && a.1.is_finite() && b.0.is_finite() && b.1.is_finite()) {
        return;
    }
    let (w, h) = (img.width() as f32, img.height() as f32);
    let x0 = (a.0.min(b.0) - radius).floor().clamp(0.0, w - 1.0) as u32;
    let x1 = (a.0.max(b.0) + radius).ceil().clamp(0.0, w - 1.0) as u32;
    let y0 = (a.1.min(b.1) - radius).floor().clamp(0.0, h - 1.0) as u32;
    let y1 = (a.1.max(b.1) + radius).ceil().clamp(0.0, h - 1.0) as u32;
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = (dx * dx + dy * dy).max(1e-6);
    for y in y0..=y1 {
        for x in x0..=x1 {
            let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
            let t = (((px - a.0) * dx + (py - a.1) * dy) / len2).clamp(0.0, 1.0);
            let (ex, ey) = (a.0 + t * dx - px, a.1 + t * dy - py);
            if ex * ex + ey * ey <= radius * radius {
                img.put_pixel(x, y, c);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::{Motion, joint};

    fn lit(img: &RgbImage) -> usize {
        img.pixels().filter(|p| **p != BACKGROUND).count()
    }

    #[test]
    fn a_standing_body_fills_the_middle_with_head_on_top() {
        let joints = Motion::standing(1).frame_joints(0);
        let cam = Camera::default();
        let img = render_pose(&joints, &cam, 64, 64);
        assert_eq!((img.width(), img.height()), (64, 64));
        let n = lit(&img);
        assert!(n > 60 && n < 64 * 64 / 2, "{n} lit pixels");
        let head = cam.project(joints[joint::HEAD]).expect("visible");
        let pelvis = cam.project(joints[joint::PELVIS]).expect("visible");
        assert!(head.y > pelvis.y);
        // The top rows above the head stay empty.
        assert!((0..64).all(|x| img.get_pixel(x, 0) == &BACKGROUND));
    }

    #[test]
    fn raising_an_arm_changes_the_image() {
        let m = Motion::standing(1);
        let mut raised = m.clone();
        raised.rotations[0][joint::L_SHOULDER] = glam::Quat::from_rotation_z(1.2);
        let cam = Camera::default();
        let a = render_pose(&m.frame_joints(0), &cam, 48, 48);
        let b = render_pose(&raised.frame_joints(0), &cam, 48, 48);
        assert_ne!(a, b);
        let blank = render_pose(&[glam::Vec3::splat(f32::NAN); JOINTS], &cam, 8, 8);
        assert_eq!(lit(&blank), 0);
    }

    #[test]
    fn an_overlaid_pose_is_drawn_in_its_colour() {
        let m = Motion::standing(1);
        let cam = Camera::default();
        let mut img = render_pose(&m.frame_joints(0), &cam, 48, 48);
        let magenta = Rgb([255, 0, 255]);
        assert!(img.pixels().all(|p| *p != magenta));
        let mut leaning = m.clone();
        leaning.rotations[0][joint::PELVIS] = glam::Quat::from_rotation_x(0.5);
        overlay_pose(&mut img, &leaning.frame_joints(0), &cam, magenta);
        assert!(img.pixels().filter(|p| **p == magenta).count() > 20);
    }
}
