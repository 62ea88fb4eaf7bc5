//! The motion on a time line: segment boundaries, generated frames, falls
//! (✗) and re-triggered steps (↻), the playhead.

use super::{ViewContext, clock};
use crate::motion::TOOL_FPS;
use crate::tokens::FRAMES_PER_TOKEN;
use crate::tui::app::SegmentLook;
use crate::tui::view::segments::look_colour;
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::Style;
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

pub fn draw(ctx: &ViewContext, frame: &mut Frame, area: Rect) {
    let state = ctx.state;
    let planned: usize = state.segments.iter().map(|r| r.segment.frames.max(1)).sum();
    let generated: usize = state
        .segments
        .iter()
        .map(|r| (r.segment.token_count() * FRAMES_PER_TOKEN).min(r.segment.frames))
        .sum();
    let title = format!(
        "Timeline · {} generated of {} planned",
        clock(generated as f32 / TOOL_FPS),
        clock(planned as f32 / TOOL_FPS)
    );
    let block = ctx.block(None, title);
    let inner = block.inner(area);
    frame.render_widget(block, area);
    let width = inner.width as usize;
    if planned == 0 || width == 0 {
        frame.render_widget(
            Paragraph::new(Line::styled(
                "No motion yet",
                Style::new().fg(ctx.theme.dim),
            )),
            inner,
        );
        return;
    }
    // Each segment gets columns in proportion to its planned frames; within
    // it, the generated share is solid and the rest dotted.
    let mut labels = String::new();
    let mut bar: Vec<(char, ratatui::style::Color)> = Vec::with_capacity(width);
    let mut start_frame = 0usize;
    for (i, row) in state.segments.iter().enumerate() {
        let s = &row.segment;
        let frames = s.frames.max(1);
        let end_frame = start_frame + frames;
        let cols = (end_frame * width)
            .div_ceil(planned)
            .min(width)
            .saturating_sub(bar.len());
        start_frame = end_frame;
        if cols == 0 {
            continue;
        }
        let done = ((s.token_count() * FRAMES_PER_TOKEN).min(frames) * cols).div_ceil(frames);
        let look = row.look();
        let colour = look_colour(ctx, look);
        let fill = if look == SegmentLook::Accepted {
            '█'
        } else {
            '▆'
        };
        let first_col = bar.len();
        for c in 0..cols {
            let glyph = match c {
                0 => '│',
                c if c < done => fill,
                _ => '·',
            };
            bar.push((glyph, colour));
        }
        // Steps the simulated body fell in, and steps that were re-triggered,
        // marked where they start (a fall outranks a re-trigger).
        let mut at = 0;
        for step in &s.steps {
            let mark = if step.fell {
                Some(('✗', ctx.theme.poor))
            } else if step.retriggers > 0 {
                Some(('↻', ctx.theme.flagged))
            } else {
                None
            };
            if let Some(mark) = mark {
                let col = first_col + (at.min(frames) * cols / frames).min(cols - 1);
                if bar[col].0 != '✗' {
                    bar[col] = mark;
                }
            }
            at += step.tokens.len() * FRAMES_PER_TOKEN;
        }
        let label = format!("{} {}", i + 1, s.text);
        labels.push_str(&super::fit(&format!("{label:<cols$}"), cols));
    }
    // The playhead: a frame of the chosen motion, on the planned scale.
    if let Some(m) = &state.preview.motion
        && !m.is_empty()
        && !bar.is_empty()
    {
        let frame_at = ((state.preview.time * m.fps) as usize) % m.len();
        let col = (frame_at * width / planned).min(bar.len() - 1);
        bar[col] = ('┃', ctx.theme.playhead);
    }
    let bar: Vec<Span> = bar
        .into_iter()
        .map(|(c, colour)| Span::styled(c.to_string(), Style::new().fg(colour)))
        .collect();
    let lines = vec![
        Line::styled(labels, Style::new().fg(ctx.theme.dim)),
        Line::from(bar),
    ];
    frame.render_widget(Paragraph::new(lines), inner);
}
