//! The update function, key by key: each key through the keymap and
//! `update`, checked on the state and the effects it asks for.

use crate::states::*;
use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use icmpg::mpg::{Command, Event, SegmentStatus};
use icmpg::tui::action::{ExportFormat, SessionEntry};
use icmpg::tui::app::{Overlay, Panel, Phase, SegmentLook};
use icmpg::tui::keymap::translate;
use icmpg::tui::{Action, Effect, Keymap, State, update};

fn press(state: &mut State, code: KeyCode, modifiers: KeyModifiers) -> Vec<Effect> {
    let keymap = Keymap::default();
    match translate(&keymap, state, KeyEvent::new(code, modifiers)) {
        Some(action) => update(state, action),
        None => Vec::new(),
    }
}

fn key(state: &mut State, c: char) -> Vec<Effect> {
    press(state, KeyCode::Char(c), KeyModifiers::NONE)
}

fn in_segments(mut state: State) -> State {
    state.focus = Panel::Segments;
    state
}

#[test]
fn typing_goes_to_the_prompt_and_enter_runs_it() {
    let mut state = new_state();
    assert_eq!(state.focus, Panel::Prompt);
    for c in "he jumps q?ax".chars() {
        assert!(key(&mut state, c).is_empty());
    }
    assert_eq!(state.prompt_text(), "he jumps q?ax");
    assert!(
        matches!(state.overlay, Overlay::None),
        "letters that are commands elsewhere type here"
    );
    press(&mut state, KeyCode::Enter, KeyModifiers::ALT);
    key(&mut state, 'w');
    assert_eq!(state.prompt.lines().len(), 2, "Alt+Enter adds a line");
    let effects = press(&mut state, KeyCode::Enter, KeyModifiers::NONE);
    assert_eq!(
        effects,
        vec![Effect::Start {
            prompt: "he jumps q?ax\nw".to_string()
        }]
    );
    assert_eq!(state.phase, Phase::Planning);
    assert_eq!(state.focus, Panel::Segments);
}

#[test]
fn an_empty_prompt_does_not_run() {
    let mut state = new_state();
    key(&mut state, ' ');
    let effects = press(&mut state, KeyCode::Enter, KeyModifiers::NONE);
    assert!(effects.is_empty());
    assert_eq!(state.phase, Phase::Idle);
    let (_, message) = state.message.clone().expect("a message says why");
    assert!(message.contains("prompt is empty"), "{message}");
}

#[test]
fn enter_does_not_start_a_second_run_while_one_is_going() {
    let mut state = in_segments(planned_state());
    assert!(press(&mut state, KeyCode::Enter, KeyModifiers::NONE).is_empty());
    assert!(state.message.is_some());
}

#[test]
fn esc_leaves_the_prompt_and_i_returns_to_it() {
    let mut state = new_state();
    press(&mut state, KeyCode::Esc, KeyModifiers::NONE);
    assert_eq!(state.focus, Panel::Segments);
    key(&mut state, 'i');
    assert_eq!(state.focus, Panel::Prompt);
}

#[test]
fn tab_cycles_the_panels_from_anywhere() {
    let mut state = new_state();
    let mut seen = vec![state.focus];
    for _ in 0..4 {
        press(&mut state, KeyCode::Tab, KeyModifiers::NONE);
        seen.push(state.focus);
    }
    assert_eq!(
        seen,
        vec![
            Panel::Prompt,
            Panel::Segments,
            Panel::Candidates,
            Panel::Preview,
            Panel::Prompt
        ]
    );
}

#[test]
fn a_accepts_a_chosen_segment_only() {
    let mut state = in_segments(mid_step_state());
    assert_eq!(
        key(&mut state, 'a'),
        vec![Effect::Engine(Command::Accept(0))]
    );
    assert_eq!(state.segments[0].look(), SegmentLook::Accepted);
    assert_eq!(state.selected_segment, 1, "moves on to the next segment");
    assert!(
        key(&mut state, 'a').is_empty(),
        "segment 2 is still generating"
    );
    assert!(
        state
            .message
            .as_ref()
            .is_some_and(|(_, m)| m.contains("not generated yet"))
    );
}

