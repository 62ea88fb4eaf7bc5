//! The thin async driver: runs the state machine's effects against the real
//! parts on tokio, and feeds the answers back in.
//!
//! Requests to the planner and generator are tokio tasks; decoding, rollouts
//! (rayon, one world per candidate) and semantic scoring run on the blocking
//! pool, so the loop keeps reading commands while a step is in flight. The
//! driver keeps one snapshot per accepted step (simulator state and decode
//! state after it): that is what candidates start from, and why the cost of
//! a step does not grow with the motion already made.

use super::MpgSettings;
use super::fsm::{Effect, Input, Machine, Planned, RollOutcome, Ticket, WorkError};
use super::handle::{COMMAND_CAPACITY, EVENT_CAPACITY, EngineHandle};
use super::parts::Parts;
use super::session;
use super::types::{Command, Event, SegmentState, Session};
use crate::llm::{GenerateRequest, Plan, Prop, PropKind};
use crate::motion::Motion;
use crate::physics::{SimState, props, r_phy, token_rewards};
use crate::tokens::{DecodeState, FRAMES_PER_TOKEN, Token};
use rayon::prelude::*;
use std::collections::{HashMap, VecDeque};
use std::path::PathBuf;
use std::sync::Arc;
use tokio::sync::mpsc;
use tokio::task::JoinSet;

/// Demonstrations retrieved for a segment (S_dem) per generator request.
pub const S_DEM: usize = 8;

/// Where the engine keeps its session after every step.
#[derive(Debug, Clone, PartialEq)]
pub enum SaveTo {
    /// `<data dir>/sessions` (what `icmpg sessions` lists).
    DataDir,
    Dir(PathBuf),
    /// Not at all (benchmarks, evaluation).
    Nowhere,
}

/// Starts runs of the loop as tokio tasks (call from inside a runtime).
pub struct Engine;

impl Engine {
    /// A fresh session for `prompt`, saved in the data dir.
    pub fn start(parts: Arc<Parts>, prompt: &str, settings: MpgSettings) -> EngineHandle {
        let session = session::new_session(prompt, settings, parts.backends());
        Engine::run(parts, session, false, SaveTo::DataDir)
    }

    /// Continue a loaded session exactly where it stopped.
    pub fn resume(parts: Arc<Parts>, session: Session) -> EngineHandle {
        Engine::run(parts, session, true, SaveTo::DataDir)
    }

    /// Run `session` (fresh, or `resume`d), saving it as `save_to` says.
    pub fn run(parts: Arc<Parts>, session: Session, resume: bool, save_to: SaveTo) -> EngineHandle {
        let (commands, command_rx) = mpsc::channel(COMMAND_CAPACITY);
        let (event_tx, events) = mpsc::channel(EVENT_CAPACITY);
        let session_id = session.id.clone();
        let first = if resume { Input::Resume } else { Input::Start };
        let driver = Driver::new(parts, save_to, event_tx);
        tokio::spawn(driver.run(Machine::new(session), first, command_rx));
        EngineHandle {
            session_id,
            commands,
            events,
        }
    }
}

/// The body and decoder after some accepted tokens.
#[derive(Clone)]
struct Snapshot {
    tokens: usize,
    sim: SimState,
    decode: DecodeState,
    /// The props in `sim`'s world, each with the segment that placed it.
    props: Vec<(usize, Prop)>,
}

impl Snapshot {
    /// The prop `segment` still needs fitted to its motion: the seat it sits
    /// down on or the box it steps onto, once; a segment that starts seated
    /// sits on the seat already in the world, or fits it when sitting down
    /// never sat still long enough to place it.
    fn prop_to_fit(&self, segment: usize, state: &SegmentState) -> Option<(usize, PropKind)> {
        let prop = state.detail.prop?;
        let kind = prop.kind;
        let in_world = self.props.iter().any(|(_, p)| *p == prop);
        let seated = kind == PropKind::Seat && state.detail.start_posture.sits() && in_world;
        let placed = self.props.iter().any(|(s, _)| *s == segment);
        (!seated && !placed).then_some((segment, kind))
    }
}

