//! The engine on the real parts (offline planner and generator, built-in
//! scorer, rapier3d): runs, commands while running, saving and resuming.

use crate::collect;
use icmpg::config::Config;
use icmpg::mpg::session::{load_in, new_session};
use icmpg::mpg::{Candidate, Command, Engine, Event, MpgSettings, Parts, SaveTo, Session};
use std::path::Path;
use std::sync::{Arc, OnceLock};
use std::time::Duration;

fn parts() -> Arc<Parts> {
    static PARTS: OnceLock<Arc<Parts>> = OnceLock::new();
    PARTS
        .get_or_init(|| {
            let cache = Path::new(env!("CARGO_TARGET_TMPDIR")).join("engine-tests-cache");
            Arc::new(Parts::build(&Config::default(), &cache).expect("parts build"))
        })
        .clone()
}

fn fresh(prompt: &str, seed: u64) -> Session {
    let settings = MpgSettings {
        seed,
        ..MpgSettings::default()
    };
    new_session(prompt, settings, parts().backends())
}

/// Every event of a run of `prompt` at `seed` from a fresh session, saved nowhere.
async fn events_of(prompt: &str, seed: u64) -> Vec<Event> {
    collect(&mut Engine::run(
        parts(),
        fresh(prompt, seed),
        false,
        SaveTo::Nowhere,
    ))
    .await
}

