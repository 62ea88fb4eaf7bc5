//! `icmpg bench io`: BVH parse/import/write and NPZ write throughput on the
//! largest shared mocap clip, in frames per second (median of several runs).

use anyhow::{Context, bail};
use icmpg::io::bvh::{BvhReadOptions, BvhWriteOptions, parse_bvh, parse_clip, write_bvh};
use icmpg::io::npz::{NpzExtras, write_npz};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Folder of BVH clips; the largest file is measured. Defaults to the
    /// shared mocap folder beside the checkout.
    #[arg(long, value_name = "DIR")]
    pub dir: Option<PathBuf>,
    /// How many timed runs of each step (the median is printed).
    #[arg(long, default_value_t = 7)]
    pub runs: usize,
}

fn largest_clip(dir: &Path) -> anyhow::Result<PathBuf> {
    let mut best: Option<(u64, PathBuf)> = None;
    for entry in std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))? {
        let path = entry?.path();
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("bvh"))
        {
            let size = std::fs::metadata(&path)?.len();
            if best.as_ref().is_none_or(|(s, _)| size > *s) {
                best = Some((size, path));
            }
        }
    }
    best.map(|(_, p)| p)
        .with_context(|| format!("no .bvh files in {}", dir.display()))
}

fn default_dir() -> anyhow::Result<PathBuf> {
    for candidate in ["../shared/mocap/bvh", "../../shared/mocap/bvh"] {
        let p = PathBuf::from(candidate);
        if p.is_dir() {
            return Ok(p);
        }
    }
    bail!("no shared mocap folder found from here; pass --dir DIR")
}

/// One timed step of the benchmark.
type Step<'a> = dyn FnMut() -> anyhow::Result<()> + 'a;

/// Median seconds of `runs` calls of `step`.
fn median_seconds(
    runs: usize,
    mut step: impl FnMut() -> anyhow::Result<()>,
) -> anyhow::Result<f64> {
    step()?; // warm-up: file cache, allocator
    let mut times = Vec::with_capacity(runs);
    for _ in 0..runs {
        let start = Instant::now();
        step()?;
        times.push(start.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    Ok(times[times.len() / 2])
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if args.runs == 0 {
        bail!("--runs must be at least 1");
    }
    let dir = match args.dir {
        Some(d) => d,
        None => default_dir()?,
    };
    let clip_path = largest_clip(&dir)?;
    let text = std::fs::read_to_string(&clip_path)
        .with_context(|| format!("reading {}", clip_path.display()))?;
    let name = clip_path.display().to_string();
    let opts = BvhReadOptions::default();
    let motion = parse_bvh(&text, &name, &opts)?;
    let frames = motion.len() as f64;
    let out = tempfile::tempdir()?;
    let bvh_out = out.path().join("bench.bvh");
    let npz_out = out.path().join("bench.npz");
    let mut stdout = std::io::stdout().lock();
    writeln!(
        stdout,
        "clip: {} ({} frames at {} fps, {} KiB), median of {} runs",
        clip_path.display(),
        motion.len(),
        motion.fps,
        text.len() / 1024,
        args.runs
    )?;
    let steps: [(&str, Box<Step>); 4] = [
        (
            "bvh parse (text to source rig)",
            Box::new(|| {
                parse_clip(&text, &name)?;
                Ok(())
            }),
        ),
        (
            "bvh import (parse + retarget)",
            Box::new(|| {
                parse_bvh(&text, &name, &opts)?;
                Ok(())
            }),
        ),
        (
            "bvh write (SMPL-22, metres)",
            Box::new(|| {
                write_bvh(&bvh_out, &motion, &BvhWriteOptions::default())?;
                Ok(())
            }),
        ),
        (
            "npz write",
            Box::new(|| {
                write_npz(&npz_out, &motion, &NpzExtras::default())?;
                Ok(())
            }),
        ),
    ];
    for (label, step) in steps {
        let secs = median_seconds(args.runs, step)?;
        writeln!(
            stdout,
            "{label:32} {:>12.0} frames/s  ({:.2} ms)",
            frames / secs,
            secs * 1e3
        )?;
    }
    Ok(())
}
