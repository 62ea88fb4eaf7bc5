//! Resuming a session whose steps were kept unsimulated: the simulator
//! rejected every candidate, the loop kept one and stood the body in its end
//! pose, and a resume must rebuild that same chain.

use icmpg::config::Config;
use icmpg::mpg::session::new_session;
use icmpg::mpg::{Engine, Event, MpgSettings, Parts, SaveTo, SegmentStatus, Session};
use std::path::Path;
use std::sync::Arc;

/// Every event until the run settles.
async fn run(parts: Arc<Parts>, session: Session, resume: bool) -> Vec<Event> {
    crate::collect(&mut Engine::run(parts, session, resume, SaveTo::Nowhere)).await
}

fn finished(events: &[Event]) -> Session {
    match events.last() {
        Some(Event::Finished { session, .. }) => (**session).clone(),
        other => panic!("expected Finished, got {other:?}"),
    }
}

/// `session` as a process killed after its first `keep` steps left it.
fn cut_after(session: &Session, mut keep: usize) -> Session {
    let mut cut = session.clone();
    cut.finished = false;
    for seg in &mut cut.segments {
        let n = seg.steps.len().min(keep);
        seg.steps.truncate(n);
        keep -= n;
        if !seg.is_complete() {
            seg.status = if seg.steps.is_empty() {
                SegmentStatus::Pending
            } else {
                SegmentStatus::Running
            };
            seg.flagged = false;
        }
    }
    cut
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_session_holding_unsimulated_steps_resumes_to_the_same_motion() {
    // Motors of infinite stiffness blow rollouts up: steps are kept
    // unsimulated.
    let mut config = Config::default();
    config.physics.joint_stiffness = f32::INFINITY;
    let cache = Path::new(env!("CARGO_TARGET_TMPDIR")).join("engine-tests-cache");
    let parts = Arc::new(Parts::build(&config, &cache).expect("parts build"));
    // Not every blown-up rollout is refused (some only fall at once), so
    // the first seed whose run keeps a step unsimulated, before its last.
    let mut found = None;
    for seed in 5..25 {
        let settings = MpgSettings {
            seed,
            max_retriggers: 0,
            ..MpgSettings::default()
        };
        let session = new_session("walk forward, then wave", settings, parts.backends());
        let events = run(parts.clone(), session, false).await;
        let warned = events
            .iter()
            .any(|e| matches!(e, Event::Warning(w) if w.contains("unsimulated")));
        let whole = finished(&events);
        let steps: Vec<_> = whole.segments.iter().flat_map(|s| &s.steps).collect();
        let unsimulated = steps.iter().position(|s| s.fell && s.r_phy == 0.0);
        if let Some(at) = unsimulated.filter(|at| warned && at + 1 < steps.len()) {
            found = Some((whole, at));
            break;
        }
    }
    let (whole, unsimulated) = found.expect("no run kept a step unsimulated before its last");

    // Killed just after the unsimulated step was saved.
    let cut = cut_after(&whole, unsimulated + 1);
    let kept = cut.tokens().len();
    assert!(kept > 0 && kept < whole.tokens().len());
    let resumed = run(parts, cut, true).await;
    assert!(
        !resumed.iter().any(|e| matches!(e, Event::Failed(_))),
        "{:?}",
        resumed.last()
    );
    assert_eq!(finished(&resumed).tokens(), whole.tokens());
}
