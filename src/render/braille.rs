//! The skeleton on a character grid: bones as braille lines on a ratatui
//! `Canvas`, with a ground grid and the body's shadow, through the orbit
//! camera. Works in any terminal, over ssh and inside tmux.

use crate::llm::Prop;
use crate::motion::{JOINTS, JointPositions, joint, skeleton::PARENTS};
use crate::render::camera::Camera;
use glam::Vec3;
use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Color;
use ratatui::symbols::Marker;
use ratatui::widgets::Widget;
use ratatui::widgets::canvas::{Canvas, Circle, Context, Line, Points};

/// The colours of the preview.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Palette {
    /// The body's centre line and right limbs.
    pub skeleton: Color,
    /// The body's left limbs, so the sides can be told apart.
    pub left: Color,
    pub candidate: Color,
    /// The simulated body over the kinematic target.
    pub physics: Color,
    pub shadow: Color,
    pub grid: Color,
}

/// Ground dots: half-size of the patch and spacing, metres.
const GRID_HALF: f32 = 3.0;
const GRID_STEP: f32 = 1.0;
/// Head circle radius, metres.
const HEAD_RADIUS: f32 = 0.1;
/// Share of the view's height a standing body spans at the default zoom.
const FILL: f32 = 0.8;
/// Height of the framed box for a body shorter than this, metres (so a
/// crouch does not zoom in).
const MIN_FRAMED_HEIGHT: f32 = 1.7;

/// One frame of the preview: the chosen pose, the highlighted candidate's
/// and the simulated body's poses drawn over it in their own colours.
#[derive(Debug, Clone, Copy)]
pub struct SkeletonCanvas<'a> {
    pub pose: Option<&'a JointPositions>,
    pub candidate: Option<&'a JointPositions>,
    pub physics: Option<&'a JointPositions>,
    /// The seats and boxes the motion uses, drawn in the grid's colour.
    pub props: &'a [Prop],
    /// Direction and lens; where it stands comes from the pose and `zoom`.
    pub camera: Camera,
    /// 1 frames a standing body at `FILL` of the height; 2 is twice as far.
    pub zoom: f32,
    pub palette: Palette,
}

impl SkeletonCanvas<'_> {
    /// The camera following the root of whichever pose is shown (the
    /// ground slides under the body) and far enough back for the body to
    /// fill most of the height.
    pub fn framed_camera(&self) -> Camera {
        match self.pose.or(self.candidate).or(self.physics) {
            Some(p) => frame_body(&self.camera, p, self.zoom),
            None => self.camera,
        }
    }
}

/// `camera` aimed at `pose`: centred on its root over the ground, backed off
/// so its height (floor to head) fills `FILL` of the view, times `zoom`.
pub fn frame_body(camera: &Camera, pose: &JointPositions, zoom: f32) -> Camera {
    let pelvis = pose[joint::PELVIS];
    let top = pose.iter().map(|j| j.y).fold(0.0f32, f32::max) + HEAD_RADIUS;
    let height = top.max(MIN_FRAMED_HEIGHT);
    let mut framed = *camera;
    framed.target = Vec3::new(pelvis.x, height * 0.5, pelvis.z);
    let fit = 0.5 * height / FILL / (camera.fov * 0.5).tan();
    framed.distance = fit * zoom;
    framed
}

impl Widget for SkeletonCanvas<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        if area.width == 0 || area.height == 0 {
            return;
        }
        // A cell is about twice as tall as wide; the camera's x spans the
        // view's aspect ratio.
        let aspect = f64::from(area.width) / (2.0 * f64::from(area.height));
        let camera = self.framed_camera();
        Canvas::default()
            .marker(Marker::Braille)
            .x_bounds([-aspect, aspect])
            .y_bounds([-1.0, 1.0])
            .paint(|ctx| {
                draw_grid(ctx, &camera, self.palette.grid);
                for prop in self.props {
                    for (a, b) in crate::render::props::edges(prop) {
                        segment(ctx, &camera, a, b, self.palette.grid);
                    }
                }
                ctx.layer();
                if let Some(pose) = self.pose.or(self.candidate) {
                    draw_bones(ctx, &camera, &shadow_of(pose), |_| self.palette.shadow);
                }
                ctx.layer();
                if let Some(pose) = self.pose {
                    draw_body(ctx, &camera, pose, |j| {
                        if is_left(j) {
                            self.palette.left
                        } else {
                            self.palette.skeleton
                        }
                    });
                }
                if let Some(candidate) = self.candidate {
                    ctx.layer();
                    draw_body(ctx, &camera, candidate, |_| self.palette.candidate);
                }
                if let Some(physics) = self.physics {
                    ctx.layer();
                    draw_body(ctx, &camera, physics, |_| self.palette.physics);
                }
            })
            .render(area, buf);
    }
}