/// A candidate as decoded and rolled, kept until its step is decided.
#[derive(Clone)]
struct Rolled {
    tokens: Vec<Token>,
    motion: Motion,
    decode: DecodeState,
    /// The body after it; `None` when the rollout was rejected.
    end: Option<SimState>,
    /// What the simulated body did, for the step's event.
    simulated: Option<Motion>,
    /// The body fell while tracking it.
    fell: bool,
    /// The prop fitted to it and placed in its world, with its segment.
    prop: Option<(usize, Prop)>,
}

/// Finished work coming back to the loop.
enum Done {
    Input(Input),
    Rolled {
        ticket: Ticket,
        rolled: Vec<Rolled>,
        results: Vec<Result<RollOutcome, WorkError>>,
    },
    Restored {
        ticket: Ticket,
        result: Result<Vec<Snapshot>, WorkError>,
    },
}

struct Driver {
    parts: Arc<Parts>,
    save_to: SaveTo,
    events: mpsc::Sender<Event>,
    /// One per accepted step, the origin first; token counts strictly rise.
    snapshots: Vec<Snapshot>,
    /// The candidates of the current step's attempts, by roll ticket.
    rolls: HashMap<Ticket, Vec<Rolled>>,
    tasks: JoinSet<()>,
    done_tx: mpsc::UnboundedSender<Done>,
    done_rx: mpsc::UnboundedReceiver<Done>,
    in_flight: usize,
    save_warned: bool,
    /// The committed candidate's simulated motion, until its `StepSelected`
    /// goes out.
    committed_simulation: Option<Motion>,
}

impl Driver {
    fn new(parts: Arc<Parts>, save_to: SaveTo, events: mpsc::Sender<Event>) -> Driver {
        let (done_tx, done_rx) = mpsc::unbounded_channel();
        let origin = Snapshot {
            tokens: 0,
            sim: parts.initial_state(),
            decode: DecodeState::origin(),
            props: Vec::new(),
        };
        Driver {
            parts,
            save_to,
            events,
            snapshots: vec![origin],
            rolls: HashMap::new(),
            tasks: JoinSet::new(),
            done_tx,
            done_rx,
            in_flight: 0,
            save_warned: false,
            committed_simulation: None,
        }
    }

    async fn run(
        mut self,
        mut machine: Machine,
        first: Input,
        mut commands: mpsc::Receiver<Command>,
    ) {
        let mut pending: VecDeque<Effect> = machine.step(first).into();
        let mut commands_open = true;
        loop {
            while let Some(effect) = pending.pop_front() {
                if !self.apply(effect, &machine).await {
                    self.tasks.abort_all();
                    return;
                }
            }
            let idle = self.in_flight == 0;
            if !commands_open && (machine.is_settled() || idle) {
                return;
            }
            tokio::select! {
                command = commands.recv(), if commands_open => match command {
                    Some(c) => pending.extend(machine.step(Input::Command(c))),
                    None => commands_open = false,
                },
                Some(done) = self.done_rx.recv(), if !idle => {
                    self.in_flight -= 1;
                    let input = self.absorb(done);
                    pending.extend(machine.step(input));
                }
            }
        }
    }

