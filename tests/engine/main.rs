//! The MPG engine driven through its handle.
#[path = "../common/mod.rs"]
mod common;

mod event_loop;
mod resume;
