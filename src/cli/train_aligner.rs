//! `icmpg library train-aligner`: fit SemAligner's projection over the
//! action set's phrasings and report top-3 retrieval accuracy on held-out
//! phrasings, with and without it.

use super::GlobalArgs;
use anyhow::Context;
use icmpg::library::actions::ActionSet;
use icmpg::text::aligner::{TrainOptions, train_projection};
use icmpg::text::{EncoderKind, SemAligner, TextEncoder, TextSettings};
use icmpg::tokens::Demonstration;
use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Where to write the projection (JSON); default: the cache dir's `aligner/`.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// The text encoder to fit on: `builtin`, `minilm` or a sentence model
    /// folder; default: `[text] encoder` of the settings file.
    #[arg(long, value_name = "ENCODER", conflicts_with = "onnx_model")]
    pub encoder: Option<String>,
    /// Use the ONNX sentence encoder in this folder (model.onnx + tokenizer.json).
    #[arg(long, value_name = "DIR")]
    pub onnx_model: Option<PathBuf>,
    /// Gradient steps over all pairs.
    #[arg(long, default_value_t = TrainOptions::default().epochs)]
    pub epochs: usize,
    /// Weight of the negative pairs (alpha).
    #[arg(long, default_value_t = TrainOptions::default().alpha)]
    pub alpha: f32,
    /// Distance negatives are pushed to (mu).
    #[arg(long, default_value_t = TrainOptions::default().margin)]
    pub margin: f32,
    /// Gradient step size.
    #[arg(long, default_value_t = TrainOptions::default().learning_rate)]
    pub learning_rate: f32,
    #[arg(long, default_value_t = TrainOptions::default().seed)]
    pub seed: u64,
}

/// One labelled sentence.
struct Example {
    text: String,
    action: String,
}

/// Training sentences (every phrasing but the last, the verb phrase, the
/// synonyms) and held-out queries (each action's last phrasing).
fn split(actions: &ActionSet) -> (Vec<Example>, Vec<Example>) {
    let (mut train, mut held_out) = (Vec::new(), Vec::new());
    for a in actions.iter() {
        let ex = |text: String| Example {
            text,
            action: a.name.clone(),
        };
        let Some((last, rest)) = a.phrasings.split_last() else {
            continue;
        };
        held_out.push(ex(last.clone()));
        train.extend(rest.iter().cloned().map(ex));
        train.push(ex(format!("he {}", a.verb)));
        train.extend(a.synonyms.iter().map(|s| ex(format!("he {s}"))));
    }
    (train, held_out)
}

/// Share of queries whose action is among the top 3 retrieved.
fn top3(aligner: &SemAligner, queries: &[Example]) -> f32 {
    let hits = queries
        .iter()
        .filter(|q| {
            aligner
                .retrieve(&q.text, 3)
                .iter()
                .any(|d| d.action.as_deref() == Some(q.action.as_str()))
        })
        .count();
    hits as f32 / queries.len().max(1) as f32
}

pub fn run(global: &GlobalArgs, args: Args) -> anyhow::Result<()> {
    let actions = ActionSet::builtin();
    let configured: TextSettings = icmpg::config::Config::load(global.config.as_deref())
        .context("loading the settings file")?
        .text;
    let settings = match (&args.onnx_model, &args.encoder) {
        (Some(dir), _) => TextSettings {
            encoder: EncoderKind::Onnx,
            model_dir: Some(dir.clone()),
            ..configured
        },
        (None, Some(name)) => TextSettings {
            encoder: EncoderKind::from(name.clone()),
            ..configured
        },
        (None, None) => configured,
    };
    // The training phrasings are embedded for the projection and again as
    // both aligners' index, and the held-out ones once per aligner.
    let encoder: Arc<dyn TextEncoder> = Arc::new(icmpg::text::RememberedEncoder::in_memory(
        icmpg::text::encoder_from_settings(&settings, actions)
            .context("building the text encoder")?,
    ));
    let (train, held_out) = split(actions);
    anyhow::ensure!(
        !train.is_empty() && !held_out.is_empty(),
        "the action set has no phrasings to train on"
    );
    let mut names: Vec<&str> = train.iter().map(|e| e.action.as_str()).collect();
    names.sort_unstable();
    names.dedup();
    let labels: Vec<usize> = train
        .iter()
        .map(|e| names.binary_search(&e.action.as_str()).unwrap_or(0))
        .collect();
    let texts: Vec<&str> = train.iter().map(|e| e.text.as_str()).collect();
    let embeddings = encoder.encode_batch(&texts);
    let opts = TrainOptions {
        epochs: args.epochs,
        alpha: args.alpha,
        margin: args.margin,
        seed: args.seed,
        learning_rate: args.learning_rate,
        ..TrainOptions::default()
    };
    let (projection, report) = train_projection(&embeddings, &labels, encoder.name(), &opts);
    let index: Vec<Demonstration> = train
        .iter()
        .map(|e| Demonstration {
            text: e.text.clone(),
            action: Some(e.action.clone()),
            side: None,
            tokens: Vec::new(),
        })
        .collect();
    let plain = SemAligner::from_demonstrations(Arc::clone(&encoder), index.clone());
    let before = top3(&plain, &held_out);
    let fitted = SemAligner::from_demonstrations(Arc::clone(&encoder), index)
        .with_projection(projection.clone());
    let after = top3(&fitted, &held_out);

    let out = match args.out {
        Some(p) => p,
        None => icmpg::io::paths::cache_dir()
            .context("no cache dir on this system; pass --out FILE")?
            .join("aligner")
            .join("projection.json"),
    };
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    icmpg::io::atomic::write_atomic(&out, projection.to_json().as_bytes())
        .with_context(|| format!("writing the projection to {}", out.display()))?;
    let mut stdout = std::io::stdout().lock();
    writeln!(stdout, "encoder: {}", encoder.name())?;
    writeln!(
        stdout,
        "trained on {} sentences of {} actions ({} positive pairs), {} epochs: loss {:.4} -> {:.4} (alpha {}, mu {})",
        train.len(),
        names.len(),
        report.pairs_positive,
        report.losses.len(),
        report.losses.first().copied().unwrap_or(0.0),
        report.losses.last().copied().unwrap_or(0.0),
        opts.alpha,
        opts.margin
    )?;
    writeln!(
        stdout,
        "top-3 retrieval accuracy on {} held-out phrasings: without projection {:.1}%, with projection {:.1}%",
        held_out.len(),
        before * 100.0,
        after * 100.0
    )?;
    if after < before {
        writeln!(
            stdout,
            "wrote {}; it retrieves worse than the encoder alone, so leave `aligner_projection` unset",
            out.display()
        )?;
    } else {
        writeln!(
            stdout,
            "wrote {}; use it with `aligner_projection = \"{}\"` under [text]",
            out.display(),
            out.display()
        )?;
    }
    Ok(())
}
