//! The one place the UI state changes: `update(&mut State, Action)`, pure,
//! returning what the event loop must do.

use crate::mpg::{Command, Event, SegmentState, SegmentStatus};
use crate::tui::action::{Action, Effect, ExportFormat, KeyCommand};
use crate::tui::app::{
    ExportDialog, Level, Overlay, Panel, Phase, SegmentRow, State, StepView, prompt_editor,
};

/// Orbit step, radians, and zoom factor per key press.
const ORBIT_STEP: f32 = 0.2;
const ZOOM_STEP: f32 = 1.15;

pub fn update(state: &mut State, action: Action) -> Vec<Effect> {
    match action {
        Action::Key(command) => on_key(state, command),
        Action::Cancel => {
            on_cancel(state);
            Vec::new()
        }
        Action::Confirm => on_confirm(state),
        Action::NewLine => {
            if matches!(state.overlay, Overlay::None) && state.focus == Panel::Prompt {
                state.prompt.insert_newline();
            }
            Vec::new()
        }
        Action::Input(input) => {
            match &mut state.overlay {
                Overlay::Export(dialog) => {
                    dialog.path.input(input);
                }
                Overlay::Edit { text, .. } => {
                    text.input(input);
                }
                Overlay::None if state.focus == Panel::Prompt => {
                    state.prompt.input(input);
                }
                _ => {}
            }
            Vec::new()
        }
        Action::Tick { dt } => {
            on_tick(state, dt);
            Vec::new()
        }
        Action::Engine(event) => on_event(state, event),
        Action::SessionLoaded(session) => {
            let summary = session.summary();
            let prompt = session.prompt.clone();
            reset_run(state, &prompt);
            state.prompt = prompt_editor(&prompt);
            state.cot = session.cot.clone();
            state.settings = session.settings.clone();
            state.segments = session
                .segments
                .iter()
                .map(|s| SegmentRow {
                    segment: s.clone(),
                    rejected: false,
                })
                .collect();
            state.rewards = step_rewards(&session.segments, state.settings.beta);
            state.focus = Panel::Segments;
            state.overlay = Overlay::None;
            if session.finished {
                state.phase = Phase::Finished(summary);
                state.log_line(Level::Info, format!("Opened session {}", session.id));
                state.session = Some(session);
                vec![Effect::LoadParts]
            } else {
                state.phase = Phase::Generating;
                state.log_line(
                    Level::Info,
                    format!("Opened session {}: resuming where it stopped", session.id),
                );
                state.session = Some(session.clone());
                vec![Effect::Resume { session }]
            }
        }
        Action::RunStarted { session_id } => {
            state.session_id = Some(session_id);
            Vec::new()
        }
        Action::BackendReady(backend) => {
            if !backend.library.is_empty() {
                state.message = Some((Level::Info, backend.library.clone()));
            }
            state.backend = backend;
            Vec::new()
        }
        Action::PreviewMotion(motion) => {
            let duration = motion.duration();
            state.preview.motion = Some(motion);
            if state.preview.time > duration {
                state.preview.time = 0.0;
            }
            Vec::new()
        }
        Action::CandidatePreview {
            segment,
            step,
            index,
            motion,
        } => {
            let current = state
                .step
                .as_ref()
                .is_some_and(|s| s.segment == segment && s.step == step);
            if current && state.selected_candidate == index {
                state.preview.candidate = Some(((segment, step, index), motion));
            }
            Vec::new()
        }
        Action::Exported {
            path,
            motion,
            phys_err,
        } => {
            state.overlay = Overlay::None;
            state.unsaved = false;
            let measured =
                phys_err.map_or_else(String::new, |k| format!(": {} motion, {k}", motion.name()));
            state.log_line(Level::Info, format!("Wrote {}{measured}", path.display()));
            Vec::new()
        }
        Action::Saved { path } => {
            state.unsaved = false;
            state.log_line(
                Level::Info,
                format!("Saved the session to {}", path.display()),
            );
            Vec::new()
        }
        Action::SessionsListed {
            sessions: list,
            unreadable: broken,
        } => {
            if let Overlay::Open {
                sessions,
                unreadable,
                selected,
            } = &mut state.overlay
            {
                *selected = 0;
                *sessions = Some(list);
                *unreadable = broken;
            }
            Vec::new()
        }
        Action::EffectFailed(message) => {
            if let Overlay::Export(dialog) = &mut state.overlay {
                dialog.writing = false;
            }
            state.log_line(Level::Error, message);
            Vec::new()
        }
    }
}

