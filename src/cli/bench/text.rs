//! `icmpg bench text`: text encoder throughput (sentences per second) of the
//! built-in encoder and of the sentence model (when installed), and
//! SemAligner retrieval latency, medians of several runs.

use anyhow::Context;
use icmpg::library::actions::ActionSet;
use icmpg::text::sentence::SentenceEncoder;
use icmpg::text::{BuiltinEncoder, SemAligner, TextEncoder};
use icmpg::tokens::Demonstration;
use std::io::Write;
use std::path::PathBuf;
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
    /// The sentence model folder to time; default: the installed minilm
    /// (skipped when there is none).
    #[arg(long, value_name = "DIR")]
    pub model: Option<PathBuf>,
    /// Sentences the sentence model encodes per timed run.
    #[arg(long, default_value_t = 200)]
    pub model_sentences: usize,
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
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "builtin encoder ({}, dim {}): {:.0} sentences/s (median of {} runs of {n}; {:.1} words a sentence)",
        encoder.name(),
        encoder.dim(),
        n as f64 / secs,
        args.runs,
        words as f64 / pool.len() as f64
    )?;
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
    writeln!(
        out,
        "SemAligner top-8 over {} texts: {:.1} us a query (median of {} runs)",
        aligner.len(),
        secs / queries as f64 * 1e6,
        args.runs
    )?;
    let model = args.model.clone().or_else(|| {
        icmpg::text::default_model_dir().filter(|d| d.join("model.safetensors").is_file())
    });
    match model {
        Some(dir) => sentence_model(&mut out, &dir, &pool, &args, &mut sink)?,
        None => writeln!(
            out,
            "sentence model: not installed, skipped (`icmpg models install minilm --from PATH`)"
        )?,
    }
    // Keeps the optimiser from dropping the work.
    std::hint::black_box(sink);
    Ok(())
}

/// One sentence at a time through the forward pass (nothing remembered),
/// then a batch over both cores, then the same texts again from memory.
fn sentence_model(
    out: &mut impl Write,
    dir: &std::path::Path,
    pool: &[String],
    args: &Args,
    sink: &mut f32,
) -> anyhow::Result<()> {
    let t = Instant::now();
    let encoder = SentenceEncoder::load(dir, 128)
        .with_context(|| format!("loading the sentence model in {}", dir.display()))?;
    let load = t.elapsed().as_secs_f64();
    let n = args.model_sentences.clamp(1, pool.len());
    let texts: Vec<&str> = pool.iter().take(n).map(String::as_str).collect();
    let runs = args.runs.min(3);
    let secs = time(runs, || {
        for text in &texts {
            *sink += encoder.try_encode(text).map_or(0.0, |v| v[0]);
        }
    });
    writeln!(
        out,
        "sentence model ({}, dim {}, loaded in {:.2} s): {:.0} sentences/s one at a time (median of {runs} runs of {n})",
        encoder.name(),
        encoder.dim(),
        load,
        n as f64 / secs
    )?;
    let t = Instant::now();
    *sink += encoder
        .encode_batch(&texts)
        .iter()
        .map(|v| v[0])
        .sum::<f32>();
    let batch = t.elapsed().as_secs_f64();
    let memory = icmpg::text::RememberedEncoder::in_memory(Arc::new(encoder));
    memory.encode_batch(&texts);
    let remembered = time(args.runs, || {
        *sink += memory
            .encode_batch(&texts)
            .iter()
            .map(|v| v[0])
            .sum::<f32>();
    });
    writeln!(
        out,
        "sentence model batch of {n}: {:.0} sentences/s across {} threads; again from memory: {:.0} sentences/s",
        n as f64 / batch,
        rayon::current_num_threads(),
        n as f64 / remembered
    )?;
    Ok(())
}
