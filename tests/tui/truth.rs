//! The screen tells what the engine did: its step records, falls, the
//! candidate it kept, the simulated body; and the preview frames the body.

use crate::states::*;
use glam::{Quat, Vec3};
use icmpg::motion::Motion;
use icmpg::mpg::{Event, SegmentStatus, StepRecord};
use icmpg::tui::action::SessionEntry;
use icmpg::tui::app::{Overlay, Panel, State};
use icmpg::tui::{Action, Effect, KeyCommand, Theme, update};
use insta::assert_snapshot;
use ratatui::buffer::Buffer;
use ratatui::style::Color;

/// The standing body leaning forward from the pelvis: where a simulated
/// body that tipped over would be.
fn leaning(frames: usize) -> Motion {
    let mut m = Motion::standing(frames);
    for pose in &mut m.rotations {
        pose[0] = Quat::from_rotation_x(0.5);
    }
    for root in &mut m.root {
        *root += Vec3::new(0.25, -0.05, 0.1);
    }
    m
}

/// The preview panel's inner rows (top, bottom), found by its title.
fn preview_rows(buf: &Buffer) -> (u16, u16, u16) {
    let area = buf.area;
    for y in 0..area.height {
        let row: String = (0..area.width)
            .map(|x| buf[(x, y)].symbol().to_string())
            .collect();
        if let Some(at) = row.find(" Preview") {
            // Column of the corner left of the title.
            let col = row[..at].chars().count().saturating_sub(1) as u16;
            let bottom = (y + 1..area.height)
                .find(|&b| matches!(buf[(col, b)].symbol(), "╰" | "┗" | "└"))
                .expect("the preview's bottom corner");
            return (y + 1, bottom - 1, col);
        }
    }
    panic!("no preview panel on screen");
}

/// Rows (first, last) holding braille dots in one of `colours`, right of `col`.
fn rows_in(buf: &Buffer, colours: &[Color], col: u16) -> Option<(u16, u16)> {
    let area = buf.area;
    let mut rows = Vec::new();
    for y in 0..area.height {
        for x in col..area.width {
            let cell = &buf[(x, y)];
            let braille = cell
                .symbol()
                .chars()
                .next()
                .is_some_and(|c| ('\u{2801}'..='\u{28ff}').contains(&c));
            if braille && colours.contains(&cell.fg) {
                rows.push(y);
            }
        }
    }
    Some((*rows.iter().min()?, *rows.iter().max()?))
}

fn body_share(state: &State, width: u16, height: u16) -> f32 {
    let theme = Theme::default();
    let buf = render_buffer(state, width, height);
    let (top, bottom, col) = preview_rows(&buf);
    let (first, last) =
        rows_in(&buf, &[theme.skeleton, theme.skeleton_left], col).expect("the body is drawn");
    (last - first + 1) as f32 / (bottom - top + 1) as f32
}

#[test]
fn the_body_fills_most_of_the_preview_at_both_sizes() {
    let mut state = finished_state();
    state.focus = Panel::Segments;
    for (w, h) in [(80, 24), (160, 48)] {
        let share = body_share(&state, w, h);
        assert!(
            share >= 0.6,
            "{w}x{h}: the body spans {share:.2} of the panel"
        );
    }
    assert_snapshot!("preview_160x48", render(&state, 160, 48));
    assert_snapshot!("preview_80x24", render(&state, 80, 24));
}

#[test]
fn left_limbs_and_the_ground_have_their_own_faint_colours() {
    let state = finished_state();
    let theme = Theme::default();
    let buf = render_buffer(&state, 160, 48);
    let (_, _, col) = preview_rows(&buf);
    let count = |c: Color| {
        let area = buf.area;
        (0..area.height)
            .flat_map(|y| (col..area.width).map(move |x| (x, y)))
            .filter(|&p| buf[p].fg == c && buf[p].symbol() != " ")
            .count()
    };
    let (body, left, grid) = (
        count(theme.skeleton),
        count(theme.skeleton_left),
        count(theme.grid),
    );
    assert!(left > 5, "left limbs drawn apart: {left}");
    assert!(body > 5, "centre and right drawn: {body}");
    assert!(
        grid < body + left,
        "the ground ({grid} cells) does not outweigh the body ({})",
        body + left
    );
}

