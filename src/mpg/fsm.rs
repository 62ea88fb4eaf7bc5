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

use super::types::{Candidate, Command, Event, SegmentState, SegmentStatus, Session, StepRecord};
use crate::rng::Rng;
use crate::tokens::Token;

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
}

/// The plan a planner returned: its reasoning and its segments.
#[derive(Debug, Clone, PartialEq)]
pub struct Planned {
    pub cot: String,
    pub segments: Vec<SegmentState>,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Input {
    /// Begin a fresh session: plan the prompt.
    Start,
    /// Continue a loaded session where it stopped.
    Resume,
    Planned {
        ticket: Ticket,
        result: Result<Planned, String>,
    },
    /// The re-plan of an edited segment (one or more segments replace it).
    Replanned {
        ticket: Ticket,
        result: Result<Vec<SegmentState>, String>,
    },
    Restored {
        ticket: Ticket,
        result: Result<(), String>,
    },
    Proposed {
        ticket: Ticket,
        result: Result<Proposed, String>,
    },
    /// One result per candidate of the `RollCandidates` it answers.
    Rolled {
        ticket: Ticket,
        results: Vec<Result<RollOutcome, String>>,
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
    top: Vec<usize>,
    best: Option<Choice>,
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

    fn start(&mut self, out: &mut Vec<Effect>) {
        if self.phase != Phase::Idle {
            return;
        }
        let text = self.session.prompt.trim().to_string();
        if text.is_empty() {
            self.fail(
                "the prompt is empty: describe the motion, e.g. \"he walks forward, then jumps\""
                    .into(),
                out,
            );
            return;
        }
        let ticket = self.ticket();
        self.phase = Phase::Planning(ticket);
        out.push(Effect::RequestPlan { ticket, text });
    }

    fn resume(&mut self, out: &mut Vec<Effect>) {
        if self.phase != Phase::Idle {
            return;
        }
        if self.session.segments.is_empty() {
            self.start(out);
            return;
        }
        Self::emit(out, self.plan_event());
        let steps: Vec<Vec<Token>> = self
            .session
            .segments
            .iter()
            .flat_map(|s| s.steps.iter().map(|r| r.tokens.clone()))
            .collect();
        if steps.is_empty() {
            self.start_step(out);
        } else {
            let ticket = self.ticket();
            self.phase = Phase::Restoring(ticket);
            out.push(Effect::Restore { ticket, steps });
        }
    }

    fn on_planned(&mut self, result: Result<Planned, String>, out: &mut Vec<Effect>) {
        match result {
            Err(e) => self.fail(format!("the planner failed: {e}"), out),
            Ok(plan) if plan.segments.is_empty() => self.fail(
                format!("the planner found no action in \"{}\": use verbs of the action set (walk, jump, wave, ...)", self.session.prompt.trim()),
                out,
            ),
            Ok(plan) => {
                self.session.cot = plan.cot;
                self.session.segments = plan.segments;
                Self::emit(out, self.plan_event());
                self.save(out);
                self.start_step(out);
            }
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

    fn start_step(&mut self, out: &mut Vec<Effect>) {
        self.work = None;
        if self.paused {
            self.phase = Phase::Held;
            return;
        }
        let Some(segment) = self.current_segment() else {
            self.phase = Phase::Finished;
            self.session.finished = true;
            self.save(out);
            Self::emit(
                out,
                Event::Finished {
                    summary: self.session.summary(),
                    session: Box::new(self.session.clone()),
                },
            );
            return;
        };
        self.session.finished = false;
        let state = &mut self.session.segments[segment];
        if state.status == SegmentStatus::Pending {
            state.status = SegmentStatus::Running;
        }
        let step = state.steps.len();
        self.work = Some(StepWork {
            segment,
            step,
            attempt: 0,
            draws: 0,
            roll: 0,
            candidates: Vec::new(),
            fell: Vec::new(),
            top: Vec::new(),
            best: None,
            fallback: None,
        });
        Self::emit(out, Event::StepStarted { segment, step });
        self.request_candidates(out);
    }

    fn horizon(&self, segment: usize) -> usize {
        let s = &self.session.segments[segment];
        let left = s.tokens_needed().saturating_sub(s.token_count()).max(1);
        self.session.settings.horizon.max(1).min(left)
    }

    fn request_candidates(&mut self, out: &mut Vec<Effect>) {
        let Some(work) = self.work.as_mut() else {
            return;
        };
        let (segment, step, draws) = (work.segment, work.step, work.draws);
        work.draws += 1;
        let settings = &self.session.settings;
        let state = &self.session.segments[segment];
        // One stream per (segment, revision, step, draw): reproducible on
        // resume, different after a reject or a re-trigger.
        let stream = ((segment as u64) << 40)
            ^ ((state.revision as u64) << 32)
            ^ ((step as u64) << 16)
            ^ draws;
        let request = CandidateRequest {
            segment,
            step,
            prefix: self.session.segments[..segment]
                .iter()
                .flat_map(SegmentState::tokens)
                .collect(),
            segment_tokens: state.tokens(),
            candidates: settings.effective_candidates(),
            horizon: self.horizon(segment),
            temperature: settings.temperature,
            top_p: settings.top_p,
            seed: Rng::fork(settings.seed, stream).next_u64(),
        };
        let ticket = self.ticket();
        self.phase = Phase::Proposing(ticket);
        out.push(Effect::RequestCandidates { ticket, request });
    }

    fn on_proposed(&mut self, result: Result<Proposed, String>, out: &mut Vec<Effect>) {
        let Some(segment) = self.work.as_ref().map(|w| w.segment) else {
            return;
        };
        let proposed = match result {
            Ok(p) => p,
            Err(e) => {
                self.fail(
                    format!("segment {}: the generator failed: {e}", segment + 1),
                    out,
                );
                return;
            }
        };
        for w in proposed.warnings {
            Self::emit(out, Event::Warning(w));
        }
        let horizon = self.horizon(segment);
        let wanted = self.session.settings.effective_candidates();
        let candidates: Vec<Vec<Token>> = proposed
            .candidates
            .into_iter()
            .map(|mut c| {
                c.truncate(horizon);
                c
            })
            .filter(|c| !c.is_empty())
            .take(wanted)
            .collect();
        if candidates.is_empty() {
            self.retrigger_or_fail("the generator proposed no usable candidate".into(), out);
            return;
        }
        let ticket = self.ticket();
        let prefix_len = self.prefix_len(segment) + self.session.segments[segment].token_count();
        if let Some(work) = self.work.as_mut() {
            work.roll = ticket;
            work.candidates = candidates
                .iter()
                .map(|tokens| Candidate {
                    tokens: tokens.clone(),
                    r_phy: 0.0,
                    r_sem: 0.0,
                    r_total: 0.0,
                    in_top_k: false,
                    rejected: None,
                })
                .collect();
        }
        self.phase = Phase::Rolling(ticket);
        out.push(Effect::RollCandidates {
            ticket,
            prefix_len,
            candidates,
        });
    }

    fn on_rolled(&mut self, results: Vec<Result<RollOutcome, String>>, out: &mut Vec<Effect>) {
        let top_k = if self.session.settings.open_loop {
            usize::MAX
        } else {
            self.session.settings.top_k.max(1)
        };
        let Some(work) = self.work.as_mut() else {
            return;
        };
        if results.len() != work.candidates.len() {
            let message = format!(
                "{} rollouts came back for {} candidates",
                results.len(),
                work.candidates.len()
            );
            self.fail(message, out);
            return;
        }
        work.fell = vec![false; results.len()];
        for (i, result) in results.into_iter().enumerate() {
            let c = &mut work.candidates[i];
            match result {
                Ok(o) if o.r_phy.is_finite() => {
                    c.r_phy = o.r_phy.clamp(0.0, 1.0);
                    c.r_total = c.r_phy;
                    work.fell[i] = o.fell;
                }
                Ok(_) => c.rejected = Some("non-finite physical reward".into()),
                Err(reason) => c.rejected = Some(reason),
            }
        }
        let mut eligible: Vec<usize> = (0..work.candidates.len())
            .filter(|&i| work.candidates[i].rejected.is_none())
            .collect();
        eligible.sort_by(|&a, &b| {
            work.candidates[b]
                .r_phy
                .total_cmp(&work.candidates[a].r_phy)
        });
        eligible.truncate(top_k);
        for &i in &eligible {
            work.candidates[i].in_top_k = true;
        }
        let (segment, step, roll) = (work.segment, work.step, work.roll);
        for (index, c) in work.candidates.iter().enumerate() {
            if !c.in_top_k {
                Self::emit(
                    out,
                    Event::CandidateScored {
                        segment,
                        step,
                        index,
                        candidate: c.clone(),
                    },
                );
            }
        }
        if eligible.is_empty() {
            if work.fallback.is_none() {
                work.fallback = Some(Choice {
                    candidate: work.candidates[0].clone(),
                    roll,
                    index: 0,
                    fell: true,
                });
            }
            self.retrigger_or_fail("every rollout was rejected".into(), out);
            return;
        }
        work.top = eligible.clone();
        let ticket = self.ticket();
        self.phase = Phase::Scoring(ticket);
        out.push(Effect::ScoreCandidates {
            ticket,
            roll,
            text: self.session.segments[segment].text.clone(),
            indices: eligible,
        });
    }

    fn on_scored(&mut self, r_sem: Vec<f32>, out: &mut Vec<Effect>) {
        let settings = self.session.settings.clone();
        let Some(work) = self.work.as_mut() else {
            return;
        };
        if r_sem.len() != work.top.len() {
            let message = format!(
                "{} semantic scores came back for {} candidates",
                r_sem.len(),
                work.top.len()
            );
            self.fail(message, out);
            return;
        }
        let (segment, step) = (work.segment, work.step);
        let mut chosen: Option<usize> = None;
        for (&i, &s) in work.top.iter().zip(&r_sem) {
            let c = &mut work.candidates[i];
            c.r_sem = if s.is_finite() {
                s.clamp(-1.0, 1.0)
            } else {
                -1.0
            };
            c.r_total = c.r_phy + settings.beta * c.r_sem;
            let total = c.r_total;
            Self::emit(
                out,
                Event::CandidateScored {
                    segment,
                    step,
                    index: i,
                    candidate: c.clone(),
                },
            );
            if chosen.is_none_or(|j| total > work.candidates[j].r_total) {
                chosen = Some(i);
            }
        }
        let Some(index) = chosen else {
            return;
        };
        let choice = Choice {
            candidate: work.candidates[index].clone(),
            roll: work.roll,
            index,
            fell: work.fell[index],
        };
        let below = !settings.open_loop && choice.candidate.r_sem < settings.epsilon;
        if work
            .best
            .as_ref()
            .is_none_or(|b| choice.candidate.r_total > b.candidate.r_total)
        {
            work.best = Some(choice.clone());
        }
        if below {
            let reason = format!(
                "R_sem {:.3} is below epsilon {:.3}",
                choice.candidate.r_sem, settings.epsilon
            );
            self.retrigger_or_fail(reason, out);
        } else {
            self.commit(choice, false, out);
        }
    }

    /// Re-trigger the step, or once the re-triggers are spent keep the best
    /// choice seen (flagging the segment), or fail when there is none.
    fn retrigger_or_fail(&mut self, reason: String, out: &mut Vec<Effect>) {
        let limit = self.session.settings.max_retriggers;
        let Some(work) = self.work.as_mut() else {
            return;
        };
        if work.attempt < limit {
            work.attempt += 1;
            Self::emit(
                out,
                Event::Retriggered {
                    segment: work.segment,
                    step: work.step,
                    attempt: work.attempt,
                    reason,
                },
            );
            self.request_candidates(out);
        } else if let Some(best) = work.best.clone() {
            let flag = format!(
                "segment {} step {}: kept the best of {} attempts ({reason})",
                work.segment + 1,
                work.step + 1,
                work.attempt + 1
            );
            Self::emit(out, Event::Warning(flag));
            self.commit(best, true, out);
        } else if let Some(fallback) = work.fallback.clone() {
            let flag = format!(
                "segment {} step {}: the simulator rejected every candidate of {} attempts ({}); kept one unsimulated and stood the body in its end pose",
                work.segment + 1,
                work.step + 1,
                work.attempt + 1,
                fallback.candidate.rejected.as_deref().unwrap_or("rejected")
            );
            Self::emit(out, Event::Warning(flag));
            self.commit(fallback, true, out);
        } else {
            let message = format!(
                "segment {} step {}: {reason} after {} attempts",
                work.segment + 1,
                work.step + 1,
                work.attempt + 1
            );
            self.fail(message, out);
        }
    }

    fn commit(&mut self, choice: Choice, flagged: bool, out: &mut Vec<Effect>) {
        let Some(work) = self.work.take() else {
            return;
        };
        let state = &mut self.session.segments[work.segment];
        state.steps.push(StepRecord {
            tokens: choice.candidate.tokens.clone(),
            r_phy: choice.candidate.r_phy,
            r_sem: choice.candidate.r_sem,
            fell: choice.fell,
            retriggers: work.attempt,
        });
        state.flagged |= flagged;
        out.push(Effect::Commit {
            roll: choice.roll,
            index: choice.index,
        });
        Self::emit(
            out,
            Event::StepSelected {
                segment: work.segment,
                step: work.step,
                chosen: choice.index,
                tokens: choice.candidate.tokens,
            },
        );
        if state.is_complete() {
            if state.status != SegmentStatus::Accepted {
                state.status = SegmentStatus::Done;
            }
            let flagged = state.flagged;
            Self::emit(
                out,
                Event::SegmentDone {
                    segment: work.segment,
                    flagged,
                },
            );
        }
        self.save(out);
        self.start_step(out);
    }

    fn on_command(&mut self, command: Command, out: &mut Vec<Effect>) {
        let count = self.session.segments.len();
        let segment_of = |c: &Command| match c {
            Command::Accept(s)
            | Command::Reject(s)
            | Command::Retrigger(s)
            | Command::Edit(s, _) => Some(*s),
            _ => None,
        };
        if let Some(s) = segment_of(&command)
            && s >= count
        {
            let message = if count == 0 {
                format!("no segment {}: the plan is not ready yet", s + 1)
            } else {
                format!("no segment {}: the plan has {count}", s + 1)
            };
            Self::emit(out, Event::Warning(message));
            return;
        }
        match command {
            Command::Accept(s) => {
                let state = &mut self.session.segments[s];
                match state.status {
                    SegmentStatus::Done => {
                        state.status = SegmentStatus::Accepted;
                        self.save(out);
                    }
                    SegmentStatus::Accepted => {}
                    _ => Self::emit(
                        out,
                        Event::Warning(format!(
                            "segment {} is not done yet: accept it once it is generated",
                            s + 1
                        )),
                    ),
                }
            }
            Command::Reject(s) => {
                if self.session.segments[s].token_count() == 0 && self.current_segment() != Some(s)
                {
                    Self::emit(
                        out,
                        Event::Warning(format!("segment {} has nothing to reject yet", s + 1)),
                    );
                } else if self.may_regenerate(s, out) {
                    self.session.segments[s].revision += 1;
                    self.regenerate_from(s, out);
                }
            }
            Command::Retrigger(s) => self.user_retrigger(s, out),
            Command::Edit(s, text) => {
                let text = text.trim().to_string();
                if text.is_empty() {
                    Self::emit(
                        out,
                        Event::Warning(format!(
                            "segment {}: an empty text was ignored; reject the segment to regenerate it",
                            s + 1
                        )),
                    );
                } else if self.may_regenerate(s, out) {
                    self.work = None;
                    let ticket = self.ticket();
                    self.phase = Phase::Replanning { ticket, segment: s };
                    self.edit_text = text.clone();
                    out.push(Effect::RequestSegmentPlan { ticket, text });
                }
            }
            Command::Pause => {
                if !self.paused {
                    self.paused = true;
                    Self::emit(out, Event::Paused);
                }
            }
            Command::Resume => {
                if self.paused {
                    self.paused = false;
                    Self::emit(out, Event::Resumed);
                    if self.phase == Phase::Held {
                        self.start_step(out);
                    }
                }
            }
            Command::Cancel => {
                self.phase = Phase::Cancelled;
                self.work = None;
                Self::emit(out, Event::Cancelled);
                self.save(out);
                out.push(Effect::Stop);
            }
            Command::SetParam(name, value) => match self.session.settings.set(&name, value) {
                Ok(()) => self.save(out),
                Err(e) => Self::emit(out, Event::Warning(e.to_string())),
            },
        }
    }

    /// Whether segment `s` and everything after it may be regenerated: none
    /// of them is frozen, and no plan or restore is in flight.
    fn may_regenerate(&self, s: usize, out: &mut Vec<Effect>) -> bool {
        if matches!(
            self.phase,
            Phase::Idle | Phase::Planning(_) | Phase::Restoring(_)
        ) {
            Self::emit(out, Event::Warning("the plan is not ready yet".into()));
            return false;
        }
        let frozen = self.session.segments[s..]
            .iter()
            .position(|x| x.status == SegmentStatus::Accepted);
        if let Some(k) = frozen {
            Self::emit(
                out,
                Event::Warning(format!(
                    "segment {} is accepted: regenerating segment {} would change what leads into it",
                    s + k + 1,
                    s + 1
                )),
            );
            return false;
        }
        true
    }

    /// Drop the tokens of `s` and after, and generate again from there.
    fn regenerate_from(&mut self, s: usize, out: &mut Vec<Effect>) {
        self.work = None;
        for state in &mut self.session.segments[s..] {
            state.steps.clear();
            state.status = SegmentStatus::Pending;
            state.flagged = false;
        }
        out.push(Effect::Truncate {
            tokens: self.prefix_len(s),
        });
        Self::emit(out, self.plan_event());
        self.save(out);
        self.start_step(out);
    }

    fn on_replanned(
        &mut self,
        s: usize,
        result: Result<Vec<SegmentState>, String>,
        out: &mut Vec<Effect>,
    ) {
        let revision = self.session.segments[s].revision + 1;
        let text = std::mem::take(&mut self.edit_text);
        match result {
            Ok(replacement) if !replacement.is_empty() => {
                let replacement = replacement.into_iter().map(|mut r| {
                    r.revision = revision;
                    r
                });
                self.session.segments.splice(s..=s, replacement);
            }
            other => {
                let why = match other {
                    Err(e) => e,
                    Ok(_) => "no action recognised".into(),
                };
                Self::emit(
                    out,
                    Event::Warning(format!(
                        "segment {}: could not re-plan \"{text}\" ({why}); keeping its action",
                        s + 1
                    )),
                );
                let state = &mut self.session.segments[s];
                state.text = text;
                state.revision = revision;
            }
        }
        self.regenerate_from(s, out);
    }

    fn user_retrigger(&mut self, s: usize, out: &mut Vec<Effect>) {
        let in_flight = matches!(
            self.phase,
            Phase::Proposing(_) | Phase::Rolling(_) | Phase::Scoring(_)
        );
        let failed_here = self.phase == Phase::Failed && self.current_segment() == Some(s);
        match self.work.as_ref() {
            Some(work) if work.segment == s && in_flight => {
                Self::emit(
                    out,
                    Event::Retriggered {
                        segment: s,
                        step: work.step,
                        attempt: work.attempt,
                        reason: "asked for".into(),
                    },
                );
                self.request_candidates(out);
            }
            _ if failed_here => self.start_step(out),
            _ => Self::emit(
                out,
                Event::Warning(format!(
                    "segment {} has no step in flight: reject it to regenerate it",
                    s + 1
                )),
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mpg::MpgSettings;
    use crate::mpg::types::Backends;

    type Propose = Box<dyn FnMut(&CandidateRequest) -> Vec<Vec<Token>>>;
    type Roll = Box<dyn Fn(&[Token]) -> Result<RollOutcome, String>>;
    type Sem = Box<dyn FnMut(&[Token]) -> f32>;
    use std::collections::{HashMap, VecDeque};

    fn session(prompt: &str, settings: MpgSettings) -> Session {
        Session {
            id: "test".into(),
            created: 0,
            updated: 0,
            prompt: prompt.into(),
            cot: String::new(),
            segments: Vec::new(),
            settings,
            backends: Backends::default(),
            finished: false,
        }
    }

    fn seg(text: &str, frames: usize) -> SegmentState {
        SegmentState::planned(text, &text.replace(' ', "_"), frames, None)
    }

    /// A scripted world: answers every effect at once, records what it saw.
    struct World {
        plan: Vec<SegmentState>,
        replan: Vec<SegmentState>,
        /// Candidates for a request.
        propose: Propose,
        roll: Roll,
        sem: Sem,
        rolls: HashMap<Ticket, Vec<Vec<Token>>>,
        /// Tokens committed, as the driver's snapshot chain sees them.
        chain: Vec<Token>,
        requests: Vec<CandidateRequest>,
        roll_prefixes: Vec<usize>,
        effects: Vec<Effect>,
        /// Stop answering candidate requests (to hold a step in flight).
        hold_proposals: bool,
        held: Vec<Input>,
    }

    impl World {
        fn new(plan: Vec<SegmentState>) -> World {
            World {
                plan,
                replan: Vec::new(),
                propose: Box::new(|r| {
                    (0..r.candidates as u16)
                        .map(|i| vec![i; r.horizon])
                        .collect()
                }),
                // Higher tokens are physically better.
                roll: Box::new(|t| {
                    Ok(RollOutcome {
                        r_phy: t[0] as f32 / 10.0,
                        fell: false,
                    })
                }),
                sem: Box::new(|_| 0.5),
                rolls: HashMap::new(),
                chain: Vec::new(),
                requests: Vec::new(),
                roll_prefixes: Vec::new(),
                effects: Vec::new(),
                hold_proposals: false,
                held: Vec::new(),
            }
        }

        fn answer(&mut self, effect: &Effect) -> Option<Input> {
            match effect {
                Effect::RequestPlan { ticket, .. } => Some(Input::Planned {
                    ticket: *ticket,
                    result: Ok(Planned {
                        cot: "because".into(),
                        segments: self.plan.clone(),
                    }),
                }),
                Effect::RequestSegmentPlan { ticket, .. } => Some(Input::Replanned {
                    ticket: *ticket,
                    result: Ok(self.replan.clone()),
                }),
                Effect::Restore { ticket, steps } => {
                    self.chain = steps.concat();
                    Some(Input::Restored {
                        ticket: *ticket,
                        result: Ok(()),
                    })
                }
                Effect::RequestCandidates { ticket, request } => {
                    self.requests.push(request.clone());
                    let input = Input::Proposed {
                        ticket: *ticket,
                        result: Ok(Proposed {
                            candidates: (self.propose)(request),
                            warnings: Vec::new(),
                        }),
                    };
                    if self.hold_proposals {
                        self.held.push(input);
                        None
                    } else {
                        Some(input)
                    }
                }
                Effect::RollCandidates {
                    ticket,
                    prefix_len,
                    candidates,
                } => {
                    assert_eq!(
                        *prefix_len,
                        self.chain.len(),
                        "rolled from a stale snapshot"
                    );
                    self.roll_prefixes.push(*prefix_len);
                    self.rolls.insert(*ticket, candidates.clone());
                    Some(Input::Rolled {
                        ticket: *ticket,
                        results: candidates.iter().map(|c| (self.roll)(c)).collect(),
                    })
                }
                Effect::ScoreCandidates {
                    ticket,
                    roll,
                    indices,
                    ..
                } => {
                    let c = self.rolls[roll].clone();
                    Some(Input::Scored {
                        ticket: *ticket,
                        r_sem: indices.iter().map(|&i| (self.sem)(&c[i])).collect(),
                    })
                }
                Effect::Commit { roll, index } => {
                    let c = self.rolls[roll][*index].clone();
                    self.chain.extend(c);
                    None
                }
                Effect::Truncate { tokens } => {
                    self.chain.truncate(*tokens);
                    None
                }
                Effect::Emit(_) | Effect::SaveSession(_) | Effect::Stop => None,
            }
        }

        /// Feed `input` and everything it leads to.
        fn run(&mut self, machine: &mut Machine, input: Input) {
            let mut queue = VecDeque::from([input]);
            while let Some(input) = queue.pop_front() {
                for effect in machine.step(input) {
                    if let Some(next) = self.answer(&effect) {
                        queue.push_back(next);
                    }
                    self.effects.push(effect);
                }
            }
        }

        fn events(&self) -> Vec<&Event> {
            self.effects
                .iter()
                .filter_map(|e| match e {
                    Effect::Emit(ev) => Some(ev),
                    _ => None,
                })
                .collect()
        }

        fn count(&self, f: impl Fn(&Event) -> bool) -> usize {
            self.events().into_iter().filter(|e| f(e)).count()
        }
    }

    #[test]
    fn segments_get_their_planned_length_and_every_step_is_saved() {
        let mut m = Machine::new(session("walk then jump", MpgSettings::default()));
        // 40 frames = 5 tokens = a step of 4 and a step of 1; 16 frames = 2.
        let mut w = World::new(vec![seg("he walks", 40), seg("he jumps", 16)]);
        w.run(&mut m, Input::Start);
        let s = m.session();
        assert!(m.is_finished());
        assert_eq!(s.segments[0].token_count(), 5);
        assert_eq!(s.segments[1].token_count(), 2);
        assert_eq!(
            s.segments.iter().map(|x| x.steps.len()).collect::<Vec<_>>(),
            vec![2, 1]
        );
        assert_eq!(w.chain, s.tokens());
        // The transition into segment 2 rolls from the end of segment 1.
        assert_eq!(w.roll_prefixes, vec![0, 4, 5]);
        let horizons: Vec<usize> = w.requests.iter().map(|r| r.horizon).collect();
        assert_eq!(horizons, vec![4, 1, 2]);
        assert_eq!(w.requests[2].prefix.len(), 5);
        assert!(w.requests[1].segment_tokens.len() == 4 && w.requests[1].prefix.is_empty());
        let saves = w
            .effects
            .iter()
            .filter(|e| matches!(e, Effect::SaveSession(_)))
            .count();
        // After the plan, after each of 3 steps, and at the end.
        assert_eq!(saves, 5);
        assert_eq!(w.count(|e| matches!(e, Event::SegmentDone { .. })), 2);
        let summary = s.summary();
        assert!(summary.success);
        assert_eq!(summary.tokens, 7);
    }

    #[test]
    fn selection_is_the_argmax_of_r_phy_plus_beta_r_sem_within_the_top_k() {
        let mut m = Machine::new(session("wave", MpgSettings::default()));
        let mut w = World::new(vec![seg("he waves", 32)]);
        // r_phy rises with the token; R_sem is best on token 0 (outside the
        // top 3) and second best on token 7 (inside it).
        w.sem = Box::new(|t| match t[0] {
            0 => 1.0,
            7 => 0.9,
            _ => 0.3,
        });
        w.run(&mut m, Input::Start);
        let chosen: Vec<(usize, Vec<Token>)> = w
            .events()
            .into_iter()
            .filter_map(|e| match e {
                Event::StepSelected { chosen, tokens, .. } => Some((*chosen, tokens.clone())),
                _ => None,
            })
            .collect();
        assert_eq!(chosen, vec![(7, vec![7; 4])]);
        let scored: Vec<&Candidate> = w
            .events()
            .into_iter()
            .filter_map(|e| match e {
                Event::CandidateScored { candidate, .. } => Some(candidate),
                _ => None,
            })
            .collect();
        assert_eq!(scored.len(), 10);
        let top: Vec<Token> = scored
            .iter()
            .filter(|c| c.in_top_k)
            .map(|c| c.tokens[0])
            .collect();
        assert_eq!(top, vec![9, 8, 7]);
        let seven = scored.iter().find(|c| c.tokens[0] == 7).unwrap();
        assert!((seven.r_total - (0.7 + 0.9)).abs() < 1e-6);
    }

    #[test]
    fn low_r_sem_retriggers_and_gives_up_after_three_keeping_the_best_flagged() {
        let mut m = Machine::new(session(
            "kick",
            MpgSettings {
                epsilon: 0.4,
                ..MpgSettings::default()
            },
        ));
        let mut w = World::new(vec![seg("he kicks", 32)]);
        let mut calls = 0;
        // Every attempt is below epsilon; the second attempt is the best.
        w.sem = Box::new(move |_| {
            calls += 1;
            if (4..=6).contains(&calls) { 0.1 } else { -0.5 }
        });
        w.run(&mut m, Input::Start);
        assert_eq!(w.count(|e| matches!(e, Event::Retriggered { .. })), 3);
        assert_eq!(w.requests.len(), 4);
        let seeds: std::collections::HashSet<u64> = w.requests.iter().map(|r| r.seed).collect();
        assert_eq!(seeds.len(), 4, "each attempt samples afresh");
        let s = &m.session().segments[0];
        assert!(s.flagged);
        assert_eq!(s.steps[0].retriggers, 3);
        assert!((s.steps[0].r_sem - 0.1).abs() < 1e-6);
        // The committed rollout is the best attempt's, not the last one's.
        assert_eq!(w.chain, s.tokens());
        assert!(m.is_finished());
    }

    #[test]
    fn a_retrigger_that_succeeds_is_not_flagged() {
        let mut m = Machine::new(session(
            "kick",
            MpgSettings {
                epsilon: 0.4,
                ..MpgSettings::default()
            },
        ));
        let mut w = World::new(vec![seg("he kicks", 32)]);
        let mut calls = 0;
        w.sem = Box::new(move |_| {
            calls += 1;
            if calls > 3 { 0.8 } else { 0.0 }
        });
        w.run(&mut m, Input::Start);
        assert_eq!(w.count(|e| matches!(e, Event::Retriggered { .. })), 1);
        assert!(!m.session().segments[0].flagged);
    }

    #[test]
    fn open_loop_takes_one_candidate_and_never_retriggers() {
        let settings = MpgSettings::default().open_loop();
        let mut m = Machine::new(session("kick", settings));
        let mut w = World::new(vec![seg("he kicks", 64)]);
        w.sem = Box::new(|_| -1.0);
        w.run(&mut m, Input::Start);
        assert!(w.requests.iter().all(|r| r.candidates == 1));
        assert_eq!(w.count(|e| matches!(e, Event::Retriggered { .. })), 0);
        assert!(!m.session().segments[0].flagged);
        assert_eq!(m.session().segments[0].token_count(), 8);
    }

    #[test]
    fn rejected_rollouts_are_never_chosen_and_all_rejected_fails_after_retries() {
        let mut m = Machine::new(session("run", MpgSettings::default()));
        let mut w = World::new(vec![seg("he runs", 32)]);
        w.roll = Box::new(|t| {
            if t[0] >= 8 {
                Err("simulation went non-finite".into())
            } else {
                Ok(RollOutcome {
                    r_phy: t[0] as f32 / 10.0,
                    fell: t[0] == 7,
                })
            }
        });
        w.run(&mut m, Input::Start);
        let s = &m.session().segments[0];
        assert_eq!(s.tokens(), vec![7; 4]);
        assert!(s.steps[0].fell);
        assert!(!m.session().summary().success);

        let mut m = Machine::new(session("run", MpgSettings::default()));
        let mut w = World::new(vec![seg("he runs", 32)]);
        w.roll = Box::new(|_| Err("exploded".into()));
        w.run(&mut m, Input::Start);
        // With nothing simulated in any attempt, one candidate is kept
        // unsimulated, counted as a fall and flagged: the motion goes on.
        assert_eq!(w.requests.len(), 4);
        assert!(m.is_finished());
        let s = &m.session().segments[0];
        assert!(s.flagged && s.steps[0].fell && s.steps[0].r_phy == 0.0);
        assert_eq!(w.chain, m.session().tokens());
        let warned = |e: &Event| matches!(e, Event::Warning(m) if m.contains("exploded"));
        assert_eq!(w.count(warned), 1);
    }

    #[test]
    fn candidates_are_cut_to_the_horizon_and_empty_ones_dropped() {
        let mut m = Machine::new(session("walk", MpgSettings::default()));
        let mut w = World::new(vec![seg("he walks", 16)]);
        w.propose = Box::new(|_| vec![vec![], vec![3, 3, 3, 3, 3, 3], vec![2]]);
        w.run(&mut m, Input::Start);
        assert_eq!(m.session().segments[0].tokens(), vec![3, 3]);
    }

    #[test]
    fn empty_prompt_and_empty_plan_fail_with_a_message() {
        let mut m = Machine::new(session("   ", MpgSettings::default()));
        let out = m.step(Input::Start);
        assert!(
            out.iter()
                .any(|e| matches!(e, Effect::Emit(Event::Failed(s)) if s.contains("empty")))
        );
        let mut m = Machine::new(session("hmm", MpgSettings::default()));
        let mut w = World::new(vec![]);
        w.run(&mut m, Input::Start);
        assert!(matches!(w.events().last(), Some(Event::Failed(_))));
        let mut m = Machine::new(session("walk", MpgSettings::default()));
        let t = match m.step(Input::Start).as_slice() {
            [Effect::RequestPlan { ticket, .. }] => *ticket,
            other => panic!("{other:?}"),
        };
        let out = m.step(Input::Planned {
            ticket: t,
            result: Err("connection refused".into()),
        });
        assert!(out.iter().any(
            |e| matches!(e, Effect::Emit(Event::Failed(s)) if s.contains("connection refused"))
        ));
    }

    #[test]
    fn a_stale_answer_after_a_retrigger_or_cancel_is_dropped() {
        let mut m = Machine::new(session("walk", MpgSettings::default()));
        let mut w = World::new(vec![seg("he walks", 32)]);
        w.hold_proposals = true;
        w.run(&mut m, Input::Start);
        assert_eq!(w.held.len(), 1);
        w.run(&mut m, Input::Command(Command::Retrigger(0)));
        assert_eq!(w.held.len(), 2);
        let stale = w.held.remove(0);
        assert!(
            m.step(stale).is_empty(),
            "the old request's answer is ignored"
        );
        w.hold_proposals = false;
        let fresh = w.held.remove(0);
        w.run(&mut m, Input::Command(Command::Cancel));
        assert!(
            m.step(fresh).is_empty(),
            "nothing is applied after a cancel"
        );
        assert!(m.is_settled());
        assert!(w.effects.iter().any(|e| matches!(e, Effect::Stop)));
        assert_eq!(m.session().segments[0].token_count(), 0);
    }

    #[test]
    fn reject_drops_the_segment_and_after_and_regenerates_with_a_new_seed() {
        let mut m = Machine::new(session("walk jump", MpgSettings::default()));
        let mut w = World::new(vec![seg("he walks", 32), seg("he jumps", 32)]);
        w.run(&mut m, Input::Start);
        let first_seed = w.requests[0].seed;
        let n = w.requests.len();
        w.run(&mut m, Input::Command(Command::Reject(0)));
        assert!(
            w.effects
                .iter()
                .any(|e| matches!(e, Effect::Truncate { tokens: 0 }))
        );
        assert!(m.is_finished());
        assert_eq!(w.requests.len(), n + 2);
        assert_ne!(w.requests[n].seed, first_seed);
        assert_eq!(m.session().segments[0].revision, 1);
        assert_eq!(w.chain, m.session().tokens());
        // Rejecting the second only truncates to the end of the first.
        w.run(&mut m, Input::Command(Command::Reject(1)));
        assert!(
            w.effects
                .iter()
                .any(|e| matches!(e, Effect::Truncate { tokens: 4 }))
        );
        assert_eq!(w.chain, m.session().tokens());
    }

    #[test]
    fn accepted_segments_are_frozen() {
        let mut m = Machine::new(session("walk jump", MpgSettings::default()));
        let mut w = World::new(vec![seg("he walks", 32), seg("he jumps", 32)]);
        w.run(&mut m, Input::Start);
        w.run(&mut m, Input::Command(Command::Accept(1)));
        assert_eq!(m.session().segments[1].status, SegmentStatus::Accepted);
        let before = m.session().tokens();
        w.run(&mut m, Input::Command(Command::Reject(0)));
        w.run(&mut m, Input::Command(Command::Edit(1, "he sits".into())));
        assert_eq!(m.session().tokens(), before);
        assert_eq!(
            w.count(|e| matches!(e, Event::Warning(s) if s.contains("accepted"))),
            2
        );
        w.run(&mut m, Input::Command(Command::Accept(7)));
        assert_eq!(
            w.count(|e| matches!(e, Event::Warning(s) if s.contains("no segment 8"))),
            1
        );
    }

    #[test]
    fn edit_replans_the_segment_and_regenerates_from_it() {
        let mut m = Machine::new(session("walk jump", MpgSettings::default()));
        let mut w = World::new(vec![seg("he walks", 32), seg("he jumps", 32)]);
        w.run(&mut m, Input::Start);
        w.replan = vec![seg("he sits", 16), seg("he stands", 16)];
        w.run(
            &mut m,
            Input::Command(Command::Edit(1, "he sits and stands".into())),
        );
        let s = m.session();
        let texts: Vec<&str> = s.segments.iter().map(|x| x.text.as_str()).collect();
        assert_eq!(texts, vec!["he walks", "he sits", "he stands"]);
        assert!(m.is_finished());
        assert_eq!(s.segments[0].revision, 0);
        assert_eq!(s.segments[1].token_count(), 2);
        assert_eq!(w.chain, s.tokens());
        // A failed re-plan keeps the action and takes the text.
        w.replan = vec![];
        w.run(
            &mut m,
            Input::Command(Command::Edit(0, "he strolls".into())),
        );
        assert_eq!(m.session().segments[0].text, "he strolls");
        assert_eq!(m.session().segments[0].action, "he_walks");
    }

    #[test]
    fn pause_holds_at_the_next_step_boundary_and_resume_continues() {
        let mut m = Machine::new(session("walk", MpgSettings::default()));
        let mut w = World::new(vec![seg("he walks", 64)]);
        w.hold_proposals = true;
        w.run(&mut m, Input::Start);
        w.run(&mut m, Input::Command(Command::Pause));
        w.hold_proposals = false;
        let answer = w.held.remove(0);
        w.run(&mut m, answer);
        // The step in flight finished; the next one did not start.
        assert_eq!(m.session().segments[0].steps.len(), 1);
        assert_eq!(w.requests.len(), 1);
        assert!(!m.is_finished());
        w.run(&mut m, Input::Command(Command::Resume));
        assert!(m.is_finished());
        assert_eq!(m.session().segments[0].steps.len(), 2);
    }

    #[test]
    fn resume_rebuilds_the_snapshots_and_continues_where_it_stopped() {
        let mut m = Machine::new(session("walk jump", MpgSettings::default()));
        let mut w = World::new(vec![seg("he walks", 64), seg("he jumps", 32)]);
        w.hold_proposals = true;
        w.run(&mut m, Input::Start);
        w.hold_proposals = false;
        let answer = w.held.remove(0);
        w.hold_proposals = true;
        w.run(&mut m, answer);
        // Saved after one step, then the process "died".
        let saved = m.session().clone();
        assert_eq!(saved.segments[0].steps.len(), 1);
        let mut resumed = Machine::new(saved.clone());
        let mut w2 = World::new(vec![]);
        w2.run(&mut resumed, Input::Resume);
        assert!(
            w2.effects
                .iter()
                .any(|e| matches!(e, Effect::Restore { steps, .. } if steps.len() == 1))
        );
        assert!(resumed.is_finished());
        assert_eq!(
            resumed.session().segments[0].steps[0],
            saved.segments[0].steps[0]
        );
        assert_eq!(resumed.session().tokens().len(), 12);
        // The resumed request is the one the original would have made next.
        assert_eq!(w2.requests[0].seed, w.requests[1].seed);
    }

    #[test]
    fn failed_work_fails_the_run_only_when_it_is_the_awaited_ticket() {
        let mut m = Machine::new(session("walk", MpgSettings::default()));
        let t = match m.step(Input::Start).as_slice() {
            [Effect::RequestPlan { ticket, .. }] => *ticket,
            other => panic!("{other:?}"),
        };
        let stale = Input::WorkFailed {
            ticket: t + 7,
            reason: "boom".into(),
        };
        assert!(m.step(stale).is_empty());
        let out = m.step(Input::WorkFailed {
            ticket: t,
            reason: "boom".into(),
        });
        assert!(
            out.iter()
                .any(|e| matches!(e, Effect::Emit(Event::Failed(s)) if s == "boom"))
        );
        assert!(m.is_settled());
    }

    #[test]
    fn set_param_applies_from_the_next_step_and_rejects_bad_values() {
        let mut m = Machine::new(session("walk", MpgSettings::default()));
        let mut w = World::new(vec![seg("he walks", 64)]);
        w.hold_proposals = true;
        w.run(&mut m, Input::Start);
        w.run(
            &mut m,
            Input::Command(Command::SetParam("candidates".into(), 5.0)),
        );
        w.run(
            &mut m,
            Input::Command(Command::SetParam("candidates".into(), -1.0)),
        );
        assert_eq!(w.count(|e| matches!(e, Event::Warning(_))), 1);
        w.hold_proposals = false;
        let answer = w.held.remove(0);
        w.run(&mut m, answer);
        assert_eq!(
            w.requests.iter().map(|r| r.candidates).collect::<Vec<_>>(),
            vec![10, 5]
        );
    }
}