#[test]
fn r_rejects_a_segment_and_everything_after() {
    let mut state = in_segments(finished_state());
    state.selected_segment = 1;
    assert_eq!(
        key(&mut state, 'r'),
        vec![Effect::Engine(Command::Reject(1))]
    );
    assert_eq!(state.segments[1].look(), SegmentLook::Rejected);
    assert_eq!(state.segments[2].segment.status, SegmentStatus::Pending);
    assert!(state.segments[2].segment.steps.is_empty());
    assert_eq!(
        state.segments[0].segment.status,
        SegmentStatus::Done,
        "earlier segments stay"
    );
    assert_eq!(state.phase, Phase::Generating);
    // It reads "generating" again once the engine starts it.
    update(
        &mut state,
        Action::Engine(Event::StepStarted {
            segment: 1,
            step: 0,
        }),
    );
    assert_eq!(state.segments[1].look(), SegmentLook::Generating);
}

#[test]
fn t_retriggers_the_step_in_flight_only() {
    let mut state = in_segments(mid_step_state());
    assert!(
        key(&mut state, 't').is_empty(),
        "segment 1 is done: nothing in flight"
    );
    key(&mut state, 'j');
    assert_eq!(
        key(&mut state, 't'),
        vec![Effect::Engine(Command::Retrigger(1))]
    );
}

#[test]
fn e_edits_a_segments_text() {
    let mut state = in_segments(finished_state());
    state.selected_segment = 2;
    key(&mut state, 'e');
    assert!(matches!(state.overlay, Overlay::Edit { segment: 2, .. }));
    for _ in 0.."waves".len() {
        press(&mut state, KeyCode::Backspace, KeyModifiers::NONE);
    }
    for c in "kicks".chars() {
        key(&mut state, c);
    }
    let effects = press(&mut state, KeyCode::Enter, KeyModifiers::NONE);
    assert_eq!(
        effects,
        vec![Effect::Engine(Command::Edit(2, "he kicks".to_string()))]
    );
    assert_eq!(state.segments[2].segment.text, "he kicks");
    assert!(matches!(state.overlay, Overlay::None));
    // Esc leaves an edit without a command.
    key(&mut state, 'e');
    assert!(press(&mut state, KeyCode::Esc, KeyModifiers::NONE).is_empty());
    assert!(matches!(state.overlay, Overlay::None));
}

#[test]
fn p_and_space_play_and_pause_the_preview() {
    let mut state = in_segments(mid_step_state());
    assert!(state.preview.playing);
    let before = state.preview.time;
    update(&mut state, Action::Tick { dt: 0.5 });
    assert!(state.preview.time != before, "playing moves the playhead");
    key(&mut state, 'p');
    assert!(!state.preview.playing);
    let paused_at = state.preview.time;
    update(&mut state, Action::Tick { dt: 0.5 });
    assert_eq!(state.preview.time, paused_at);
    key(&mut state, ' ');
    assert!(state.preview.playing);
}

#[test]
fn j_k_and_arrows_move_between_segments_and_candidates() {
    let mut state = in_segments(mid_step_state());
    key(&mut state, 'j');
    press(&mut state, KeyCode::Down, KeyModifiers::NONE);
    assert_eq!(state.selected_segment, 2);
    key(&mut state, 'j');
    assert_eq!(state.selected_segment, 2, "stops at the last");
    key(&mut state, 'k');
    press(&mut state, KeyCode::Up, KeyModifiers::NONE);
    press(&mut state, KeyCode::Up, KeyModifiers::NONE);
    assert_eq!(state.selected_segment, 0);

    state.focus = Panel::Candidates;
    let effects = key(&mut state, 'j');
    assert_eq!(state.selected_candidate, 1);
    assert_eq!(
        effects,
        vec![Effect::DecodeCandidate {
            segment: 1,
            step: 0,
            index: 1
        }]
    );
    for _ in 0..5 {
        key(&mut state, 'j');
    }
    assert_eq!(state.selected_candidate, 6);
    assert!(
        key(&mut state, 'j').is_empty(),
        "an unscored candidate has nothing to decode"
    );
    press(&mut state, KeyCode::Up, KeyModifiers::NONE);
    assert_eq!(state.selected_candidate, 6);
}

#[test]
fn arrows_orbit_and_plus_minus_zoom() {
    let mut state = in_segments(new_state());
    let start = state.preview.camera;
    press(&mut state, KeyCode::Left, KeyModifiers::NONE);
    assert!(state.preview.camera.yaw != start.yaw);
    press(&mut state, KeyCode::Right, KeyModifiers::NONE);
    assert!((state.preview.camera.yaw - start.yaw).abs() < 1e-5);
    key(&mut state, '+');
    assert!(state.preview.zoom < 1.0);
    key(&mut state, '-');
    key(&mut state, '-');
    assert!(state.preview.zoom > 1.0);
}

