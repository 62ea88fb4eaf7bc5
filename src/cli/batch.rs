//! `icmpg batch`: many prompts at once against one LLM server, resumable.
//!
//! Each prompt's files land in the output folder as `<id>.<format>`; the
//! manifest (`manifest.json`, rewritten atomically after every prompt) lists
//! what finished, so a second run skips those.

use super::GlobalArgs;
use super::backend::BackendArgs;
use super::generate::{
    LoopArgs, Report, check_prompt, load_config, loop_settings, runtime, write_output,
};
use anyhow::{Context, bail};
use futures_util::StreamExt;
use icmpg::mpg::driver::SaveTo;
use icmpg::mpg::headless::run_to_end;
use icmpg::mpg::{MpgSettings, session};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// JSON lines, one prompt each: {"prompt": "...", "id": "...", "seed": N}
    /// (`id` and `seed` optional; `text` is taken for `prompt`).
    #[arg(value_name = "PROMPTS.jsonl")]
    pub prompts: PathBuf,
    /// Folder for the motions and the manifest (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out_dir: PathBuf,
    /// Prompts in flight at once (a vLLM server answers many together).
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=256))]
    pub concurrency: u32,
    /// Formats to write for every prompt.
    #[arg(long = "format", value_name = "EXT", default_values_t = ["bvh".to_string(), "json".to_string()])]
    pub formats: Vec<String>,
    /// Seed of prompts without their own; line i uses seed + i.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[command(flatten)]
    pub loop_args: LoopArgs,
    #[command(flatten)]
    pub backend: BackendArgs,
    #[command(flatten)]
    pub library: super::library_args::LibraryArgs,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct Line {
    #[serde(alias = "text")]
    prompt: String,
    id: Option<String>,
    seed: Option<u64>,
}

/// One prompt of the batch.
#[derive(Debug, Clone)]
pub struct Job {
    pub id: String,
    pub prompt: String,
    pub seed: u64,
}

/// What the manifest says about one prompt.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    pub id: String,
    pub prompt: String,
    pub seed: u64,
    pub ok: bool,
    pub files: Vec<String>,
    pub session: Option<String>,
    pub success: Option<bool>,
    pub r_phy: Option<f32>,
    pub r_sem: Option<f32>,
    pub phys_err_mm: Option<f32>,
    pub elapsed_ms: Option<f64>,
    pub error: Option<String>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Manifest {
    pub settings: Option<MpgSettings>,
    /// By prompt id.
    pub entries: BTreeMap<String, Entry>,
}

/// The jobs of a JSONL prompt file; errors name the line.
pub fn read_jobs(path: &Path, base_seed: u64) -> anyhow::Result<Vec<Job>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading the prompt file {}", path.display()))?;
    let mut jobs: Vec<Job> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let raw = raw.trim();
        if raw.is_empty() {
            continue;
        }
        let where_ = || format!("{} line {}", path.display(), i + 1);
        let line: Line = serde_json::from_str(raw).with_context(|| {
            format!(
                "{}: expected {{\"prompt\": \"...\"}} with optional \"id\" and \"seed\"",
                where_()
            )
        })?;
        let prompt = check_prompt(Some(&line.prompt)).with_context(where_)?;
        let id = line.id.unwrap_or_else(|| format!("p{:04}", i + 1));
        if id.is_empty()
            || !id
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
            || id.starts_with('.')
        {
            bail!(
                "{}: id {id:?} must be letters, digits, '-', '_' or '.' (it names the output files)",
                where_()
            );
        }
        if jobs.iter().any(|j| j.id == id) {
            bail!("{}: id {id:?} is used twice", where_());
        }
        jobs.push(Job {
            id,
            prompt,
            seed: line.seed.unwrap_or(base_seed.wrapping_add(i as u64)),
        });
    }
    if jobs.is_empty() {
        bail!("{} holds no prompt", path.display());
    }
    Ok(jobs)
}

fn manifest_path(dir: &Path) -> PathBuf {
    dir.join("manifest.json")
}

pub fn read_manifest(dir: &Path) -> anyhow::Result<Manifest> {
    let path = manifest_path(dir);
    match std::fs::read_to_string(&path) {
        Ok(text) => serde_json::from_str(&text).with_context(|| {
            format!(
                "{} is not a batch manifest (move it away to start afresh)",
                path.display()
            )
        }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Manifest::default()),
        Err(e) => Err(e).with_context(|| format!("reading {}", path.display())),
    }
}