fn on_key(state: &mut State, command: KeyCommand) -> Vec<Effect> {
    // Inside a dialog, the movement keys move its cursor; all else waits.
    match &mut state.overlay {
        Overlay::None => {}
        Overlay::Export(dialog) => {
            match command {
                KeyCommand::NextPanel => dialog.next_field(),
                KeyCommand::Up => dialog.step(false),
                KeyCommand::Down => dialog.step(true),
                _ => {}
            }
            return Vec::new();
        }
        Overlay::Open {
            sessions: Some(list),
            selected,
            ..
        } => {
            match command {
                KeyCommand::Up => *selected = selected.saturating_sub(1),
                KeyCommand::Down => *selected = (*selected + 1).min(list.len().saturating_sub(1)),
                _ => {}
            }
            return Vec::new();
        }
        Overlay::ConfirmQuit if command == KeyCommand::Quit => {
            state.overlay = Overlay::None;
            return quit(state);
        }
        Overlay::ConfirmQuit if command == KeyCommand::Save => {
            state.overlay = Overlay::None;
            return vec![Effect::Save];
        }
        _ => return Vec::new(),
    }
    match command {
        KeyCommand::Run => run(state),
        KeyCommand::Accept => accept(state),
        KeyCommand::Reject => reject(state),
        KeyCommand::Retrigger => retrigger(state),
        KeyCommand::Edit => {
            match state.segments.get(state.selected_segment) {
                Some(row) => {
                    state.overlay = Overlay::Edit {
                        segment: state.selected_segment,
                        text: prompt_editor(&row.segment.text),
                    }
                }
                None => nothing_yet(state, "edit"),
            }
            Vec::new()
        }
        KeyCommand::Prompt => {
            state.focus = Panel::Prompt;
            Vec::new()
        }
        KeyCommand::Play => {
            state.preview.playing = !state.preview.playing;
            Vec::new()
        }
        KeyCommand::FrameBack => {
            step_frames(state, -1);
            Vec::new()
        }
        KeyCommand::FrameForward => {
            step_frames(state, 1);
            Vec::new()
        }
        KeyCommand::SegmentBack => {
            jump_segment(state, -1);
            Vec::new()
        }
        KeyCommand::SegmentForward => {
            jump_segment(state, 1);
            Vec::new()
        }
        KeyCommand::Slower => {
            set_speed(state, 0.5);
            Vec::new()
        }
        KeyCommand::Faster => {
            set_speed(state, 2.0);
            Vec::new()
        }
        KeyCommand::Physics => {
            toggle_physics(state);
            Vec::new()
        }
        KeyCommand::Up => move_cursor(state, -1),
        KeyCommand::Down => move_cursor(state, 1),
        KeyCommand::OrbitLeft => {
            state.preview.camera.orbit(-ORBIT_STEP);
            Vec::new()
        }
        KeyCommand::OrbitRight => {
            state.preview.camera.orbit(ORBIT_STEP);
            Vec::new()
        }
        KeyCommand::ZoomIn => {
            zoom(state, 1.0 / ZOOM_STEP);
            Vec::new()
        }
        KeyCommand::ZoomOut => {
            zoom(state, ZOOM_STEP);
            Vec::new()
        }
        KeyCommand::NextPanel => {
            state.focus = state.focus.next();
            Vec::new()
        }
        KeyCommand::Export => {
            if state.progress().0 == 0 {
                nothing_yet(state, "export");
            } else {
                let path = state.default_export_path(ExportFormat::Bvh);
                state.overlay = Overlay::Export(ExportDialog::new(
                    &path.display().to_string(),
                    state.export.clone(),
                ));
            }
            Vec::new()
        }
        KeyCommand::Save => {
            if state.run_prompt.is_none() {
                nothing_yet(state, "save");
                Vec::new()
            } else {
                vec![Effect::Save]
            }
        }
        KeyCommand::Open => {
            state.overlay = Overlay::Open {
                sessions: None,
                unreadable: Vec::new(),
                selected: 0,
            };
            vec![Effect::ListSessions]
        }
        KeyCommand::Log => {
            state.show_log = !state.show_log;
            Vec::new()
        }
        KeyCommand::Help => {
            state.overlay = Overlay::Help;
            Vec::new()
        }
        KeyCommand::Quit => {
            if state.unsaved {
                state.overlay = Overlay::ConfirmQuit;
                Vec::new()
            } else {
                quit(state)
            }
        }
    }
}

