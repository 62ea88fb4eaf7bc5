//! `icmpg library`: import a person's mocap, list libraries, and the library's
//! training tools.

use super::GlobalArgs;
use anyhow::Context;
use icmpg::config::Config;
use icmpg::library::import::{ImportFailure, ImportOptions, import_path};
use icmpg::library::labels::ActiveLibrary;
use icmpg::library::store::{list_libraries, load_named, save_user_library};
use icmpg::tokens::cache::load_or_build;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;

#[derive(Debug, clap::Subcommand)]
pub enum Command {
    /// Import BVH, HumanML3D or AMASS mocap as a user library and build its codebook.
    Import(ImportArgs),
    /// List the built-in library and the imported ones (* marks the active ones).
    List(ListArgs),
    /// A library's labels with their clips and frames, its codebook's
    /// reconstruction error, and which labels became new actions.
    Show(ShowArgs),
    /// Write the library as planner and generator training pairs (chat JSONL).
    ExportSft(super::export_sft::Args),
    /// Fit SemAligner's projection over the library's phrasings.
    TrainAligner(super::train_aligner::Args),
    /// Hold the built-in motions' kinematic statistics against real mocap.
    Calibrate(super::calibrate::Args),
}

pub fn run(global: &GlobalArgs, command: Command) -> anyhow::Result<()> {
    match command {
        Command::Import(a) => import(global, a),
        Command::List(a) => list(global, a),
        Command::Show(a) => show(global, a),
        Command::ExportSft(a) => super::export_sft::run(global, a),
        Command::TrainAligner(a) => super::train_aligner::run(global, a),
        Command::Calibrate(a) => super::calibrate::run(a),
    }
}

fn load_config(global: &GlobalArgs) -> anyhow::Result<Config> {
    Config::load(global.config.as_deref()).context("loading the settings file")
}

