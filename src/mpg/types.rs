//! The data the engine and its faces (TUI, CLI) exchange.

use super::MpgSettings;
use crate::llm::{Prop, Segment, SegmentDetail, placed_props};
use crate::motion::Motion;
use crate::tokens::Token;
use serde::{Deserialize, Serialize};

/// One proposal of a step, with its rewards once they are known.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    pub tokens: Vec<Token>,
    /// Discounted physical reward over the horizon, in [0, 1].
    pub r_phy: f32,
    /// Semantic reward (cosine); 0 when not scored (outside the top-K).
    pub r_sem: f32,
    /// `r_phy + beta * r_sem`; `r_phy` alone when not scored.
    pub r_total: f32,
    /// Among the top-K by `r_phy`, so eligible for selection.
    pub in_top_k: bool,
    /// Why it was dropped before selection (its rollout was rejected).
    pub rejected: Option<String>,
    /// The simulated body fell while tracking it.
    #[serde(default)]
    pub fell: bool,
}

/// Where a segment stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SegmentStatus {
    /// Not started yet.
    Pending,
    /// Its steps are being generated.
    Running,
    /// It has all its frames.
    Done,
    /// Done and frozen by the user: never regenerated.
    Accepted,
}

/// One accepted step: the tokens appended and how they scored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    pub tokens: Vec<Token>,
    pub r_phy: f32,
    pub r_sem: f32,
    /// The simulated body fell while tracking these tokens.
    pub fell: bool,
    /// Re-triggers spent on this step.
    pub retriggers: usize,
}

/// A planned segment and what has been generated for it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentState {
    /// The atomic description, e.g. "he walks forward".
    pub text: String,
    /// The action id of the atomic action set, e.g. "walk_forward".
    pub action: String,
    /// Target length at 30 fps, from the plan.
    pub frames: usize,
    /// The planner's note on this segment (for example an unknown verb).
    pub plan_flag: Option<String>,
    pub status: SegmentStatus,
    /// A step ran out of re-triggers below epsilon: the best was kept.
    pub flagged: bool,
    /// Times this segment was rejected or edited (varies its sampling seed).
    pub revision: u32,
    pub steps: Vec<StepRecord>,
    /// Side, count, body state, props and provenance, as planned.
    #[serde(flatten)]
    pub detail: SegmentDetail,
}

impl SegmentState {
    pub fn planned(text: &str, action: &str, frames: usize, plan_flag: Option<String>) -> Self {
        SegmentState {
            text: text.to_string(),
            action: action.to_string(),
            frames,
            plan_flag,
            status: SegmentStatus::Pending,
            flagged: false,
            revision: 0,
            steps: Vec::new(),
            detail: SegmentDetail::default(),
        }
    }

    /// The planner's segment, not started.
    pub fn from_plan(segment: &Segment) -> Self {
        SegmentState {
            detail: segment.detail.clone(),
            ..SegmentState::planned(
                &segment.text,
                &segment.action,
                segment.frames,
                segment.flag.clone(),
            )
        }
    }

    /// The segment as the planner's plan holds it (what the generator reads).
    pub fn as_plan(&self) -> Segment {
        Segment {
            text: self.text.clone(),
            action: self.action.clone(),
            frames: self.frames,
            flag: self.plan_flag.clone(),
            detail: self.detail.clone(),
        }
    }

    /// The tokens chosen so far, in order.
    pub fn tokens(&self) -> Vec<Token> {
        self.steps
            .iter()
            .flat_map(|s| s.tokens.iter().copied())
            .collect()
    }

    pub fn token_count(&self) -> usize {
        self.steps.iter().map(|s| s.tokens.len()).sum()
    }

    /// Tokens this segment needs to cover its frames (at least one).
    pub fn tokens_needed(&self) -> usize {
        self.frames.div_ceil(crate::tokens::FRAMES_PER_TOKEN).max(1)
    }

    pub fn is_complete(&self) -> bool {
        self.token_count() >= self.tokens_needed()
    }
}

