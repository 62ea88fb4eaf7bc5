//! The MPG engine driven through its handle.
#[path = "../common/mod.rs"]
mod common;

mod event_loop;
mod foot_lock;
mod resume;

use icmpg::mpg::{EngineHandle, Event};
use std::time::Duration;

/// Every event until the run settles (finished, failed, cancelled) or ends.
async fn collect(handle: &mut EngineHandle) -> Vec<Event> {
    let mut events = Vec::new();
    loop {
        let next = tokio::time::timeout(Duration::from_secs(120), handle.events.recv())
            .await
            .expect("the engine went quiet for two minutes");
        match next {
            Some(e) => {
                let settled = matches!(
                    e,
                    Event::Finished { .. } | Event::Failed(_) | Event::Cancelled
                );
                events.push(e);
                if settled {
                    return events;
                }
            }
            None => return events,
        }
    }
}
