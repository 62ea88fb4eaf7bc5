//! The protocol between the machine and whoever runs its effects: tickets,
//! the inputs that answer them and the effects that ask for work.

use crate::llm::{LlmError, Prop};
use crate::mpg::types::{Command, Event, SegmentState, Session};
use crate::physics::RolloutRejected;
use crate::tokens::Token;
use std::sync::Arc;

/// Names one piece of requested work; answers carry it back.
pub type Ticket = u64;

/// What the generator proposed for one request.
#[derive(Debug, Clone, PartialEq)]
pub struct Proposed {
    pub candidates: Vec<Vec<Token>>,
    pub warnings: Vec<String>,
}

/// What the simulator made of one candidate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollOutcome {
    pub r_phy: f32,
    pub fell: bool,
    /// The prop the segment needs, fitted to this candidate and placed in
    /// its world; `None` when none was placed.
    pub prop: Option<Prop>,
}

/// The plan a planner returned: its reasoning and its segments.
#[derive(Debug, Clone, PartialEq)]
pub struct Planned {
    pub cot: String,
    pub segments: Vec<SegmentState>,
}

/// Why a piece of requested work came back without its result.
#[derive(Debug, Clone, thiserror::Error)]
pub enum WorkError {
    /// The planner or generator failed.
    #[error(transparent)]
    Llm(Arc<LlmError>),
    /// The simulator refused the candidate.
    #[error(transparent)]
    Rejected(#[from] RolloutRejected),
    #[error("no simulation snapshot after {0} tokens")]
    NoSnapshot(usize),
    #[error("step {0} could not be decoded")]
    Undecodable(usize),
}

impl From<LlmError> for WorkError {
    fn from(e: LlmError) -> WorkError {
        WorkError::Llm(Arc::new(e))
    }
}

#[derive(Debug, Clone)]
pub enum Input {
    /// Begin a fresh session: plan the prompt.
    Start,
    /// Continue a loaded session where it stopped.
    Resume,
    Planned {
        ticket: Ticket,
        result: Result<Planned, WorkError>,
    },
    /// The re-plan of an edited segment (one or more segments replace it).
    Replanned {
        ticket: Ticket,
        result: Result<Vec<SegmentState>, WorkError>,
    },
    Restored {
        ticket: Ticket,
        result: Result<(), WorkError>,
    },
    Proposed {
        ticket: Ticket,
        result: Result<Proposed, WorkError>,
    },
    /// One result per candidate of the `RollCandidates` it answers.
    Rolled {
        ticket: Ticket,
        results: Vec<Result<RollOutcome, WorkError>>,
    },
    /// One R_sem per index of the `ScoreCandidates` it answers.
    Scored {
        ticket: Ticket,
        r_sem: Vec<f32>,
    },
    /// The work for `ticket` could not be done at all (it panicked).
    WorkFailed {
        ticket: Ticket,
        reason: String,
    },
    Command(Command),
}

/// What the generator is asked for in one step.
#[derive(Debug, Clone, PartialEq)]
pub struct CandidateRequest {
    pub segment: usize,
    pub step: usize,
    /// Tokens of every segment before this one.
    pub prefix: Vec<Token>,
    /// Tokens already chosen in this segment.
    pub segment_tokens: Vec<Token>,
    pub candidates: usize,
    pub horizon: usize,
    pub temperature: f32,
    pub top_p: f32,
    pub seed: u64,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Effect {
    RequestPlan {
        ticket: Ticket,
        text: String,
    },
    RequestSegmentPlan {
        ticket: Ticket,
        text: String,
    },
    /// Rebuild the snapshot chain by rolling these accepted steps in order.
    Restore {
        ticket: Ticket,
        steps: Vec<Vec<Token>>,
    },
    RequestCandidates {
        ticket: Ticket,
        request: CandidateRequest,
    },
    /// Decode each candidate after the first `prefix_len` accepted tokens and
    /// roll it from that snapshot; keep the results under `ticket`.
    RollCandidates {
        ticket: Ticket,
        prefix_len: usize,
        candidates: Vec<Vec<Token>>,
    },
    /// R_sem of the rolled candidates `indices` of `roll` against `text`.
    ScoreCandidates {
        ticket: Ticket,
        roll: Ticket,
        text: String,
        indices: Vec<usize>,
    },
    /// Append candidate `index` of `roll`: its end state is the next snapshot.
    Commit {
        roll: Ticket,
        index: usize,
    },
    /// Drop the snapshots past the first `tokens` accepted tokens.
    Truncate {
        tokens: usize,
    },
    Emit(Event),
    SaveSession(Box<Session>),
    /// The run is over for good (cancelled).
    Stop,
}