/// Fastest and slowest playback.
const SPEED_RANGE: (f32, f32) = (0.125, 4.0);

/// Pauses and moves the playhead `delta` frames, wrapping around.
fn step_frames(state: &mut State, delta: isize) {
    let Some(motion) = state.preview.motion.as_ref().filter(|m| !m.is_empty()) else {
        return;
    };
    let (len, fps) = (motion.len() as isize, motion.fps);
    let at = state.playhead_frame().unwrap_or(0) as isize;
    let frame = (at + delta).rem_euclid(len);
    state.preview.playing = false;
    // The middle of the frame, so rounding never lands on its neighbour.
    state.preview.time = (frame as f32 + 0.5) / fps;
}

/// Moves the playhead to the start of the previous or next segment.
fn jump_segment(state: &mut State, delta: isize) {
    let Some(fps) = state.preview.motion.as_ref().map(|m| m.fps) else {
        return;
    };
    let Some(frame) = state.playhead_frame() else {
        return;
    };
    let starts: Vec<usize> = state
        .segment_starts()
        .into_iter()
        .zip(&state.segments)
        .filter(|(_, row)| row.segment.token_count() > 0)
        .map(|(start, _)| start)
        .collect();
    // The segment under the playhead is the last one starting at or before it.
    let current = starts.iter().rposition(|&s| s <= frame).unwrap_or(0);
    let target = (current as isize + delta).clamp(0, starts.len() as isize - 1);
    if let Some(&start) = starts.get(target as usize) {
        state.preview.time = (start as f32 + 0.5) / fps;
    }
}

/// Closest and farthest zoom, as multiples of the framing distance.
const ZOOM_RANGE: (f32, f32) = (0.4, 8.0);

fn zoom(state: &mut State, factor: f32) {
    let (closest, farthest) = ZOOM_RANGE;
    state.preview.zoom = (state.preview.zoom * factor).clamp(closest, farthest);
}

fn set_speed(state: &mut State, factor: f32) {
    let (slowest, fastest) = SPEED_RANGE;
    state.preview.speed = (state.preview.speed * factor).clamp(slowest, fastest);
    state.message = Some((
        Level::Info,
        format!("Preview speed ×{}", state.preview.speed),
    ));
}

fn toggle_physics(state: &mut State) {
    state.preview.show_physics = !state.preview.show_physics;
    let text = if !state.preview.show_physics {
        "Physics overlay off".to_string()
    } else if state.preview.simulated.is_empty() {
        "Physics overlay on: no simulated step yet (opened sessions keep no simulation)".to_string()
    } else {
        "Physics overlay on: the simulated body in its own colour over the target".to_string()
    };
    state.message = Some((Level::Info, text));
}

fn nothing_yet(state: &mut State, what: &str) {
    state.message = Some((
        Level::Warning,
        format!("Nothing to {what} yet: type a prompt and press Enter to run it"),
    ));
}

fn quit(state: &mut State) -> Vec<Effect> {
    state.quit = true;
    vec![Effect::Quit]
}

fn reset_run(state: &mut State, prompt: &str) {
    state.run_prompt = Some(prompt.to_string());
    state.cot.clear();
    state.session = None;
    state.session_id = None;
    state.segments.clear();
    state.selected_segment = 0;
    state.step = None;
    state.selected_candidate = 0;
    state.rewards.clear();
    state.preview.motion = None;
    state.preview.candidate = None;
    state.preview.simulated.clear();
    state.preview.time = 0.0;
    state.run_started = Some(state.clock);
}

fn run(state: &mut State) -> Vec<Effect> {
    if state.phase.is_running() {
        state.message = Some((
            Level::Warning,
            "A run is in progress: steer it with a/r/t/e, or quit with q".to_string(),
        ));
        return Vec::new();
    }
    let prompt = state.prompt_text();
    if prompt.is_empty() {
        state.focus = Panel::Prompt;
        state.message = Some((
            Level::Warning,
            "The prompt is empty: type what the body should do, e.g. \"he walks forward, then jumps, then waves\"".to_string(),
        ));
        return Vec::new();
    }
    reset_run(state, &prompt);
    state.phase = Phase::Planning;
    state.focus = Panel::Segments;
    state.log_line(Level::Info, format!("Run: {prompt}"));
    vec![Effect::Start { prompt }]
}

