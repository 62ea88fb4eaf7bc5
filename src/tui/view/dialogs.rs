//! What covers the panels: help, export, segment edit, open, quit.

use super::{ViewContext, fit};
use crate::io::export::MotionSource;
use crate::tui::action::{ExportFormat, KeyCommand};
use crate::tui::app::{ExportField, Overlay};
use ratatui::Frame;
use ratatui::layout::{Constraint, Rect};
use ratatui::style::Style;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, BorderType, Clear, Paragraph};
use ratatui_textarea::TextArea;

pub fn draw(ctx: &ViewContext, frame: &mut Frame, area: Rect) {
    match &ctx.state.overlay {
        Overlay::None => {}
        Overlay::Help => draw_help(ctx, frame, area),
        Overlay::Export(dialog) => {
            let focused = |field: ExportField| {
                if field == dialog.field {
                    Style::new().fg(ctx.theme.accent).bold()
                } else {
                    Style::new().fg(ctx.theme.text)
                }
            };
            let mut lines = vec![Line::styled(
                "Format (↑/↓ changes the choice, Tab moves to the next):",
                focused(ExportField::Format),
            )];
            for format in ExportFormat::ALL {
                let on = format == dialog.format;
                let style = if on {
                    Style::new().fg(ctx.theme.accent).bold()
                } else {
                    Style::new().fg(ctx.theme.text)
                };
                lines.push(Line::styled(
                    format!("  {} {}", if on { "●" } else { "○" }, format.label()),
                    style,
                ));
            }
            let o = &dialog.options;
            lines.push(Line::styled(
                format!("Frame rate: {} fps", o.fps),
                focused(ExportField::Fps),
            ));
            lines.push(Line::styled(
                format!(
                    "In place: {}",
                    if o.in_place {
                        "yes (root travel removed)"
                    } else {
                        "no (root travel kept)"
                    }
                ),
                focused(ExportField::InPlace),
            ));
            lines.push(Line::styled(
                format!("Rig: {}", o.rig.name()),
                focused(ExportField::Rig),
            ));
            lines.push(Line::styled(
                format!(
                    "Motion: {}",
                    match o.motion {
                        MotionSource::Kinematic => "kinematic (as generated)",
                        MotionSource::Simulated => "simulated (what the physics body did)",
                    }
                ),
                focused(ExportField::Motion),
            ));
            lines.push(Line::raw(""));
            lines.push(Line::raw("Path (type to change):"));
            let footer = if dialog.writing {
                "Writing…"
            } else {
                "Enter writes · Esc cancels"
            };
            draw_field_dialog(ctx, frame, area, "Export", lines, &dialog.path, footer);
        }
        Overlay::Edit { segment, text } => {
            let lines = vec![
                Line::raw(format!(
                    "Segment {}: describe it with one atomic action,",
                    segment + 1
                )),
                Line::raw("e.g. \"he jumps forward\". It is planned and generated again."),
            ];
            draw_field_dialog(
                ctx,
                frame,
                area,
                "Edit segment",
                lines,
                text,
                "Enter applies · Esc cancels",
            );
        }
        Overlay::Open {
            sessions,
            unreadable,
            selected,
        } => {
            let mut lines = Vec::new();
            match sessions {
                None => lines.push(Line::raw("Listing saved sessions…")),
                Some(list) if list.is_empty() => lines.push(Line::raw(
                    "No saved sessions yet: every run is saved as it goes.",
                )),
                Some(list) => {
                    let first = selected.saturating_sub(11);
                    for (i, entry) in list.iter().enumerate().skip(first).take(12) {
                        let on = i == *selected;
                        let style = if on {
                            Style::new().bg(ctx.theme.selection).fg(ctx.theme.text)
                        } else {
                            Style::new().fg(ctx.theme.text)
                        };
                        lines.push(Line::styled(
                            format!("{} {}", if on { "▶" } else { " " }, fit(&entry.prompt, 60)),
                            style,
                        ));
                    }
                }
            }
            if !unreadable.is_empty() {
                lines.push(Line::raw(""));
                lines.push(Line::styled(
                    format!("Could not be read ({}):", unreadable.len()),
                    Style::new().fg(ctx.theme.warning),
                ));
                for why in unreadable.iter().take(4) {
                    lines.push(Line::styled(
                        format!("  ✗ {}", fit(why, 84)),
                        Style::new().fg(ctx.theme.dim),
                    ));
                }
            }
            lines.push(Line::raw(""));
            lines.push(Line::styled(
                "↑/↓ chooses · Enter opens · Esc cancels",
                Style::new().fg(ctx.theme.dim),
            ));
            draw_box(ctx, frame, area, "Open a session", lines, 90);
        }
        Overlay::ConfirmOpen { .. } => {
            let lines = vec![
                Line::raw("A run is going. Opening the session stops it"),
                Line::raw("(it is saved as it stands first)."),
                Line::raw(""),
                Line::from(vec![
                    Span::styled(" Enter ", Style::new().fg(ctx.theme.accent).bold()),
                    Span::raw("stop it and open  "),
                    Span::styled(" Esc ", Style::new().fg(ctx.theme.accent).bold()),
                    Span::raw("keep running"),
                ]),
            ];
            draw_box(ctx, frame, area, "Open?", lines, 60);
        }
        Overlay::ConfirmQuit => {
            let lines = vec![
                Line::raw("The motion has not been exported or saved."),
                Line::raw(""),
                Line::from(vec![
                    Span::styled(
                        format!(" {} ", ctx.key(KeyCommand::Quit)),
                        Style::new().fg(ctx.theme.accent).bold(),
                    ),
                    Span::raw("quit anyway  "),
                    Span::styled(
                        format!(" {} ", ctx.key(KeyCommand::Save)),
                        Style::new().fg(ctx.theme.accent).bold(),
                    ),
                    Span::raw("save the session  "),
                    Span::styled(" Esc ", Style::new().fg(ctx.theme.accent).bold()),
                    Span::raw("stay"),
                ]),
            ];
            draw_box(ctx, frame, area, "Quit?", lines, 60);
        }
    }
}

