//! `icmpg generate`: one prompt to a motion file, headless.

use super::GlobalArgs;
use super::backend::BackendArgs;
use anyhow::{Context, bail};
use icmpg::config::Config;
use icmpg::io::ExportSettings;
pub use icmpg::io::export::Format;
use icmpg::io::export::{Body, MotionSource};
use icmpg::io::rig::{RestPose, Rig};
use icmpg::mpg::driver::SaveTo;
use icmpg::mpg::headless::{Drift, Outcome, run_to_end};
use icmpg::mpg::{Event, MpgSettings, session};
use icmpg::physics::{KinematicMetrics, Simulator};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// What the body should do, e.g. "walk forward, then jump and wave".
    #[arg(required_unless_present = "resume")]
    pub text: Option<String>,
    /// Where to write the motion; the extension picks the format (.bvh, .npz,
    /// .glb, .gltf, .json). Repeat for several files.
    #[arg(long, short, value_name = "FILE")]
    pub out: Vec<PathBuf>,
    #[command(flatten)]
    pub export: ExportArgs,
    /// Seed of every sampled choice (the same seed gives the same motion).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Print the result as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub loop_args: LoopArgs,
    /// Continue the saved session ID (see `icmpg sessions`) where it stopped.
    #[arg(long, value_name = "ID", conflicts_with = "text")]
    pub resume: Option<String>,
    #[command(flatten)]
    pub backend: BackendArgs,
    #[command(flatten)]
    pub library: super::library_args::LibraryArgs,
}

/// The loop's knobs as flags; unset ones keep the settings file's values.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct LoopArgs {
    /// Proposals a step.
    #[arg(long, value_name = "N")]
    pub candidates: Option<usize>,
    /// Tokens a step appends (H).
    #[arg(long, value_name = "H")]
    pub horizon: Option<usize>,
    /// Candidates kept by R_phy before the semantic choice.
    #[arg(long, value_name = "K")]
    pub top_k: Option<usize>,
    /// Weight of R_sem in the selection.
    #[arg(long, value_name = "B")]
    pub beta: Option<f32>,
    /// R_sem below this re-triggers a step (-1 never re-triggers).
    #[arg(long, value_name = "E", allow_negative_numbers = true)]
    pub epsilon: Option<f32>,
    /// The "without MPG" ablation: one candidate a step, no physics selection.
    #[arg(long)]
    pub open_loop: bool,
}

impl LoopArgs {
    /// `settings` with these flags applied (through `MpgSettings::set`, so
    /// the same ranges hold as everywhere).
    pub fn apply(&self, settings: &mut MpgSettings) -> anyhow::Result<()> {
        let numbers = [
            ("candidates", self.candidates.map(|v| v as f64)),
            ("horizon", self.horizon.map(|v| v as f64)),
            ("top_k", self.top_k.map(|v| v as f64)),
            ("beta", self.beta.map(f64::from)),
            ("epsilon", self.epsilon.map(f64::from)),
        ];
        for (name, value) in numbers {
            if let Some(v) = value {
                settings
                    .set(name, v)
                    .with_context(|| format!("--{}", name.replace('_', "-")))?;
            }
        }
        if self.open_loop {
            settings.open_loop = true;
        }
        Ok(())
    }
}

/// How files are written, as flags; unset ones keep the `[export]` settings.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ExportArgs {
    /// Which motion the files hold: kinematic (as decoded) or simulated (what
    /// the physics body did playing it back, PhysDiff's physics projection).
    #[arg(long, value_name = "MOTION")]
    pub motion: Option<MotionSource>,
    /// Frame rate of the files written (24, 25, 30, 50, 60, 120, ...), resampled with slerp.
    #[arg(long, value_name = "N", value_parser = parse_fps)]
    pub fps: Option<f32>,
    /// Remove the root's travel over the floor, keeping its height (root motion off).
    #[arg(long)]
    pub in_place: bool,
    /// Joint names of BVH and glTF files: smpl, mixamo (mixamorig:Hips, ...) or ue5 (pelvis, thigh_l, ...).
    #[arg(long, value_name = "RIG")]
    pub rig: Option<Rig>,
    /// Rest pose of BVH and glTF files: smpl or t-pose.
    #[arg(long, value_name = "POSE")]
    pub rest: Option<RestPose>,
    /// Leave the mannequin mesh out of glTF files (skeleton and animation only).
    #[arg(long)]
    pub no_mesh: bool,
}

fn parse_fps(text: &str) -> Result<f32, String> {
    let fps: f32 = text
        .trim()
        .parse()
        .map_err(|_| format!("`{text}` is not a number of frames per second"))?;
    icmpg::io::export::check_fps(fps).map_err(|e| e.to_string())
}

