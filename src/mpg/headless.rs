//! One session run to its end with no face attached, and what came of it:
//! the decoded motion, its kinematic physics metrics, the rewards.

use super::driver::{Engine, SaveTo};
use super::parts::Parts;
use super::types::{Event, Session, Summary};
use crate::motion::Motion;
use crate::physics::{KinematicMetrics, kinematic_metrics};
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
    /// The same of what the physics body did playing `motion` back (the
    /// simulated export); `None` when the body could not play it.
    pub simulated_metrics: Option<KinematicMetrics>,
    pub elapsed: Duration,
    pub warnings: Vec<String>,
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
    while let Some(event) = events.recv().await {
        on_event(&event);
        match event {
            Event::Finished { summary, session } => {
                let motion = parts.decode(&session.tokens());
                let metrics = kinematic_metrics(&motion.joints(), motion.fps);
                let simulated_metrics = parts
                    .simulator
                    .project(&motion)
                    .ok()
                    .map(|p| kinematic_metrics(&p.motion.joints(), p.motion.fps));
                return Ok(Outcome {
                    session: *session,
                    summary,
                    motion,
                    metrics,
                    simulated_metrics,
                    elapsed: started.elapsed(),
                    warnings,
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
