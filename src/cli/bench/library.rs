//! `icmpg bench library`: codebook build time (cold, no cache) and encode /
//! decode throughput over the built-in library.

use icmpg::library::Library;
use icmpg::tokens::cache::train_for;
use icmpg::tokens::{CodebookSettings, FRAMES_PER_TOKEN};
use std::io::Write;
use std::time::Instant;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Builds to time (the median is reported).
    #[arg(long, default_value_t = 3)]
    pub runs: usize,
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let runs = args.runs.max(1);
    let started = Instant::now();
    let library = Library::builtin();
    let motions: Vec<_> = library.clips.iter().map(|c| c.motion.clone()).collect();
    let frames: usize = motions.iter().map(|m| m.len()).sum();
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "library: {} clips, {} frames, built in {:.3} s",
        motions.len(),
        frames,
        started.elapsed().as_secs_f64()
    )?;
    let settings = CodebookSettings::default();
    let mut builds = Vec::new();
    let mut book = None;
    for _ in 0..runs {
        let t = Instant::now();
        book = Some(train_for(&library, &settings));
        builds.push(t.elapsed().as_secs_f64());
    }
    let book = book.ok_or_else(|| anyhow::anyhow!("no build ran"))?;
    writeln!(
        out,
        "codebook build (k = {}, stride {}): median {:.3} s over {runs} runs",
        book.size(),
        settings.stride,
        median(builds)
    )?;
    let (mut enc, mut dec) = (Vec::new(), Vec::new());
    let mut tokens = Vec::new();
    for _ in 0..runs {
        let t = Instant::now();
        tokens = motions.iter().map(|m| book.encode(m)).collect::<Vec<_>>();
        enc.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let decoded: usize = tokens.iter().map(|ts| book.decode(ts).len()).sum();
        dec.push(t.elapsed().as_secs_f64());
        std::hint::black_box(decoded);
    }
    let count: usize = tokens.iter().map(Vec::len).sum();
    let (enc, dec) = (median(enc), median(dec));
    writeln!(
        out,
        "encode: {:.0} tokens/s ({:.0} frames/s), median {:.4} s for {count} tokens",
        count as f64 / enc,
        (count * FRAMES_PER_TOKEN) as f64 / enc,
        enc
    )?;
    writeln!(
        out,
        "decode: {:.0} tokens/s ({:.0} frames/s), median {:.4} s",
        count as f64 / dec,
        (count * FRAMES_PER_TOKEN) as f64 / dec,
        dec
    )?;
    let errors: Vec<f64> = motions
        .iter()
        .map(|m| book.reconstruction_error(m) as f64 * 1000.0)
        .collect();
    let mean = errors.iter().sum::<f64>() / errors.len().max(1) as f64;
    writeln!(
        out,
        "reconstruction MPJPE: mean {:.1} mm, median {:.1} mm, worst {:.1} mm",
        mean,
        median(errors.clone()),
        errors.iter().copied().fold(0.0, f64::max)
    )?;
    Ok(())
}