impl ExportArgs {
    /// `settings` with these flags applied.
    pub fn apply(&self, settings: &ExportSettings) -> ExportSettings {
        let mut out = settings.clone();
        if let Some(motion) = self.motion {
            out.motion = motion;
        }
        if let Some(fps) = self.fps {
            out.fps = fps;
        }
        out.in_place |= self.in_place;
        if let Some(rig) = self.rig {
            out.rig = rig;
        }
        if let Some(rest) = self.rest {
            out.rest = rest;
        }
        out.mesh &= !self.no_mesh;
        out
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct SegmentReport {
    pub text: String,
    pub action: String,
    pub frames: usize,
    pub flagged: bool,
    /// Side, count, postures, inserted, warnings, prop, as planned.
    #[serde(flatten)]
    pub detail: icmpg::llm::SegmentDetail,
}

/// What `--json` prints (and a `.json` output holds).
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub session: String,
    pub prompt: String,
    pub segments: Vec<SegmentReport>,
    pub frames: usize,
    pub fps: f32,
    pub tokens: Vec<u16>,
    pub r_phy: f32,
    pub r_sem: f32,
    pub success: bool,
    pub phys_err_mm: KinematicMetrics,
    /// How far the simulated body ended from the motion's root, metres.
    pub drift_m: Drift,
    /// Phys-Err of what the physics body did playing the motion back (what
    /// `--motion simulated` writes); null when it could not play it.
    pub phys_err_simulated_mm: Option<KinematicMetrics>,
    /// Frames where the body playing the motion back had fallen and was
    /// stood again in the motion's pose: a simulated export jumps there.
    pub simulated_falls: Vec<usize>,
    pub elapsed_ms: f64,
    pub settings: MpgSettings,
    pub warnings: Vec<String>,
}

impl Report {
    pub fn new(outcome: &Outcome) -> Report {
        let s = &outcome.session;
        Report {
            session: s.id.clone(),
            prompt: s.prompt.clone(),
            segments: s
                .segments
                .iter()
                .map(|x| SegmentReport {
                    text: x.text.clone(),
                    action: x.action.clone(),
                    frames: x.frames,
                    flagged: x.flagged,
                    detail: x.detail.clone(),
                })
                .collect(),
            frames: outcome.motion.len(),
            fps: outcome.motion.fps,
            tokens: s.tokens(),
            r_phy: outcome.summary.r_phy,
            r_sem: outcome.summary.r_sem,
            success: outcome.summary.success,
            phys_err_mm: outcome.metrics,
            drift_m: outcome.drift,
            phys_err_simulated_mm: outcome.playback.as_ref().map(|p| p.metrics),
            simulated_falls: outcome
                .playback
                .as_ref()
                .map_or_else(Vec::new, |p| p.falls.clone()),
            elapsed_ms: outcome.elapsed.as_secs_f64() * 1000.0,
            settings: s.settings.clone(),
            // The plan's approximations first, then what the run met.
            warnings: s
                .segments
                .iter()
                .enumerate()
                .flat_map(|(i, x)| {
                    x.detail
                        .warnings
                        .iter()
                        .map(move |w| format!("segment {}: {w}", i + 1))
                })
                .chain(outcome.warnings.iter().cloned())
                .collect(),
        }
    }
}

/// The settings file, with the backend flags applied.
pub fn load_config(global: &GlobalArgs, backend: &BackendArgs) -> anyhow::Result<Config> {
    let mut config = Config::load(global.config.as_deref())?;
    backend.apply(&mut config.llm);
    Ok(config)
}

pub fn runtime() -> anyhow::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("starting the async runtime")
}

/// Write `outcome` to `path` in the format its extension names; a `.json`
/// file holds the report.
pub fn write_output(
    path: &Path,
    outcome: &Outcome,
    export: &ExportSettings,
    body: &Simulator,
) -> anyhow::Result<()> {
    let extras = icmpg::io::npz::NpzExtras {
        text: Some(outcome.session.prompt.clone()),
        tokens: Some(outcome.session.tokens()),
        props: outcome.session.props(),
    };
    let report = match Format::of(path)? {
        Format::Json => Some(serde_json::to_value(Report::new(outcome))?),
        _ => None,
    };
    // The run played its motion back for the report already.
    let body = match &outcome.playback {
        Some(played) => Body::Simulated(&played.motion),
        None => Body::Simulate(body),
    };
    icmpg::io::export::export(
        path,
        &outcome.motion,
        &extras,
        report.as_ref(),
        export,
        body,
    )?;
    Ok(())
}

/// The prompt, trimmed; an empty one is an error, not an empty file.
pub fn check_prompt(text: Option<&str>) -> anyhow::Result<String> {
    let text = text.unwrap_or("").trim();
    if text.is_empty() {
        bail!(
            "the prompt is empty: say what the body should do, e.g. icmpg generate \"walk forward, then wave\""
        );
    }
    Ok(text.to_string())
}

/// The settings file's loop settings with the flags applied.
pub fn loop_settings(
    config: &Config,
    loop_args: &LoopArgs,
    seed: Option<u64>,
) -> anyhow::Result<MpgSettings> {
    let mut settings = config.mpg.clone();
    loop_args.apply(&mut settings)?;
    if let Some(seed) = seed {
        settings.seed = seed;
    }
    Ok(settings)
}

