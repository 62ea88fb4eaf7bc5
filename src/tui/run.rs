//! The event loop: terminal input first, then engine events and the results
//! of effects; the screen redrawn at most `fps` times a second from the
//! state as it stands. The engine runs on tokio tasks and never waits on
//! the screen.

use crate::config::Config;
use crate::motion::{Motion, TOOL_FPS};
use crate::mpg::{Command, Engine, EngineHandle, Event, Parts, Session};
use crate::physics::{KinematicMetrics, kinematic_metrics_on};
use crate::tokens::Token;
use crate::tui::action::{Action, Backend, Effect, ExportFormat, SessionEntry};
use crate::tui::app::State;
use crate::tui::keymap::{Keymap, translate};
use crate::tui::terminal::{self, Screen};
use crate::tui::theme::Theme;
use crate::tui::view::{ViewContext, draw};
use crate::tui::{TuiError, update};
use crossterm::event::{Event as TermEvent, EventStream};
use futures_util::StreamExt;
use ratatui_image::picker::Picker;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::mpsc;

/// How the UI starts.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Overrides `[tui] theme`.
    pub theme: Option<String>,
    /// Text to put in the prompt editor.
    pub prompt: Option<String>,
    /// Where the export dialog proposes to write (the working directory).
    pub export_dir: PathBuf,
}

/// Opens the UI in this terminal and runs until the user quits.
pub fn run(config: Config, options: RunOptions) -> Result<(), TuiError> {
    let keymap = Keymap::with_overrides(&config.tui.keys)?;
    let theme_name = options
        .theme
        .clone()
        .unwrap_or_else(|| config.tui.theme.clone());
    let themes_dir = crate::io::paths::config_dir().map(|d| d.join("themes"));
    let theme = Theme::load(&theme_name, themes_dir.as_deref())?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()?;
    let mut screen = terminal::setup()?;
    // Found from the environment: a query would wait on terminals that never
    // answer and read the keys typed meanwhile.
    let picker = terminal::image_picker(config.tui.preview);
    let mut state = State::new(
        config.mpg.clone(),
        Backend::default(),
        options.export_dir.clone(),
    );
    if let Some(prompt) = &options.prompt {
        state.prompt = crate::tui::app::prompt_editor(prompt);
    }
    state.export = config.export.clone();
    let outcome = runtime.block_on(event_loop(
        &mut screen,
        &mut state,
        config,
        Look {
            keymap,
            theme,
            picker,
        },
    ));
    terminal::restore();
    // Whatever the engine's tasks still hold (a rollout in flight) may not
    // keep the process open: the engine saved before it stopped.
    runtime.shutdown_timeout(Duration::from_millis(200));
    outcome
}

/// How long quitting waits for the engine to save and stop.
const STOP_WAIT: Duration = Duration::from_secs(3);

/// Asks the engine to stop and save, and waits until it has: its event
/// channel closes once the save after the cancel is written. `false` when
/// it did not stop within `STOP_WAIT`.
pub async fn stop_engine(mut handle: EngineHandle) -> bool {
    let stopped = async {
        // A closed command channel means the engine has already ended.
        let _ = handle.commands.send(Command::Cancel).await;
        while handle.events.recv().await.is_some() {}
    };
    tokio::time::timeout(STOP_WAIT, stopped).await.is_ok()
}

