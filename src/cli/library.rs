//! `icmpg library`: import a person's mocap, list libraries, and the library's
//! training tools.

use super::GlobalArgs;
use anyhow::Context;
use icmpg::config::Config;
use icmpg::library::import::{ImportFailure, ImportOptions, import_path};
use icmpg::library::store::{BUILTIN, list_libraries, save_user_library};
use icmpg::tokens::cache::load_or_build;
use std::path::PathBuf;

#[derive(Debug, clap::Subcommand)]
pub enum Command {
    /// Import BVH, HumanML3D or AMASS mocap as a user library and build its codebook.
    Import(ImportArgs),
    /// List the built-in library and the imported ones (* marks the active one).
    List(ListArgs),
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
    if report.library.clips.is_empty() {
        if args.json {
            println!(
                "{}",
                serde_json::json!({"clips_imported": 0, "failed": failed, "frames": 0, "codebook": 0})
            );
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
        let out = serde_json::json!({
            "library": report.library.name,
            "path": saved.display().to_string(),
            "clips_imported": report.library.clips.len(),
            "failed": failed,
            "frames": frames,
            "codebook": codebook.size(),
        });
        println!("{out}");
    } else {
        println!(
            "imported {} clips ({} frames at 30 fps) into library `{}` ({})",
            report.library.clips.len(),
            frames,
            report.library.name,
            saved.display()
        );
        println!("codebook: {} tokens", codebook.size());
        print_failures(&report.failed);
        println!(
            "use it with `[library] active = \"{}\"` in the settings file",
            report.library.name
        );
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
    let active = match config.library.active.as_str() {
        "" => BUILTIN,
        name => name,
    };
    let entries = list_libraries().context("listing libraries")?;
    if args.json {
        let rows: Vec<serde_json::Value> = entries
            .iter()
            .map(|e| match e {
                Ok(info) => serde_json::json!({
                    "name": info.name, "clips": info.clips, "frames": info.frames,
                    "path": info.path.as_ref().map(|p| p.display().to_string()),
                    "active": info.name == active,
                }),
                Err(err) => serde_json::json!({"error": err.to_string()}),
            })
            .collect();
        println!("{}", serde_json::Value::Array(rows));
        return Ok(());
    }
    for entry in entries {
        match entry {
            Ok(info) => println!(
                "{} {:<24} {:>5} clips {:>8} frames{}",
                if info.name == active { "*" } else { " " },
                info.name,
                info.clips,
                info.frames,
                info.path
                    .map(|p| format!("  {}", p.display()))
                    .unwrap_or_default()
            ),
            Err(err) => println!("  (unreadable) {err}"),
        }
    }
    Ok(())
}
