//! Planners and generators, offline and against a loopback OpenAI-compatible server.
#[path = "../common/mod.rs"]
mod common;

mod cli;
mod kitml;
mod minilm_kitml;
mod plan_cli;
mod plan_engine;
mod plan_state;
mod reply_mutation;
mod server;