fn finished(events: &[Event]) -> &Session {
    match events.last() {
        Some(Event::Finished { session, .. }) => session,
        other => panic!("expected Finished, got {other:?}"),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_prompt_runs_to_its_planned_length_and_is_saved() {
    let dir = tempfile::tempdir().unwrap();
    let session = fresh("walk forward, then wave", 1);
    let id = session.id.clone();
    let mut h = Engine::run(parts(), session, false, SaveTo::Dir(dir.path().into()));
    let events = collect(&mut h).await;
    let s = finished(&events);
    assert_eq!(s.segments.len(), 2, "{:?}", s.segments);
    for seg in &s.segments {
        assert_eq!(seg.token_count(), seg.tokens_needed(), "{}", seg.text);
    }
    // Every selection was preceded by its candidates' scores.
    let mut scored = 0;
    for e in &events {
        match e {
            Event::CandidateScored { candidate, .. } => {
                assert!((0.0..=1.0).contains(&candidate.r_phy));
                scored += 1;
            }
            Event::StepSelected { .. } => {
                assert!(scored > 0, "a step was selected with no candidate scored");
                scored = 0;
            }
            _ => {}
        }
    }
    let saved = load_in(dir.path(), &id).unwrap();
    assert!(saved.finished);
    assert_eq!(saved.tokens(), s.tokens());
    let decoded = parts().decode(&s.tokens());
    assert_eq!(decoded.len(), s.tokens().len() * 8);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_same_seed_gives_the_same_motion_and_another_seed_another() {
    let a = events_of("walk forward, then jump", 5).await;
    let b = events_of("walk forward, then jump", 5).await;
    let c = events_of("walk forward, then jump", 6).await;
    assert_eq!(finished(&a).tokens(), finished(&b).tokens());
    assert_eq!(proposals(&a), proposals(&b));
    // The seed reaches the generator: another seed proposes other candidates.
    // The kept motion may still agree, as the best candidate of a step can be
    // the same demonstration played from where the segment stands (seeds 5 to
    // 8 keep the same tokens for this prompt).
    assert_ne!(proposals(&a), proposals(&c));
}

/// Every candidate's tokens by segment, step and index.
fn proposals(events: &[Event]) -> Vec<(usize, usize, usize, Vec<icmpg::tokens::Token>)> {
    let mut all: Vec<_> = events
        .iter()
        .filter_map(|e| match e {
            Event::CandidateScored {
                segment,
                step,
                index,
                candidate,
            } => Some((*segment, *step, *index, candidate.tokens.clone())),
            _ => None,
        })
        .collect();
    all.sort();
    all
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_candidate_proposed_twice_in_a_step_is_one_motion_with_one_score() {
    let events = events_of("sit down, wait, then stand up", 1).await;
    // One attempt's candidates come between two selections.
    let mut attempts: Vec<Vec<Candidate>> = vec![Vec::new()];
    for e in &events {
        match e {
            Event::CandidateScored { candidate, .. } => {
                attempts.last_mut().unwrap().push(candidate.clone())
            }
            Event::StepSelected { .. } => attempts.push(Vec::new()),
            _ => {}
        }
    }
    let (mut copies, mut told_apart) = (0, 0);
    for candidates in &attempts {
        for (i, a) in candidates.iter().enumerate() {
            for b in &candidates[i + 1..] {
                if a.tokens == b.tokens {
                    copies += 1;
                    assert_eq!((a.r_phy, a.fell), (b.r_phy, b.fell), "{:?}", a.tokens);
                } else if a.r_phy != b.r_phy {
                    told_apart += 1;
                }
            }
        }
    }
    assert!(copies > 0, "no step proposed the same tokens twice");
    assert!(told_apart > 0, "every candidate of every step scored alike");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cancel_stops_cleanly_and_resume_continues_to_the_same_motion() {
    let prompt = "walk forward, then squat, then wave";
    let whole = events_of(prompt, 9).await;
    let whole = finished(&whole).tokens();

    let dir = tempfile::tempdir().unwrap();
    let session = fresh(prompt, 9);
    let id = session.id.clone();
    let mut h = Engine::run(parts(), session, false, SaveTo::Dir(dir.path().into()));
    let mut events = Vec::new();
    // Cancel as soon as the second step starts: a step is in flight.
    let mut steps = 0;
    while let Some(e) = h.events.recv().await {
        if matches!(e, Event::StepStarted { .. }) {
            steps += 1;
            if steps == 2 {
                h.commands.send(Command::Cancel).await.unwrap();
            }
        }
        events.push(e);
    }
    let cancelled = events.iter().position(|e| matches!(e, Event::Cancelled));
    let cancelled = cancelled.expect("no Cancelled event");
    assert_eq!(
        cancelled,
        events.len() - 1,
        "events after the cancel: {:?}",
        &events[cancelled..]
    );

    let saved = load_in(dir.path(), &id).unwrap();
    assert!(!saved.finished);
    let done_before = saved.tokens();
    assert!(!done_before.is_empty() && done_before.len() < whole.len());
    let mut h = Engine::run(parts(), saved, true, SaveTo::Dir(dir.path().into()));
    let resumed = collect(&mut h).await;
    assert_eq!(
        finished(&resumed).tokens(),
        whole,
        "resuming changed the motion"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn reject_and_edit_regenerate_from_the_segment() {
    let mut h = Engine::run(
        parts(),
        fresh("walk forward, then jump", 3),
        false,
        SaveTo::Nowhere,
    );
    let first = collect(&mut h).await;
    let before = finished(&first).clone();
    h.commands.send(Command::Reject(1)).await.unwrap();
    let second = collect(&mut h).await;
    let after = finished(&second);
    assert_eq!(after.segments[0].tokens(), before.segments[0].tokens());
    assert_eq!(after.segments[1].revision, 1);
    assert_eq!(
        after.segments[1].token_count(),
        after.segments[1].tokens_needed()
    );

    h.commands
        .send(Command::Edit(0, "he runs forward".into()))
        .await
        .unwrap();
    let third = collect(&mut h).await;
    let edited = finished(&third);
    // The edit is re-planned: its text is the planner's atomic phrasing.
    assert_ne!(edited.segments[0].text, before.segments[0].text);
    assert_ne!(edited.segments[0].action, before.segments[0].action);
    assert!(third.iter().any(|e| matches!(e, Event::PlanReady { .. })));
    h.commands.send(Command::Accept(0)).await.unwrap();
    h.commands.send(Command::Reject(0)).await.unwrap();
    let warning = tokio::time::timeout(Duration::from_secs(30), h.events.recv())
        .await
        .unwrap();
    assert!(
        matches!(&warning, Some(Event::Warning(w)) if w.contains("accepted")),
        "{warning:?}"
    );
    drop(h.commands);
    assert!(
        h.events.recv().await.is_none(),
        "the engine ends once its commands are dropped"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_empty_prompt_fails_with_a_message() {
    let events = events_of("   ", 0).await;
    assert!(matches!(events.last(), Some(Event::Failed(m)) if m.contains("empty")));
}

#[test]
fn the_default_epsilon_follows_its_rule_on_the_library() {
    let c = icmpg::mpg::epsilon::Calibration::measure(
        &parts(),
        icmpg::library::ActionSet::builtin(),
        MpgSettings::default().horizon,
    );
    assert!(c.matched.len() > 100 && c.mismatched.len() > 50);
    let eps = MpgSettings::default().epsilon;
    let share = icmpg::mpg::epsilon::Calibration::share_at_or_above;
    // It keeps nearly every true match and re-triggers most mismatches.
    assert!(
        share(&c.matched, eps) >= 0.9,
        "matched kept {}",
        share(&c.matched, eps)
    );
    // Mismatches (the next action in the set, often a near neighbour) score
    // lower than true matches on the whole.
    let median = |v: &[f32]| icmpg::mpg::epsilon::Calibration::quantile(v, 0.5);
    assert!(
        median(&c.matched) > median(&c.mismatched) + 0.1,
        "matched median {} against mismatched {}",
        median(&c.matched),
        median(&c.mismatched)
    );
    assert!(
        (c.epsilon() - eps).abs() <= 0.1,
        "rule gives {}, default {eps}",
        c.epsilon()
    );
}
