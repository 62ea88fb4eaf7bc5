//! The current step's candidates, filling in as each score arrives, and the
//! reward history.

use super::{ViewContext, fit};
use crate::tui::app::{Panel, Phase};
use ratatui::Frame;
use ratatui::layout::{Constraint, Rect};
use ratatui::style::Style;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Cell, Paragraph, Row, Sparkline, Table};

pub fn draw(ctx: &ViewContext, frame: &mut Frame, area: Rect) {
    let state = ctx.state;
    let Some(step) = &state.step else {
        let block = ctx.block(Some(Panel::Candidates), "Candidates".to_string());
        let inner = block.inner(area);
        frame.render_widget(block, area);
        let text = match state.phase {
            Phase::Idle => "Each step proposes candidates; they are simulated and scored here",
            _ => "Waiting for the first step…",
        };
        frame.render_widget(
            Paragraph::new(Line::styled(text, Style::new().fg(ctx.theme.dim))),
            inner,
        );
        return;
    };
    let scored = step.candidates.iter().filter(|c| c.is_some()).count();
    let steps = state
        .segments
        .get(step.segment)
        .map(|row| state.steps_of(&row.segment))
        .unwrap_or(0);
    let mut title = format!(
        "Candidates · segment {} step {}/{} · {scored}/{} scored",
        step.segment + 1,
        step.step + 1,
        steps.max(step.step + 1),
        step.candidates.len()
    );
    if let Some((attempt, _)) = step.retriggers.last() {
        title.push_str(&format!(" · re-trigger {attempt}"));
    }
    let block = ctx.block(Some(Panel::Candidates), title);
    let inner = block.inner(area);
    frame.render_widget(block, area);

    let header = Row::new(["  #", "tokens", "R_phy", "R_sem", "R_tot", "fall", ""])
        .style(Style::new().fg(ctx.theme.dim));
    // Tokens and marks share what the fixed columns leave.
    let token_width = (inner.width.saturating_sub(28) / 2) as usize;
    // The kept candidate, when it is not among the attempt listed (the
    // re-triggers ran out and the best of an earlier attempt was kept).
    let kept_earlier = step.chosen.as_ref().filter(|(i, kept)| {
        step.candidates
            .get(*i)
            .and_then(Option::as_ref)
            .is_some_and(|c| c.tokens != kept.tokens)
    });
    let visible = inner
        .height
        .saturating_sub(1 + u16::from(kept_earlier.is_some())) as usize;
    let first = state
        .selected_candidate
        .saturating_sub(visible.saturating_sub(1));
    let listed = step
        .candidates
        .iter()
        .enumerate()
        .skip(first)
        .take(visible)
        .map(|(i, c)| {
            // A slot whose score never arrived still shows what was kept there.
            let kept = step
                .chosen
                .as_ref()
                .filter(|(k, _)| *k == i)
                .map(|(_, c)| c);
            (i, c.as_ref().or(kept), false)
        });
    let earlier = kept_earlier.map(|(i, c)| (*i, Some(c), true));
    let rows = listed.chain(earlier).map(|(i, c, from_earlier)| {
        let selected = i == state.selected_candidate && !from_earlier;
        let cursor = if selected { "▶" } else { " " };
        let row_style = if selected {
            Style::new().bg(ctx.theme.selection)
        } else {
            Style::new()
        };
        let Some(c) = c else {
            return Row::new(vec![
                Cell::from(format!("{cursor}{:>2}", i + 1)),
                Cell::from("scoring…").style(Style::new().fg(ctx.theme.dim)),
            ])
            .style(row_style);
        };
        // A candidate proposed again in the step is the same motion: it
        // shares its first showing's rollout and, when that one was scored
        // against the words, its R_sem.
        let first_showing = step.candidates[..i.min(step.candidates.len())]
            .iter()
            .position(|o| o.as_ref().is_some_and(|o| o.tokens == c.tokens))
            .filter(|_| !from_earlier);
        let scored_words = first_showing
            .and_then(|j| step.candidates[j].as_ref())
            .filter(|o| o.in_top_k && !c.in_top_k)
            .unwrap_or(c);
        let tokens: Vec<String> = c.tokens.iter().map(|t| format!("mt{t}")).collect();
        let reward =
            |v: f32| Cell::from(format!("{v:>5.2}")).style(Style::new().fg(ctx.theme.reward(v)));
        let not_scored = || Cell::from("    –").style(Style::new().fg(ctx.theme.dim));
        let mut mark = Vec::new();
        let chosen = step
            .chosen
            .as_ref()
            .is_some_and(|(k, kept)| *k == i && kept.tokens == c.tokens);
        if from_earlier {
            mark.push(Span::styled(
                "✓ kept (earlier attempt) ",
                Style::new().fg(ctx.theme.flagged).bold(),
            ));
        } else if chosen {
            mark.push(Span::styled(
                "✓ chosen ",
                Style::new().fg(ctx.theme.good).bold(),
            ));
        }
        if c.in_top_k {
            mark.push(Span::styled("top-K", Style::new().fg(ctx.theme.accent)));
        }
        if let Some(j) = first_showing {
            mark.push(Span::styled(
                format!("same as #{} ", j + 1),
                Style::new().fg(ctx.theme.dim),
            ));
        }
        if let Some(why) = &c.rejected {
            mark.push(Span::styled(
                format!("✗ {why}"),
                Style::new().fg(ctx.theme.poor),
            ));
        }
        Row::new(vec![
            Cell::from(format!("{cursor}{:>2}", i + 1)),
            Cell::from(fit(&tokens.join(" "), token_width)).style(Style::new().fg(ctx.theme.text)),
            reward(c.r_phy),
            // Only the top-K by R_phy are scored against the words: the
            // others have no R_sem, so no R_total to compare either.
            if scored_words.in_top_k {
                reward(scored_words.r_sem)
            } else {
                not_scored()
            },
            // R_total is R_phy + beta R_sem, up to 1 + beta.
            if scored_words.in_top_k {
                let r_total = scored_words.r_total;
                Cell::from(format!("{r_total:>5.2}")).style(
                    Style::new().fg(ctx
                        .theme
                        .reward(r_total / (1.0 + state.settings.beta.max(0.0)))),
                )
            } else {
                not_scored()
            },
            if c.fell {
                Cell::from("fell").style(Style::new().fg(ctx.theme.poor).bold())
            } else {
                Cell::from("")
            },
            Cell::from(Line::from(mark)),
        ])
        .style(row_style)
    });
    let widths = [
        Constraint::Length(3),
        Constraint::Fill(1),
        Constraint::Length(5),
        Constraint::Length(5),
        Constraint::Length(5),
        Constraint::Length(4),
        Constraint::Fill(1),
    ];
    frame.render_widget(
        Table::new(rows, widths).header(header).column_spacing(1),
        inner,
    );
}

pub fn draw_rewards(ctx: &ViewContext, frame: &mut Frame, area: Rect) {
    let rewards = &ctx.state.rewards;
    let title = match rewards.last() {
        Some(last) => format!(
            "Reward per step · last R_total {last:.2} · mean {:.2}",
            rewards.iter().sum::<f32>() / rewards.len() as f32
        ),
        None => "Reward per step".to_string(),
    };
    let block = ctx.block(None, title);
    let inner = block.inner(area);
    frame.render_widget(block, area);
    // The newest steps that fit, scaled so 1 + beta is full height.
    let ceiling = 1.0 + ctx.state.settings.beta.max(0.0);
    let shown = rewards.len().saturating_sub(inner.width as usize);
    let data: Vec<u64> = rewards[shown..]
        .iter()
        .map(|r| ((r.max(0.0) / ceiling) * 100.0).round() as u64)
        .collect();
    let colour = rewards
        .last()
        .map(|r| ctx.theme.reward(r / ceiling))
        .unwrap_or(ctx.theme.dim);
    frame.render_widget(
        Sparkline::default()
            .data(&data)
            .max(100)
            .style(Style::new().fg(colour)),
        inner,
    );
}
