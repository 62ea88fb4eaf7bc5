//! `icmpg eval`: success rate, Phys-Err and rewards over a prompt file.

use super::GlobalArgs;
use super::backend::BackendArgs;
use super::generate::{LoopArgs, Report, load_config, loop_settings, runtime};
use anyhow::{Context, bail};
use icmpg::mpg::driver::SaveTo;
use icmpg::mpg::headless::run_to_end;
use icmpg::mpg::{MpgSettings, Session, session};
use icmpg::physics::{KinematicMetrics, skate_ratio};
use icmpg::tokens::FRAMES_PER_TOKEN;
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// A text file with one prompt a line (blank lines and `#` comments skipped).
    #[arg(long, value_name = "FILE")]
    pub prompts: PathBuf,
    /// Seed of the first prompt; prompt i uses seed + i.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print the result as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// A row per prompt as well.
    #[arg(long)]
    pub verbose: bool,
    #[command(flatten)]
    pub loop_args: LoopArgs,
    #[command(flatten)]
    pub backend: BackendArgs,
    #[command(flatten)]
    pub library: super::library_args::LibraryArgs,
}

/// One prompt's result.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub prompt: String,
    pub seed: u64,
    pub success: bool,
    pub r_phy: f32,
    pub r_sem: f32,
    pub phys_err_mm: KinematicMetrics,
    /// Share of frames with a skating foot (see `physics::skate_ratio`).
    pub skate_ratio: f32,
    pub elapsed_ms: f64,
    pub flagged_segments: usize,
    /// The accepted steps whose simulated body fell.
    pub falls: Vec<Fall>,
    /// Phys-Err of the simulated export (the body playing the whole motion
    /// back); `None` when it could not play it.
    pub phys_err_simulated_mm: Option<KinematicMetrics>,
    /// Frames where that body fell and was stood again.
    pub simulated_falls: Vec<usize>,
    /// Why the run failed, when it did.
    pub error: Option<String>,
}

/// An accepted step in which the simulated body fell.
#[derive(Debug, Clone, Serialize)]
pub struct Fall {
    pub prompt: String,
    pub seed: u64,
    /// Index of the planned segment, from 0.
    pub segment: usize,
    /// The segment's atomic description.
    pub text: String,
    /// First frame of the step in the final motion (30 fps).
    pub frame: usize,
}

/// The falls of a finished session.
fn falls_of(session: &Session, seed: u64) -> Vec<Fall> {
    let mut frame = 0;
    let mut falls = Vec::new();
    for (segment, state) in session.segments.iter().enumerate() {
        for step in &state.steps {
            if step.fell {
                falls.push(Fall {
                    prompt: session.prompt.clone(),
                    seed,
                    segment,
                    text: state.text.clone(),
                    frame,
                });
            }
            frame += step.tokens.len() * FRAMES_PER_TOKEN;
        }
    }
    falls
}

#[derive(Debug, Clone, Serialize)]
pub struct Evaluation {
    pub prompts: usize,
    pub success_rate: f32,
    /// Means over the prompts that produced a motion.
    pub phys_err_mm: KinematicMetrics,
    pub skate_ratio: f32,
    pub r_phy_mean: f32,
    pub r_sem_mean: f32,
    pub elapsed_ms_median: f64,
    /// Every fall, prompt by prompt.
    pub falls: Vec<Fall>,
    /// Means of the simulated exports' Phys-Err over the prompts whose
    /// motion the body could play back.
    pub phys_err_simulated_mm: KinematicMetrics,
    /// The prompts whose simulated export measures a lower Phys-Err than the
    /// kinematic one, and those no higher (within `PHYS_ERR_TIE_MM`: a
    /// motion that measures 0 cannot get lower).
    pub simulated_lower: usize,
    pub simulated_no_higher: usize,
    /// Falls of the body playing the whole motions back, and in how many
    /// prompts.
    pub simulated_falls: usize,
    pub simulated_falls_prompts: usize,
    pub settings: MpgSettings,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rows: Option<Vec<Row>>,
}

