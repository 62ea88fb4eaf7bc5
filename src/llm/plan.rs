//! What the planner and the generator hand the engine, and the two traits.
use crate::tokens::{Demonstration, Token};
use async_trait::async_trait;
use serde::{Deserialize, Serialize};

/// One atomic piece of the planned motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// Atomic description starting with "he", e.g. "he walks forward".
    pub text: String,
    /// Id of the action in the atomic action set, e.g. "walk_forward".
    pub action: String,
    /// Length at 30 fps, a multiple of the token length.
    pub frames: usize,
    /// Why this segment deserves a look (a verb mapped to its nearest action,
    /// a fallback); `None` when the plan is as asked.
    pub flag: Option<String>,
    /// Side, count, body state, props and provenance.
    #[serde(flatten)]
    pub detail: SegmentDetail,
}

impl Segment {
    /// A segment with nothing but its words, action and length.
    pub fn new(text: impl Into<String>, action: impl Into<String>, frames: usize) -> Segment {
        Segment {
            text: text.into(),
            action: action.into(),
            frames,
            flag: None,
            detail: SegmentDetail::default(),
        }
    }
}

/// How the body is held at a segment's start or end.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Posture {
    #[default]
    Standing,
    /// On the floor.
    Sitting,
    /// On a chair's seat, the feet on the floor.
    Seated,
    Kneeling,
    Crouching,
    Lying,
}

impl Posture {
    /// Sitting on something, the floor or a chair: the seat under the body
    /// carries its weight.
    pub fn sits(self) -> bool {
        matches!(self, Posture::Sitting | Posture::Seated)
    }
}

/// The limb side a one-sided action uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    Left,
    Right,
}

/// What a prop is, for the physics world and the exports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PropKind {
    /// A chair or bench seat.
    Seat,
    /// A box or step to stand on.
    Box,
    /// A wall to lean on.
    Wall,
}

/// A static object a segment needs, in world metres (Y-up).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Prop {
    pub kind: PropKind,
    /// Centre of the prop's box.
    pub position: [f32; 3],
    /// Full extent of the prop's box.
    pub size: [f32; 3],
}

impl PropKind {
    /// The kind as the exports write it.
    pub fn name(self) -> &'static str {
        match self {
            PropKind::Seat => "seat",
            PropKind::Box => "box",
            PropKind::Wall => "wall",
        }
    }
}

impl Prop {
    /// Whether the physics world fitted it to the motion (a planned prop
    /// has no place or size yet).
    pub fn is_placed(&self) -> bool {
        self.size.iter().any(|&s| s > 0.0)
    }
}

/// The props placed for the segments whose details these are, each once,
/// in the order the segments use them.
pub fn placed_props<'a>(details: impl IntoIterator<Item = &'a SegmentDetail>) -> Vec<Prop> {
    let mut out: Vec<Prop> = Vec::new();
    for prop in details.into_iter().filter_map(|d| d.prop) {
        if prop.is_placed() && !out.contains(&prop) {
            out.push(prop);
        }
    }
    out
}

/// What a segment knows beyond its words: filled by the planner, the plan
/// repair, and the engine. Every field defaults, so older sessions load.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SegmentDetail {
    /// The side asked for, for one-sided actions.
    pub side: Option<Side>,
    /// Repetitions asked for ("twice", "three times").
    pub count: Option<u32>,
    /// Duration asked for, in seconds ("for 3 seconds").
    pub seconds: Option<f32>,
    /// Posture the segment starts from and ends in.
    pub start_posture: Posture,
    pub end_posture: Posture,
    /// Inserted by the plan repair as a transition, not asked for.
    pub inserted: bool,
    /// Approximations and repairs a person should see.
    pub warnings: Vec<String>,
    /// A static object the segment needs.
    pub prop: Option<Prop>,
    /// The library the segment's action came from.
    pub library: Option<String>,
    /// Names of the clips its demonstrations were drawn from.
    pub demo_clips: Vec<String>,
}

/// The planner's answer: the segments in time order and its reasoning.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub segments: Vec<Segment>,
    pub cot: String,
}

impl Plan {
    /// The target prompt t_p as the paper writes it: "he walks forward, he jumps".
    pub fn motions(&self) -> String {
        self.segments
            .iter()
            .map(|s| s.text.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Total length in frames.
    pub fn frames(&self) -> usize {
        self.segments.iter().map(|s| s.frames).sum()
    }
}

/// Everything the generator needs for one receding-horizon step.
#[derive(Debug, Clone, PartialEq)]
pub struct GenerateRequest {
    pub plan: Plan,
    /// Index into `plan.segments` of the segment being generated.
    pub segment: usize,
    /// Tokens chosen for the segments before this one.
    pub prefix: Vec<Token>,
    /// Tokens already chosen in this segment.
    pub segment_tokens: Vec<Token>,
    /// One short token sequence per atomic action (A_dem), by action id.
    pub a_dem: Vec<(String, Vec<Token>)>,
    /// Retrieved demonstrations for this segment (S_dem).
    pub s_dem: Vec<Demonstration>,
    /// Codebook size: tokens at or above it do not exist.
    pub vocabulary: usize,
    pub candidates: usize,
    /// Tokens per candidate (H).
    pub horizon: usize,
    pub temperature: f32,
    pub top_p: f32,
    pub seed: u64,
}

impl GenerateRequest {
    /// The segment being generated, if the index is in range.
    pub fn current(&self) -> Option<&Segment> {
        self.plan.segments.get(self.segment)
    }
}

/// The generator's answer for one step.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Proposals {
    /// Candidate continuations, each at most `horizon` tokens, all in the codebook.
    pub candidates: Vec<Vec<Token>>,
    /// Tokens the model named that are not in the codebook.
    pub dropped_tokens: usize,
    /// What went wrong but was recovered from (a re-ask, an offline fallback).
    pub warnings: Vec<String>,
}

#[derive(Debug, thiserror::Error)]
pub enum LlmError {
    #[error("the prompt is empty: type what the body should do, e.g. \"walk forward, then wave\"")]
    EmptyPrompt,
    #[error(
        "no action in the action set matches \"{0}\": describe a movement such as walking, jumping, squatting or waving"
    )]
    NoAction(String),
    #[error(
        "no server answered at {url}: {reason}. Start it (for Ollama: `ollama serve`), check --base-url, or use --llm offline"
    )]
    Unreachable { url: String, reason: String },
    #[error(
        "{url} did not answer within {secs} s (after {attempts} attempts): raise llm.timeout_secs or use a smaller model"
    )]
    Timeout {
        url: String,
        secs: f32,
        attempts: u32,
    },
    #[error("{url} answered HTTP {status}: {body}")]
    Http {
        url: String,
        status: u16,
        body: String,
    },
    #[error("the model's reply could not be used: {reason} (reply began: {excerpt:?})")]
    Reply { reason: String, excerpt: String },
    #[error("prompt template {path}: {reason}")]
    Template { path: String, reason: String },
    #[error("segment {index} does not exist: the plan has {len} segments")]
    NoSegment { index: usize, len: usize },
}

/// Turns the person's text into time-ordered atomic segments.
#[async_trait]
pub trait Planner: Send + Sync {
    fn name(&self) -> String;
    async fn plan(&self, text: &str) -> Result<Plan, LlmError>;
}

/// Proposes candidate token continuations for the current segment.
#[async_trait]
pub trait Generator: Send + Sync {
    fn name(&self) -> String;
    async fn propose(&self, req: &GenerateRequest) -> Result<Proposals, LlmError>;
}