#[test]
fn g_draws_the_kept_rollouts_body_over_the_target() {
    let mut state = finished_state();
    state.preview.time = 0.0;
    // The first step's rollout leaned over: what the engine reports.
    let c = candidate(1);
    update(
        &mut state,
        Action::Engine(Event::StepStarted {
            segment: 0,
            step: 0,
        }),
    );
    update(
        &mut state,
        selected_with(0, 0, 1, c, true, Some(leaning(16))),
    );
    state.focus = Panel::Segments;
    let theme = Theme::default();
    let before = render_buffer(&state, 160, 48);
    let (_, _, col) = preview_rows(&before);
    assert!(
        rows_in(&before, &[theme.physics], col).is_none(),
        "off until asked"
    );
    update(&mut state, Action::Key(KeyCommand::Physics));
    assert!(state.preview.show_physics);
    let buf = render_buffer(&state, 160, 48);
    assert!(
        rows_in(&buf, &[theme.physics], col).is_some(),
        "the simulated body is drawn in its own colour"
    );
    let screen = render(&state, 160, 48);
    assert!(screen.contains("physics over target"), "{screen}");
    assert_snapshot!("physics_overlay", screen);
    // Past the simulated steps there is nothing to show, and it says so.
    update(&mut state, Action::Key(KeyCommand::SegmentForward));
    update(&mut state, Action::Key(KeyCommand::SegmentForward));
    let screen = render(&state, 160, 48);
    assert!(screen.contains("physics: none here"), "{screen}");
}

#[test]
fn a_step_that_fell_shows_fell_on_its_segment_and_in_the_record() {
    let mut state = planned_state();
    update(
        &mut state,
        Action::Engine(Event::StepStarted {
            segment: 0,
            step: 0,
        }),
    );
    update(&mut state, selected_with(0, 0, 1, candidate(1), true, None));
    assert!(state.segments[0].segment.steps[0].fell);
    let screen = render(&state, 160, 48);
    let row = screen
        .lines()
        .find(|l| l.contains("he walks forward") && l.contains("64f"))
        .expect("the segment row");
    assert!(row.contains("fell"), "{row}");
    // The timeline marks it.
    assert!(screen.contains('✗'), "{screen}");
    // The segment's end state comes from the engine, and says so too.
    let done = segment_done(&state, 0, false);
    update(&mut state, done);
    assert!(state.segments[0].segment.steps[0].fell);
    assert!(
        state.log.iter().any(|l| l.text.contains("fell")),
        "the log says it fell"
    );
}

#[test]
fn after_the_retriggers_run_out_the_kept_candidates_scores_are_shown() {
    let mut state = planned_state();
    update(
        &mut state,
        Action::Engine(Event::StepStarted {
            segment: 0,
            step: 0,
        }),
    );
    let first: Vec<_> = (0..3).map(candidate).collect();
    for (i, c) in first.iter().enumerate() {
        update(
            &mut state,
            Action::Engine(Event::CandidateScored {
                segment: 0,
                step: 0,
                index: i,
                candidate: c.clone(),
            }),
        );
    }
    update(
        &mut state,
        Action::Engine(Event::Retriggered {
            segment: 0,
            step: 0,
            attempt: 1,
            reason: "R_sem 0.10 is below epsilon 0.20".into(),
        }),
    );
    // The second attempt scores worse, in the same slots.
    for i in 0..3 {
        let mut c = candidate(i + 5);
        c.r_sem = 0.01;
        update(
            &mut state,
            Action::Engine(Event::CandidateScored {
                segment: 0,
                step: 0,
                index: i,
                candidate: c,
            }),
        );
    }
    // The engine keeps the best seen: slot 1 of the first attempt.
    let kept = first[1].clone();
    update(&mut state, selected(0, 0, 1, kept.clone()));
    let record: &StepRecord = &state.segments[0].segment.steps[0];
    assert_eq!((record.r_phy, record.r_sem), (kept.r_phy, kept.r_sem));
    assert_eq!(record.tokens, kept.tokens);
    let reward = state.rewards.last().copied().expect("a reward");
    assert!((reward - (kept.r_phy + state.settings.beta * kept.r_sem)).abs() < 1e-6);
    state.focus = Panel::Candidates;
    let screen = render(&state, 160, 48);
    let row = screen
        .lines()
        .find(|l| l.contains("kept (earlier attempt)"))
        .unwrap_or_else(|| panic!("the kept candidate is listed:\n{screen}"));
    assert!(row.contains(&format!("{:.2}", kept.r_phy)), "{row}");
    assert!(row.contains(&format!("{:.2}", kept.r_sem)), "{row}");
}

#[test]
fn candidates_show_the_fall_flag_and_the_reject_reason() {
    let mut state = mid_step_state();
    for i in 6..10 {
        update(
            &mut state,
            Action::Engine(Event::CandidateScored {
                segment: 1,
                step: 0,
                index: i,
                candidate: candidate(i),
            }),
        );
    }
    state.focus = Panel::Candidates;
    let screen = render(&state, 160, 48);
    let row = |n: &str| row_with(&screen, n);
    assert!(row("  9 mt141").contains("fell"), "{}", row("  9 mt141"));
    assert!(row("the rollout exploded").contains("10"));
}

