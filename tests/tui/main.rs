//! The terminal UI: update, view snapshots and the real binary in tmux.
#[path = "../common/mod.rs"]
mod common;
mod states;
mod tmux;

mod e2e;
mod engine_events;
mod startup;
mod truth;
mod update;
mod view;