/// Why an effect could not be carried out (shown in the status line).
#[derive(Debug, thiserror::Error)]
enum EffectError {
    #[error(transparent)]
    Session(#[from] crate::mpg::session::SessionError),
    #[error("{0}")]
    Export(String),
}

/// What the background work reports to the loop besides actions.
enum Report {
    Action(Action),
    Parts(Arc<Parts>),
    /// The parts could not load; what waited on them is dropped.
    PartsFailed(String),
    Started(EngineHandle),
}

struct Loop {
    config: Config,
    parts: Option<Arc<Parts>>,
    engine: Option<EngineHandle>,
    /// The run waiting for the parts to load.
    pending_run: Option<PendingRun>,
    /// The export waiting for the parts (the codebook) to load.
    pending_export: Option<(ExportFormat, PathBuf, crate::io::ExportSettings)>,
    loading: bool,
    reports: mpsc::UnboundedSender<Report>,
    /// Chosen tokens the preview was last decoded from.
    previewed: Vec<Token>,
}

/// A run asked for before the parts were there.
enum PendingRun {
    Start(String),
    Resume(Box<Session>),
}

/// How the screen is drawn, fixed for the session.
struct Look {
    keymap: Keymap,
    theme: Theme,
    picker: Option<Picker>,
}

async fn event_loop(
    screen: &mut Screen,
    state: &mut State,
    config: Config,
    look: Look,
) -> Result<(), TuiError> {
    let Look {
        keymap,
        theme,
        picker,
    } = look;
    let (reports, mut report_rx) = mpsc::unbounded_channel();
    let fps = config.tui.fps.clamp(1, 120);
    let mut lp = Loop {
        config,
        parts: None,
        engine: None,
        pending_run: None,
        pending_export: None,
        loading: false,
        reports,
        previewed: Vec::new(),
    };
    let mut input = EventStream::new();
    let mut frame_timer = tokio::time::interval(Duration::from_secs_f32(1.0 / fps as f32));
    frame_timer.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let mut last_tick = Instant::now();
    let mut dirty = true;
    let (mut sigterm, mut sigint) = signals()?;

    while !state.quit {
        tokio::select! {
            biased;
            event = input.next() => match event {
                Some(Ok(TermEvent::Key(key))) => {
                    if let Some(action) = translate(&keymap, state, key) {
                        apply(&mut lp, state, action);
                        dirty = true;
                    }
                }
                Some(Ok(TermEvent::Resize(_, _))) => {
                    screen.autoresize()?;
                    dirty = true;
                }
                Some(Ok(_)) => {}
                Some(Err(err)) => return Err(TuiError::Terminal(err)),
                None => break,
            },
            _ = sigterm.recv() => quit_now(state),
            _ = sigint.recv() => quit_now(state),
            Some(report) = report_rx.recv() => {
                match report {
                    Report::Action(action) => apply(&mut lp, state, action),
                    Report::Parts(parts) => {
                        lp.loading = false;
                        let names = parts.backends();
                        let model = match lp.config.llm.backend {
                            crate::llm::BackendKind::Offline => String::new(),
                            _ => lp.config.llm.model.clone(),
                        };
                        apply(&mut lp, state, Action::BackendReady(Backend {
                            planner: names.planner,
                            generator: names.generator,
                            model,
                            library: parts.build_summary(),
                        }));
                        lp.parts = Some(parts);
                        if let Some(run) = lp.pending_run.take() {
                            start(&mut lp, state, run);
                        }
                        if let Some((format, path, options)) = lp.pending_export.take() {
                            perform(&mut lp, state, Effect::Export { format, path, options });
                        }
                        refresh_preview(&mut lp, state);
                    }
                    Report::PartsFailed(message) => {
                        lp.loading = false;
                        lp.pending_run = None;
                        if lp.pending_export.take().is_some() {
                            apply(&mut lp, state, Action::EffectFailed(message.clone()));
                        }
                        apply(&mut lp, state, Action::Engine(Event::Failed(message)));
                    }
                    Report::Started(handle) => {
                        let session_id = handle.session_id.clone();
                        lp.engine = Some(handle);
                        apply(&mut lp, state, Action::RunStarted { session_id });
                    }
                }
                dirty = true;
            },
            event = next_engine_event(&mut lp.engine) => {
                match event {
                    Some(event) => apply(&mut lp, state, Action::Engine(event)),
                    None => lp.engine = None,
                }
                dirty = true;
            },
            _ = frame_timer.tick() => {
                let now = Instant::now();
                let dt = now.duration_since(last_tick).as_secs_f32();
                last_tick = now;
                let animating = state.preview.playing && state.preview.motion.is_some();
                apply(&mut lp, state, Action::Tick { dt });
                if dirty || animating || state.phase.is_running() {
                    let ctx = ViewContext {
                        state,
                        theme: &theme,
                        keymap: &keymap,
                        picker: picker.as_ref(),
                    };
                    screen.draw(|frame| draw(&ctx, frame))?;
                    dirty = false;
                }
            },
        }
    }
    if let Some(handle) = lp.engine.take()
        && !stop_engine(handle).await
    {
        eprintln!(
            "icmpg: the engine did not stop within {} s; its last autosave is what the session holds",
            STOP_WAIT.as_secs()
        );
    }
    Ok(())
}

#[cfg(unix)]
fn signals() -> std::io::Result<(tokio::signal::unix::Signal, tokio::signal::unix::Signal)> {
    use tokio::signal::unix::{SignalKind, signal};
    Ok((
        signal(SignalKind::terminate())?,
        signal(SignalKind::interrupt())?,
    ))
}

/// A signal quits without asking; the loop's end stops the engine.
fn quit_now(state: &mut State) {
    state.quit = true;
}

async fn next_engine_event(engine: &mut Option<EngineHandle>) -> Option<Event> {
    match engine {
        Some(handle) => handle.events.recv().await,
        None => std::future::pending().await,
    }
}

/// `update`, then carry out its effects and keep the preview's motion in
/// step with the chosen tokens.
fn apply(lp: &mut Loop, state: &mut State, action: Action) {
    for effect in update(state, action) {
        perform(lp, state, effect);
    }
    refresh_preview(lp, state);
}

/// Decodes the chosen tokens for the preview when they changed (once the
/// codebook is there).
fn refresh_preview(lp: &mut Loop, state: &State) {
    let Some(parts) = lp.parts.clone() else {
        return;
    };
    let chosen: Vec<Token> = state
        .segments
        .iter()
        .flat_map(|r| r.segment.tokens())
        .collect();
    if chosen != lp.previewed {
        lp.previewed = chosen.clone();
        background(lp, move || Ok(Action::PreviewMotion(parts.decode(&chosen))));
    }
}

/// Runs `work` on the blocking pool and reports its action (or its error).
fn background(lp: &Loop, work: impl FnOnce() -> Result<Action, EffectError> + Send + 'static) {
    let reports = lp.reports.clone();
    tokio::task::spawn_blocking(move || {
        let action = work().unwrap_or_else(|e| Action::EffectFailed(e.to_string()));
        let _ = reports.send(Report::Action(action));
    });
}

fn perform(lp: &mut Loop, state: &mut State, effect: Effect) {
    match effect {
        Effect::Start { prompt } => begin(lp, state, PendingRun::Start(prompt)),
        Effect::Resume { session } => begin(lp, state, PendingRun::Resume(session)),
        Effect::LoadParts => {
            if lp.parts.is_none() {
                load_parts(lp);
            }
        }
        Effect::Engine(command) => match &lp.engine {
            Some(handle) => {
                if handle.commands.try_send(command).is_err() {
                    let _ = lp.reports.send(Report::Action(Action::EffectFailed(
                        "the engine is not taking commands (its run ended); press Enter to run again"
                            .to_string(),
                    )));
                }
            }
            None => {
                let _ = lp.reports.send(Report::Action(Action::EffectFailed(
                    "no run in progress: press Enter to run the prompt".to_string(),
                )));
            }
        },
        Effect::DecodeCandidate {
            segment,
            step,
            index,
        } => {
            let (Some(parts), Some((_, candidate))) =
                (lp.parts.clone(), state.highlighted_candidate())
            else {
                return;
            };
            let tokens = candidate.tokens.clone();
            // The candidate continues from the tokens chosen before its step.
            let prefix: Vec<Token> = state
                .segments
                .iter()
                .take(segment)
                .flat_map(|r| r.segment.tokens())
                .chain(
                    state
                        .segments
                        .get(segment)
                        .into_iter()
                        .flat_map(|r| r.segment.steps.iter().take(step))
                        .flat_map(|s| s.tokens.iter().copied()),
                )
                .collect();
            background(lp, move || {
                let mut all = prefix.clone();
                all.extend_from_slice(&tokens);
                let whole = parts.decode(&all);
                let start = (prefix.len() * crate::tokens::FRAMES_PER_TOKEN).min(whole.len());
                let motion = whole.slice(start..whole.len());
                Ok(Action::CandidatePreview {
                    segment,
                    step,
                    index,
                    motion,
                })
            });
        }
        Effect::Export {
            format,
            path,
            options,
        } => {
            let Some(parts) = lp.parts.clone() else {
                // An opened session has tokens but no decoder yet.
                lp.pending_export = Some((format, path, options));
                load_parts(lp);
                return;
            };
            let session = current_session(state);
            background(lp, move || {
                let phys_err = write_export(&parts, &session, format, &path, &options)
                    .map_err(EffectError::Export)?;
                Ok(Action::Exported {
                    path,
                    motion: options.motion,
                    phys_err,
                })
            });
        }
        Effect::Save => {
            let session = current_session(state);
            background(lp, move || {
                let path = crate::mpg::session::save(&session)?;
                Ok(Action::Saved { path })
            });
        }
        Effect::ListSessions => background(lp, || {
            let (infos, broken) = crate::mpg::session::list()?;
            Ok(Action::SessionsListed {
                sessions: infos
                    .into_iter()
                    .map(|i| SessionEntry {
                        id: i.id,
                        prompt: i.prompt,
                        finished: i.finished,
                    })
                    .collect(),
                unreadable: broken.iter().map(ToString::to_string).collect(),
            })
        }),
        Effect::Open { id } => {
            // The run on screen gives way (the user agreed): it saves first.
            if let Some(handle) = lp.engine.take() {
                tokio::spawn(stop_engine(handle));
            }
            background(lp, move || {
                let session = crate::mpg::session::load(&id)?;
                Ok(Action::SessionLoaded(Box::new(session)))
            })
        }
        // `update` has set `state.quit`: the loop ends there and stops the
        // engine on its way out.
        Effect::Quit => {}
    }
}

fn load_parts(lp: &mut Loop) {
    if lp.loading {
        return;
    }
    lp.loading = true;
    let config = lp.config.clone();
    let reports = lp.reports.clone();
    tokio::task::spawn_blocking(move || match Parts::from_config(&config) {
        Ok(parts) => {
            let _ = reports.send(Report::Parts(Arc::new(parts)));
        }
        Err(err) => {
            let _ = reports.send(Report::PartsFailed(format!(
                "could not load the motion library, codebook and models: {err}"
            )));
        }
    });
}

/// Ends the run in progress and starts `run`, once the parts are loaded.
fn begin(lp: &mut Loop, state: &State, run: PendingRun) {
    if let Some(handle) = lp.engine.take() {
        tokio::spawn(stop_engine(handle));
    }
    lp.previewed.clear();
    if lp.parts.is_some() {
        start(lp, state, run);
    } else {
        lp.pending_run = Some(run);
        load_parts(lp);
    }
}

fn start(lp: &mut Loop, state: &State, run: PendingRun) {
    let Some(parts) = lp.parts.clone() else {
        return;
    };
    let handle = match run {
        PendingRun::Start(prompt) => Engine::start(parts, &prompt, state.settings.clone()),
        PendingRun::Resume(session) => Engine::resume(parts, *session),
    };
    let _ = lp.reports.send(Report::Started(handle));
}

/// The session as the screen shows it: the engine's last save with the
/// segments as they stand now.
fn current_session(state: &State) -> Session {
    let prompt = state
        .run_prompt
        .clone()
        .unwrap_or_else(|| state.prompt_text());
    let mut session = state.session.as_deref().cloned().unwrap_or_else(|| {
        crate::mpg::session::new_session(&prompt, state.settings.clone(), Default::default())
    });
    session.cot = state.cot.clone();
    session.segments = state.segments.iter().map(|r| r.segment.clone()).collect();
    session
}

/// Writes the session's motion and returns the Phys-Err of the motion as
/// written (`None` for the JSON record).
fn write_export(
    parts: &Parts,
    session: &Session,
    format: ExportFormat,
    path: &Path,
    export: &crate::io::ExportSettings,
) -> Result<Option<KinematicMetrics>, String> {
    let tokens = session.tokens();
    if tokens.is_empty() && format.holds_motion() {
        return Err("nothing generated yet to export".to_string());
    }
    let motion = if format.holds_motion() {
        parts.decode(&tokens)
    } else {
        Motion::still(0, TOOL_FPS, Default::default())
    };
    let record = serde_json::to_value(session).map_err(|e| e.to_string())?;
    let extras = crate::io::npz::NpzExtras {
        text: Some(session.prompt.clone()),
        tokens: Some(tokens),
        props: session.props(),
    };
    let written = crate::io::export::export(
        path,
        &motion,
        &extras,
        Some(&record),
        export,
        crate::io::export::Body::Simulate(&parts.simulator),
    )
    .map_err(|e| e.to_string())?;
    Ok(written.map(|m| kinematic_metrics_on(&m.joints(), m.fps, &extras.props)))
}