/// The prompts of a prompt file.
pub fn read_prompts(path: &Path) -> anyhow::Result<Vec<String>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading the prompt file {}", path.display()))?;
    let prompts: Vec<String> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(str::to_string)
        .collect();
    if prompts.is_empty() {
        bail!(
            "{} holds no prompt: write one prompt a line, e.g. \"walk forward, then wave\"",
            path.display()
        );
    }
    Ok(prompts)
}

pub fn run(global: &GlobalArgs, args: Args) -> anyhow::Result<()> {
    let prompts = read_prompts(&args.prompts)?;
    let mut config = load_config(global, &args.backend)?;
    args.library.apply(&mut config.library);
    let settings = loop_settings(&config, &args.loop_args, None)?;
    let parts = Arc::new(super::library_args::load_parts(&config)?);
    let rt = runtime()?;
    let mut out = std::io::stdout().lock();
    let mut rows = Vec::with_capacity(prompts.len());
    for (i, prompt) in prompts.iter().enumerate() {
        let seed = args.seed.wrapping_add(i as u64);
        let settings = MpgSettings {
            seed,
            ..settings.clone()
        };
        let session = session::new_session(prompt, settings, parts.backends());
        let result = rt.block_on(run_to_end(
            parts.clone(),
            session,
            false,
            SaveTo::Nowhere,
            |_| {},
        ));
        let row = match result {
            Ok(outcome) => {
                let r = Report::new(&outcome);
                Row {
                    prompt: prompt.clone(),
                    seed,
                    success: r.success,
                    r_phy: r.r_phy,
                    r_sem: r.r_sem,
                    phys_err_mm: r.phys_err_mm,
                    skate_ratio: skate_ratio(&outcome.motion.joints(), outcome.motion.fps),
                    elapsed_ms: r.elapsed_ms,
                    flagged_segments: outcome.summary.flagged_segments,
                    falls: falls_of(&outcome.session, seed),
                    phys_err_simulated_mm: r.phys_err_simulated_mm,
                    simulated_falls: r.simulated_falls,
                    error: None,
                }
            }
            Err(e) => Row {
                prompt: prompt.clone(),
                seed,
                success: false,
                r_phy: 0.0,
                r_sem: 0.0,
                phys_err_mm: KinematicMetrics::default(),
                skate_ratio: 0.0,
                elapsed_ms: 0.0,
                flagged_segments: 0,
                falls: Vec::new(),
                phys_err_simulated_mm: None,
                simulated_falls: Vec::new(),
                error: Some(e.to_string()),
            },
        };
        if !args.json && args.verbose {
            print_row(&mut out, &row)?;
        }
        rows.push(row);
    }
    let evaluation = evaluate(rows, settings, args.verbose);
    if args.json {
        writeln!(out, "{}", serde_json::to_string_pretty(&evaluation)?)?;
    } else {
        print_summary(&mut out, &evaluation)?;
    }
    Ok(())
}

/// The totals of `rows`.
pub fn evaluate(rows: Vec<Row>, settings: MpgSettings, keep_rows: bool) -> Evaluation {
    let made: Vec<&Row> = rows.iter().filter(|r| r.error.is_none()).collect();
    let mean = |f: &dyn Fn(&Row) -> f32| {
        if made.is_empty() {
            0.0
        } else {
            made.iter().map(|r| f(r)).sum::<f32>() / made.len() as f32
        }
    };
    let mut elapsed: Vec<f64> = made.iter().map(|r| r.elapsed_ms).collect();
    elapsed.sort_by(f64::total_cmp);
    let phys_err_mm = mean_metrics(made.iter().map(|r| r.phys_err_mm));
    let phys_err_simulated_mm = mean_metrics(made.iter().filter_map(|r| r.phys_err_simulated_mm));
    Evaluation {
        prompts: rows.len(),
        success_rate: rows.iter().filter(|r| r.success).count() as f32 / rows.len().max(1) as f32,
        phys_err_mm,
        skate_ratio: mean(&|r| r.skate_ratio),
        r_phy_mean: mean(&|r| r.r_phy),
        r_sem_mean: mean(&|r| r.r_sem),
        elapsed_ms_median: median(&elapsed),
        falls: rows.iter().flat_map(|r| r.falls.clone()).collect(),
        phys_err_simulated_mm,
        simulated_lower: simulated_against_kinematic(&made, |s, k| s < k),
        simulated_no_higher: simulated_against_kinematic(&made, |s, k| s < k + PHYS_ERR_TIE_MM),
        simulated_falls: rows.iter().map(|r| r.simulated_falls.len()).sum(),
        simulated_falls_prompts: rows
            .iter()
            .filter(|r| !r.simulated_falls.is_empty())
            .count(),
        settings,
        rows: keep_rows.then_some(rows),
    }
}

