//! `icmpg library export-sft`: the library as planner and generator training
//! pairs in chat format (one JSON object a line, `{"messages": [...]}`), for
//! fine-tuning the model the generator's fine-tuned mode then serves.

use super::GlobalArgs;
use super::backend::prompt_dir;
use anyhow::Context;
use icmpg::library::Library;
use icmpg::library::actions::ActionSet;
use icmpg::llm::offline::ActionIndex;
use icmpg::llm::prompt::{Templates, fine_tuned_prompt, fine_tuned_reply};
use icmpg::tokens::{CodebookSettings, cache};
use serde_json::json;
use std::io::Write;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Where to write the pairs (JSON lines).
    #[arg(value_name = "FILE.jsonl")]
    pub file: PathBuf,
    /// Tokens each generator pair asks for (the loop's horizon H).
    #[arg(long, default_value_t = 4)]
    pub horizon: usize,
}

pub fn run(_global: &GlobalArgs, args: Args) -> anyhow::Result<()> {
    anyhow::ensure!(args.horizon > 0, "--horizon must be at least 1");
    let library = Library::builtin();
    let codebook = cache::load_or_build(&library, &CodebookSettings::default())
        .context("cannot build the codebook")?;
    let set = ActionSet::builtin();
    let index = ActionIndex::from_action_set(set);
    let templates = Templates::load(prompt_dir().as_deref())?;
    let mut lines = Vec::new();
    let (mut planner_pairs, mut generator_pairs) = (0, 0);
    for clip in &library.clips {
        let Some(action) = clip.action.as_deref().and_then(|a| set.get(a)) else {
            continue;
        };
        let tokens = codebook.encode(&clip.motion);
        let motion = format!("he {}", action.verb);
        let plan =
            json!({"CoT": format!("One atomic action: {}.", action.name), "Motions": motion});
        lines.push(pair(
            templates.planner_prompt(index.verbs(), &clip.text),
            plan.to_string(),
        ));
        planner_pairs += 1;
        for start in (0..tokens.len()).step_by(args.horizon) {
            let end = (start + args.horizon).min(tokens.len());
            let prompt = fine_tuned_prompt(&motion, &tokens[..start], args.horizon);
            lines.push(pair(prompt, fine_tuned_reply(&tokens[start..end])));
            generator_pairs += 1;
        }
    }
    let mut text = lines.join("\n");
    text.push('\n');
    icmpg::io::atomic::write_atomic(&args.file, text.as_bytes())
        .with_context(|| format!("cannot write {}", args.file.display()))?;
    writeln!(
        std::io::stdout().lock(),
        "wrote {} pairs to {} ({planner_pairs} planner, {generator_pairs} generator; codebook of {} tokens)",
        planner_pairs + generator_pairs,
        args.file.display(),
        codebook.size()
    )?;
    Ok(())
}

fn pair(user: String, assistant: String) -> String {
    json!({"messages": [{"role": "user", "content": user}, {"role": "assistant", "content": assistant}]})
        .to_string()
}
