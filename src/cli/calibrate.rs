//! `icmpg library calibrate`: the built-in motions' kinematic statistics
//! beside the range a folder of real mocap spans.

use anyhow::Context;
use icmpg::io::bvh::{BvhReadOptions, read_bvh};
use icmpg::library::calibrate::{ActionReport, RealClip, calibrate};
use icmpg::library::{ActionSet, Library, stats};
use icmpg::llm::offline::ActionIndex;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// A folder of BVH clips named `<label>_<style>_<take>.bvh` (e.g. Bandai
    /// Namco's `walk-back_tired_001.bvh`); the label picks the built-in action.
    #[arg(long)]
    pub against: PathBuf,
    /// Read a label as a built-in action, e.g. `--map jog=run`; repeatable.
    /// Bandai Namco's labels that name no action in so many words are known
    /// already (dash, bye, byebye).
    #[arg(long = "map", value_name = "LABEL=ACTION")]
    pub map: Vec<String>,
    /// Also list every real clip's own statistics.
    #[arg(long)]
    pub clips: bool,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Labels of Bandai Namco's motion set whose words the action set does not
/// read as the motion their clips show. (Its walk-left and walk-right are
/// walks facing the way they go, not side steps: the planner's reading,
/// walk_forward, is right for them.)
const KNOWN_LABELS: [(&str, &str); 3] = [("dash", "sprint"), ("bye", "wave"), ("byebye", "wave")];

pub fn run(args: Args) -> anyhow::Result<()> {
    let set = ActionSet::builtin();
    let mut map: BTreeMap<String, String> = KNOWN_LABELS
        .iter()
        .map(|(l, a)| (l.to_string(), a.to_string()))
        .collect();
    for entry in &args.map {
        let Some((label, action)) = entry.split_once('=') else {
            anyhow::bail!("--map {entry}: write it as LABEL=ACTION, e.g. --map jog=run");
        };
        if set.get(action.trim()).is_none() {
            anyhow::bail!(
                "--map {entry}: `{}` is not a built-in action; `icmpg library list` names the library, assets/actions.toml the actions",
                action.trim()
            );
        }
        map.insert(label.trim().to_string(), action.trim().to_string());
    }
    let (real, skipped) = read_real_clips(&args.against, &map)?;
    if real.is_empty() {
        anyhow::bail!(
            "{}: no BVH clip there shows a built-in action; name files `<label>_<style>_<take>.bvh`, e.g. `walk_tired_001.bvh`",
            args.against.display()
        );
    }
    let reports = calibrate(&Library::builtin(), &real);
    let per_clip: Vec<serde_json::Value> = real
        .iter()
        .map(|c| {
            serde_json::json!({
                "label": c.label, "style": c.style, "action": c.action,
                "frames": c.motion.len(), "stats": stats::measure_all(&c.motion),
            })
        })
        .collect();
    let mut out = std::io::stdout().lock();
    if args.json {
        let mut json = serde_json::json!({
            "against": args.against.display().to_string(),
            "clips": real.len(),
            "skipped": skipped,
            "actions": reports,
        });
        if args.clips {
            json["per_clip"] = serde_json::Value::Array(per_clip);
        }
        writeln!(out, "{}", serde_json::to_string_pretty(&json)?)?;
    } else {
        if args.clips {
            for c in &per_clip {
                writeln!(out, "{c}")?;
            }
        }
        print_reports(&mut out, &reports, real.len(), &skipped)?;
    }
    Ok(())
}

/// The BVH clips of `dir` whose label names a built-in action, and the files
/// left out with why.
fn read_real_clips(
    dir: &Path,
    map: &BTreeMap<String, String>,
) -> anyhow::Result<(Vec<RealClip>, Vec<String>)> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x.eq_ignore_ascii_case("bvh")))
        .collect();
    files.sort();
    let actions = ActionIndex::from_action_set(ActionSet::builtin());
    let mut real = Vec::new();
    let mut skipped = Vec::new();
    for path in files {
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        let mut parts = stem.split('_');
        let label = parts.next().unwrap_or_default().to_string();
        let style = parts.next().unwrap_or_default().to_string();
        let action = match map.get(&label) {
            Some(action) => action.clone(),
            None => match actions.best(&format!("he {}", label.replace('-', " "))) {
                Some(found) => found.name,
                None => {
                    skipped.push(format!(
                        "{}: `{label}` names no built-in action (--map {label}=ACTION reads it as one)",
                        path.display()
                    ));
                    continue;
                }
            },
        };
        match read_bvh(&path, &BvhReadOptions::default()) {
            Ok(motion) => real.push(RealClip {
                label,
                style,
                action,
                motion,
            }),
            Err(err) => skipped.push(err.to_string()),
        }
    }
    Ok((real, skipped))
}

fn print_reports(
    out: &mut impl Write,
    reports: &[ActionReport],
    clips: usize,
    skipped: &[String],
) -> std::io::Result<()> {
    writeln!(
        out,
        "{clips} real clips; statistics of the built-in default variation beside the real range (min / median / max over the clips)"
    )?;
    for r in reports {
        writeln!(
            out,
            "\n{} ({}, {} real clips of {}):",
            r.action,
            r.family.name(),
            r.real_clips,
            r.labels.join(", ")
        )?;
        writeln!(
            out,
            "  {:<20} {:>9} {:>19}   {:>9} {:>9} {:>9}",
            "statistic", "built-in", "variations", "real min", "median", "max"
        )?;
        for row in &r.rows {
            writeln!(
                out,
                "  {:<20} {:>9.3} {:>9.3}..{:<9.3} {:>9.3} {:>9.3} {:>9.3}  {:<9}{}",
                row.name,
                row.builtin,
                row.variations[0],
                row.variations[1],
                row.real.min,
                row.real.median,
                row.real.max,
                row.unit,
                if row.inside { "" } else { "  OUTSIDE" }
            )?;
        }
        if !r.unmeasured.is_empty() {
            writeln!(out, "  not measurable: {}", r.unmeasured.join(", "))?;
        }
    }
    let outside: usize = reports.iter().map(|r| r.outside().count()).sum();
    writeln!(out, "\n{outside} statistics outside the real range")?;
    for s in skipped {
        writeln!(out, "skipped {s}")?;
    }
    Ok(())
}