fn write_manifest(dir: &Path, manifest: &Manifest) -> anyhow::Result<()> {
    let json = serde_json::to_vec_pretty(manifest)?;
    icmpg::io::atomic::write_atomic(&manifest_path(dir), &json)?;
    Ok(())
}

pub fn run(global: &GlobalArgs, args: Args) -> anyhow::Result<()> {
    let jobs = read_jobs(&args.prompts, args.seed)?;
    let formats: Vec<String> = args
        .formats
        .iter()
        .map(|f| f.trim_start_matches('.').to_ascii_lowercase())
        .collect();
    for f in &formats {
        super::generate::Format::of(Path::new(&format!("x.{f}")))?;
    }
    let mut config = load_config(global, &args.backend)?;
    args.library.apply(&mut config.library);
    let settings = loop_settings(&config, &args.loop_args, None)?;
    std::fs::create_dir_all(&args.out_dir)
        .with_context(|| format!("creating the output folder {}", args.out_dir.display()))?;
    let mut manifest = read_manifest(&args.out_dir)?;
    let todo: Vec<Job> = jobs
        .into_iter()
        .filter(|j| !manifest.entries.get(&j.id).is_some_and(|e| e.ok))
        .collect();
    let skipped = manifest.entries.values().filter(|e| e.ok).count();
    if todo.is_empty() {
        eprintln!(
            "every prompt is done already ({skipped} in {})",
            manifest_path(&args.out_dir).display()
        );
        return Ok(());
    }
    manifest.settings = Some(settings.clone());
    let parts = Arc::new(super::library_args::load_parts(&config)?);
    let rt = runtime()?;
    let out_dir = args.out_dir.clone();
    let export = config.export.clone();
    let total = todo.len();
    let (mut ok, mut failed) = (0usize, 0usize);
    rt.block_on(async {
        let mut runs = futures_util::stream::iter(todo.into_iter().map(|job| {
            let parts = parts.clone();
            let settings = MpgSettings {
                seed: job.seed,
                ..settings.clone()
            };
            async move {
                let session = session::new_session(&job.prompt, settings, parts.backends());
                let result = run_to_end(parts, session, false, SaveTo::DataDir, |_| {}).await;
                (job, result)
            }
        }))
        .buffer_unordered(args.concurrency as usize);
        while let Some((job, result)) = runs.next().await {
            let entry = match result {
                Ok(outcome) => {
                    let mut files = Vec::new();
                    let mut error = None;
                    for f in &formats {
                        let path = out_dir.join(format!("{}.{f}", job.id));
                        match write_output(&path, &outcome, &export, &parts.simulator) {
                            Ok(()) => files.push(
                                path.file_name()
                                    .map(|n| n.to_string_lossy().into_owned())
                                    .unwrap_or_default(),
                            ),
                            Err(e) => error = Some(format!("{e:#}")),
                        }
                    }
                    let r = Report::new(&outcome);
                    Entry {
                        id: job.id.clone(),
                        prompt: job.prompt.clone(),
                        seed: job.seed,
                        ok: error.is_none(),
                        files,
                        session: Some(r.session),
                        success: Some(r.success),
                        r_phy: Some(r.r_phy),
                        r_sem: Some(r.r_sem),
                        phys_err_mm: Some(r.phys_err_mm.total),
                        elapsed_ms: Some(r.elapsed_ms),
                        error,
                    }
                }
                Err(e) => Entry {
                    id: job.id.clone(),
                    prompt: job.prompt.clone(),
                    seed: job.seed,
                    ok: false,
                    files: Vec::new(),
                    session: None,
                    success: None,
                    r_phy: None,
                    r_sem: None,
                    phys_err_mm: None,
                    elapsed_ms: None,
                    error: Some(e.to_string()),
                },
            };
            match &entry.error {
                None => ok += 1,
                Some(e) => {
                    failed += 1;
                    eprintln!("{}: {e}", job.id);
                }
            }
            manifest.entries.insert(job.id, entry);
            write_manifest(&out_dir, &manifest)?;
        }
        anyhow::Ok(())
    })?;
    writeln!(
        std::io::stdout().lock(),
        "{ok} of {total} prompts written to {} ({failed} failed, {skipped} done before); manifest {}",
        out_dir.display(),
        manifest_path(&out_dir).display()
    )?;
    if failed > 0 {
        bail!("{failed} prompts failed (see the manifest); run again to retry them");
    }
    Ok(())
}
