//! `icmpg bench tui`: the time from launch to the first frame (the real
//! binary in a 160x48 tmux pane), and the time to render one 160x48 frame
//! in the middle of a real run (offline backend) with the physics overlay
//! on, median over many frames.

use crate::cli::GlobalArgs;
use anyhow::Context;
use icmpg::config::Config;
use icmpg::mpg::{Engine, Event, Parts};
use icmpg::tui::app::{Backend, Panel};
use icmpg::tui::view::{ViewContext, draw};
use icmpg::tui::{Action, Keymap, State, Theme, update};
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use std::io::Write;
use std::process::Command;
use std::sync::Arc;
use std::time::{Duration, Instant};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Frames to render and time.
    #[arg(long, default_value_t = 500)]
    pub frames: usize,
    #[arg(long, default_value = "he walks forward, then jumps, then waves")]
    pub prompt: String,
    /// Launches to time to the first frame (needs tmux; 0 skips).
    #[arg(long, default_value_t = 5)]
    pub launches: usize,
}

/// Stops feeding engine events once this many steps are chosen, leaving
/// the UI mid-run with a plan, a history and a step's candidates.
const STEPS_BEFORE_TIMING: usize = 3;

pub fn run(global: &GlobalArgs, args: Args) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    first_frame(&mut out, global, args.launches)?;
    let config = &Config::load(global.config.as_deref()).context("loading the settings")?;
    let parts = Arc::new(Parts::from_config(config).context("loading the parts")?);
    let names = parts.backends();
    let mut state = State::new(
        config.mpg.clone(),
        Backend {
            planner: names.planner,
            generator: names.generator,
            model: String::new(),
            library: parts.build_summary(),
        },
        std::env::temp_dir(),
    );
    state.prompt = icmpg::tui::app::prompt_editor(&args.prompt);
    update(&mut state, Action::Key(icmpg::tui::KeyCommand::Run));
    let runtime = tokio::runtime::Runtime::new().context("starting tokio")?;
    runtime.block_on(async {
        let mut handle = Engine::start(parts.clone(), &args.prompt, config.mpg.clone());
        let mut chosen = 0;
        while let Some(event) = handle.events.recv().await {
            let started = matches!(event, Event::StepStarted { .. });
            let done = matches!(event, Event::Finished { .. } | Event::Failed(_));
            chosen += usize::from(matches!(event, Event::StepSelected { .. }));
            update(&mut state, Action::Engine(event));
            // Mid-step: the step after the last timed one has started and
            // its first candidates are in.
            if (started && chosen >= STEPS_BEFORE_TIMING) || done {
                for _ in 0..4 {
                    match handle.events.recv().await {
                        Some(e) => {
                            update(&mut state, Action::Engine(e));
                        }
                        None => break,
                    }
                }
                break;
            }
        }
        let _ = handle.commands.send(icmpg::mpg::Command::Cancel).await;
    });
    let tokens: Vec<_> = state
        .segments
        .iter()
        .flat_map(|r| r.segment.tokens())
        .collect();
    update(&mut state, Action::PreviewMotion(parts.decode(&tokens)));
    state.focus = Panel::Candidates;
    update(&mut state, Action::Key(icmpg::tui::KeyCommand::Physics));
    let simulated = state.preview.simulated.len();

    let theme = Theme::default();
    let keymap = Keymap::default();
    let mut terminal = Terminal::new(TestBackend::new(160, 48)).context("test backend")?;
    let mut times = Vec::with_capacity(args.frames);
    for _ in 0..args.frames.max(1) {
        // A new playhead position each frame, as when the preview plays.
        update(&mut state, Action::Tick { dt: 1.0 / 30.0 });
        let start = Instant::now();
        terminal
            .draw(|frame| {
                draw(
                    &ViewContext {
                        state: &state,
                        theme: &theme,
                        keymap: &keymap,
                        picker: None,
                    },
                    frame,
                )
            })
            .context("drawing")?;
        times.push(start.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    let at = |q: f64| times[((times.len() - 1) as f64 * q).round() as usize];
    let scored = state
        .step
        .as_ref()
        .map(|s| s.candidates.iter().flatten().count())
        .unwrap_or(0);
    writeln!(
        out,
        "tui: one 160x48 frame mid-run, physics overlay on ({} segments, {} steps chosen, {simulated} with their simulation, {scored} candidates scored in the step shown)",
        state.segments.len(),
        state.rewards.len()
    )?;
    writeln!(
        out,
        "  median {:.3} ms, p90 {:.3} ms, max {:.3} ms over {} frames (goal: at most 2 ms)",
        at(0.5),
        at(0.9),
        at(1.0),
        times.len()
    )?;
    Ok(())
}

/// What the first frame always shows.
const FIRST_FRAME_TEXT: &str = "Type what the body should do";

/// Launches the binary in a detached 160x48 tmux pane `launches` times and
/// times each from `new-session` to the first frame on the pane.
fn first_frame(
    stdout: &mut impl Write,
    global: &GlobalArgs,
    launches: usize,
) -> anyhow::Result<()> {
    if launches == 0 {
        return Ok(());
    }
    let tmux_works = Command::new("tmux")
        .arg("-V")
        .output()
        .is_ok_and(|o| o.status.success());
    if !tmux_works {
        writeln!(
            stdout,
            "tui: time to first frame not measured: tmux is not installed"
        )?;
        return Ok(());
    }
    let exe = std::env::current_exe().context("finding this binary")?;
    let mut command = format!("'{}'", exe.display().to_string().replace('\'', "'\\''"));
    if let Some(config) = &global.config {
        command.push_str(&format!(
            " --config '{}'",
            config.display().to_string().replace('\'', "'\\''")
        ));
    }
    let mut times = Vec::with_capacity(launches);
    for launch in 0..launches {
        // A server of its own each time: a killed one takes a moment to go.
        let socket = format!("icmpg-bench-{}-{launch}", std::process::id());
        let tmux = |args: &[&str]| {
            Command::new("tmux")
                .arg("-L")
                .arg(&socket)
                .args(args)
                .output()
        };
        let start = Instant::now();
        let out = tmux(&[
            "new-session",
            "-d",
            "-s",
            "bench",
            "-x",
            "160",
            "-y",
            "48",
            &command,
        ])
        .context("starting tmux")?;
        anyhow::ensure!(
            out.status.success(),
            "tmux new-session failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let shown = loop {
            let screen =
                tmux(&["capture-pane", "-p", "-t", "bench"]).context("reading the pane")?;
            if String::from_utf8_lossy(&screen.stdout).contains(FIRST_FRAME_TEXT) {
                break Some(start.elapsed());
            }
            if start.elapsed() > Duration::from_secs(10) {
                break None;
            }
            std::thread::sleep(Duration::from_millis(1));
        };
        let _ = tmux(&["kill-server"]);
        let shown = shown.context("the UI showed no first frame within 10 s")?;
        times.push(shown.as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    writeln!(
        stdout,
        "tui: time to first frame in a 160x48 tmux pane: median {:.1} ms, max {:.1} ms over {} launches (goal: at most 150 ms)",
        times[times.len() / 2],
        times[times.len() - 1],
        times.len()
    )?;
    Ok(())
}
