//! `icmpg sessions`: the saved sessions.

use super::GlobalArgs;
use icmpg::mpg::session::{self, timestamp};
use serde::Serialize;
use std::io::Write;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print the list as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct Row<'a> {
    id: &'a str,
    updated: u64,
    prompt: &'a str,
    segments: usize,
    tokens: usize,
    finished: bool,
}

pub fn run(_global: &GlobalArgs, args: Args) -> anyhow::Result<()> {
    let (infos, broken) = session::list()?;
    for e in &broken {
        eprintln!("warning: skipped {e}");
    }
    let mut out = std::io::stdout().lock();
    if args.json {
        let rows: Vec<Row> = infos
            .iter()
            .map(|s| Row {
                id: &s.id,
                updated: s.updated,
                prompt: &s.prompt,
                segments: s.segments,
                tokens: s.tokens,
                finished: s.finished,
            })
            .collect();
        writeln!(out, "{}", serde_json::to_string_pretty(&rows)?)?;
        return Ok(());
    }
    if infos.is_empty() {
        writeln!(
            out,
            "no saved sessions in {}",
            session::sessions_dir()?.display()
        )?;
        return Ok(());
    }
    for s in &infos {
        writeln!(
            out,
            "{}  {}  {:>2} segments {:>4} tokens  {:<8}  {}",
            s.id,
            timestamp(s.updated),
            s.segments,
            s.tokens,
            if s.finished { "finished" } else { "open" },
            s.prompt
        )?;
    }
    Ok(())
}