/// Joints of the body's left side (their bones are drawn in `left`).
fn is_left(j: usize) -> bool {
    matches!(
        j,
        joint::L_HIP
            | joint::L_KNEE
            | joint::L_ANKLE
            | joint::L_FOOT
            | joint::L_COLLAR
            | joint::L_SHOULDER
            | joint::L_ELBOW
            | joint::L_WRIST
    )
}

/// The pose flattened onto the ground (light from straight above).
fn shadow_of(pose: &JointPositions) -> JointPositions {
    let mut flat = *pose;
    for p in flat.iter_mut() {
        p.y = 0.0;
    }
    flat
}

fn segment(ctx: &mut Context, camera: &Camera, a: Vec3, b: Vec3, color: Color) {
    if let (Some(pa), Some(pb)) = (camera.project(a), camera.project(b)) {
        ctx.draw(&Line::new(
            f64::from(pa.x),
            f64::from(pa.y),
            f64::from(pb.x),
            f64::from(pb.y),
            color,
        ));
    }
}

fn draw_grid(ctx: &mut Context, camera: &Camera, color: Color) {
    // Single dots where the metre lines cross, fixed to the world and
    // snapped around the camera's target: walking shows as the floor
    // sliding by, and the floor never outweighs the body.
    let cx = (camera.target.x / GRID_STEP).round() * GRID_STEP;
    let cz = (camera.target.z / GRID_STEP).round() * GRID_STEP;
    let n = (GRID_HALF / GRID_STEP).round() as i32;
    let mut coords = Vec::with_capacity(((2 * n + 1) * (2 * n + 1)) as usize);
    for i in -n..=n {
        for k in -n..=n {
            let p = Vec3::new(cx + i as f32 * GRID_STEP, 0.0, cz + k as f32 * GRID_STEP);
            if let Some(q) = camera.project(p) {
                coords.push((f64::from(q.x), f64::from(q.y)));
            }
        }
    }
    ctx.draw(&Points {
        coords: &coords,
        color,
    });
}

fn draw_bones(
    ctx: &mut Context,
    camera: &Camera,
    pose: &JointPositions,
    colour: impl Fn(usize) -> Color,
) {
    for j in 1..JOINTS {
        if let Some(parent) = PARENTS[j] {
            segment(ctx, camera, pose[parent], pose[j], colour(j));
        }
    }
}

