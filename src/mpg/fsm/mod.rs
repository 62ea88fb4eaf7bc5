//! The loop's decisions as a pure state machine: inputs in, effects out.
//!
//! The machine never waits, sleeps or calls a part. It asks for work with an
//! `Effect` carrying a fresh `Ticket`, and it only accepts the `Input` that
//! answers the ticket it is waiting on, so a result that arrives after a
//! cancel, reject, edit or re-trigger is dropped instead of applied.
//!
//! Position in the motion is "the first segment that still needs tokens".
//! The driver keeps one simulator snapshot per accepted step, so
//! `RollCandidates::prefix_len` names the snapshot the candidates start from:
//! the state the body is in after the accepted prefix. The first step of a
//! segment starts from the previous segment's end, so the transition into a
//! segment is proposed, rolled and scored like any other step.

mod commands;
mod protocol;
pub mod select;
mod step;
#[cfg(test)]
mod tests;

pub use protocol::{
    CandidateRequest, Effect, Input, Planned, Proposed, RollOutcome, Ticket, WorkError,
};

use super::types::{Candidate, Event, SegmentState, Session};
use crate::llm::Prop;
use crate::tokens::Token;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    Idle,
    Planning(Ticket),
    Replanning {
        ticket: Ticket,
        segment: usize,
    },
    Restoring(Ticket),
    Proposing(Ticket),
    Rolling(Ticket),
    Scoring(Ticket),
    /// Paused at a step boundary.
    Held,
    Finished,
    Failed,
    Cancelled,
}

/// The best choice seen over a step's attempts.
#[derive(Debug, Clone)]
struct Choice {
    candidate: Candidate,
    roll: Ticket,
    index: usize,
    fell: bool,
    /// The prop this candidate placed in the world.
    prop: Option<Prop>,
}

/// The step being generated.
#[derive(Debug, Clone)]
struct StepWork {
    segment: usize,
    step: usize,
    /// Automatic re-triggers so far (bounded by `max_retriggers`).
    attempt: usize,
    /// Requests made for this step (varies the seed, user re-triggers too).
    draws: u64,
    roll: Ticket,
    candidates: Vec<Candidate>,
    fell: Vec<bool>,
    /// The prop each candidate placed, by index.
    props: Vec<Option<Prop>>,
    top: Vec<usize>,
    best: Option<Choice>,
    /// The tokens not to choose again: the step's earlier choice, when the
    /// loop backed off from the step after it.
    excluded: Option<Vec<Token>>,
    /// A candidate whose rollout was rejected, kept in case no attempt has
    /// any other: the motion goes on unsimulated rather than stopping.
    fallback: Option<Choice>,
}

/// The engine's state machine.
#[derive(Debug, Clone)]
pub struct Machine {
    session: Session,
    phase: Phase,
    next_ticket: Ticket,
    paused: bool,
    work: Option<StepWork>,
    /// The text of an edit waiting for its re-plan.
    edit_text: String,
    /// The steps (segment, step) that have backed off: each may once, so
    /// the loop cannot go back and forth for ever.
    backed_off: Vec<(usize, usize)>,
    /// The choice the next step must not repeat: the one a back-off dropped.
    redo: Option<Vec<Token>>,
}

impl Machine {
    /// A machine for `session`; feed it `Input::Start` (fresh) or
    /// `Input::Resume` (loaded).
    pub fn new(session: Session) -> Machine {
        Machine {
            session,
            phase: Phase::Idle,
            next_ticket: 1,
            paused: false,
            work: None,
            edit_text: String::new(),
            backed_off: Vec::new(),
            redo: None,
        }
    }

    pub fn session(&self) -> &Session {
        &self.session
    }

    /// Done with every segment (until a command regenerates one).
    pub fn is_finished(&self) -> bool {
        self.phase == Phase::Finished
    }

    /// Nothing more will happen without a command: finished, failed or cancelled.
    pub fn is_settled(&self) -> bool {
        matches!(
            self.phase,
            Phase::Finished | Phase::Failed | Phase::Cancelled
        )
    }

    pub fn step(&mut self, input: Input) -> Vec<Effect> {
        let mut out = Vec::new();
        if self.phase == Phase::Cancelled {
            return out;
        }
        match input {
            Input::Start => self.start(&mut out),
            Input::Resume => self.resume(&mut out),
            Input::Planned { ticket, result } => {
                if self.phase == Phase::Planning(ticket) {
                    self.on_planned(result, &mut out);
                }
            }
            Input::Replanned { ticket, result } => {
                if let Phase::Replanning { ticket: t, segment } = self.phase
                    && t == ticket
                {
                    self.on_replanned(segment, result, &mut out);
                }
            }
            Input::Restored { ticket, result } => {
                if self.phase == Phase::Restoring(ticket) {
                    match result {
                        Ok(()) => self.start_step(&mut out),
                        Err(e) => {
                            self.fail(format!("could not rebuild the simulation: {e}"), &mut out)
                        }
                    }
                }
            }
            Input::Proposed { ticket, result } => {
                if self.phase == Phase::Proposing(ticket) {
                    self.on_proposed(result, &mut out);
                }
            }
            Input::Rolled { ticket, results } => {
                if self.phase == Phase::Rolling(ticket) {
                    self.on_rolled(results, &mut out);
                }
            }
            Input::Scored { ticket, r_sem } => {
                if self.phase == Phase::Scoring(ticket) {
                    self.on_scored(r_sem, &mut out);
                }
            }
            Input::WorkFailed { ticket, reason } => {
                if self.waiting_on() == Some(ticket) {
                    self.fail(reason, &mut out);
                }
            }
            Input::Command(command) => self.on_command(command, &mut out),
        }
        out
    }

    /// The ticket whose answer the machine is waiting for.
    fn waiting_on(&self) -> Option<Ticket> {
        match self.phase {
            Phase::Planning(t)
            | Phase::Replanning { ticket: t, .. }
            | Phase::Restoring(t)
            | Phase::Proposing(t)
            | Phase::Rolling(t)
            | Phase::Scoring(t) => Some(t),
            _ => None,
        }
    }

    fn ticket(&mut self) -> Ticket {
        let t = self.next_ticket;
        self.next_ticket += 1;
        t
    }

    fn emit(out: &mut Vec<Effect>, event: Event) {
        out.push(Effect::Emit(event));
    }

    fn save(&self, out: &mut Vec<Effect>) {
        out.push(Effect::SaveSession(Box::new(self.session.clone())));
    }

    fn fail(&mut self, message: String, out: &mut Vec<Effect>) {
        self.phase = Phase::Failed;
        Self::emit(out, Event::Failed(message));
        self.save(out);
    }

    fn plan_event(&self) -> Event {
        Event::PlanReady {
            cot: self.session.cot.clone(),
            segments: self.session.segments.clone(),
        }
    }

    /// Tokens of every segment before `segment`.
    fn prefix_len(&self, segment: usize) -> usize {
        self.session.segments[..segment]
            .iter()
            .map(SegmentState::token_count)
            .sum()
    }

    fn current_segment(&self) -> Option<usize> {
        self.session.segments.iter().position(|s| !s.is_complete())
    }
}