#[test]
fn x_opens_the_export_dialog_with_a_path_from_the_prompt() {
    let mut state = in_segments(new_state());
    key(&mut state, 'x');
    assert!(
        matches!(state.overlay, Overlay::None),
        "nothing to export yet"
    );

    let mut state = in_segments(finished_state());
    key(&mut state, 'x');
    let Overlay::Export(dialog) = &state.overlay else {
        panic!("export dialog")
    };
    assert_eq!(dialog.format, ExportFormat::Bvh);
    assert_eq!(
        dialog.path.lines().join(""),
        "/tmp/exports/he-walks-forward-then-jumps-then.bvh"
    );
    press(&mut state, KeyCode::Down, KeyModifiers::NONE);
    let Overlay::Export(dialog) = &state.overlay else {
        panic!("export dialog")
    };
    assert_eq!(dialog.format, ExportFormat::Npz);
    assert!(
        dialog.path.lines().join("").ends_with("then.npz"),
        "the extension follows"
    );
    // Letters type into the path, not commands.
    key(&mut state, 'q');
    let Overlay::Export(dialog) = &state.overlay else {
        panic!("still open")
    };
    assert!(dialog.path.lines().join("").ends_with(".npzq"));
    press(&mut state, KeyCode::Backspace, KeyModifiers::NONE);
    let effects = press(&mut state, KeyCode::Enter, KeyModifiers::NONE);
    assert_eq!(
        effects,
        vec![Effect::Export {
            format: ExportFormat::Npz,
            path: "/tmp/exports/he-walks-forward-then-jumps-then.npz".into(),
            options: icmpg::io::ExportSettings::default(),
        }]
    );
    update(
        &mut state,
        Action::Exported {
            path: "/tmp/exports/x.npz".into(),
            motion: icmpg::io::export::MotionSource::Simulated,
            phys_err: Some(icmpg::physics::KinematicMetrics {
                penetrate: 0.1,
                float: 0.3,
                skate: 2.0,
                total: 2.4,
            }),
        },
    );
    assert!(matches!(state.overlay, Overlay::None));
    assert!(!state.unsaved);
    // The log says which motion was written and how physically clean it is.
    let last = &state.log.last().expect("a log line").text;
    assert_eq!(
        last,
        "Wrote /tmp/exports/x.npz: simulated motion, Phys-Err 2.4 mm (penetrate 0.1, float 0.3, skate 2.0)"
    );
}

#[test]
fn a_failed_export_keeps_the_dialog_open_and_says_why() {
    let mut state = in_segments(finished_state());
    key(&mut state, 'x');
    press(&mut state, KeyCode::Enter, KeyModifiers::NONE);
    update(
        &mut state,
        Action::EffectFailed("cannot write /nope/x.bvh: permission denied".into()),
    );
    let Overlay::Export(dialog) = &state.overlay else {
        panic!("still open")
    };
    assert!(!dialog.writing);
    assert!(
        state
            .message
            .as_ref()
            .is_some_and(|(_, m)| m.contains("permission denied"))
    );
    assert!(state.unsaved);
}

#[test]
fn s_saves_once_there_is_a_run() {
    let mut state = in_segments(new_state());
    assert!(key(&mut state, 's').is_empty());
    let mut state = in_segments(finished_state());
    assert_eq!(key(&mut state, 's'), vec![Effect::Save]);
    update(
        &mut state,
        Action::Saved {
            path: "/tmp/s.json".into(),
        },
    );
    assert!(!state.unsaved);
}

#[test]
fn o_lists_sessions_and_enter_opens_one() {
    let mut state = in_segments(new_state());
    assert_eq!(key(&mut state, 'o'), vec![Effect::ListSessions]);
    update(
        &mut state,
        Action::SessionsListed {
            sessions: vec![
                SessionEntry {
                    id: "a".into(),
                    prompt: "he waves".into(),
                    finished: true,
                },
                SessionEntry {
                    id: "b".into(),
                    prompt: "he runs".into(),
                    finished: false,
                },
            ],
            unreadable: Vec::new(),
        },
    );
    key(&mut state, 'j');
    assert_eq!(
        press(&mut state, KeyCode::Enter, KeyModifiers::NONE),
        vec![Effect::Open { id: "b".into() }]
    );
}