    /// Carry out one effect; `false` when the run must end.
    async fn apply(&mut self, effect: Effect, machine: &Machine) -> bool {
        match effect {
            Effect::Emit(mut event) => {
                if let Event::StepSelected { simulated, .. } = &mut event {
                    *simulated = self.committed_simulation.take();
                }
                return self.events.send(event).await.is_ok();
            }
            Effect::SaveSession(s) => self.save(&s).await,
            Effect::Stop => return false,
            Effect::Commit { roll, index } => self.commit(roll, index),
            Effect::Truncate { tokens } => {
                self.snapshots.retain(|s| s.tokens <= tokens);
                self.rolls.clear();
            }
            Effect::RequestPlan { ticket, text } => {
                let parts = self.parts.clone();
                self.spawn(ticket, async move {
                    let result = parts
                        .planner
                        .plan(&text)
                        .await
                        .map(|plan| Planned {
                            segments: segment_states(&parts, &plan),
                            cot: plan.cot,
                        })
                        .map_err(WorkError::from);
                    Done::Input(Input::Planned { ticket, result })
                });
            }
            Effect::RequestSegmentPlan { ticket, text } => {
                let parts = self.parts.clone();
                self.spawn(ticket, async move {
                    let result = parts
                        .planner
                        .plan(&text)
                        .await
                        .map(|plan| segment_states(&parts, &plan))
                        .map_err(WorkError::from);
                    Done::Input(Input::Replanned { ticket, result })
                });
            }
            Effect::RequestCandidates { ticket, request } => {
                let parts = self.parts.clone();
                let session = machine.session();
                let text = &session.segments[request.segment].text;
                let req = GenerateRequest {
                    plan: plan_of(session),
                    segment: request.segment,
                    s_dem: parts.retrieve(text, S_DEM),
                    prefix: request.prefix,
                    segment_tokens: request.segment_tokens,
                    a_dem: parts.demonstrations.a_dem_list(),
                    vocabulary: parts.codebook.size(),
                    candidates: request.candidates,
                    horizon: request.horizon,
                    temperature: request.temperature,
                    top_p: request.top_p,
                    seed: request.seed,
                };
                self.spawn(ticket, async move {
                    let result = parts
                        .generator
                        .propose(&req)
                        .await
                        .map(|p| parts.checked(p))
                        .map_err(WorkError::from);
                    Done::Input(Input::Proposed { ticket, result })
                });
            }
            Effect::RollCandidates {
                ticket,
                prefix_len,
                candidates,
            } => {
                let session = machine.session();
                let gamma = session.settings.gamma;
                match self.snapshots.iter().rfind(|s| s.tokens == prefix_len) {
                    Some(from) => {
                        let fit = session
                            .segments
                            .iter()
                            .position(|s| !s.is_complete())
                            .and_then(|i| from.prop_to_fit(i, &session.segments[i]));
                        let (parts, from) = (self.parts.clone(), from.clone());
                        self.spawn_blocking(ticket, move || {
                            let (rolled, results) =
                                decode_and_roll(&parts, &from, &candidates, gamma, fit)
                                    .into_iter()
                                    .unzip();
                            Done::Rolled {
                                ticket,
                                rolled,
                                results,
                            }
                        });
                    }
                    None => {
                        let results = candidates
                            .iter()
                            .map(|_| Err(WorkError::NoSnapshot(prefix_len)))
                            .collect();
                        self.spawn(ticket, async move {
                            Done::Input(Input::Rolled { ticket, results })
                        });
                    }
                }
            }
            Effect::ScoreCandidates {
                ticket,
                roll,
                text,
                indices,
            } => {
                let picked: Vec<(Vec<Token>, Motion)> = indices
                    .iter()
                    .filter_map(|&i| self.rolls.get(&roll)?.get(i))
                    .map(|r| (r.tokens.clone(), r.motion.clone()))
                    .collect();
                let parts = self.parts.clone();
                self.spawn_blocking(ticket, move || {
                    let r_sem = picked
                        .iter()
                        .map(|(tokens, motion)| parts.scorer.score(&text, tokens, motion))
                        .collect();
                    Done::Input(Input::Scored { ticket, r_sem })
                });
            }
            Effect::Restore { ticket, steps } => {
                let parts = self.parts.clone();
                let origin = self.snapshots[0].clone();
                let session = machine.session();
                let gamma = session.settings.gamma;
                // The segment of each step, in the order the steps come.
                let segments: Vec<(usize, SegmentState)> = session
                    .segments
                    .iter()
                    .enumerate()
                    .flat_map(|(i, s)| s.steps.iter().map(move |_| (i, s.clone())))
                    .collect();
                self.spawn_blocking(ticket, move || Done::Restored {
                    ticket,
                    result: replay(&parts, origin, &steps, &segments, gamma),
                });
            }
        }
        true
    }

