//! The user's commands: accept, reject, re-trigger, edit, pause, cancel, set.

use super::{Effect, Machine, Phase, WorkError};
use crate::mpg::types::{Command, Event, SegmentState, SegmentStatus};

impl Machine {
    pub(super) fn on_command(&mut self, command: Command, out: &mut Vec<Effect>) {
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
        self.redo = None;
        self.backed_off.retain(|&(segment, _)| segment < s);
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

    pub(super) fn on_replanned(
        &mut self,
        s: usize,
        result: Result<Vec<SegmentState>, WorkError>,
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
                    Err(e) => e.to_string(),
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
