//! The backend that needs no model: a clause-splitting planner matched onto
//! the action set, and an n-gram token sampler over the demonstrations.
pub mod actions;
pub mod extent;
pub mod generator;
pub mod lexicon;
pub mod planner;
pub mod repair;

pub use actions::{ActionIndex, ActionMatch};
pub use generator::OfflineGenerator;
pub use lexicon::{Lexicon, LexiconError};
pub use planner::OfflinePlanner;
pub use repair::repair;
