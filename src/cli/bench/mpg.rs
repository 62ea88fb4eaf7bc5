//! `icmpg bench mpg`: the engine's time per step without the generator's,
//! a 4-segment offline prompt end to end, and 32 segments against 4.

use crate::cli::GlobalArgs;
use crate::cli::eval::median;
use crate::cli::generate::{load_config, runtime};
use anyhow::{Context, bail};
use async_trait::async_trait;
use icmpg::llm::{GenerateRequest, Generator, LlmError, Proposals};
use icmpg::mpg::driver::SaveTo;
use icmpg::mpg::headless::{Outcome, run_to_end};
use icmpg::mpg::{Event, MpgSettings, Parts, session};
use std::io::Write;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Runs of each end-to-end measurement (the median is printed).
    #[arg(long, default_value_t = 5)]
    pub runs: usize,
}

const FOUR: &str = "walk forward, then jump, then wave, then squat";

/// Times every proposal of the generator it wraps, so the engine's own time
/// per step is the step's wall time minus these.
struct Timed {
    inner: Arc<dyn Generator>,
    spent: Mutex<Vec<Duration>>,
}

#[async_trait]
impl Generator for Timed {
    fn name(&self) -> String {
        self.inner.name()
    }

    async fn propose(&self, req: &GenerateRequest) -> Result<Proposals, LlmError> {
        let started = Instant::now();
        let result = self.inner.propose(req).await;
        if let Ok(mut spent) = self.spent.lock() {
            spent.push(started.elapsed());
        }
        result
    }
}

pub fn run(global: &GlobalArgs, args: Args) -> anyhow::Result<()> {
    if cfg!(debug_assertions) {
        eprintln!("note: a debug build; run `cargo run --release -- bench mpg` for real figures");
    }
    let config = load_config(global, &Default::default())?;
    let mut out = std::io::stdout().lock();
    let built = Instant::now();
    let parts = Parts::from_config(&config).context("building the parts")?;
    writeln!(
        out,
        "parts built in {:.0} ms",
        built.elapsed().as_secs_f64() * 1e3
    )?;
    let timed = Arc::new(Timed {
        inner: parts.generator.clone(),
        spent: Mutex::new(Vec::new()),
    });
    let parts = Arc::new(Parts {
        generator: timed.clone(),
        ..parts
    });
    let rt = runtime()?;
    let settings = config.mpg.clone();

    // One step: 10 candidates of H = 4 decoded, rolled and scored. Epsilon
    // is off so that every step is exactly one round.
    let step_settings = MpgSettings {
        epsilon: -1.0,
        candidates: 10,
        horizon: 4,
        ..settings.clone()
    };
    let mut step_ms = Vec::new();
    for run in 0..args.runs.max(1) {
        let seeded = MpgSettings {
            seed: run as u64,
            ..step_settings.clone()
        };
        if let Ok(mut spent) = timed.spent.lock() {
            spent.clear();
        }
        let mut marks: Vec<(Instant, Instant)> = Vec::new();
        let mut started = None;
        let s = session::new_session(FOUR, seeded, parts.backends());
        rt.block_on(run_to_end(
            parts.clone(),
            s,
            false,
            SaveTo::Nowhere,
            |e| match e {
                Event::StepStarted { .. } => started = Some(Instant::now()),
                Event::StepSelected { .. } => {
                    if let Some(t) = started.take() {
                        marks.push((t, Instant::now()));
                    }
                }
                _ => {}
            },
        ))?;
        let spent = timed.spent.lock().map(|s| s.clone()).unwrap_or_default();
        if spent.len() != marks.len() {
            bail!(
                "{} proposals for {} steps: the step timing is off",
                spent.len(),
                marks.len()
            );
        }
        for ((a, b), g) in marks.iter().zip(&spent) {
            step_ms.push((b.duration_since(*a).saturating_sub(*g)).as_secs_f64() * 1e3);
        }
    }
    step_ms.sort_by(f64::total_cmp);
    writeln!(
        out,
        "one step (10 candidates, H = 4), engine time without the generator: median {:.1} ms over {} steps (goal <= 50 ms)",
        median(&step_ms),
        step_ms.len()
    )?;

    let four = end_to_end(&rt, &parts, FOUR, &settings, args.runs)?;
    writeln!(
        out,
        "4-segment offline prompt end to end: median {:.0} ms, {} tokens (goal <= 1000 ms)",
        four.0, four.1
    )?;
    let long = [FOUR; 8].join(", then ");
    let many = end_to_end(&rt, &parts, &long, &settings, args.runs)?;
    writeln!(
        out,
        "{}-segment offline prompt end to end: median {:.0} ms, {} tokens; {:.2}x the 4-segment time for {:.2}x its tokens (goal <= 9x)",
        many.2,
        many.0,
        many.1,
        many.0 / four.0.max(1e-9),
        many.1 as f64 / four.1.max(1) as f64
    )?;
    let calibration = icmpg::mpg::epsilon::Calibration::measure(
        &parts,
        icmpg::library::ActionSet::builtin(),
        settings.horizon,
    );
    use icmpg::mpg::epsilon::Calibration as C;
    writeln!(
        out,
        "epsilon {:.2}: library windows against their own phrasings p05 {:.3} (kept {:.0} %), against another action's median {:.3} (kept {:.0} %); the rule gives {:.2}",
        settings.epsilon,
        C::quantile(&calibration.matched, 0.05),
        100.0 * C::share_at_or_above(&calibration.matched, settings.epsilon),
        C::quantile(&calibration.mismatched, 0.5),
        100.0 * C::share_at_or_above(&calibration.mismatched, settings.epsilon),
        calibration.epsilon()
    )?;
    Ok(())
}

/// Median wall time (ms) of `runs` runs of `prompt`, its tokens and segments.
fn end_to_end(
    rt: &tokio::runtime::Runtime,
    parts: &Arc<Parts>,
    prompt: &str,
    settings: &MpgSettings,
    runs: usize,
) -> anyhow::Result<(f64, usize, usize)> {
    let mut times = Vec::new();
    let mut last: Option<Outcome> = None;
    for run in 0..runs.max(1) {
        let seeded = MpgSettings {
            seed: run as u64,
            ..settings.clone()
        };
        let s = session::new_session(prompt, seeded, parts.backends());
        let started = Instant::now();
        let outcome = rt.block_on(run_to_end(parts.clone(), s, false, SaveTo::Nowhere, |_| {}))?;
        times.push(started.elapsed().as_secs_f64() * 1e3);
        last = Some(outcome);
    }
    times.sort_by(f64::total_cmp);
    let (tokens, segments) = last
        .map(|o| (o.session.tokens().len(), o.session.segments.len()))
        .unwrap_or_default();
    Ok((median(&times), tokens, segments))
}