#[test]
fn the_segment_row_shows_the_planners_side_count_transition_and_warnings() {
    let mut state = new_state();
    type_text(&mut state, PROMPT);
    update(&mut state, Action::Key(KeyCommand::Run));
    let mut segments = plan();
    segments[1].detail.inserted = true;
    segments[1].text = "he stands up".into();
    segments[2].detail.side = Some(icmpg::llm::Side::Left);
    segments[2].detail.count = Some(3);
    segments[2].detail.warnings = vec!["no wave in the library: using raise arm".into()];
    update(
        &mut state,
        Action::Engine(Event::PlanReady {
            cot: String::new(),
            segments,
        }),
    );
    let screen = render(&state, 160, 48);
    let row = |n: &str| row_with(&screen, n);
    assert!(row("he stands up").contains("↳"), "{}", row("he stands up"));
    assert!(row("he stands up").contains("transition"));
    let waves = row("he waves");
    assert!(waves.contains("left ×3"), "{waves}");
    assert!(waves.contains("⚠ no wave in the library"), "{waves}");
}

#[test]
fn frame_and_segment_keys_move_the_playhead_and_speed_keys_scale_it() {
    let mut state = finished_state();
    state.focus = Panel::Segments;
    state.preview.time = 0.0;
    assert_eq!(state.playhead_frame(), Some(0));
    update(&mut state, Action::Key(KeyCommand::FrameForward));
    assert!(!state.preview.playing, "stepping pauses");
    assert_eq!(state.playhead_frame(), Some(1));
    update(&mut state, Action::Key(KeyCommand::FrameBack));
    update(&mut state, Action::Key(KeyCommand::FrameBack));
    assert_eq!(state.playhead_frame(), Some(159), "wraps to the end");
    // Segments of 2, 1 and 2 steps of 4 tokens start at frames 0, 64 and 96.
    let step_frames = 4 * icmpg::tokens::FRAMES_PER_TOKEN;
    assert_eq!(
        state.segment_starts(),
        vec![0, 2 * step_frames, 3 * step_frames]
    );
    update(&mut state, Action::Key(KeyCommand::SegmentBack));
    assert_eq!(state.playhead_frame(), Some(2 * step_frames));
    update(&mut state, Action::Key(KeyCommand::SegmentForward));
    assert_eq!(state.playhead_frame(), Some(3 * step_frames));
    update(&mut state, Action::Key(KeyCommand::SegmentBack));
    update(&mut state, Action::Key(KeyCommand::SegmentBack));
    assert_eq!(state.playhead_frame(), Some(0));
    update(&mut state, Action::Key(KeyCommand::Faster));
    state.preview.playing = true;
    update(&mut state, Action::Tick { dt: 0.5 });
    // Half a second at twice the speed: one second, 30 frames on.
    assert_eq!(state.playhead_frame(), Some(30));
    update(&mut state, Action::Key(KeyCommand::Slower));
    update(&mut state, Action::Key(KeyCommand::Slower));
    assert!((state.preview.speed - 0.5).abs() < 1e-6);
}

#[test]
fn opening_a_session_during_a_run_asks_first_and_unreadable_files_are_listed() {
    let mut state = mid_step_state();
    state.focus = Panel::Segments;
    assert_eq!(
        update(&mut state, Action::Key(KeyCommand::Open)),
        vec![Effect::ListSessions]
    );
    update(
        &mut state,
        Action::SessionsListed {
            sessions: vec![SessionEntry {
                id: "a".into(),
                prompt: "he waves".into(),
                finished: true,
            }],
            unreadable: vec!["/home/me/sessions/broken.json is not a session file: EOF".into()],
        },
    );
    let screen = render(&state, 160, 48);
    assert!(screen.contains("Could not be read (1)"), "{screen}");
    assert!(
        screen.contains("broken.json is not a session file"),
        "{screen}"
    );
    assert!(
        update(&mut state, Action::Confirm).is_empty(),
        "a run is going: nothing opens yet"
    );
    assert!(matches!(state.overlay, Overlay::ConfirmOpen { .. }));
    assert!(render(&state, 160, 48).contains("Opening the session stops it"));
    assert_eq!(
        update(&mut state, Action::Confirm),
        vec![Effect::Open { id: "a".into() }]
    );
    // Esc at the question keeps the run.
    update(&mut state, Action::Key(KeyCommand::Open));
    update(
        &mut state,
        Action::SessionsListed {
            sessions: vec![SessionEntry {
                id: "a".into(),
                prompt: "he waves".into(),
                finished: true,
            }],
            unreadable: Vec::new(),
        },
    );
    update(&mut state, Action::Confirm);
    update(&mut state, Action::Cancel);
    assert!(matches!(state.overlay, Overlay::None));
    assert_eq!(state.segments[0].segment.status, SegmentStatus::Done);
}

/// The first line of `screen` that holds `text`; the test fails without one.
fn row_with(screen: &str, text: &str) -> String {
    screen
        .lines()
        .find(|l| l.contains(text))
        .unwrap_or_else(|| panic!("row {text}:\n{screen}"))
        .to_string()
}
