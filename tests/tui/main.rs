//! The terminal UI: update, view snapshots and the real binary in tmux.
#[path = "../common/mod.rs"]
mod common;
mod states;

mod e2e;
mod update;
mod view;
