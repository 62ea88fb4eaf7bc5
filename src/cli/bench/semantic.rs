//! `icmpg bench semantic`: the built-in scorer's training time on the
//! built-in library and its scoring throughput on decoded candidates.

use icmpg::library::{ActionSet, Library};
use icmpg::motion::Motion;
use icmpg::mpg::MpgSettings;
use icmpg::semantic::train::{TrainingSet, train};
use icmpg::semantic::{BuiltinScorer, SemanticScorer};
use icmpg::text::{BuiltinEncoder, TextEncoder};
use icmpg::tokens::FRAMES_PER_TOKEN;
use std::io::Write;
use std::sync::Arc;
use std::time::Instant;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Candidates scored per timed run.
    #[arg(long, default_value_t = 2_000)]
    pub candidates: usize,
    /// Timed runs (the median is printed).
    #[arg(long, default_value_t = 5)]
    pub runs: usize,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let settings = MpgSettings::default();
    let library = Library::builtin();
    let text: Arc<dyn TextEncoder> = Arc::new(BuiltinEncoder::new(ActionSet::builtin()));
    let t = Instant::now();
    let set = TrainingSet::new(&library.clips, text.as_ref());
    let model = train(&set, settings.key_frames);
    let train_s = t.elapsed().as_secs_f64();
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "training: {:.2} s on {} clips, {} descriptions (N_G = {})",
        train_s,
        library.clips.len(),
        set.texts.len(),
        settings.key_frames
    )?;
    let scorer = BuiltinScorer::new(text, model, settings.key_frames);
    // A step's candidates: H tokens of decoded motion, cut from the library.
    let frames = settings.horizon * FRAMES_PER_TOKEN;
    let pool: Vec<Motion> = library
        .clips
        .iter()
        .filter(|c| c.motion.len() >= frames)
        .map(|c| c.motion.slice(0..frames))
        .collect();
    anyhow::ensure!(!pool.is_empty(), "no library clip is {frames} frames long");
    let n = args.candidates.max(1);
    let mut sink = 0.0f32;
    let mut runs: Vec<f64> = (0..args.runs.max(1))
        .map(|_| {
            let t = Instant::now();
            for i in 0..n {
                sink += scorer.score("he walks forward", &[], &pool[i % pool.len()]);
            }
            t.elapsed().as_secs_f64()
        })
        .collect();
    runs.sort_by(f64::total_cmp);
    let secs = runs[runs.len() / 2];
    let per_candidate_ms = secs * 1000.0 / n as f64;
    writeln!(
        out,
        "scoring: {:.0} candidates/s ({frames} frames each), a step's {} candidates {:.2} ms (budget 5 ms){}",
        n as f64 / secs,
        settings.candidates,
        per_candidate_ms * settings.candidates as f64,
        if sink.is_nan() { " (NaN scores)" } else { "" }
    )?;
    Ok(())
}
