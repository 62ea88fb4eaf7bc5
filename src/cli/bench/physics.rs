//! `icmpg bench physics`: how much faster than real time the humanoid tracks a
//! fixed 10-second walk, on one thread and then on every core, with the
//! settings file's `[physics]` and the flags over them.

use crate::cli::GlobalArgs;
use anyhow::{Context, bail};
use icmpg::config::Config;
use icmpg::physics::{Humanoid, PhysicsSettings, Simulator, gait, roll_candidates};
use serde::Serialize;
use std::io::Write;
use std::time::Instant;

/// The walk every run tracks, s.
const WALK_SECONDS: f32 = 10.0;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print one JSON object per line instead of text.
    #[arg(long)]
    pub json: bool,
    /// Timed runs per figure; the median is reported.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub repeats: u32,
    /// Solver substeps per frame (default: the settings' value).
    #[arg(long)]
    pub substeps: Option<usize>,
    /// Solver iterations per substep (default: the settings' value).
    #[arg(long)]
    pub solver_iterations: Option<usize>,
    /// Balance feedback gain, 0 for none (default: the settings' value).
    #[arg(long)]
    pub balance: Option<f32>,
    /// The humanoid: full (22 bodies) or light (15; default: the settings' value).
    #[arg(long)]
    pub humanoid: Option<Humanoid>,
}

#[derive(Debug, Serialize)]
struct Figure {
    /// Simulated seconds per wall-clock second (all threads together).
    realtime_factor: f64,
    threads: usize,
    bodies: usize,
    /// Solver steps per simulated second.
    step_hz: f32,
    /// Mean per-frame reward of the tracked walk: the run was stable.
    mean_reward: f32,
    /// The assist's impulse over the walk as a share of body weight x time.
    assist_share: f32,
    fell: bool,
}

pub fn run(global: &GlobalArgs, args: Args) -> anyhow::Result<()> {
    let file = Config::load(global.config.as_deref())
        .context("loading the settings file")?
        .physics;
    let settings = PhysicsSettings {
        substeps: args.substeps.unwrap_or(file.substeps),
        solver_iterations: args.solver_iterations.unwrap_or(file.solver_iterations),
        balance: args.balance.unwrap_or(file.balance),
        humanoid: args.humanoid.unwrap_or(file.humanoid),
        ..file
    };
    let sim = Simulator::new(&settings);
    let walk = gait::reference_walk(WALK_SECONDS);
    let start = sim.initial_state(walk.root[0], &walk.rotations[0]);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());

    let mut out = std::io::stdout().lock();
    for threads in [1, cores] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .context("could not start the benchmark's thread pool")?;
        // One candidate per thread, as one MPC step rolls them.
        let candidates = vec![walk.clone(); threads];
        let mut times = Vec::with_capacity(args.repeats as usize);
        let mut outcome = None;
        for _ in 0..args.repeats {
            let t = Instant::now();
            let results = pool.install(|| roll_candidates(&sim, &start, &candidates));
            times.push(t.elapsed().as_secs_f64());
            outcome = results.into_iter().next();
        }
        let rollout = match outcome {
            Some(Ok(r)) => r,
            Some(Err(e)) => bail!("the benchmark walk was rejected: {e}"),
            None => bail!("the benchmark ran nothing"),
        };
        times.sort_by(f64::total_cmp);
        let median = times[times.len() / 2].max(1e-9);
        let figure = Figure {
            realtime_factor: f64::from(walk.duration()) * threads as f64 / median,
            threads,
            bodies: settings.humanoid.bodies(),
            step_hz: walk.fps * settings.substeps as f32,
            mean_reward: rollout.rewards.iter().sum::<f32>() / rollout.rewards.len().max(1) as f32,
            assist_share: rollout.assist.iter().sum::<f32>() / rollout.assist.len().max(1) as f32,
            fell: rollout.fell,
        };
        if args.json {
            writeln!(out, "{}", serde_json::to_string(&figure)?)?;
        } else {
            writeln!(
                out,
                "{} thread(s): {:.0}x real time, {} bodies at {} Hz, mean R {:.3}, assist share {:.3}{}",
                figure.threads,
                figure.realtime_factor,
                figure.bodies,
                figure.step_hz,
                figure.mean_reward,
                figure.assist_share,
                if figure.fell { " (fell)" } else { "" }
            )?;
        }
        if cores == 1 {
            break;
        }
    }
    Ok(())
}
