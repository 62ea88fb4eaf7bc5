//! One session run to its end with no face attached, and what came of it:
//! the decoded motion, its kinematic physics metrics, the rewards.

use super::driver::{Engine, SaveTo};
use super::parts::Parts;
use super::types::{Event, Session, Summary};
use crate::motion::Motion;
use crate::physics::{KinematicMetrics, kinematic_metrics_on};
use crate::tokens::FRAMES_PER_TOKEN;
use glam::Vec3;
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::{Duration, Instant};
use thiserror::Error;

#[derive(Debug, Error)]
pub enum RunError {
    #[error("{0}")]
    Failed(String),
    #[error("the run was cancelled")]
    Cancelled,
    #[error("the engine stopped before the motion was finished")]
    Stopped,
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub session: Session,
    pub summary: Summary,
    /// Every chosen token decoded from the origin, 30 fps.
    pub motion: Motion,
    /// PhysDiff's Penetrate, Float, Skate and Phys-Err of `motion`, mm.
    pub metrics: KinematicMetrics,
    /// What the physics body did playing `motion` back (the simulated
    /// export); `None` when the body could not play it.
    pub playback: Option<Playback>,
    pub elapsed: Duration,
    pub warnings: Vec<String>,
    /// How far the simulated body was from the motion's root.
    pub drift: Drift,
}

/// The simulated export of a finished run, measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Playback {
    /// What the body did, one frame per frame of the motion: what a
    /// simulated export writes.
    pub motion: Motion,
    /// PhysDiff's Penetrate, Float, Skate and Phys-Err of what the body did
    /// among the session's props, mm.
    pub metrics: KinematicMetrics,
    /// Frames where the body had fallen and was stood again in the motion's
    /// pose: the simulated motion jumps there.
    pub falls: Vec<usize>,
}

/// Distance from the simulated pelvis to the motion's root at the last
/// simulated frame of each step this run simulated, metres: what the next
/// step's candidates start from.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Drift {
    /// After the motion's last simulated step.
    pub end: f32,
    /// The largest over the steps.
    pub max: f32,
}

impl Drift {
    /// The drift of `motion` against where the simulated body was after
    /// each step of `session` in `ends` (by segment and step).
    fn measure(
        session: &Session,
        motion: &Motion,
        ends: &BTreeMap<(usize, usize), (usize, Vec3)>,
    ) -> Drift {
        let mut drift = Drift::default();
        let mut start = 0;
        for (i, segment) in session.segments.iter().enumerate() {
            for (k, step) in segment.steps.iter().enumerate() {
                if let Some(&(len, pelvis)) = ends.get(&(i, k))
                    && let Some(root) = motion.root.get(start + len.saturating_sub(1))
                {
                    drift.end = pelvis.distance(*root);
                    drift.max = drift.max.max(drift.end);
                }
                start += step.tokens.len() * FRAMES_PER_TOKEN;
            }
        }
        drift
    }
}

/// Run `session` (fresh, or `resume`d) until every segment is done, calling
/// `on_event` with each event as it comes.
pub async fn run_to_end(
    parts: Arc<Parts>,
    session: Session,
    resume: bool,
    save_to: SaveTo,
    mut on_event: impl FnMut(&Event),
) -> Result<Outcome, RunError> {
    let started = Instant::now();
    let handle = Engine::run(parts.clone(), session, resume, save_to);
    // No commands: the run ends by itself once it is finished.
    drop(handle.commands);
    let mut events = handle.events;
    let mut warnings = Vec::new();
    let mut ends = BTreeMap::new();
    while let Some(event) = events.recv().await {
        on_event(&event);
        match event {
            Event::StepSelected {
                segment,
                step,
                simulated: Some(m),
                ..
            } => {
                if let Some(&pelvis) = m.root.last() {
                    ends.insert((segment, step), (m.len(), pelvis));
                }
            }
            Event::Finished { summary, session } => {
                let motion = parts.decode(&session.tokens());
                let props = session.props();
                let metrics = kinematic_metrics_on(&motion.joints(), motion.fps, &props);
                let drift = Drift::measure(&session, &motion, &ends);
                let playback = parts
                    .simulator
                    .project(&motion, &props)
                    .ok()
                    .map(|p| Playback {
                        metrics: kinematic_metrics_on(&p.motion.joints(), p.motion.fps, &props),
                        falls: p.resets,
                        motion: p.motion,
                    });
                return Ok(Outcome {
                    session: *session,
                    summary,
                    motion,
                    metrics,
                    playback,
                    elapsed: started.elapsed(),
                    warnings,
                    drift,
                });
            }
            Event::Failed(message) => return Err(RunError::Failed(message)),
            Event::Cancelled => return Err(RunError::Cancelled),
            Event::Warning(w) => warnings.push(w),
            _ => {}
        }
    }
    Err(RunError::Stopped)
}