fn selected_row(state: &mut State, what: &str) -> Option<usize> {
    if state.segments.get(state.selected_segment).is_some() {
        Some(state.selected_segment)
    } else {
        nothing_yet(state, what);
        None
    }
}

fn accept(state: &mut State) -> Vec<Effect> {
    let Some(i) = selected_row(state, "accept") else {
        return Vec::new();
    };
    let row = &mut state.segments[i];
    match row.segment.status {
        SegmentStatus::Done => {
            row.segment.status = SegmentStatus::Accepted;
            row.rejected = false;
            let text = row.segment.text.clone();
            state.log_line(Level::Info, format!("Accepted segment {}: {text}", i + 1));
            // Move on to the next segment to review.
            if i + 1 < state.segments.len() {
                state.selected_segment = i + 1;
            }
            vec![Effect::Engine(Command::Accept(i))]
        }
        SegmentStatus::Accepted => {
            state.message = Some((
                Level::Info,
                format!("Segment {} is already accepted", i + 1),
            ));
            Vec::new()
        }
        SegmentStatus::Pending | SegmentStatus::Running => {
            state.message = Some((
                Level::Warning,
                format!(
                    "Segment {} is not generated yet: accept it once it reads \"chosen\"",
                    i + 1
                ),
            ));
            Vec::new()
        }
    }
}

/// Drops the tokens of segment `i` and everything after, as the engine does
/// on a reject or an edit.
fn clear_from(state: &mut State, i: usize) {
    for row in state.segments.iter_mut().skip(i) {
        row.segment.status = SegmentStatus::Pending;
        row.segment.steps.clear();
        row.segment.flagged = false;
    }
    state.step = None;
    state.preview.candidate = None;
    if matches!(state.phase, Phase::Finished(_) | Phase::Failed(_)) {
        state.phase = Phase::Generating;
    }
}

fn reject(state: &mut State) -> Vec<Effect> {
    let Some(i) = selected_row(state, "reject") else {
        return Vec::new();
    };
    if state.segments[i].segment.status == SegmentStatus::Pending {
        state.message = Some((
            Level::Warning,
            format!("Segment {} has nothing generated to reject yet", i + 1),
        ));
        return Vec::new();
    }
    clear_from(state, i);
    state.segments[i].rejected = true;
    state.log_line(
        Level::Info,
        format!("Rejected segment {}: it is generated again", i + 1),
    );
    vec![Effect::Engine(Command::Reject(i))]
}

fn retrigger(state: &mut State) -> Vec<Effect> {
    let Some(i) = selected_row(state, "re-trigger") else {
        return Vec::new();
    };
    if state.segments[i].segment.status != SegmentStatus::Running {
        state.message = Some((
            Level::Warning,
            format!(
                "Segment {} has no step in flight: re-trigger works while it is generating; reject (r) regenerates a finished one",
                i + 1
            ),
        ));
        return Vec::new();
    }
    vec![Effect::Engine(Command::Retrigger(i))]
}

fn move_cursor(state: &mut State, delta: isize) -> Vec<Effect> {
    let step_by = |at: usize, len: usize| -> usize {
        if len == 0 {
            0
        } else {
            (at as isize + delta).clamp(0, len as isize - 1) as usize
        }
    };
    match state.focus {
        Panel::Candidates => {
            let Some(step) = &state.step else {
                return Vec::new();
            };
            let (segment, step_index, len) = (step.segment, step.step, step.candidates.len());
            state.selected_candidate = step_by(state.selected_candidate, len);
            highlight_candidate(state, segment, step_index)
        }
        _ => {
            state.selected_segment = step_by(state.selected_segment, state.segments.len());
            Vec::new()
        }
    }
}

/// Asks for the highlighted candidate's motion unless it is already shown.
fn highlight_candidate(state: &mut State, segment: usize, step: usize) -> Vec<Effect> {
    let index = state.selected_candidate;
    let shown = state.preview.candidate.as_ref().map(|(key, _)| *key);
    let scored = state.highlighted_candidate().is_some();
    if scored && shown != Some((segment, step, index)) {
        vec![Effect::DecodeCandidate {
            segment,
            step,
            index,
        }]
    } else {
        Vec::new()
    }
}

