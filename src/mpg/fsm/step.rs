//! A step's work: propose, roll, score, select, and commit the choice.

use super::select::{Rule, Selection, clamp_r_phy, clamp_r_sem, select, top_k};
use super::{
    CandidateRequest, Choice, Effect, Machine, Phase, Planned, Proposed, RollOutcome, StepWork,
    WorkError,
};
use crate::llm::{Prop, PropKind};
use crate::mpg::types::{Candidate, Event, SegmentState, SegmentStatus, StepRecord};
use crate::rng::Rng;
use crate::tokens::Token;

/// The first draw of a step chosen again after a back-off: far above any
/// count of re-triggers, so its seeds are new.
const REDO_DRAWS: u64 = 1 << 15;

impl Machine {
    pub(super) fn start(&mut self, out: &mut Vec<Effect>) {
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

    pub(super) fn resume(&mut self, out: &mut Vec<Effect>) {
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

    pub(super) fn on_planned(&mut self, result: Result<Planned, WorkError>, out: &mut Vec<Effect>) {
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

    pub(super) fn start_step(&mut self, out: &mut Vec<Effect>) {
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
        let excluded = self.redo.take();
        self.work = Some(StepWork {
            segment,
            step,
            attempt: 0,
            // A step chosen again after a back-off draws other streams than
            // the first time it was generated.
            draws: if excluded.is_some() { REDO_DRAWS } else { 0 },
            roll: 0,
            candidates: Vec::new(),
            fell: Vec::new(),
            props: Vec::new(),
            top: Vec::new(),
            best: None,
            excluded,
            fallback: None,
        });
        Self::emit(out, Event::StepStarted { segment, step });
        self.request_candidates(out);
    }

    pub(super) fn horizon(&self, segment: usize) -> usize {
        let s = &self.session.segments[segment];
        let left = s.tokens_needed().saturating_sub(s.token_count()).max(1);
        self.session.settings.horizon.max(1).min(left)
    }

    pub(super) fn request_candidates(&mut self, out: &mut Vec<Effect>) {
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

    pub(super) fn on_proposed(
        &mut self,
        result: Result<Proposed, WorkError>,
        out: &mut Vec<Effect>,
    ) {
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
        let excluded = self.work.as_ref().and_then(|w| w.excluded.as_ref());
        let candidates: Vec<Vec<Token>> = proposed
            .candidates
            .into_iter()
            .map(|mut c| {
                c.truncate(horizon);
                c
            })
            .filter(|c| !c.is_empty() && excluded != Some(c))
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
                    fell: false,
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

    /// The rule's knobs from the session's settings.
    fn rule(&self) -> Rule {
        let settings = &self.session.settings;
        Rule {
            top_k: if settings.open_loop {
                usize::MAX
            } else {
                settings.top_k
            },
            beta: settings.beta,
            epsilon: (!settings.open_loop).then_some(settings.epsilon),
        }
    }

    pub(super) fn on_rolled(
        &mut self,
        results: Vec<Result<RollOutcome, WorkError>>,
        out: &mut Vec<Effect>,
    ) {
        let rule = self.rule();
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
        work.props = vec![None; results.len()];
        for (i, result) in results.into_iter().enumerate() {
            let c = &mut work.candidates[i];
            match result.map(|o| (clamp_r_phy(o.r_phy), o.fell, o.prop)) {
                Ok((Some(r_phy), fell, prop)) => {
                    c.r_phy = r_phy;
                    c.r_total = r_phy;
                    c.fell = fell;
                    work.fell[i] = fell;
                    work.props[i] = prop;
                }
                Ok((None, _, _)) => c.rejected = Some("non-finite physical reward".into()),
                Err(reason) => c.rejected = Some(reason.to_string()),
            }
        }
        let top = top_k(&work.candidates, rule.top_k);
        for &i in &top {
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
        if top.is_empty() {
            if work.fallback.is_none() {
                work.fallback = Some(Choice {
                    candidate: work.candidates[0].clone(),
                    roll,
                    index: 0,
                    fell: true,
                    prop: None,
                });
            }
            self.retrigger_or_fail("every rollout was rejected".into(), out);
            return;
        }
        work.top = top.clone();
        let ticket = self.ticket();
        self.phase = Phase::Scoring(ticket);
        out.push(Effect::ScoreCandidates {
            ticket,
            roll,
            text: self.session.segments[segment].text.clone(),
            indices: top,
        });
    }

    pub(super) fn on_scored(&mut self, r_sem: Vec<f32>, out: &mut Vec<Effect>) {
        let rule = self.rule();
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
        for (&i, &s) in work.top.iter().zip(&r_sem) {
            let c = &mut work.candidates[i];
            c.r_sem = clamp_r_sem(s);
            c.r_total = c.r_phy + rule.beta * c.r_sem;
            Self::emit(
                out,
                Event::CandidateScored {
                    segment,
                    step,
                    index: i,
                    candidate: c.clone(),
                },
            );
        }
        let Selection::Chosen {
            index,
            below_epsilon,
            ..
        } = select(&rule, &work.candidates)
        else {
            return;
        };
        let choice = Choice {
            candidate: work.candidates[index].clone(),
            roll: work.roll,
            index,
            fell: work.fell[index],
            prop: work.props[index],
        };
        // Across attempts an upright choice beats one that fell, then R_total decides.
        if work.best.as_ref().is_none_or(|b| {
            (!choice.fell, choice.candidate.r_total) > (!b.fell, b.candidate.r_total)
        }) {
            work.best = Some(choice.clone());
        }
        if choice.fell || below_epsilon {
            let reason = shortfall(&choice, self.session.settings.epsilon);
            self.retrigger_or_fail(reason, out);
        } else {
            self.commit(choice, false, out);
        }
    }

    /// Re-trigger the step; once the re-triggers are spent, back off to the
    /// step before when every attempt fell, or else keep the best choice seen
    /// (flagging the segment), or fail when there is none.
    pub(super) fn retrigger_or_fail(&mut self, reason: String, out: &mut Vec<Effect>) {
        let settings = &self.session.settings;
        // The open loop is the ablation without the loop's feedback: what it
        // proposed first is kept, fallen or not.
        let open_loop = settings.open_loop;
        let epsilon = settings.epsilon;
        let limit = if open_loop {
            0
        } else {
            settings.max_retriggers
        };
        let every_attempt_fell = !open_loop
            && self
                .work
                .as_ref()
                .is_some_and(|w| w.attempt >= limit && w.best.as_ref().is_some_and(|b| b.fell));
        if every_attempt_fell && self.back_off(out) {
            return;
        }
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
            // What the kept choice falls short in, not what the last attempt did.
            let flag = format!(
                "segment {} step {}: kept the best of {} attempts ({})",
                work.segment + 1,
                work.step + 1,
                work.attempt + 1,
                shortfall(&best, epsilon)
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

    /// When every candidate of every attempt fell, the likelier culprit is
    /// the state the step before left the body in (a sprint that ends in a
    /// leap's landing throws the body whatever comes next): drop that step
    /// and choose it again, from other candidates and never its old choice.
    /// A step backs off once; falling again after that, it lets the step
    /// before it back off in its place, so the loop can go back two steps.
    /// It never backs into an accepted segment or one with a prop placed
    /// (the seat would outlive the step that placed it).
    fn back_off(&mut self, out: &mut Vec<Effect>) -> bool {
        let Some(current) = self.work.as_ref().map(|w| (w.segment, w.step)) else {
            return false;
        };
        let mut steps: Vec<(usize, usize)> = self.session.segments[..=current.0]
            .iter()
            .enumerate()
            .flat_map(|(i, s)| (0..s.steps.len()).map(move |k| (i, k)))
            .collect();
        steps.push(current);
        let mut at = steps.len() - 1;
        if self.backed_off.contains(&steps[at]) && at > 0 {
            at -= 1;
        }
        if at == 0 || self.backed_off.contains(&steps[at]) {
            return false;
        }
        let (segment, step) = steps[at - 1];
        let frozen = self.session.segments[segment..=current.0]
            .iter()
            .any(|s| s.status == SegmentStatus::Accepted || s.detail.prop.is_some());
        if frozen {
            return false;
        }
        self.backed_off.push(steps[at]);
        let attempts = self.work.as_ref().map_or(1, |w| w.attempt + 1);
        Self::emit(
            out,
            Event::Warning(format!(
                "segment {} step {}: every body fell in {attempts} attempts; choosing segment {} step {} again",
                current.0 + 1,
                current.1 + 1,
                segment + 1,
                step + 1
            )),
        );
        let dropped = self.session.segments[segment].steps.drain(step..).next();
        self.redo = dropped.map(|r| r.tokens);
        self.session.segments[segment].status = SegmentStatus::Running;
        for later in &mut self.session.segments[segment + 1..=current.0] {
            later.steps.clear();
            later.status = SegmentStatus::Pending;
        }
        out.push(Effect::Truncate {
            tokens: self.prefix_len(segment) + self.session.segments[segment].token_count(),
        });
        Self::emit(out, self.plan_event());
        self.save(out);
        self.start_step(out);
        true
    }

    pub(super) fn commit(&mut self, choice: Choice, flagged: bool, out: &mut Vec<Effect>) {
        let Some(work) = self.work.take() else {
            return;
        };
        let state = &mut self.session.segments[work.segment];
        let record = StepRecord {
            tokens: choice.candidate.tokens.clone(),
            r_phy: choice.candidate.r_phy,
            r_sem: choice.candidate.r_sem,
            fell: choice.fell,
            retriggers: work.attempt,
        };
        state.steps.push(record.clone());
        state.flagged |= flagged;
        if let Some(prop) = choice.prop {
            self.place_prop(work.segment, prop);
        }
        let state = &mut self.session.segments[work.segment];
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
                record,
                candidate: choice.candidate,
                flagged,
                // The driver fills it: the machine never sees motion.
                simulated: None,
            },
        );
        if state.is_complete() {
            if state.status != SegmentStatus::Accepted {
                state.status = SegmentStatus::Done;
            }
            Self::emit(
                out,
                Event::SegmentDone {
                    segment: work.segment,
                    state: state.clone(),
                },
            );
        }
        self.save(out);
        self.start_step(out);
    }

    /// Records the prop placed for `segment` in the plan: on it, and on the
    /// segments before and after it that sit on the same seat (a sit-down
    /// whose steps never sat still leaves its seat to be fitted by the
    /// sitting still after it).
    fn place_prop(&mut self, segment: usize, prop: Prop) {
        self.session.segments[segment].detail.prop = Some(prop);
        if prop.kind != PropKind::Seat {
            return;
        }
        let unplaced_seat =
            |p: Option<Prop>| p.is_some_and(|p| p.kind == PropKind::Seat && !p.is_placed());
        for earlier in self.session.segments[..segment].iter_mut().rev() {
            let d = &mut earlier.detail;
            if !(d.end_posture.sits() && unplaced_seat(d.prop)) {
                break;
            }
            d.prop = Some(prop);
            if !d.start_posture.sits() {
                break;
            }
        }
        for later in &mut self.session.segments[segment + 1..] {
            let d = &mut later.detail;
            let on_seat =
                d.start_posture.sits() && d.prop.is_some_and(|p| p.kind == PropKind::Seat);
            if !on_seat {
                break;
            }
            d.prop = Some(prop);
        }
    }
}

/// Why `choice` is not committed unflagged: its body fell, or its R_sem is
/// below `epsilon`. R_sem is rounded down, so that a value just under
/// epsilon never reads as equal to it ("0.050 is below 0.050").
fn shortfall(choice: &Choice, epsilon: f32) -> String {
    if choice.fell {
        "every candidate's body fell".into()
    } else {
        let shown = (choice.candidate.r_sem * 1000.0).floor() / 1000.0;
        format!("R_sem {shown:.3} is below epsilon {epsilon:.3}")
    }
}
