//! `icmpg doctor`: is the LLM server up, which models it lists, is ONNX
//! Runtime found, which text encoder is set and does it load, where the log file is.

use super::GlobalArgs;
use super::backend::{BackendArgs, llm_settings};
use icmpg::llm::BackendKind;
use icmpg::llm::client::ChatClient;
use std::io::Write;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub backend: BackendArgs,
}

pub fn run(global: &GlobalArgs, args: Args) -> anyhow::Result<()> {
    let settings = llm_settings(global, &args.backend)?;
    let in_use = settings.backend == BackendKind::Openai;
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "LLM backend: {}",
        if in_use {
            format!("openai ({} at {})", settings.model, settings.base_url)
        } else {
            "offline (built in; no server needed)".to_string()
        }
    )?;
    let key = std::env::var(&settings.api_key_env).is_ok_and(|k| !k.trim().is_empty());
    writeln!(
        out,
        "API key: {}",
        if key {
            format!("read from ${}", settings.api_key_env)
        } else {
            format!(
                "${} is not set (fine for a local server)",
                settings.api_key_env
            )
        }
    )?;
    let client = ChatClient::new(&settings)?;
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    let server_ok = match runtime.block_on(client.models()) {
        Ok(models) => {
            writeln!(
                out,
                "Server: {} answers; models: {}",
                client.base_url(),
                listed(&models)
            )?;
            if in_use && !models.is_empty() && !models.iter().any(|m| m == &settings.model) {
                writeln!(
                    out,
                    "  warning: the configured model \"{}\" is not among them; set --model or [llm] model",
                    settings.model
                )?;
            }
            true
        }
        Err(err) => {
            writeln!(out, "Server: {err}")?;
            false
        }
    };
    let ort = icmpg::text::onnx::ort_status();
    match &ort.found {
        Some(path) => writeln!(out, "ONNX Runtime: found at {}", path.display())?,
        None => writeln!(out, "ONNX Runtime: {}", ort.not_found_message())?,
    }
    let text = icmpg::config::Config::load(global.config.as_deref())?.text;
    let encoder_ok = text_encoder(&mut out, &text)?;
    match icmpg::logging::log_file() {
        Some(path) => writeln!(out, "Log: {}", path.display())?,
        None => writeln!(out, "Log: no data directory (set ICMPG_HOME)")?,
    }
    if in_use && !server_ok {
        anyhow::bail!("the configured LLM server does not answer (see above)");
    }
    if !encoder_ok {
        anyhow::bail!("the configured text encoder does not load (see above)");
    }
    Ok(())
}

/// Prints the `[text] encoder` in force and whether it loads.
fn text_encoder(
    out: &mut impl Write,
    settings: &icmpg::text::TextSettings,
) -> std::io::Result<bool> {
    let setting: String = settings.encoder.clone().into();
    match icmpg::text::encoder_from_settings(
        settings,
        icmpg::library::actions::ActionSet::builtin(),
    ) {
        Ok(encoder) => {
            writeln!(
                out,
                "Text encoder: {setting}: loads ({}, {} dimensions)",
                encoder.name(),
                encoder.dim()
            )?;
            Ok(true)
        }
        Err(err) => {
            writeln!(out, "Text encoder: {setting}: does not load: {err}")?;
            Ok(false)
        }
    }
}

fn listed(models: &[String]) -> String {
    if models.is_empty() {
        "none listed".to_string()
    } else {
        models.join(", ")
    }
}
