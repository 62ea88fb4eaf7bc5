//! `icmpg check`: the physics report and R_sem of any clip on disk.

use super::GlobalArgs;
use anyhow::{Context, bail};
use icmpg::config::Config;
use icmpg::io::bvh::{BvhReadOptions, read_bvh};
use icmpg::io::npz::{HUMANML3D_FPS, read_amass, read_humanml3d_joints, read_npz};
use icmpg::library::import::fit_rotations;
use icmpg::library::stats;
use icmpg::motion::{Motion, TOOL_FPS};
use icmpg::physics::{KinematicMetrics, Simulator, kinematic_metrics, skate_ratio};
use icmpg::semantic::SemanticScorer;
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Clips: BVH, NPZ (the tool's exports or AMASS) or HumanML3D new_joints .npy.
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// A description to score every clip against (R_sem); repeat for more.
    #[arg(long = "text", value_name = "TEXT")]
    pub texts: Vec<String>,
    /// Print one JSON array with a row per clip read.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub library: super::library_args::LibraryArgs,
}

/// What `check` found in one clip.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub file: PathBuf,
    /// Frames and rate as stored in the file.
    pub frames: usize,
    pub fps: f32,
    pub seconds: f32,
    /// Mean tracking reward over the clip simulated from its first frame.
    pub r_phy: f32,
    pub fell: bool,
    /// The frame (in the file's frames) the body fell at.
    pub fell_frame: Option<usize>,
    /// Why the simulation stopped tracking the clip early, when it refused
    /// a frame (a joint turning faster than a body can); R_phy counts the
    /// frames after it as 0.
    pub rejected: Option<String>,
    pub phys_err_mm: KinematicMetrics,
    pub skate_ratio: f32,
    pub r_sem: BTreeMap<String, f32>,
    /// The `--text` with the highest R_sem.
    pub best_text: Option<String>,
    /// Kinematic statistics by family (gait, gesture, bow) as `library
    /// calibrate` measures them, for every family the clip can be measured as.
    pub stats: BTreeMap<&'static str, stats::Stats>,
}

/// Longest reference simulated in one rollout; a longer clip carries on
/// from the state the last piece ended in, as the loop's steps do.
const CHUNK_FRAMES: usize = 300;

pub fn run(global: &GlobalArgs, args: Args) -> anyhow::Result<()> {
    let mut config = Config::load(global.config.as_deref())?;
    args.library.apply(&mut config.library);
    let parts = super::library_args::load_parts(&config)?;
    let mut out = std::io::stdout().lock();
    let mut rows = Vec::new();
    let mut failed = 0usize;
    for file in &args.files {
        match check_file(file, &parts.simulator, parts.scorer.as_ref(), &args.texts) {
            Ok(row) => {
                if !args.json {
                    print_row(&mut out, &row)?;
                }
                rows.push(row);
            }
            Err(e) => {
                failed += 1;
                eprintln!("error: {e:#}");
            }
        }
    }
    if args.json {
        writeln!(out, "{}", serde_json::to_string_pretty(&rows)?)?;
    }
    if failed > 0 {
        bail!(
            "{failed} of {} files could not be checked (see above)",
            args.files.len()
        );
    }
    Ok(())
}

/// Reads `path` (by its extension) onto the tool's skeleton: the motion at
/// the file's own rate.
pub fn read_clip(path: &Path) -> anyhow::Result<Motion> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let motion = match ext.as_str() {
        "bvh" => read_bvh(path, &BvhReadOptions::default())?,
        "npz" => {
            // The tool's exports hold the joint positions as well; AMASS does not.
            let names: Vec<String> = npyz::npz::NpzArchive::open(path)
                .with_context(|| format!("{}: not a readable NPZ archive", path.display()))?
                .array_names()
                .map(str::to_string)
                .collect();
            if names.iter().any(|n| n == "joints") {
                read_npz(path)?
            } else {
                read_amass(path)?
            }
        }
        "npy" => fit_rotations(&read_humanml3d_joints(path)?, HUMANML3D_FPS),
        _ => bail!(
            "{}: not a clip the tool reads (expected .bvh, .npz or HumanML3D .npy)",
            path.display()
        ),
    };
    if motion.is_empty() {
        bail!("{}: the file holds no frames", path.display());
    }
    if !motion.is_finite() {
        bail!(
            "{}: the file holds numbers that are not finite (NaN or infinity)",
            path.display()
        );
    }
    Ok(motion)
}