/// Phys-Errs this close are the same, mm.
const PHYS_ERR_TIE_MM: f32 = 0.01;

/// How many of `rows` have a simulated Phys-Err `beside` the kinematic one.
fn simulated_against_kinematic(rows: &[&Row], beside: impl Fn(f32, f32) -> bool) -> usize {
    rows.iter()
        .filter(|r| {
            r.phys_err_simulated_mm
                .is_some_and(|s| beside(s.total, r.phys_err_mm.total))
        })
        .count()
}

/// The component-wise mean of `metrics` (zeros for none).
fn mean_metrics(metrics: impl Iterator<Item = KinematicMetrics>) -> KinematicMetrics {
    let (mut sum, mut n) = (KinematicMetrics::default(), 0.0);
    for m in metrics {
        sum.penetrate += m.penetrate;
        sum.float += m.float;
        sum.skate += m.skate;
        sum.total += m.total;
        n += 1.0;
    }
    if n > 0.0 {
        sum.penetrate /= n;
        sum.float /= n;
        sum.skate /= n;
        sum.total /= n;
    }
    sum
}

/// The median of sorted values (0 for none).
pub fn median(sorted: &[f64]) -> f64 {
    match sorted.len() {
        0 => 0.0,
        n if n % 2 == 1 => sorted[n / 2],
        n => (sorted[n / 2 - 1] + sorted[n / 2]) / 2.0,
    }
}

fn print_row(out: &mut impl Write, row: &Row) -> std::io::Result<()> {
    match &row.error {
        Some(e) => writeln!(out, "FAIL  {}: {e}", row.prompt),
        None => writeln!(
            out,
            "{}  R_phy {:.3}  R_sem {:.3}  Phys-Err {:6.1} mm (simulated {:>6}, {} falls)  skate ratio {:.3}  {:6.0} ms  {}",
            if row.success { "ok  " } else { "fell" },
            row.r_phy,
            row.r_sem,
            row.phys_err_mm.total,
            row.phys_err_simulated_mm
                .map_or_else(|| "-".to_string(), |m| format!("{:.1}", m.total)),
            row.simulated_falls.len(),
            row.skate_ratio,
            row.elapsed_ms,
            row.prompt
        ),
    }
}

fn print_summary(out: &mut impl Write, e: &Evaluation) -> std::io::Result<()> {
    writeln!(
        out,
        "{} prompts{}: success rate {:.2}, {}, skate ratio {:.3}, R_phy {:.3}, R_sem {:.3}, median {:.0} ms",
        e.prompts,
        if e.settings.open_loop {
            " (open loop)"
        } else {
            ""
        },
        e.success_rate,
        e.phys_err_mm,
        e.skate_ratio,
        e.r_phy_mean,
        e.r_sem_mean,
        e.elapsed_ms_median
    )?;
    writeln!(
        out,
        "simulated export: {}, lower than the kinematic motion's in {} prompts and no higher in {}; the body fell {} times in {} prompts playing the motions back",
        e.phys_err_simulated_mm,
        e.simulated_lower,
        e.simulated_no_higher,
        e.simulated_falls,
        e.simulated_falls_prompts
    )?;
    for f in &e.falls {
        writeln!(
            out,
            "fell: \"{}\" (seed {}) in segment {} \"{}\" at frame {}",
            f.prompt, f.seed, f.segment, f.text, f.frame
        )?;
    }
    Ok(())
}