/// Engine to UI.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Event {
    /// The plan (again after an edit re-planned a segment, or on resume).
    PlanReady {
        cot: String,
        segments: Vec<SegmentState>,
    },
    StepStarted {
        segment: usize,
        step: usize,
    },
    CandidateScored {
        segment: usize,
        step: usize,
        index: usize,
        candidate: Candidate,
    },
    /// A step is decided: what the session now holds for it.
    StepSelected {
        segment: usize,
        step: usize,
        chosen: usize,
        /// The step as saved (tokens, R_phy, R_sem, fell, re-triggers).
        record: StepRecord,
        /// The chosen candidate as scored; `rejected` says why when the
        /// simulator refused it and it was kept unsimulated.
        candidate: Candidate,
        /// Kept after the re-triggers ran out, below epsilon or unsimulated.
        flagged: bool,
        /// What the simulated body did over the step; `None` when its
        /// rollout was rejected.
        simulated: Option<Motion>,
    },
    Retriggered {
        segment: usize,
        step: usize,
        attempt: usize,
        reason: String,
    },
    /// A segment has all its frames: its state as the session holds it.
    SegmentDone {
        segment: usize,
        state: SegmentState,
    },
    /// Every segment is done; more commands may still regenerate some.
    /// `session` is the state as saved, tokens included.
    Finished {
        summary: Summary,
        session: Box<Session>,
    },
    Paused,
    Resumed,
    /// The run was cancelled; the session is saved as it stands.
    Cancelled,
    Warning(String),
    Failed(String),
}

/// UI to engine. Segments are indices into the plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Command {
    /// Freeze a done segment: it is never regenerated.
    Accept(usize),
    /// Drop a segment's tokens (and everything after) and regenerate it.
    Reject(usize),
    /// Redo the step in flight of this segment.
    Retrigger(usize),
    /// Change a segment's text, re-plan it and regenerate from there.
    Edit(usize, String),
    /// Hold at the next step boundary.
    Pause,
    Resume,
    Cancel,
    /// Change a loop setting (see `MpgSettings::set`) from the next step.
    SetParam(String, f64),
}

/// How a run came out, in totals.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub segments: usize,
    pub tokens: usize,
    /// Mean over accepted steps, weighted by their tokens.
    pub r_phy: f32,
    pub r_sem: f32,
    /// No accepted step fell in simulation.
    pub success: bool,
    pub flagged_segments: usize,
}

/// The names of the parts a session ran with, to reproduce it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Backends {
    pub planner: String,
    pub generator: String,
    pub scorer: String,
    pub library: String,
}

/// Everything needed to reproduce and resume a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Session {
    pub id: String,
    /// Unix seconds.
    pub created: u64,
    pub updated: u64,
    pub prompt: String,
    pub cot: String,
    pub segments: Vec<SegmentState>,
    pub settings: MpgSettings,
    pub backends: Backends,
    pub finished: bool,
}

impl Session {
    /// The props the physics world placed for the motion (a seat, a box).
    pub fn props(&self) -> Vec<Prop> {
        placed_props(self.segments.iter().map(|s| &s.detail))
    }

    /// Every chosen token, segment after segment.
    pub fn tokens(&self) -> Vec<Token> {
        self.segments.iter().flat_map(|s| s.tokens()).collect()
    }

    pub fn summary(&self) -> Summary {
        let steps: Vec<&StepRecord> = self.segments.iter().flat_map(|s| &s.steps).collect();
        let weight: usize = steps.iter().map(|s| s.tokens.len()).sum();
        let mean = |f: fn(&StepRecord) -> f32| {
            if weight == 0 {
                0.0
            } else {
                steps
                    .iter()
                    .map(|s| f(s) * s.tokens.len() as f32)
                    .sum::<f32>()
                    / weight as f32
            }
        };
        Summary {
            segments: self.segments.len(),
            tokens: weight,
            r_phy: mean(|s| s.r_phy),
            r_sem: mean(|s| s.r_sem),
            success: weight > 0 && steps.iter().all(|s| !s.fell),
            flagged_segments: self.segments.iter().filter(|s| s.flagged).count(),
        }
    }
}
