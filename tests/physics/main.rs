//! Rollouts in rapier3d: candidates, tracking, real mocap.
#[path = "../common/mod.rs"]
mod common;

mod balance;
mod candidates;
mod mocap;
mod tracking;
