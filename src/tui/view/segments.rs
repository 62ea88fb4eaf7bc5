//! The planner's segments with their state and length.

use super::{ViewContext, fit};
use crate::llm::Side;
use crate::mpg::SegmentState;
use crate::tui::app::{Panel, Phase, SegmentLook};
use ratatui::Frame;
use ratatui::layout::{Constraint, Rect};
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Cell, Paragraph, Row, Table};

pub fn look_colour(ctx: &ViewContext, look: SegmentLook) -> Color {
    let t = ctx.theme;
    match look {
        SegmentLook::Planned => t.planned,
        SegmentLook::Generating => t.generating,
        SegmentLook::Chosen => t.chosen,
        SegmentLook::Accepted => t.accepted,
        SegmentLook::Rejected => t.rejected,
        SegmentLook::Flagged => t.flagged,
    }
}

pub fn draw(ctx: &ViewContext, frame: &mut Frame, area: Rect) {
    let state = ctx.state;
    let accepted = state
        .segments
        .iter()
        .filter(|r| r.look() == SegmentLook::Accepted)
        .count();
    let title = if state.segments.is_empty() {
        "Segments".to_string()
    } else {
        format!("Segments · {accepted}/{} accepted", state.segments.len())
    };
    let block = ctx.block(Some(Panel::Segments), title);
    let inner = block.inner(area);
    frame.render_widget(block, area);
    if state.segments.is_empty() {
        let text = match state.phase {
            Phase::Planning if state.backend.planner.is_empty() => {
                "Loading the motion library and codebook (built once, then cached), then planning…"
            }
            Phase::Planning => "Planning: splitting the prompt into atomic actions…",
            _ => "The plan appears here: one row per atomic action",
        };
        frame.render_widget(
            Paragraph::new(Line::styled(text, Style::new().fg(ctx.theme.dim))),
            inner,
        );
        return;
    }
    // The action id is the first thing to go on a narrow screen.
    let with_action = inner.width >= 70;
    let text_width = inner
        .width
        .saturating_sub(if with_action { 45 } else { 32 }) as usize;
    // Keep the selected row in view.
    let visible = inner.height as usize;
    let first = state
        .selected_segment
        .saturating_sub(visible.saturating_sub(1));
    let rows = state
        .segments
        .iter()
        .enumerate()
        .skip(first)
        .take(visible)
        .map(|(i, row)| {
            let s = &row.segment;
            let look = row.look();
            let colour = look_colour(ctx, look);
            let selected = i == state.selected_segment;
            let marker = if selected { "▶" } else { " " };
            let steps = format!("{}/{}", s.steps.len(), state.steps_of(s));
            let style = if selected {
                Style::new().bg(ctx.theme.selection)
            } else {
                Style::new()
            };
            let mut cells = vec![
                Cell::from(format!("{marker}{}", i + 1)),
                Cell::from(describe(ctx, s, text_width)),
                Cell::from(Line::from(vec![
                    Span::styled(look.label(), Style::new().fg(colour)),
                    // The engine's record: the simulated body fell in a step.
                    if s.steps.iter().any(|st| st.fell) {
                        Span::styled(" fell", Style::new().fg(ctx.theme.poor).bold())
                    } else {
                        Span::raw("")
                    },
                ])),
                Cell::from(format!("{:>4}f", s.frames)).style(Style::new().fg(ctx.theme.dim)),
                Cell::from(format!("{:>5}", steps)).style(Style::new().fg(ctx.theme.dim)),
            ];
            if with_action {
                cells.push(Cell::from(fit(&s.action, 12)).style(Style::new().fg(ctx.theme.dim)));
            }
            Row::new(cells).style(style)
        });
    let mut widths = vec![
        Constraint::Length(3),
        Constraint::Min(10),
        Constraint::Length(15),
        Constraint::Length(5),
        Constraint::Length(5),
    ];
    if with_action {
        widths.push(Constraint::Length(12));
    }
    frame.render_widget(Table::new(rows, widths).column_spacing(1), inner);
}

/// The segment's text with what the planner made of it: the side and count
/// it read, a transition it inserted, the approximations it warned of.
fn describe(ctx: &ViewContext, s: &SegmentState, width: usize) -> Line<'static> {
    let mut spans = Vec::new();
    if s.detail.inserted {
        spans.push(Span::styled("↳ ", Style::new().fg(ctx.theme.dim)));
    }
    spans.push(Span::styled(
        s.text.clone(),
        Style::new().fg(if s.detail.inserted {
            ctx.theme.dim
        } else {
            ctx.theme.text
        }),
    ));
    let mut facts = Vec::new();
    if s.detail.inserted {
        facts.push("transition".to_string());
    }
    match s.detail.side {
        Some(Side::Left) => facts.push("left".to_string()),
        Some(Side::Right) => facts.push("right".to_string()),
        None => {}
    }
    if let Some(n) = s.detail.count.filter(|&n| n > 1) {
        facts.push(format!("×{n}"));
    }
    if !facts.is_empty() {
        spans.push(Span::styled(
            format!(" · {}", facts.join(" ")),
            Style::new().fg(ctx.theme.accent),
        ));
    }
    let warnings: Vec<&str> = s
        .plan_flag
        .iter()
        .chain(&s.detail.warnings)
        .map(String::as_str)
        .collect();
    if let Some(first) = warnings.first() {
        let more = match warnings.len() {
            1 => String::new(),
            n => format!(" (+{})", n - 1),
        };
        spans.push(Span::styled(
            format!(" ⚠ {first}{more}"),
            Style::new().fg(ctx.theme.warning),
        ));
    }
    fit_spans(spans, width)
}

/// Spans cut to `width` characters, the last with '…'.
fn fit_spans(spans: Vec<Span<'static>>, width: usize) -> Line<'static> {
    let mut left = width;
    let mut out = Vec::new();
    for span in spans {
        if left == 0 {
            break;
        }
        let text = fit(&span.content, left);
        left -= text.chars().count();
        out.push(Span::styled(text, span.style));
    }
    Line::from(out)
}
