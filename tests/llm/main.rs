//! Planners and generators, offline and against a loopback OpenAI-compatible server.
#[path = "../common/mod.rs"]
mod common;

mod cli;
mod kitml;
mod reply_mutation;
mod server;