fn dialog_block(ctx: &ViewContext, title: &str) -> Block<'static> {
    Block::bordered()
        .border_type(BorderType::Double)
        .border_style(Style::new().fg(ctx.theme.border_focus))
        .title(Span::styled(
            format!(" {title} "),
            Style::new().fg(ctx.theme.border_focus).bold(),
        ))
}

fn draw_box(
    ctx: &ViewContext,
    frame: &mut Frame,
    area: Rect,
    title: &str,
    lines: Vec<Line>,
    width: u16,
) {
    let height = lines.len() as u16 + 2;
    let rect = area.centered(
        Constraint::Length(width.min(area.width)),
        Constraint::Length(height.min(area.height)),
    );
    frame.render_widget(Clear, rect);
    frame.render_widget(Paragraph::new(lines).block(dialog_block(ctx, title)), rect);
}

fn draw_field_dialog(
    ctx: &ViewContext,
    frame: &mut Frame,
    area: Rect,
    title: &str,
    lines: Vec<Line>,
    field: &TextArea<'static>,
    footer: &str,
) {
    let width = area.width.saturating_sub(8).min(100);
    let height = lines.len() as u16 + 5;
    let rect = area.centered(
        Constraint::Length(width),
        Constraint::Length(height.min(area.height)),
    );
    frame.render_widget(Clear, rect);
    let block = dialog_block(ctx, title);
    let inner = block.inner(rect);
    frame.render_widget(block, rect);
    let n = lines.len() as u16;
    frame.render_widget(
        Paragraph::new(lines),
        Rect {
            height: n.min(inner.height),
            ..inner
        },
    );
    let field_area = Rect {
        y: inner.y + n,
        height: 1,
        ..inner
    };
    let mut editor = field.clone();
    editor.set_style(Style::new().fg(ctx.theme.text).bg(ctx.theme.selection));
    editor.set_cursor_line_style(Style::new());
    if field_area.bottom() <= inner.bottom() {
        frame.render_widget(&editor, field_area);
    }
    let footer_area = Rect {
        y: inner.y + n + 2,
        height: 1,
        ..inner
    };
    if footer_area.bottom() <= inner.bottom() {
        frame.render_widget(
            Paragraph::new(Line::styled(
                footer.to_string(),
                Style::new().fg(ctx.theme.dim),
            )),
            footer_area,
        );
    }
}

fn draw_help(ctx: &ViewContext, frame: &mut Frame, area: Rect) {
    let key_style = Style::new().fg(ctx.theme.accent).bold();
    let intro = [
        "How it goes",
        " 1. Type what the body should do in the prompt, e.g.",
        "    \"he walks forward, then jumps, then waves\", and press Enter.",
        " 2. The plan splits it into segments; each step's candidates are",
        "    simulated and scored live, the best is kept and previewed.",
        " 3. Review each segment: accept it, reject it, or edit its text.",
        " 4. Export: choose BVH, NPZ or JSON, check the path, press Enter.",
        "",
    ];
    let mut keys: Vec<(String, &str)> = KeyCommand::ALL
        .iter()
        .map(|&c| (ctx.key(c), c.help()))
        .collect();
    keys.push((
        "Alt+Enter".to_string(),
        "new line in the prompt (it takes typing while focused)",
    ));
    keys.push((
        "Esc".to_string(),
        "leave the prompt, close a dialog or the log",
    ));
    let footer = Line::styled(
        "Keys can be changed under [tui.keys] in the settings file. Any key closes this help.",
        Style::new().fg(ctx.theme.dim),
    );
    let width = 84.min(area.width);
    let room = area.height.saturating_sub(2) as usize;
    // One column with the walk-through when it fits, else two columns of keys.
    let one_column = intro.len() + 1 + keys.len() + 2 <= room;
    let mut lines: Vec<Line> = Vec::new();
    if one_column {
        lines.extend(intro.iter().enumerate().map(|(i, t)| {
            if i == 0 {
                Line::styled(*t, Style::new().bold())
            } else {
                Line::raw(*t)
            }
        }));
        lines.push(Line::styled("Keys", Style::new().bold()));
        for (key, what) in &keys {
            lines.push(Line::from(vec![
                Span::styled(format!("  {key:<12}"), key_style),
                Span::raw(*what),
            ]));
        }
    } else {
        let column = (width.saturating_sub(2) / 2) as usize;
        let half = keys.len().div_ceil(2);
        for row in 0..half {
            let mut spans = Vec::new();
            for (key, what) in [keys.get(row), keys.get(row + half)].into_iter().flatten() {
                spans.push(Span::styled(format!(" {key:<10}"), key_style));
                spans.push(Span::raw(format!(
                    "{:<w$}",
                    fit(what, column - 11),
                    w = column - 11
                )));
            }
            lines.push(Line::from(spans));
        }
    }
    lines.push(Line::raw(""));
    lines.push(footer);
    let height = (lines.len() as u16 + 2).min(area.height);
    let rect = area.centered(Constraint::Length(width), Constraint::Length(height));
    frame.render_widget(Clear, rect);
    frame.render_widget(Paragraph::new(lines).block(dialog_block(ctx, "Help")), rect);
}
