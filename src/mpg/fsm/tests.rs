//! The machine driven by a scripted world.

use super::*;
use crate::llm::LlmError;
use crate::mpg::MpgSettings;
use crate::mpg::types::{Backends, Command, SegmentStatus};
use crate::physics::RolloutRejected;
use crate::tokens::Token;

type Propose = Box<dyn FnMut(&CandidateRequest) -> Vec<Vec<Token>>>;
/// A candidate's rollout, from the tokens committed before it.
type Roll = Box<dyn Fn(&[Token], &[Token]) -> Result<RollOutcome, WorkError>>;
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
            roll: Box::new(|_, t| {
                Ok(RollOutcome {
                    r_phy: t[0] as f32 / 10.0,
                    fell: false,
                    prop: None,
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
                    results: candidates
                        .iter()
                        .map(|c| (self.roll)(&self.chain, c))
                        .collect(),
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

    fn warnings(&self) -> Vec<&String> {
        self.events()
            .into_iter()
            .filter_map(|e| match e {
                Event::Warning(m) => Some(m),
                _ => None,
            })
            .collect()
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
            Event::StepSelected { chosen, record, .. } => Some((*chosen, record.tokens.clone())),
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

/// One 32-frame kick segment, re-triggered below R_sem 0.4.
fn kick_with_epsilon_0_4() -> (Machine, World) {
    let settings = MpgSettings {
        epsilon: 0.4,
        ..MpgSettings::default()
    };
    let m = Machine::new(session("kick", settings));
    (m, World::new(vec![seg("he kicks", 32)]))
}

#[test]
fn low_r_sem_retriggers_and_gives_up_after_three_keeping_the_best_flagged() {
    let (mut m, mut w) = kick_with_epsilon_0_4();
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
    // And the flag names what the kept attempt fell short in.
    let flags = w.warnings();
    assert_eq!(flags.len(), 1, "{flags:?}");
    assert!(
        flags[0].contains("kept the best of 4 attempts (R_sem 0.100 is below epsilon 0.400)"),
        "{}",
        flags[0]
    );
}

#[test]
fn an_r_sem_just_under_epsilon_never_reads_as_equal_to_it() {
    let settings = MpgSettings {
        epsilon: 0.05,
        ..MpgSettings::default()
    };
    let mut m = Machine::new(session("kick", settings));
    let mut w = World::new(vec![seg("he kicks", 32)]);
    w.sem = Box::new(|_| 0.0498);
    w.run(&mut m, Input::Start);
    let below = |e: &Event| match e {
        Event::Retriggered { reason, .. } => reason.contains("R_sem 0.049 is below epsilon 0.050"),
        Event::Warning(m) => m.contains("(R_sem 0.049 is below epsilon 0.050)"),
        _ => false,
    };
    assert_eq!(w.count(below), 4, "3 re-triggers and the flag");
}

#[test]
fn a_retrigger_that_succeeds_is_not_flagged() {
    let (mut m, mut w) = kick_with_epsilon_0_4();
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

    // Nor when its bodies fall: no re-trigger, no back-off, the fall is kept.
    let mut m = Machine::new(session(
        "sprint then walk",
        MpgSettings::default().open_loop(),
    ));
    let mut w = World::new(vec![seg("he sprints", 32), seg("he walks", 32)]);
    w.roll = Box::new(|before, _| {
        Ok(RollOutcome {
            r_phy: 0.5,
            fell: !before.is_empty(),
            prop: None,
        })
    });
    w.run(&mut m, Input::Start);
    assert!(m.is_finished());
    assert_eq!(w.requests.len(), 2);
    assert_eq!(w.count(|e| matches!(e, Event::Retriggered { .. })), 0);
    assert_eq!(w.count(backed_off), 0);
    assert!(m.session().segments[1].steps[0].fell);
    assert!(!m.session().summary().success);
}

#[test]
fn a_step_where_every_body_fell_tries_again_and_keeps_an_upright_attempt() {
    // The first attempt's bodies all fall; the second's stand.
    let (mut m, mut w) = kick_with_epsilon_0_4();
    let rolled = std::cell::Cell::new(0usize);
    w.roll = Box::new(move |_, _| {
        let attempt = rolled.get() / 10;
        rolled.set(rolled.get() + 1);
        Ok(RollOutcome {
            r_phy: 0.9,
            fell: attempt == 0,
            prop: None,
        })
    });
    w.run(&mut m, Input::Start);
    assert_eq!(w.count(|e| matches!(e, Event::Retriggered { .. })), 1);
    let s = &m.session().segments[0];
    assert!(!s.steps[0].fell && !s.flagged);

    // Every attempt is below epsilon and only the third stands: once the
    // re-triggers are spent the upright attempt is kept, though the ones
    // that fell score higher.
    let (mut m, mut w) = kick_with_epsilon_0_4();
    let rolled = std::cell::Cell::new(0usize);
    w.roll = Box::new(move |_, _| {
        let upright = rolled.get() / 10 == 2;
        rolled.set(rolled.get() + 1);
        Ok(RollOutcome {
            r_phy: if upright { 0.3 } else { 0.9 },
            fell: !upright,
            prop: None,
        })
    });
    w.sem = Box::new(|_| 0.1);
    w.run(&mut m, Input::Start);
    assert_eq!(w.count(|e| matches!(e, Event::Retriggered { .. })), 3);
    let s = &m.session().segments[0];
    assert!(s.flagged);
    assert!(!s.steps[0].fell, "kept a fall over an upright attempt");
    assert!((s.steps[0].r_phy - 0.3).abs() < 1e-6);
    assert_eq!(w.chain, s.tokens());
}

/// A sprint, then a walk whose bodies all fall after `doomed` sprint
/// tokens (and stand after any other).
fn sprint_then_walk(doomed: impl Fn(Token) -> bool + 'static) -> (Machine, World) {
    let m = Machine::new(session("sprint then walk", MpgSettings::default()));
    let mut w = World::new(vec![seg("he sprints", 32), seg("he walks", 32)]);
    w.roll = Box::new(move |before, t| {
        Ok(RollOutcome {
            r_phy: t[0] as f32 / 10.0,
            fell: before.last().is_some_and(|&last| doomed(last)),
            prop: None,
        })
    });
    (m, w)
}

fn backed_off(e: &Event) -> bool {
    matches!(e, Event::Warning(m) if m.contains("choosing segment 1 step 1 again"))
}

#[test]
fn a_step_where_every_attempt_fell_backs_off_and_chooses_the_step_before_again() {
    // The sprint's best candidate (9) leaves the body where every walk falls.
    let (mut m, mut w) = sprint_then_walk(|last| last == 9);
    w.run(&mut m, Input::Start);
    assert!(m.is_finished());
    let s = m.session();
    assert_eq!(
        s.segments[0].tokens(),
        vec![8; 4],
        "the old choice came back"
    );
    assert_eq!(s.segments[1].tokens(), vec![9; 4]);
    assert!(s.segments.iter().flat_map(|x| &x.steps).all(|r| !r.fell));
    assert!(s.summary().success);
    assert_eq!(w.chain, s.tokens());
    assert_eq!(w.count(backed_off), 1);
    // The sprint was rolled twice from the start, the walk after each choice.
    assert_eq!(w.roll_prefixes, vec![0, 4, 4, 4, 4, 0, 4]);
    let sprint_seeds: Vec<u64> = w
        .requests
        .iter()
        .filter(|r| r.segment == 0)
        .map(|r| r.seed)
        .collect();
    assert_eq!(sprint_seeds.len(), 2);
    assert_ne!(sprint_seeds[0], sprint_seeds[1], "the redo sampled afresh");
    // The UI heard that the sprint lost its step before it was chosen again.
    let replanned = w.events().into_iter().any(|e| {
        matches!(e, Event::PlanReady { segments, .. }
            if segments[0].steps.is_empty() && segments[0].status == SegmentStatus::Running)
    });
    assert!(replanned);
}

#[test]
fn falling_again_after_a_back_off_backs_off_one_step_further() {
    // A 2-step sprint whose first step's best candidate (9) dooms the walk.
    let mut m = Machine::new(session("sprint then walk", MpgSettings::default()));
    let mut w = World::new(vec![seg("he sprints", 64), seg("he walks", 32)]);
    w.roll = Box::new(|before, t| {
        Ok(RollOutcome {
            r_phy: t[0] as f32 / 10.0,
            fell: before.len() == 8 && before[3] == 9,
            prop: None,
        })
    });
    w.run(&mut m, Input::Start);
    assert!(m.is_finished());
    let s = m.session();
    assert_eq!(s.segments[0].tokens(), [vec![8; 4], vec![9; 4]].concat());
    assert_eq!(s.segments[1].tokens(), vec![9; 4]);
    assert!(s.summary().success);
    assert_eq!(w.chain, s.tokens());
    let warnings = w.warnings();
    assert_eq!(warnings.len(), 2, "{warnings:?}");
    assert!(warnings[0].contains("choosing segment 1 step 2 again"));
    assert!(warnings[1].contains("choosing segment 1 step 1 again"));
}

#[test]
fn a_step_backs_off_once_then_keeps_its_best_fall() {
    // Every walk falls whatever the sprint did.
    let (mut m, mut w) = sprint_then_walk(|_| true);
    w.run(&mut m, Input::Start);
    assert!(m.is_finished());
    assert_eq!(w.count(backed_off), 1);
    let s = m.session();
    assert!(s.segments[1].steps[0].fell && s.segments[1].flagged);
    assert!(!s.summary().success);
    assert_eq!(w.chain, s.tokens());

    // The first step of the motion has nothing to back off to.
    let mut m = Machine::new(session("run", MpgSettings::default()));
    let mut w = World::new(vec![seg("he runs", 32)]);
    w.roll = Box::new(|_, _| {
        Ok(RollOutcome {
            r_phy: 0.5,
            fell: true,
            prop: None,
        })
    });
    w.run(&mut m, Input::Start);
    assert!(m.is_finished());
    assert_eq!(w.requests.len(), 4);
    assert!(m.session().segments[0].steps[0].fell);
}

#[test]
fn rejected_rollouts_are_never_chosen_and_all_rejected_fails_after_retries() {
    let mut m = Machine::new(session("run", MpgSettings::default()));
    let mut w = World::new(vec![seg("he runs", 32)]);
    w.roll = Box::new(|_, t| {
        if t[0] >= 8 {
            Err(RolloutRejected::Diverged { frame: 3 }.into())
        } else {
            Ok(RollOutcome {
                r_phy: t[0] as f32 / 10.0,
                fell: t[0] == 7,
                prop: None,
            })
        }
    });
    w.run(&mut m, Input::Start);
    // 8 and 9 were rejected and 7 fell: the best upright one is kept.
    let s = &m.session().segments[0];
    assert_eq!(s.tokens(), vec![6; 4]);
    assert!(!s.steps[0].fell);
    assert!(m.session().summary().success);

    let mut m = Machine::new(session("run", MpgSettings::default()));
    let mut w = World::new(vec![seg("he runs", 32)]);
    w.roll = Box::new(|_, _| Err(RolloutRejected::Diverged { frame: 3 }.into()));
    w.run(&mut m, Input::Start);
    // With nothing simulated in any attempt, one candidate is kept
    // unsimulated, counted as a fall and flagged: the motion goes on.
    assert_eq!(w.requests.len(), 4);
    assert!(m.is_finished());
    let s = &m.session().segments[0];
    assert!(s.flagged && s.steps[0].fell && s.steps[0].r_phy == 0.0);
    assert_eq!(w.chain, m.session().tokens());
    let warned = |e: &Event| matches!(e, Event::Warning(m) if m.contains("blew up"));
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
        result: Err(LlmError::Unreachable {
            url: "http://127.0.0.1:9".into(),
            reason: "connection refused".into(),
        }
        .into()),
    });
    assert!(
        out.iter().any(
            |e| matches!(e, Effect::Emit(Event::Failed(s)) if s.contains("connection refused"))
        )
    );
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