#[test]
fn capital_l_toggles_the_log() {
    let mut state = in_segments(new_state());
    press(&mut state, KeyCode::Char('L'), KeyModifiers::SHIFT);
    assert!(state.show_log);
    press(&mut state, KeyCode::Esc, KeyModifiers::NONE);
    assert!(!state.show_log);
}

#[test]
fn question_mark_shows_help_and_any_key_closes_it() {
    let mut state = in_segments(new_state());
    press(&mut state, KeyCode::Char('?'), KeyModifiers::SHIFT);
    assert!(matches!(state.overlay, Overlay::Help));
    assert!(
        key(&mut state, 'q').is_empty(),
        "q closes help, it does not quit"
    );
    assert!(matches!(state.overlay, Overlay::None));
    assert!(!state.quit);
    // F1 opens help from inside the prompt editor, where ? types.
    let mut state = new_state();
    press(&mut state, KeyCode::F(1), KeyModifiers::NONE);
    assert!(matches!(state.overlay, Overlay::Help));
}

#[test]
fn q_quits_at_once_when_nothing_is_unsaved() {
    let mut state = in_segments(new_state());
    assert_eq!(key(&mut state, 'q'), vec![Effect::Quit]);
    assert!(state.quit);
}

#[test]
fn q_asks_once_when_motion_is_unsaved() {
    let mut state = in_segments(finished_state());
    assert!(state.unsaved);
    assert!(key(&mut state, 'q').is_empty());
    assert!(matches!(state.overlay, Overlay::ConfirmQuit));
    key(&mut state, 'n');
    assert!(
        matches!(state.overlay, Overlay::None),
        "any other key stays"
    );
    key(&mut state, 'q');
    assert_eq!(key(&mut state, 'q'), vec![Effect::Quit]);
    // From the question, s saves instead.
    let mut state = in_segments(finished_state());
    key(&mut state, 'q');
    assert_eq!(key(&mut state, 's'), vec![Effect::Save]);
}

#[test]
fn ctrl_c_quits_even_from_the_prompt() {
    let mut state = new_state();
    assert_eq!(
        press(&mut state, KeyCode::Char('c'), KeyModifiers::CONTROL),
        vec![Effect::Quit]
    );
}

#[test]
fn rebound_keys_drive_the_same_commands() {
    let mut overrides = std::collections::BTreeMap::new();
    overrides.insert("accept".to_string(), vec!["y".to_string()]);
    let keymap = Keymap::with_overrides(&overrides).expect("valid");
    let mut state = in_segments(mid_step_state());
    let action = translate(
        &keymap,
        &state,
        KeyEvent::new(KeyCode::Char('y'), KeyModifiers::NONE),
    );
    let effects = update(&mut state, action.expect("bound"));
    assert_eq!(effects, vec![Effect::Engine(Command::Accept(0))]);
    assert!(
        translate(
            &keymap,
            &state,
            KeyEvent::new(KeyCode::Char('a'), KeyModifiers::NONE)
        )
        .is_none()
    );
}

#[test]
fn engine_events_fill_the_candidate_table_and_the_history() {
    let state = mid_step_state();
    let step = state.step.as_ref().expect("a step in flight");
    assert_eq!((step.segment, step.step), (1, 0));
    assert_eq!(step.candidates.iter().filter(|c| c.is_some()).count(), 6);
    assert_eq!(step.retriggers.len(), 1);
    assert_eq!(state.segments[0].segment.steps.len(), 2);
    assert_eq!(state.segments[0].segment.token_count(), 8);
    assert_eq!(state.rewards.len(), 2);
    let c1 = candidate(1);
    assert!((state.rewards[0] - (c1.r_phy + c1.r_sem)).abs() < 1e-6);
}

#[test]
fn failures_and_warnings_land_in_the_status_and_the_log() {
    let mut state = planned_state();
    update(
        &mut state,
        Action::Engine(Event::Warning(
            "dropped 2 tokens not in the codebook".into(),
        )),
    );
    assert_eq!(state.warnings, 1);
    update(
        &mut state,
        Action::Engine(Event::Failed(
            "the LLM server at 127.0.0.1:9 refused".into(),
        )),
    );
    assert!(matches!(state.phase, Phase::Failed(_)));
    assert!(state.log.iter().any(|l| l.text.contains("refused")));
    // A failed run can be started again.
    state.focus = Panel::Prompt;
    assert!(matches!(
        press(&mut state, KeyCode::Enter, KeyModifiers::NONE).as_slice(),
        [Effect::Start { .. }]
    ));
}

