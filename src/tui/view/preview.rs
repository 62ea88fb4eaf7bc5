//! The skeleton preview: the chosen motion playing, the highlighted
//! candidate over it in its own colour.

use super::{ViewContext, clock};
use crate::motion::{JointPositions, Motion};
use crate::render::braille::{Palette, SkeletonCanvas, frame_body};
use crate::tui::action::KeyCommand;
use crate::tui::app::{Panel, State};
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui_image::picker::Picker;
use ratatui_image::{Image, Resize};

/// The frame of `motion` at `time` seconds, looping.
fn pose_at(motion: &Motion, time: f32) -> Option<JointPositions> {
    if motion.is_empty() {
        return None;
    }
    let frame = ((time * motion.fps).max(0.0) as usize) % motion.len();
    Some(motion.frame_joints(frame))
}

pub fn draw(ctx: &ViewContext, frame: &mut Frame, area: Rect) {
    let state = ctx.state;
    let preview = &state.preview;
    let pose = preview
        .motion
        .as_ref()
        .and_then(|m| pose_at(m, preview.time));
    let candidate = preview
        .candidate
        .as_ref()
        .and_then(|(_, m)| pose_at(m, preview.time));
    let physics = preview
        .show_physics
        .then(|| simulated_pose(state))
        .flatten();
    let play = if preview.playing { "▶" } else { "⏸" };
    let mut title = match &preview.motion {
        Some(m) => format!(
            "Preview {play} {} / {}",
            clock(preview.time),
            clock(m.duration())
        ),
        None => "Preview".to_string(),
    };
    if (preview.speed - 1.0).abs() > 1e-3 {
        title.push_str(&format!(" ×{}", preview.speed));
    }
    if let Some(((_, _, index), _)) = &preview.candidate {
        title.push_str(&format!(" · candidate {} in colour", index + 1));
    }
    if preview.show_physics {
        title.push_str(match physics {
            Some(_) => " · physics over target",
            None => " · physics: none here",
        });
    }
    let keys = format!(
        " · {} {} orbit · {} {} zoom · {} physics",
        ctx.short_key(KeyCommand::OrbitLeft),
        ctx.short_key(KeyCommand::OrbitRight),
        ctx.short_key(KeyCommand::ZoomIn),
        ctx.short_key(KeyCommand::ZoomOut),
        ctx.short_key(KeyCommand::Physics)
    );
    if title.chars().count() + keys.chars().count() + 4 <= area.width as usize {
        title.push_str(&keys);
    }
    let block = ctx.block(Some(Panel::Preview), title);
    let inner = block.inner(area);
    frame.render_widget(block, area);
    // Before anything is generated, the body stands at rest.
    let rest = (pose.is_none() && candidate.is_none()).then(|| Motion::standing(1).frame_joints(0));
    let theme = ctx.theme;
    let (skeleton, left) = if rest.is_some() {
        (theme.dim, theme.dim)
    } else {
        (theme.skeleton, theme.skeleton_left)
    };
    let props = crate::llm::placed_props(state.segments.iter().map(|r| &r.segment.detail));
    let canvas = SkeletonCanvas {
        pose: pose.as_ref().or(rest.as_ref()),
        candidate: candidate.as_ref(),
        physics: physics.as_ref(),
        props: &props,
        camera: preview.camera,
        zoom: preview.zoom,
        palette: Palette {
            skeleton,
            left,
            candidate: theme.candidate,
            physics: theme.physics,
            shadow: theme.shadow,
            grid: theme.grid,
        },
    };
    match (ctx.picker, pose.as_ref().or(rest.as_ref())) {
        (Some(picker), Some(shown)) => draw_image(picker, frame, inner, shown, &canvas),
        _ => frame.render_widget(canvas, inner),
    }
}

/// The simulated body at the playhead: the kept rollout of the step that
/// made this frame, at the same frame into it. `None` where there is none
/// (an opened session, an unsimulated step, frames after a fall).
fn simulated_pose(state: &State) -> Option<JointPositions> {
    let at = state.step_at(state.playhead_frame()?)?;
    let motion = state.preview.simulated.get(&(at.segment, at.step))?;
    (at.offset < motion.len()).then(|| motion.frame_joints(at.offset))
}

/// The pose rasterised and sent through the terminal's graphics protocol;
/// braille if the image cannot be made.
fn draw_image(
    picker: &Picker,
    frame: &mut Frame,
    area: Rect,
    pose: &JointPositions,
    canvas: &SkeletonCanvas,
) {
    let font = picker.font_size();
    // Capped so encoding stays well inside a frame's time.
    let width = (u32::from(area.width) * u32::from(font.width)).min(640);
    let height = (u32::from(area.height) * u32::from(font.height)).min(480);
    let camera = frame_body(&canvas.camera, pose, canvas.zoom);
    let mut image = crate::render::raster::render_pose(pose, &camera, width, height);
    crate::render::raster::overlay_props(
        &mut image,
        canvas.props,
        &camera,
        rgb(canvas.palette.grid),
    );
    if let Some(physics) = canvas.physics {
        crate::render::raster::overlay_pose(
            &mut image,
            physics,
            &camera,
            rgb(canvas.palette.physics),
        );
    }
    match picker.new_protocol(
        image::DynamicImage::ImageRgb8(image),
        area.into(),
        Resize::Fit(None),
    ) {
        Ok(protocol) => frame.render_widget(Image::new(&protocol), area),
        Err(_) => frame.render_widget(*canvas, area),
    }
}

/// A theme colour as a pixel; named terminal colours map to their usual RGB.
fn rgb(colour: ratatui::style::Color) -> image::Rgb<u8> {
    use ratatui::style::Color;
    let [r, g, b] = match colour {
        Color::Rgb(r, g, b) => [r, g, b],
        Color::Red | Color::LightRed => [255, 80, 80],
        Color::Green | Color::LightGreen => [80, 220, 80],
        Color::Yellow | Color::LightYellow => [240, 220, 60],
        Color::Blue | Color::LightBlue => [90, 140, 255],
        Color::Cyan | Color::LightCyan => [80, 220, 230],
        Color::Black => [0, 0, 0],
        Color::White | Color::Gray | Color::Reset => [235, 235, 235],
        Color::DarkGray => [110, 110, 110],
        // Magenta and the indexed colours: the overlay's usual hue.
        _ => [255, 95, 215],
    };
    image::Rgb([r, g, b])
}