/// The report of one file: read, moved to start over the origin with its
/// lowest joint on the floor (turned as it was recorded, so "to the left"
/// keeps its meaning), simulated from its first frame and scored.
pub fn check_file(
    path: &Path,
    simulator: &Simulator,
    scorer: &dyn SemanticScorer,
    texts: &[String],
) -> anyhow::Result<Row> {
    let raw = read_clip(path)?;
    let mut motion = raw.resample(TOOL_FPS);
    let start = motion.root[0];
    let floor = motion.lowest_height();
    for r in &mut motion.root {
        *r -= glam::Vec3::new(start.x, floor, start.z);
    }
    let joints = motion.joints();
    let mut state = simulator.initial_state(motion.root[0], &motion.rotations[0]);
    let (mut reward, mut fell_at, mut rejected) = (0.0f32, None, None);
    for start in (0..motion.len()).step_by(CHUNK_FRAMES) {
        let piece = motion.slice(start..(start + CHUNK_FRAMES).min(motion.len()));
        let rollout = match simulator.rollout(&state, &piece) {
            Ok(r) => r,
            Err(e) => {
                rejected = Some(format!("from frame {start} (at 30 fps): {e}"));
                break;
            }
        };
        reward += rollout.rewards.iter().sum::<f32>();
        if rollout.fell {
            fell_at = Some(start + rollout.simulated.len().saturating_sub(1));
            break;
        }
        state = rollout.end;
    }
    let r_sem: BTreeMap<String, f32> = texts
        .iter()
        .map(|t| (t.clone(), scorer.score(t, &[], &motion)))
        .collect();
    let best_text = r_sem
        .iter()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map(|(t, _)| t.clone());
    let to_file_frame = raw.fps / TOOL_FPS;
    Ok(Row {
        file: path.to_path_buf(),
        frames: raw.len(),
        fps: raw.fps,
        seconds: raw.len() as f32 / raw.fps,
        r_phy: reward / motion.len() as f32,
        fell: fell_at.is_some(),
        fell_frame: fell_at
            .map(|f| ((f as f32 * to_file_frame).round() as usize).min(raw.len() - 1)),
        rejected,
        phys_err_mm: kinematic_metrics(&joints, motion.fps),
        skate_ratio: skate_ratio(&joints, motion.fps),
        r_sem,
        best_text,
        stats: stats::measure_all(&motion),
    })
}

fn print_row(out: &mut impl Write, row: &Row) -> std::io::Result<()> {
    writeln!(
        out,
        "{}: {} frames at {:.0} fps ({:.1} s), R_phy {:.3}, {}, {}, skate ratio {:.3}",
        row.file.display(),
        row.frames,
        row.fps,
        row.seconds,
        row.r_phy,
        match row.fell_frame {
            Some(f) => format!("fell at frame {f}"),
            None => "stayed up".to_string(),
        },
        row.phys_err_mm,
        row.skate_ratio
    )?;
    if let Some(why) = &row.rejected {
        writeln!(out, "    the simulation stopped tracking {why}")?;
    }
    for (text, score) in &row.r_sem {
        let best = row.best_text.as_deref() == Some(text.as_str());
        writeln!(
            out,
            "    R_sem {score:+.3}  {text}{}",
            if best { "  (best)" } else { "" }
        )?;
    }
    Ok(())
}