#[test]
fn a_back_off_drops_the_step_and_its_simulation_and_says_why() {
    let mut state = planned_state();
    for step in 0..2 {
        let simulated = Some(icmpg::motion::Motion::standing(32));
        feed(
            &mut state,
            [
                Action::Engine(Event::StepStarted { segment: 0, step }),
                selected_with(0, step, 1, candidate(1), false, simulated),
            ],
        );
    }
    assert_eq!(state.preview.simulated.len(), 2);
    assert_eq!(state.rewards.len(), 2);
    let logged = state.log.len();
    // Every walk after it fell: the engine drops segment 1's second step.
    let mut segments: Vec<_> = state.segments.iter().map(|r| r.segment.clone()).collect();
    segments[0].steps.truncate(1);
    segments[0].status = SegmentStatus::Running;
    let cot = state.cot.clone();
    feed(
        &mut state,
        [
            Action::Engine(Event::Warning(
                "segment 2 step 1: every body fell in 4 attempts; choosing segment 1 step 2 again"
                    .into(),
            )),
            Action::Engine(Event::PlanReady { cot, segments }),
        ],
    );
    assert_eq!(state.segments[0].segment.steps.len(), 1);
    assert!(state.preview.simulated.contains_key(&(0, 0)));
    assert!(!state.preview.simulated.contains_key(&(0, 1)));
    assert_eq!(state.rewards.len(), 1, "the dropped step's reward is gone");
    let lines: Vec<&str> = state.log[logged..]
        .iter()
        .map(|l| l.text.as_str())
        .collect();
    assert!(
        lines
            .iter()
            .any(|l| l.contains("choosing segment 1 step 2 again")),
        "{lines:?}"
    );
    assert!(
        !lines.iter().any(|l| l.starts_with("Plan:")),
        "the plan did not change: {lines:?}"
    );
}

#[test]
fn an_opened_finished_session_loads_the_decoder_and_exports() {
    let mut state = in_segments(new_state());
    let mut saved = session();
    saved.segments[0].steps.push(icmpg::mpg::StepRecord {
        tokens: candidate(1).tokens,
        r_phy: 0.9,
        r_sem: 0.5,
        fell: false,
        retriggers: 0,
    });
    saved.segments[0].status = SegmentStatus::Done;
    let effects = update(&mut state, Action::SessionLoaded(Box::new(saved)));
    assert_eq!(
        effects,
        vec![Effect::LoadParts],
        "no run loads the codebook, so opening must"
    );
    assert!(matches!(state.phase, Phase::Finished(_)));
    assert!(key(&mut state, 'x').is_empty());
    assert!(matches!(state.overlay, Overlay::Export(_)));
    let effects = press(&mut state, KeyCode::Enter, KeyModifiers::NONE);
    assert!(
        matches!(
            &effects[..],
            [Effect::Export {
                format: ExportFormat::Bvh,
                ..
            }]
        ),
        "{effects:?}"
    );
}

#[test]
fn an_opened_unfinished_session_resumes() {
    let mut state = in_segments(new_state());
    let mut saved = session();
    saved.finished = false;
    let effects = update(&mut state, Action::SessionLoaded(Box::new(saved.clone())));
    assert_eq!(
        effects,
        vec![Effect::Resume {
            session: Box::new(saved)
        }]
    );
    assert!(state.phase.is_running(), "{:?}", state.phase);
    assert_eq!(state.segments.len(), 3);
}

#[test]
fn loaded_parts_say_how_the_library_was_had() {
    let mut state = new_state();
    let mut backend = state.backend.clone();
    backend.library = "library `studio`: built its codebook and index in 31.20 s".into();
    update(&mut state, Action::BackendReady(backend));
    let (_, message) = state.message.clone().expect("a status message");
    assert!(
        message.contains("studio") && message.contains("31.20 s"),
        "{message}"
    );
    // A backend with nothing to say leaves the status line as it was.
    state.message = None;
    let quiet = icmpg::tui::app::Backend {
        library: String::new(),
        ..state.backend.clone()
    };
    update(&mut state, Action::BackendReady(quiet));
    assert!(state.message.is_none());
}
