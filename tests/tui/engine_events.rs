//! The UI shows the engine's records: the real engine (offline parts,
//! rapier) feeding the real `update`, and quitting through the UI's stop.

use icmpg::config::Config;
use icmpg::mpg::session::{load_in, new_session};
use icmpg::mpg::{Engine, Event, MpgSettings, Parts, SaveTo, StepRecord};
use icmpg::tui::app::{Backend, State};
use icmpg::tui::run::stop_engine;
use icmpg::tui::{Action, update};
use std::path::Path;
use std::sync::{Arc, OnceLock};
use std::time::Duration;

fn parts() -> Arc<Parts> {
    static PARTS: OnceLock<Arc<Parts>> = OnceLock::new();
    PARTS
        .get_or_init(|| {
            let cache = Path::new(env!("CARGO_TARGET_TMPDIR")).join("tui-engine-cache");
            Arc::new(Parts::build(&Config::default(), &cache).expect("parts build"))
        })
        .clone()
}

fn settings() -> MpgSettings {
    MpgSettings {
        seed: 5,
        ..MpgSettings::default()
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_screen_holds_exactly_what_the_engine_saved() {
    let dir = tempfile::tempdir().expect("temp dir");
    let session = new_session("walk forward, then wave", settings(), parts().backends());
    let mut handle = Engine::run(parts(), session, false, SaveTo::Dir(dir.path().into()));
    let mut state = State::new(settings(), Backend::default(), dir.path().into());
    let mut records: Vec<(usize, usize, StepRecord)> = Vec::new();
    let mut simulated_steps = 0;
    let saved = loop {
        let event = tokio::time::timeout(Duration::from_secs(120), handle.events.recv())
            .await
            .expect("the engine went quiet for two minutes")
            .expect("the run ended before it finished");
        if let Event::StepSelected {
            segment,
            step,
            record,
            candidate,
            simulated,
            ..
        } = &event
        {
            assert_eq!(
                record.tokens, candidate.tokens,
                "the record is the kept candidate's"
            );
            assert_eq!(
                (record.r_phy, record.r_sem),
                (candidate.r_phy, candidate.r_sem)
            );
            if candidate.rejected.is_none() {
                assert_eq!(record.fell, candidate.fell);
            }
            if let Some(m) = simulated {
                assert!(!m.is_empty() && m.is_finite(), "the kept rollout's motion");
                simulated_steps += 1;
            }
            records.push((*segment, *step, record.clone()));
        }
        let finished = match &event {
            Event::Finished { session, .. } => Some(session.clone()),
            _ => None,
        };
        update(&mut state, Action::Engine(event));
        if let Some(s) = finished {
            break s;
        }
    };
    assert!(simulated_steps > 0, "kept steps carry their simulation");
    assert_eq!(state.preview.simulated.len(), simulated_steps);
    // Every record the events carried is the one the session holds.
    for (segment, step, record) in &records {
        assert_eq!(&saved.segments[*segment].steps[*step], record);
    }
    // The screen's segments are the engine's, field for field.
    let shown: Vec<_> = state.segments.iter().map(|r| r.segment.clone()).collect();
    assert_eq!(shown, saved.segments);
    let on_disk = load_in(dir.path(), &saved.id).expect("the engine saved it");
    assert_eq!(on_disk.segments, saved.segments);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn quitting_mid_run_waits_for_the_engine_to_save_its_own_session() {
    let dir = tempfile::tempdir().expect("temp dir");
    let session = new_session(
        "walk forward, then jump, then wave, then turn left",
        settings(),
        parts().backends(),
    );
    let id = session.id.clone();
    let mut handle = Engine::run(parts(), session, false, SaveTo::Dir(dir.path().into()));
    let first = loop {
        let event = tokio::time::timeout(Duration::from_secs(120), handle.events.recv())
            .await
            .expect("the engine went quiet for two minutes")
            .expect("the run ended before its first step");
        if let Event::StepSelected { record, .. } = event {
            break record;
        }
    };
    // The autosave of that step may be on disk already; what matters is
    // that after the stop the file is the engine's last word, cancel
    // included, with nothing written after.
    assert!(
        stop_engine(handle).await,
        "the engine stops within the wait"
    );
    let saved = load_in(dir.path(), &id).expect("the engine's session is on disk");
    assert!(!saved.finished, "stopped mid-run");
    assert_eq!(saved.segments[0].steps[0], first);
    let before = std::fs::read(dir.path().join(format!("{id}.json"))).expect("read it");
    tokio::time::sleep(Duration::from_millis(300)).await;
    let after = std::fs::read(dir.path().join(format!("{id}.json"))).expect("read it again");
    assert_eq!(before, after, "nothing saves after the stop returned");
}
