//! Shared by the TUI tests: states built by feeding engine events by hand,
//! and drawing them on ratatui's TestBackend.
#![allow(dead_code)]

use icmpg::motion::Motion;
use icmpg::mpg::{
    Backends, Candidate, Event, MpgSettings, SegmentState, SegmentStatus, Session, StepRecord,
    Summary,
};
use icmpg::tui::app::Backend;
use icmpg::tui::view::{ViewContext, draw};
use icmpg::tui::{Action, Effect, Keymap, State, Theme, update};
use ratatui::Terminal;
use ratatui::backend::TestBackend;

pub fn new_state() -> State {
    let backend = Backend {
        planner: "offline".to_string(),
        generator: "offline".to_string(),
        model: String::new(),
        library: String::new(),
    };
    State::new(MpgSettings::default(), backend, "/tmp/exports".into())
}

pub fn feed(state: &mut State, actions: impl IntoIterator<Item = Action>) -> Vec<Effect> {
    actions.into_iter().flat_map(|a| update(state, a)).collect()
}

pub fn type_text(state: &mut State, text: &str) {
    for c in text.chars() {
        let key = crossterm::event::KeyEvent::new(
            crossterm::event::KeyCode::Char(c),
            crossterm::event::KeyModifiers::NONE,
        );
        update(state, Action::Input(key.into()));
    }
}

pub const PROMPT: &str = "he walks forward, then jumps, then waves";

pub fn plan() -> Vec<SegmentState> {
    vec![
        SegmentState::planned("he walks forward", "walk_forward", 64, None),
        SegmentState::planned("he jumps", "jump", 32, None),
        SegmentState::planned("he waves", "wave", 48, None),
    ]
}

/// Candidate `i` as the engine reports it: the first five are the top-K by
/// R_phy and scored against the words; the rest have R_phy alone.
pub fn candidate(i: usize) -> Candidate {
    let r_phy = 0.95 - 0.07 * i as f32;
    let in_top_k = i < 5;
    let r_sem = if in_top_k {
        0.30 + 0.04 * ((i * 7) % 5) as f32
    } else {
        0.0
    };
    Candidate {
        tokens: (0..4).map(|t| (17 * i + 3 * t + 5) as u16).collect(),
        r_phy,
        r_sem,
        r_total: r_phy + r_sem,
        in_top_k,
        rejected: (i == 9).then(|| "the rollout exploded".to_string()),
        fell: i == 8,
    }
}

/// The engine's word that candidate `c` was kept for this step.
pub fn selected(segment: usize, step: usize, chosen: usize, c: Candidate) -> Action {
    selected_with(segment, step, chosen, c, false, None)
}

pub fn selected_with(
    segment: usize,
    step: usize,
    chosen: usize,
    c: Candidate,
    fell: bool,
    simulated: Option<Motion>,
) -> Action {
    Action::Engine(Event::StepSelected {
        segment,
        step,
        chosen,
        record: StepRecord {
            tokens: c.tokens.clone(),
            r_phy: c.r_phy,
            r_sem: c.r_sem,
            fell,
            retriggers: 0,
        },
        candidate: c,
        flagged: false,
        simulated,
    })
}

/// The engine's word that `segment` is done, with the state it holds:
/// the steps `state` has recorded for it.
pub fn segment_done(state: &State, segment: usize, flagged: bool) -> Action {
    let mut done = state.segments[segment].segment.clone();
    done.status = SegmentStatus::Done;
    done.flagged = flagged;
    Action::Engine(Event::SegmentDone {
        segment,
        state: done,
    })
}

/// A run planned, typed and started: the planner has answered.
pub fn planned_state() -> State {
    let mut state = new_state();
    type_text(&mut state, PROMPT);
    feed(
        &mut state,
        [
            Action::Key(icmpg::tui::KeyCommand::Run),
            Action::Engine(Event::PlanReady {
                cot: "three actions in order".into(),
                segments: plan(),
            }),
        ],
    );
    state
}

/// Segment 1 done (two steps), segment 2 mid-step with 6 of 10 scored.
pub fn mid_step_state() -> State {
    let mut state = planned_state();
    for step in 0..2 {
        let mut actions = vec![Action::Engine(Event::StepStarted { segment: 0, step })];
        for i in 0..10 {
            actions.push(Action::Engine(Event::CandidateScored {
                segment: 0,
                step,
                index: i,
                candidate: candidate(i),
            }));
        }
        actions.push(selected(0, step, 1, candidate(1)));
        feed(&mut state, actions);
    }
    let done = segment_done(&state, 0, false);
    feed(
        &mut state,
        [
            done,
            Action::Engine(Event::StepStarted {
                segment: 1,
                step: 0,
            }),
            Action::Engine(Event::Retriggered {
                segment: 1,
                step: 0,
                attempt: 1,
                reason: "R_sem 0.12 below epsilon 0.20".into(),
            }),
        ],
    );
    for i in 0..6 {
        feed(
            &mut state,
            [Action::Engine(Event::CandidateScored {
                segment: 1,
                step: 0,
                index: i,
                candidate: candidate(i),
            })],
        );
    }
    feed(
        &mut state,
        [
            Action::PreviewMotion(Motion::standing(64)),
            Action::Tick { dt: 12.5 },
        ],
    );
    state
}

pub fn finished_state() -> State {
    let mut state = mid_step_state();
    feed(&mut state, [selected(1, 0, 0, candidate(0))]);
    let mut actions = vec![segment_done(&state, 1, false)];
    for step in 0..2 {
        actions.push(Action::Engine(Event::StepStarted { segment: 2, step }));
        actions.push(Action::Engine(Event::CandidateScored {
            segment: 2,
            step,
            index: 0,
            candidate: candidate(4),
        }));
        actions.push(selected(2, step, 0, candidate(4)));
    }
    feed(&mut state, actions);
    let mut actions = vec![segment_done(&state, 2, true)];
    actions.push(Action::Engine(Event::Finished {
        summary: Summary {
            segments: 3,
            tokens: 20,
            r_phy: 0.84,
            r_sem: 0.41,
            success: true,
            flagged_segments: 1,
        },
        session: Box::new(session()),
    }));
    actions.push(Action::PreviewMotion(Motion::standing(160)));
    feed(&mut state, actions);
    state
}

pub fn session() -> Session {
    Session {
        id: "20261212-213000-he-walks".to_string(),
        created: 1_800_000_000,
        updated: 1_800_000_060,
        prompt: PROMPT.to_string(),
        cot: "three actions in order".to_string(),
        segments: plan(),
        settings: MpgSettings::default(),
        backends: Backends::default(),
        finished: true,
    }
}

/// A test terminal of `width` x `height` with `state` drawn on it.
fn drawn(state: &State, width: u16, height: u16) -> Terminal<TestBackend> {
    let theme = Theme::default();
    let keymap = Keymap::default();
    let mut terminal = Terminal::new(TestBackend::new(width, height)).expect("test backend");
    terminal
        .draw(|frame| {
            draw(
                &ViewContext {
                    state,
                    theme: &theme,
                    keymap: &keymap,
                    picker: None,
                },
                frame,
            )
        })
        .expect("draw");
    terminal
}

/// The screen's cells, colours included.
pub fn render_buffer(state: &State, width: u16, height: u16) -> ratatui::buffer::Buffer {
    drawn(state, width, height).backend().buffer().clone()
}

pub fn render(state: &State, width: u16, height: u16) -> String {
    drawn(state, width, height).backend().to_string()
}