    /// Run `work` as a task; its answer comes back through `done_rx`.
    fn spawn(&mut self, ticket: Ticket, work: impl Future<Output = Done> + Send + 'static) {
        let tx = self.done_tx.clone();
        self.in_flight += 1;
        self.tasks.spawn(async move {
            let inner = tokio::spawn(work);
            let done = inner.await.unwrap_or_else(|e| {
                Done::Input(Input::WorkFailed {
                    ticket,
                    reason: format!("internal error: {e}"),
                })
            });
            // The loop may be gone (cancelled): nothing to tell then.
            let _ = tx.send(done);
        });
    }

    fn spawn_blocking(&mut self, ticket: Ticket, work: impl FnOnce() -> Done + Send + 'static) {
        self.spawn(ticket, async move {
            tokio::task::spawn_blocking(work).await.unwrap_or_else(|e| {
                Done::Input(Input::WorkFailed {
                    ticket,
                    reason: format!("internal error: {e}"),
                })
            })
        });
    }

    /// Keep what the machine does not see (motions, states); hand it the rest.
    fn absorb(&mut self, done: Done) -> Input {
        match done {
            Done::Input(input) => input,
            Done::Rolled {
                ticket,
                rolled,
                results,
            } => {
                self.rolls.insert(ticket, rolled);
                Input::Rolled { ticket, results }
            }
            Done::Restored { ticket, result } => {
                let result = result.map(|snapshots| {
                    self.snapshots.truncate(1);
                    self.snapshots.extend(snapshots);
                });
                Input::Restored { ticket, result }
            }
        }
    }

    fn commit(&mut self, roll: Ticket, index: usize) {
        let Some(last) = self.snapshots.last() else {
            return;
        };
        let chosen = self
            .rolls
            .remove(&roll)
            .and_then(|mut r| (index < r.len()).then(|| r.swap_remove(index)));
        if let Some(mut r) = chosen {
            self.committed_simulation = r.simulated.take();
            let next = advance(&self.parts, last, r);
            self.snapshots.push(next);
        }
        self.rolls.clear();
    }

    async fn save(&mut self, s: &Session) {
        let result = match &self.save_to {
            SaveTo::Nowhere => return,
            SaveTo::DataDir => session::save(s),
            SaveTo::Dir(dir) => session::save_in(dir, s),
        };
        if let Err(e) = result
            && !self.save_warned
        {
            self.save_warned = true;
            let _ = self
                .events
                .send(Event::Warning(format!(
                    "the session is not being saved: {e}"
                )))
                .await;
        }
    }
}

/// Decode each candidate from `from` (only the candidate: the prefix is in
/// the decode state) and roll it from `from`'s simulator state, with the
/// prop `fit` names (segment, kind) fitted to the candidate and placed in
/// its world when it needs one. Candidates roll in parallel, each in a world
/// of its own. The generator often proposes the same tokens more than once
/// (7 of 10 candidates of a stand-up step); decoded from one state they are
/// one motion with one rollout, so each distinct candidate is rolled once
/// and its copies share the result.
fn decode_and_roll(
    parts: &Parts,
    from: &Snapshot,
    candidates: &[Vec<Token>],
    gamma: f32,
    fit: Option<(usize, PropKind)>,
) -> Vec<(Rolled, Result<RollOutcome, WorkError>)> {
    let mut distinct: Vec<&Vec<Token>> = Vec::with_capacity(candidates.len());
    let slots: Vec<usize> = candidates
        .iter()
        .map(|tokens| match distinct.iter().position(|d| *d == tokens) {
            Some(slot) => slot,
            None => {
                distinct.push(tokens);
                distinct.len() - 1
            }
        })
        .collect();
    let friction = parts.simulator.settings().friction;
    let rolled: Vec<(Rolled, Result<RollOutcome, WorkError>)> = distinct
        .par_iter()
        .map(|&tokens| {
            let (motion, decode) = parts.codebook.decode_from(&from.decode, tokens);
            let prop = fit.and_then(|(segment, kind)| Some((segment, props::fit(kind, &motion)?)));
            let rollout = match prop {
                Some((_, p)) => {
                    let mut start = from.sim.clone();
                    props::place(&mut start, &p, friction);
                    parts.simulator.rollout(&start, &motion)
                }
                None => parts.simulator.rollout(&from.sim, &motion),
            };
            let mut rolled = Rolled {
                tokens: tokens.clone(),
                motion,
                decode,
                end: None,
                simulated: None,
                fell: false,
                prop: None,
            };
            match rollout {
                Ok(r) => {
                    let outcome = RollOutcome {
                        r_phy: r_phy(&token_rewards(&r.rewards, FRAMES_PER_TOKEN), gamma),
                        fell: r.fell,
                        prop: prop.map(|(_, p)| p),
                    };
                    rolled.end = Some(r.end);
                    rolled.simulated = Some(r.simulated);
                    rolled.fell = r.fell;
                    rolled.prop = prop;
                    (rolled, Ok(outcome))
                }
                Err(e) => (rolled, Err(e.into())),
            }
        })
        .collect();
    // Each result moves into the last slot that shows it; earlier copies clone it.
    let mut last_use = vec![0; rolled.len()];
    for (i, &slot) in slots.iter().enumerate() {
        last_use[slot] = i;
    }
    let mut rolled: Vec<Option<_>> = rolled.into_iter().map(Some).collect();
    slots
        .iter()
        .enumerate()
        .filter_map(|(i, &slot)| {
            if last_use[slot] == i {
                rolled[slot].take()
            } else {
                rolled[slot].clone()
            }
        })
        .collect()
}

