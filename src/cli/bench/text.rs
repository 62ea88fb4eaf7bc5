//! `icmpg bench text`: built-in text encoder throughput (sentences per
//! second) and SemAligner retrieval latency, medians of several runs.

use icmpg::library::actions::ActionSet;
use icmpg::text::{BuiltinEncoder, SemAligner, TextEncoder};
use icmpg::tokens::Demonstration;
use std::sync::Arc;
use std::time::Instant;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Sentences encoded per timed run.
    #[arg(long, default_value_t = 100_000)]
    pub sentences: usize,
    /// Timed runs (the median is printed).
    #[arg(long, default_value_t = 7)]
    pub runs: usize,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(0.0)
}

/// Median seconds of `runs` calls of `step`, after one warm-up call.
fn time(runs: usize, mut step: impl FnMut()) -> f64 {
    step();
    median(
        (0..runs.max(1))
            .map(|_| {
                let t = Instant::now();
                step();
                t.elapsed().as_secs_f64()
            })
            .collect(),
    )
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let actions = ActionSet::builtin();
    let encoder: Arc<dyn TextEncoder> = Arc::new(BuiltinEncoder::new(actions));
    // The planner's kind of sentences: every phrasing and verb phrase.
    let mut pool: Vec<String> = actions
        .iter()
        .flat_map(|a| {
            a.phrasings
                .iter()
                .cloned()
                .chain(std::iter::once(format!("he {}", a.verb)))
        })
        .collect();
    pool.sort();
    anyhow::ensure!(!pool.is_empty(), "the action set has no phrasings");
    let n = args.sentences.max(1);
    let mut sink = 0.0f32;
    let secs = time(args.runs, || {
        for i in 0..n {
            sink += encoder.encode(&pool[i % pool.len()])[0];
        }
    });
    let words: usize = pool.iter().map(|s| s.split_whitespace().count()).sum();
    println!(
        "builtin encoder ({}, dim {}): {:.0} sentences/s (median of {} runs of {n}; {:.1} words a sentence)",
        encoder.name(),
        encoder.dim(),
        n as f64 / secs,
        args.runs,
        words as f64 / pool.len() as f64
    );
    let demos: Vec<Demonstration> = pool
        .iter()
        .map(|t| Demonstration {
            text: t.clone(),
            action: None,
            side: None,
            tokens: Vec::new(),
        })
        .collect();
    let aligner = SemAligner::from_demonstrations(Arc::clone(&encoder), demos);
    let queries = 1000;
    let secs = time(args.runs, || {
        for i in 0..queries {
            sink += aligner.retrieve_scored(&pool[(i * 7) % pool.len()], 8)[0].1;
        }
    });
    println!(
        "SemAligner top-8 over {} texts: {:.1} us a query (median of {} runs)",
        aligner.len(),
        secs / queries as f64 * 1e6,
        args.runs
    );
    // Keeps the optimiser from dropping the work.
    std::hint::black_box(sink);
    Ok(())
}
