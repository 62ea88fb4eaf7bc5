//! The planner and the generator: an OpenAI-compatible client and an offline
//! backend that needs no model.
//!
//! Both speak the paper's two calls: the planner turns a sentence into
//! time-ordered atomic segments ("he walks forward, he jumps"), the generator
//! proposes motion-token continuations for the current segment. Replies from a
//! model are data: parsed, validated against the codebook, never run.
use serde::{Deserialize, Serialize};

pub mod backend;
pub mod client;
pub mod offline;
pub mod parse;
pub mod plan;
pub mod prompt;
pub mod remote;

pub use crate::tokens::Demonstration;
pub use plan::{
    GenerateRequest, Generator, LlmError, Plan, Planner, Posture, Prop, PropKind, Proposals,
    Segment, SegmentDetail, Side, placed_props,
};

/// Which backend answers the planner and generator calls.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum BackendKind {
    /// Built in: clause splitting and action-set matching, n-gram token sampling.
    #[default]
    Offline,
    /// Any OpenAI-compatible chat endpoint (Ollama, llama.cpp, vLLM, LM Studio, OpenAI).
    Openai,
}

/// How the generator asks the model for candidates.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GeneratorMode {
    /// The paper's frozen model prompted in context with A_dem and S_dem,
    /// several candidates a step.
    #[default]
    InContext,
    /// The paper's LoRA variant: a model fine-tuned on `icmpg library
    /// export-sft` pairs, prompted in the same short format, one candidate a step.
    FineTuned,
}

/// Which language model backend to use (the `[llm]` table of the settings file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LlmSettings {
    pub backend: BackendKind,
    /// Base URL of the OpenAI-compatible API, up to and including `/v1`.
    pub base_url: String,
    pub model: String,
    /// Name of the environment variable holding the API key; an unset or
    /// empty variable sends no key (local servers need none).
    pub api_key_env: String,
    pub generator_mode: GeneratorMode,
    /// Candidates asked for in one reply; a step's others come from further
    /// replies (one request with `n` where the server honours it).
    pub candidates_per_reply: usize,
    pub temperature: f32,
    pub top_p: f32,
    pub max_tokens: u32,
    /// Seconds one request may take before it is abandoned and retried.
    pub timeout_secs: f32,
    /// Further attempts after a 429, a 5xx, a time-out or a refused connection.
    pub retries: u32,
    /// First back-off delay; doubled on each retry.
    pub backoff_ms: u64,
}

impl Default for LlmSettings {
    fn default() -> Self {
        LlmSettings {
            backend: BackendKind::Offline,
            base_url: "http://localhost:11434/v1".to_string(),
            model: "llama3.1".to_string(),
            api_key_env: "OPENAI_API_KEY".to_string(),
            generator_mode: GeneratorMode::InContext,
            candidates_per_reply: 1,
            temperature: 0.6,
            top_p: 0.9,
            max_tokens: 1024,
            timeout_secs: 60.0,
            retries: 2,
            backoff_ms: 500,
        }
    }
}

/// Spells a token the way every prompt and reply does: `mt<N>`.
pub fn token_name(token: crate::tokens::Token) -> String {
    format!("mt{token}")
}

/// Reads `mt<N>` (also a bare number, or `<mt12>`); `None` for anything else.
pub fn parse_token_name(word: &str) -> Option<u32> {
    let word = word
        .trim()
        .trim_matches(|c| c == '<' || c == '>' || c == '"' || c == '\'');
    let digits = word
        .strip_prefix("mt")
        .or_else(|| word.strip_prefix("MT"))
        .unwrap_or(word);
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn token_names_round_trip_and_reject_other_words() {
        assert_eq!(token_name(40), "mt40");
        assert_eq!(parse_token_name("mt40"), Some(40));
        assert_eq!(parse_token_name(" <mt7> "), Some(7));
        assert_eq!(parse_token_name("12"), Some(12));
        assert_eq!(parse_token_name("mtx"), None);
        assert_eq!(parse_token_name("mt"), None);
        assert_eq!(parse_token_name("walk"), None);
    }

    #[test]
    fn settings_defaults_follow_the_paper_and_parse_from_toml() {
        let s = LlmSettings::default();
        assert_eq!((s.temperature, s.top_p), (0.6, 0.9));
        assert_eq!(s.backend, BackendKind::Offline);
        let parsed: LlmSettings = toml::from_str(
            "backend = \"openai\"\nmodel = \"qwen\"\ngenerator_mode = \"fine-tuned\"",
        )
        .unwrap();
        assert_eq!(parsed.backend, BackendKind::Openai);
        assert_eq!(parsed.generator_mode, GeneratorMode::FineTuned);
        assert_eq!(parsed.base_url, s.base_url);
        assert!(toml::from_str::<LlmSettings>("modle = \"x\"").is_err());
    }
}