pub fn run(global: &GlobalArgs, args: Args) -> anyhow::Result<()> {
    for path in &args.out {
        Format::of(path)?;
    }
    let mut config = load_config(global, &args.backend)?;
    args.library.apply(&mut config.library);
    config.export = args.export.apply(&config.export);
    // Check what the person typed before the parts are built (that takes a while).
    let fresh = match &args.resume {
        Some(_) => None,
        None => Some((
            check_prompt(args.text.as_deref())?,
            loop_settings(&config, &args.loop_args, args.seed)?,
        )),
    };
    let parts = Arc::new(super::library_args::load_parts(&config)?);
    let (session, resume) = match (&args.resume, fresh) {
        (Some(id), _) => (session::load(id)?, true),
        (None, Some((text, settings))) => (
            session::new_session(&text, settings, parts.backends()),
            false,
        ),
        (None, None) => bail!("give a prompt or --resume ID"),
    };
    let progress = (!args.json && std::io::stderr().is_terminal()).then(progress_bar);
    let rt = runtime()?;
    let outcome = rt.block_on(run_to_end(
        parts.clone(),
        session,
        resume,
        SaveTo::DataDir,
        |e| {
            if let Some(bar) = &progress {
                show(bar, e);
            }
        },
    ));
    if let Some(bar) = &progress {
        bar.finish_and_clear();
    }
    let outcome = outcome?;
    for path in &args.out {
        write_output(path, &outcome, &config.export, &parts.simulator)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    let mut report = Report::new(&outcome);
    if config.export.motion == MotionSource::Simulated
        && !args.out.is_empty()
        && !report.simulated_falls.is_empty()
    {
        report.warnings.push(format!(
            "the simulated body fell playing the motion back and was stood again in its pose at frame{} {}: the files jump there (the kinematic motion has no such jump)",
            plural(report.simulated_falls.len()),
            list_frames(&report.simulated_falls)
        ));
    }
    let mut out = std::io::stdout().lock();
    if args.json {
        writeln!(out, "{}", serde_json::to_string_pretty(&report)?)?;
    } else {
        print_human(&mut out, &report, &args.out)?;
    }
    Ok(())
}

/// The ending of a counted noun: "1 frame", "2 frames".
fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

/// Frame numbers for a message: "12, 40 and 77".
fn list_frames(frames: &[usize]) -> String {
    let words: Vec<String> = frames.iter().map(usize::to_string).collect();
    match words.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} and {last}", rest.join(", ")),
        _ => words.concat(),
    }
}

fn progress_bar() -> ProgressBar {
    let bar = ProgressBar::new(0);
    bar.set_style(
        ProgressStyle::with_template("{spinner} {msg} [{bar:30}] {pos}/{len} tokens")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message("planning");
    bar
}

fn show(bar: &ProgressBar, event: &Event) {
    match event {
        Event::PlanReady { segments, .. } => {
            bar.set_length(segments.iter().map(|s| s.tokens_needed() as u64).sum());
            bar.set_position(segments.iter().map(|s| s.token_count() as u64).sum());
        }
        Event::StepStarted { segment, step } => {
            bar.set_message(format!("segment {} step {}", segment + 1, step + 1))
        }
        Event::StepSelected { record, .. } => bar.inc(record.tokens.len() as u64),
        Event::Warning(w) => bar.println(format!("warning: {w}")),
        _ => {}
    }
}

fn print_human(out: &mut impl Write, report: &Report, outs: &[PathBuf]) -> std::io::Result<()> {
    for (i, s) in report.segments.iter().enumerate() {
        let flag = if s.flagged {
            "  (flagged: below epsilon)"
        } else {
            ""
        };
        writeln!(
            out,
            "{:>2}. {} [{}, {} frames]{flag}",
            i + 1,
            s.text,
            s.action,
            s.frames
        )?;
    }
    let simulated = match (report.phys_err_simulated_mm, report.simulated_falls.len()) {
        (None, _) => String::new(),
        (Some(m), 0) => format!(" ({:.1} mm simulated)", m.total),
        (Some(m), n) => format!(
            " ({:.1} mm simulated, where the body fell {n} time{})",
            m.total,
            plural(n)
        ),
    };
    writeln!(
        out,
        "{} frames at {} fps, {} tokens; R_phy {:.3}, R_sem {:.3}, {}; Phys-Err {:.1} mm{simulated}",
        report.frames,
        report.fps,
        report.tokens.len(),
        report.r_phy,
        report.r_sem,
        if report.success { "no fall" } else { "fell" },
        report.phys_err_mm.total
    )?;
    for w in &report.warnings {
        eprintln!("warning: {w}");
    }
    for path in outs {
        writeln!(out, "wrote {}", path.display())?;
    }
    writeln!(
        out,
        "session {} (icmpg generate --resume {})",
        report.session, report.session
    )
}