fn draw_body(
    ctx: &mut Context,
    camera: &Camera,
    pose: &JointPositions,
    colour: impl Fn(usize) -> Color,
) {
    draw_bones(ctx, camera, pose, &colour);
    let head = pose[joint::HEAD];
    if let Some(p) = camera.project(head) {
        let radius = HEAD_RADIUS / (p.depth * (camera.fov * 0.5).tan());
        ctx.draw(&Circle::new(
            f64::from(p.x),
            f64::from(p.y),
            f64::from(radius),
            colour(joint::HEAD),
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::Motion;

    const PALETTE: Palette = Palette {
        skeleton: Color::White,
        left: Color::Cyan,
        candidate: Color::Red,
        physics: Color::Magenta,
        shadow: Color::DarkGray,
        grid: Color::Blue,
    };

    fn cells_with(buf: &Buffer, color: Color) -> Vec<(u16, u16)> {
        let area = buf.area;
        let mut out = Vec::new();
        for y in area.top()..area.bottom() {
            for x in area.left()..area.right() {
                let cell = &buf[(x, y)];
                if cell.fg == color && cell.symbol() != " " {
                    out.push((x, y));
                }
            }
        }
        out
    }

    fn draw(canvas: SkeletonCanvas, w: u16, h: u16) -> Buffer {
        let area = Rect::new(0, 0, w, h);
        let mut buf = Buffer::empty(area);
        canvas.render(area, &mut buf);
        buf
    }

    #[test]
    fn standing_body_is_drawn_upright_above_its_shadow_and_the_grid() {
        let pose = Motion::standing(1).frame_joints(0);
        let buf = draw(
            SkeletonCanvas {
                pose: Some(&pose),
                candidate: None,
                physics: None,
                props: &[],
                zoom: 1.0,
                camera: Camera::default(),
                palette: PALETTE,
            },
            60,
            30,
        );
        let body = cells_with(&buf, Color::White);
        let shadow = cells_with(&buf, Color::DarkGray);
        let grid = cells_with(&buf, Color::Blue);
        let left = cells_with(&buf, Color::Cyan);
        assert!(body.len() > 20, "body drawn: {}", body.len());
        assert!(left.len() > 5, "left limbs in their colour: {}", left.len());
        assert!(!shadow.is_empty() && grid.len() > 5);
        assert!(
            grid.len() < body.len() + left.len(),
            "the ground is sparse: {} cells against the body's {}",
            grid.len(),
            body.len() + left.len()
        );
        let top = body.iter().chain(&left).map(|c| c.1).min().unwrap_or(0);
        let bottom = body.iter().chain(&left).map(|c| c.1).max().unwrap_or(0);
        assert!(
            bottom - top >= 18,
            "a standing body spans most of the 30 rows: {top}..{bottom}"
        );
        let shadow_top = shadow.iter().map(|c| c.1).min().unwrap_or(0);
        assert!(shadow_top > top + 10, "the shadow lies at the feet");
    }

    #[test]
    fn the_candidate_is_drawn_in_its_own_colour_and_orbiting_moves_the_view() {
        let pose = Motion::standing(1).frame_joints(0);
        let mut lifted = pose;
        lifted[joint::R_WRIST].y += 0.6;
        lifted[joint::R_ELBOW].y += 0.3;
        let camera = Camera::default();
        let front = draw(
            SkeletonCanvas {
                pose: Some(&pose),
                candidate: Some(&lifted),
                physics: None,
                props: &[],
                zoom: 1.0,
                camera,
                palette: PALETTE,
            },
            60,
            30,
        );
        assert!(!cells_with(&front, Color::Red).is_empty());
        let mut side = camera;
        side.orbit(std::f32::consts::FRAC_PI_2);
        let turned = draw(
            SkeletonCanvas {
                pose: Some(&pose),
                candidate: None,
                physics: None,
                props: &[],
                zoom: 1.0,
                camera: side,
                palette: PALETTE,
            },
            60,
            30,
        );
        assert_ne!(
            cells_with(&front, Color::White),
            cells_with(&turned, Color::White)
        );
    }

    #[test]
    fn empty_and_zero_areas_draw_only_the_grid() {
        let buf = draw(
            SkeletonCanvas {
                pose: None,
                candidate: None,
                physics: None,
                props: &[],
                zoom: 1.0,
                camera: Camera::default(),
                palette: PALETTE,
            },
            40,
            20,
        );
        assert!(cells_with(&buf, Color::White).is_empty());
        assert!(!cells_with(&buf, Color::Blue).is_empty());
        let mut tiny = Buffer::empty(Rect::new(0, 0, 0, 0));
        SkeletonCanvas {
            pose: None,
            candidate: None,
            physics: None,
            props: &[],
            zoom: 1.0,
            camera: Camera::default(),
            palette: PALETTE,
        }
        .render(Rect::new(0, 0, 0, 0), &mut tiny);
    }

    #[test]
    fn a_seat_is_drawn_beside_the_body_in_the_grid_colour() {
        let pose = Motion::standing(1).frame_joints(0);
        let seat = Prop {
            kind: crate::llm::PropKind::Seat,
            position: [0.0, 0.22, -0.45],
            size: [0.36, 0.44, 0.36],
        };
        let canvas = |props| SkeletonCanvas {
            pose: Some(&pose),
            candidate: None,
            physics: None,
            props,
            zoom: 1.0,
            camera: Camera::default(),
            palette: PALETTE,
        };
        let bare = cells_with(&draw(canvas(&[]), 60, 30), Color::Blue).len();
        let with = cells_with(
            &draw(canvas(std::slice::from_ref(&seat)), 60, 30),
            Color::Blue,
        )
        .len();
        assert!(
            with > bare + 10,
            "{with} grid cells with the seat, {bare} without"
        );
    }
}