/// The snapshot after `at` once the step `r` (decoded from `at`) is kept.
/// The plant is re-anchored to the kept motion when its simulation did not
/// reach the motion's end: a step the simulator rejected leaves no end
/// state, and a body that fell lies where it fell while the motion goes on
/// from the step's end, so every later candidate would start farther from
/// it (after a fall in a run the next steps fell at once and the body was
/// left 7 m behind). The body then starts again at rest in the step's last
/// pose, with the props in place.
fn advance(parts: &Parts, at: &Snapshot, r: Rolled) -> Snapshot {
    let mut props = at.props.clone();
    props.extend(r.prop);
    let sim = match r.end {
        Some(sim) if !r.fell => sim,
        _ => {
            let mut sim = parts.state_at_end_of(&r.motion);
            let friction = parts.simulator.settings().friction;
            props::place_all(&mut sim, props.iter().map(|(_, p)| p), friction);
            sim
        }
    };
    Snapshot {
        tokens: at.tokens + r.tokens.len(),
        sim,
        decode: r.decode,
        props,
    }
}

/// The snapshots after each accepted step, rebuilt by rolling them again:
/// rollouts are deterministic, so this is the chain the session had, steps
/// kept unsimulated included.
fn replay(
    parts: &Parts,
    origin: Snapshot,
    steps: &[Vec<Token>],
    segments: &[(usize, SegmentState)],
    gamma: f32,
) -> Result<Vec<Snapshot>, WorkError> {
    let mut chain = Vec::with_capacity(steps.len());
    let mut at = origin;
    for (i, step) in steps.iter().enumerate() {
        let fit = segments
            .get(i)
            .and_then(|(segment, state)| at.prop_to_fit(*segment, state));
        let mut rolled = decode_and_roll(parts, &at, std::slice::from_ref(step), gamma, fit);
        let Some((r, _)) = rolled.pop() else {
            return Err(WorkError::Undecodable(i + 1));
        };
        at = advance(parts, &at, r);
        chain.push(at.clone());
    }
    Ok(chain)
}

/// The engine's segments as the planner's plan (what the generator reads).
fn plan_of(session: &Session) -> Plan {
    Plan {
        segments: session.segments.iter().map(SegmentState::as_plan).collect(),
        cot: session.cot.clone(),
    }
}

/// The plan's segments, each naming the library and clips it draws on.
fn segment_states(parts: &Parts, plan: &Plan) -> Vec<SegmentState> {
    plan.segments
        .iter()
        .map(|seg| {
            let mut state = SegmentState::from_plan(seg);
            parts.provenance(&mut state, S_DEM);
            state
        })
        .collect()
}