fn on_cancel(state: &mut State) {
    match state.overlay {
        Overlay::None => {
            if state.focus == Panel::Prompt {
                state.focus = Panel::Segments;
            } else if state.show_log {
                state.show_log = false;
            } else {
                state.message = None;
            }
        }
        _ => state.overlay = Overlay::None,
    }
}

fn on_confirm(state: &mut State) -> Vec<Effect> {
    match std::mem::replace(&mut state.overlay, Overlay::None) {
        Overlay::Export(mut dialog) => {
            let path = dialog.path.lines().join("").trim().to_string();
            if path.is_empty() {
                state.message = Some((
                    Level::Warning,
                    "Type a path to write the export to".to_string(),
                ));
                state.overlay = Overlay::Export(dialog);
                return Vec::new();
            }
            let format = dialog.format;
            let options = dialog.options.clone();
            dialog.writing = true;
            state.overlay = Overlay::Export(dialog);
            vec![Effect::Export {
                format,
                path: path.into(),
                options,
            }]
        }
        Overlay::Edit { segment, text } => {
            let new_text = text.lines().join(" ").trim().to_string();
            let unchanged = state
                .segments
                .get(segment)
                .is_none_or(|row| row.segment.text == new_text);
            if new_text.is_empty() || unchanged {
                return Vec::new();
            }
            clear_from(state, segment);
            state.segments[segment].segment.text = new_text.clone();
            state.log_line(
                Level::Info,
                format!("Edited segment {}: {new_text}", segment + 1),
            );
            vec![Effect::Engine(Command::Edit(segment, new_text))]
        }
        Overlay::Open {
            sessions: Some(list),
            selected,
            ..
        } => match list.get(selected) {
            Some(entry) if state.phase.is_running() => {
                state.overlay = Overlay::ConfirmOpen {
                    id: entry.id.clone(),
                };
                Vec::new()
            }
            Some(entry) => vec![Effect::Open {
                id: entry.id.clone(),
            }],
            None => Vec::new(),
        },
        Overlay::ConfirmOpen { id } => vec![Effect::Open { id }],
        Overlay::ConfirmQuit => quit(state),
        other => {
            state.overlay = other;
            Vec::new()
        }
    }
}

fn on_tick(state: &mut State, dt: f32) {
    let dt = if dt.is_finite() { dt.max(0.0) } else { 0.0 };
    state.clock += dt;
    if !state.preview.playing {
        return;
    }
    if let Some(motion) = &state.preview.motion {
        let duration = motion.duration();
        state.preview.time = if duration > 0.0 {
            (state.preview.time + dt * state.preview.speed) % duration
        } else {
            0.0
        };
    }
}

fn segment_mut(state: &mut State, i: usize) -> Option<&mut SegmentState> {
    state.segments.get_mut(i).map(|row| &mut row.segment)
}

/// R_total of each kept step, in order: what the reward chart shows.
fn step_rewards(segments: &[SegmentState], beta: f32) -> Vec<f32> {
    segments
        .iter()
        .flat_map(|s| s.steps.iter().map(|st| st.r_phy + beta * st.r_sem))
        .collect()
}