/// `icmpg library import`: read mocap into a user library and build its codebook.
#[derive(Debug, clap::Args)]
pub struct ImportArgs {
    /// A BVH file or folder, a HumanML3D folder (new_joints/ + texts/), or AMASS npz files.
    pub path: PathBuf,
    /// Name of the library to create (default: the file or folder name).
    #[arg(long)]
    pub name: Option<String>,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `icmpg library list`: the built-in library and every imported one.
#[derive(Debug, clap::Args)]
pub struct ListArgs {
    /// Print the list as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `icmpg library show`: what one library holds and makes.
#[derive(Debug, clap::Args)]
pub struct ShowArgs {
    /// The library: `builtin` or a name from `icmpg library list`.
    pub name: String,
    /// Print it as JSON.
    #[arg(long)]
    pub json: bool,
}

fn import(global: &GlobalArgs, args: ImportArgs) -> anyhow::Result<()> {
    let config = load_config(global)?;
    let options = ImportOptions {
        name: args.name.clone(),
    };
    let report = import_path(&args.path, &options);
    let frames = report.frames();
    let failed: Vec<serde_json::Value> = report
        .failed
        .iter()
        .map(|f| serde_json::json!({"file": f.file.display().to_string(), "error": f.error}))
        .collect();
    let mut out = std::io::stdout().lock();
    if report.library.clips.is_empty() {
        if args.json {
            writeln!(
                out,
                "{}",
                serde_json::json!({"clips_imported": 0, "failed": failed, "frames": 0, "codebook": 0})
            )?;
        } else {
            print_failures(&report.failed);
        }
        anyhow::bail!("nothing imported from {}", args.path.display());
    }
    let saved = save_user_library(&report.library)
        .with_context(|| format!("saving library `{}`", report.library.name))?;
    let codebook = load_or_build(&report.library, &config.codebook)
        .context("building the library's codebook")?;
    if args.json {
        let json = serde_json::json!({
            "library": report.library.name,
            "path": saved.display().to_string(),
            "clips_imported": report.library.clips.len(),
            "failed": failed,
            "frames": frames,
            "codebook": codebook.size(),
        });
        writeln!(out, "{json}")?;
    } else {
        writeln!(
            out,
            "imported {} clips ({} frames at 30 fps) into library `{}` ({})",
            report.library.clips.len(),
            frames,
            report.library.name,
            saved.display()
        )?;
        writeln!(out, "codebook: {} tokens", codebook.size())?;
        print_failures(&report.failed);
        writeln!(
            out,
            "use it with `[library] active = \"{}\"` in the settings file",
            report.library.name
        )?;
    }
    Ok(())
}

fn print_failures(failed: &[ImportFailure]) {
    for f in failed {
        eprintln!("failed: {}: {}", f.file.display(), f.error);
    }
}

fn list(global: &GlobalArgs, args: ListArgs) -> anyhow::Result<()> {
    let config = load_config(global)?;
    let active = config.library.active.names();
    let active = |name: &str| active.iter().any(|a| a == name);
    let entries = list_libraries().context("listing libraries")?;
    let mut out = std::io::stdout().lock();
    if args.json {
        let rows: Vec<serde_json::Value> = entries
            .iter()
            .map(|e| match e {
                Ok(info) => serde_json::json!({
                    "name": info.name, "clips": info.clips, "frames": info.frames,
                    "path": info.path.as_ref().map(|p| p.display().to_string()),
                    "active": active(&info.name),
                }),
                Err(err) => serde_json::json!({"error": err.to_string()}),
            })
            .collect();
        writeln!(out, "{}", serde_json::Value::Array(rows))?;
        return Ok(());
    }
    for entry in entries {
        match entry {
            Ok(info) => writeln!(
                out,
                "{} {:<24} {:>5} clips {:>8} frames{}",
                if active(&info.name) { "*" } else { " " },
                info.name,
                info.clips,
                info.frames,
                info.path
                    .map(|p| format!("  {}", p.display()))
                    .unwrap_or_default()
            )?,
            Err(err) => writeln!(out, "  (unreadable) {err}")?,
        }
    }
    Ok(())
}

/// One label of a library: how many clips show it, their frames, and the
/// action it is planned as.
#[derive(Debug, serde::Serialize)]
struct LabelRow {
    label: String,
    clips: usize,
    frames: usize,
    action: Option<String>,
    new_action: bool,
}

fn show(global: &GlobalArgs, args: ShowArgs) -> anyhow::Result<()> {
    let config = load_config(global)?;
    let library = load_named(&args.name)?;
    let active = ActiveLibrary::combine(vec![(args.name.clone(), library)])?;
    let codebook = load_or_build(&active.library, &config.codebook)
        .context("building the library's codebook")?;
    let mut rows: BTreeMap<String, LabelRow> = BTreeMap::new();
    for clip in &active.tagged {
        let row = rows.entry(clip.text.clone()).or_insert_with(|| LabelRow {
            label: clip.text.clone(),
            clips: 0,
            frames: 0,
            new_action: clip
                .action
                .as_ref()
                .is_some_and(|a| active.new_actions.contains_key(a)),
            action: clip.action.clone(),
        });
        row.clips += 1;
        row.frames += clip.motion.len();
    }
    let errors: Vec<f32> = active
        .library
        .clips
        .iter()
        .map(|c| codebook.reconstruction_error(&c.motion))
        .collect();
    let mean_mm = 1000.0 * errors.iter().sum::<f32>() / errors.len().max(1) as f32;
    let rows: Vec<LabelRow> = rows.into_values().collect();
    let mut out = std::io::stdout().lock();
    if args.json {
        let json = serde_json::json!({
            "library": args.name,
            "clips": active.library.clips.len(),
            "frames": active.library.clips.iter().map(|c| c.motion.len()).sum::<usize>(),
            "codebook": codebook.size(),
            "reconstruction_error_mm": mean_mm,
            "labels": rows,
            "new_actions": active.new_actions.keys().collect::<Vec<_>>(),
        });
        writeln!(out, "{json}")?;
        return Ok(());
    }
    writeln!(
        out,
        "library `{}`: {} clips, codebook of {} tokens, reconstruction error {mean_mm:.1} mm (pelvis-relative, mean over clips)",
        args.name,
        active.library.clips.len(),
        codebook.size()
    )?;
    writeln!(
        out,
        "{:<28} {:>5} {:>8}  action",
        "label", "clips", "frames"
    )?;
    for r in &rows {
        writeln!(
            out,
            "{:<28} {:>5} {:>8}  {}{}",
            r.label,
            r.clips,
            r.frames,
            r.action.as_deref().unwrap_or("-"),
            if r.new_action { " (new)" } else { "" }
        )?;
    }
    let new: Vec<&str> = active.new_actions.keys().map(String::as_str).collect();
    if new.is_empty() {
        writeln!(out, "every label means a built-in action")?;
    } else {
        writeln!(out, "new actions: {}", new.join(", "))?;
    }
    Ok(())
}