fn on_event(state: &mut State, event: Event) -> Vec<Effect> {
    match event {
        Event::PlanReady { cot, segments } => {
            state.cot = cot;
            let list: Vec<String> = segments.iter().map(|s| s.text.clone()).collect();
            // A reject or a back-off sends the same plan with fewer steps:
            // the rewards of the steps it dropped go with them.
            let replanned = state.segments.iter().map(|r| &r.segment.text).ne(&list);
            state.rewards = step_rewards(&segments, state.settings.beta);
            state.segments = segments
                .into_iter()
                .map(|segment| SegmentRow {
                    segment,
                    rejected: false,
                })
                .collect();
            state.selected_segment = state
                .selected_segment
                .min(state.segments.len().saturating_sub(1));
            // A re-plan drops steps: their simulation goes with them.
            let kept: Vec<usize> = state
                .segments
                .iter()
                .map(|r| r.segment.steps.len())
                .collect();
            state
                .preview
                .simulated
                .retain(|(segment, step), _| kept.get(*segment).is_some_and(|n| step < n));
            if state.phase == Phase::Planning {
                state.phase = Phase::Generating;
            }
            if replanned {
                state.log_line(
                    Level::Info,
                    format!("Plan: {} segments: {}", list.len(), list.join(", ")),
                );
            }
            Vec::new()
        }
        Event::StepStarted { segment, step } => {
            if let Some(row) = state.segments.get_mut(segment) {
                row.rejected = false;
                row.segment.status = SegmentStatus::Running;
            }
            state.step = Some(StepView {
                segment,
                step,
                candidates: vec![None; state.settings.effective_candidates()],
                chosen: None,
                retriggers: Vec::new(),
            });
            state.selected_candidate = 0;
            state.preview.candidate = None;
            if matches!(state.phase, Phase::Planning | Phase::Finished(_)) {
                state.phase = Phase::Generating;
            }
            Vec::new()
        }
        Event::CandidateScored {
            segment,
            step,
            index,
            candidate,
        } => {
            let Some(view) = state
                .step
                .as_mut()
                .filter(|v| v.segment == segment && v.step == step)
            else {
                return Vec::new();
            };
            if view.candidates.len() <= index {
                view.candidates.resize(index + 1, None);
            }
            view.candidates[index] = Some(candidate);
            if index == state.selected_candidate {
                highlight_candidate(state, segment, step)
            } else {
                Vec::new()
            }
        }
        Event::StepSelected {
            segment,
            step,
            chosen,
            record,
            candidate,
            flagged,
            simulated,
        } => {
            if let Some(view) = state
                .step
                .as_mut()
                .filter(|v| v.segment == segment && v.step == step)
            {
                view.chosen = Some((chosen, candidate));
            }
            state
                .rewards
                .push(record.r_phy + state.settings.beta * record.r_sem);
            match simulated {
                Some(motion) => {
                    state.preview.simulated.insert((segment, step), motion);
                }
                None => {
                    state.preview.simulated.remove(&(segment, step));
                }
            }
            if let Some(s) = segment_mut(state, segment) {
                s.steps.truncate(step);
                s.steps.push(record);
                s.flagged |= flagged;
            }
            state.selected_candidate = chosen;
            state.unsaved = true;
            Vec::new()
        }
        Event::Retriggered {
            segment,
            step,
            attempt,
            reason,
        } => {
            if let Some(view) = state
                .step
                .as_mut()
                .filter(|v| v.segment == segment && v.step == step)
            {
                view.retriggers.push((attempt, reason.clone()));
                view.candidates.iter_mut().for_each(|c| *c = None);
            }
            state.preview.candidate = None;
            state.log_line(
                Level::Info,
                format!(
                    "Segment {} step {}: re-trigger {attempt} ({reason})",
                    segment + 1,
                    step + 1
                ),
            );
            Vec::new()
        }
        Event::SegmentDone {
            segment,
            state: done,
        } => {
            if let Some(row) = state.segments.get_mut(segment) {
                // Accepting is the user's mark; the rest is the engine's.
                let accepted = row.segment.status == SegmentStatus::Accepted;
                row.segment = done;
                if accepted {
                    row.segment.status = SegmentStatus::Accepted;
                }
                let s = &row.segment;
                let mut note = String::new();
                if s.steps.iter().any(|st| st.fell) {
                    note.push_str(" (the simulated body fell in it)");
                }
                if s.flagged {
                    note.push_str(" (flagged: the words matched poorly; r regenerates it)");
                }
                let text = format!("Segment {} done: {}{note}", segment + 1, s.text);
                state.log_line(Level::Info, text);
            }
            Vec::new()
        }
        Event::Finished { summary, session } => {
            state.session = Some(session);
            state.log_line(
                Level::Info,
                format!(
                    "Finished: {} segments, {} tokens, R_phy {:.2}, R_sem {:.2}. Review with j/k, a accepts, r rejects, x exports",
                    summary.segments, summary.tokens, summary.r_phy, summary.r_sem
                ),
            );
            state.phase = Phase::Finished(summary);
            state.preview.candidate = None;
            Vec::new()
        }
        Event::Paused => {
            state.phase = Phase::Paused;
            Vec::new()
        }
        Event::Resumed => {
            state.phase = Phase::Generating;
            Vec::new()
        }
        Event::Cancelled => {
            state.phase = Phase::Failed("cancelled".to_string());
            state.log_line(
                Level::Info,
                "The run was cancelled; the session is saved as it stands",
            );
            Vec::new()
        }
        Event::Warning(text) => {
            state.log_line(Level::Warning, text);
            Vec::new()
        }
        Event::Failed(text) => {
            state.log_line(Level::Error, text.clone());
            state.phase = Phase::Failed(text);
            Vec::new()
        }
    }
}
