//! End to end: the real binary inside tmux, driven by keys as a person would
//! from an empty screen to an exported BVH, read back and checked.

use crate::tmux::{Tmux, shell_quote};
use icmpg::io::bvh::{BvhReadOptions, read_bvh};
use std::path::Path;
use std::time::Duration;

#[test]
fn prompt_to_run_accept_export_and_quit() {
    if !crate::common::require_tmux() {
        return;
    }
    let home = crate::common::temp_home();
    let work = tempfile::tempdir().expect("temp work dir");
    let tmux = Tmux::new("e2e");
    let launch = |marker: &str| {
        format!(
            "env ICMPG_HOME={} TERM=xterm-256color {}; echo {marker}-$?; sleep 600",
            shell_quote(home.path()),
            shell_quote(Path::new(crate::common::BIN))
        )
    };
    let command = launch("icmpg-exited");
    tmux.start(&command, Some(work.path()));

    // The empty screen says what to do and where help is.
    let screen = tmux.wait_for("Type what the body should do", Duration::from_secs(20));
    assert!(screen.contains("F1 help"), "{screen}");

    tmux.type_text("he walks forward, then jumps, then waves");
    tmux.keys(&["Enter"]);
    // Loading the parts builds the codebook on a fresh machine.
    let screen = tmux.wait_for(" finished ", Duration::from_secs(300));
    assert!(screen.contains("Segments"), "{screen}");
    for n in ["1 ", "2 ", "3 "] {
        assert!(
            screen.contains(&format!("┃ {n}")) || screen.contains(&format!("┃▶{n}")),
            "{screen}"
        );
    }

    tmux.keys(&["k", "k", "a", "a", "a"]);
    tmux.wait_for("3/3 accepted", Duration::from_secs(10));

    tmux.keys(&["x"]);
    let screen = tmux.wait_for("Enter writes", Duration::from_secs(10));
    let expected = work.path().join("he-walks-forward-then-jumps-then.bvh");
    assert!(
        screen.contains("he-walks-forward-then-jumps-then.bvh"),
        "{screen}"
    );
    tmux.keys(&["Enter"]);
    // The log line names the motion written and its Phys-Err.
    let screen = tmux.wait_for("Wrote ", Duration::from_secs(30));
    assert!(screen.contains("kinematic motion, Phys-Err"), "{screen}");

    // Exported and nothing unsaved: q quits at once, and the terminal is back.
    tmux.keys(&["q"]);
    let screen = tmux.wait_for("icmpg-exited-", Duration::from_secs(10));
    assert!(screen.contains("icmpg-exited-0"), "{screen}");

    // Quitting had the engine save its own session, accepts included.
    let sessions: Vec<_> = std::fs::read_dir(home.path().join("data/sessions"))
        .expect("the sessions folder")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    assert_eq!(sessions.len(), 1, "{sessions:?}");
    let saved: icmpg::mpg::Session =
        serde_json::from_str(&std::fs::read_to_string(&sessions[0]).expect("read the session"))
            .expect("a session file");
    assert_eq!(saved.segments.len(), 3);
    assert!(
        saved
            .segments
            .iter()
            .all(|s| s.status == icmpg::mpg::SegmentStatus::Accepted),
        "{:?}",
        saved.segments.iter().map(|s| s.status).collect::<Vec<_>>()
    );

    // A fresh start opens the saved session and exports it with no run.
    std::fs::remove_file(&expected).expect("remove the first export");
    let reopened = tmux.run(&["respawn-pane", "-k", "-t", "e2e", &launch("icmpg-reopened")]);
    assert!(reopened.status.success(), "tmux respawn-pane");
    tmux.wait_for("Type what the body should do", Duration::from_secs(20));
    // Tab, not Esc: Esc and a letter sent together read as Alt+letter.
    tmux.keys(&["Tab"]);
    tmux.keys(&["o"]);
    tmux.wait_for("▶ he walks forward, then", Duration::from_secs(10));
    tmux.keys(&["Enter"]);
    tmux.wait_for("Opened session", Duration::from_secs(10));
    tmux.keys(&["x"]);
    tmux.wait_for("Enter writes", Duration::from_secs(10));
    tmux.keys(&["Enter"]);
    tmux.wait_for("Wrote ", Duration::from_secs(120));
    tmux.keys(&["q"]);
    let screen = tmux.wait_for("icmpg-reopened-", Duration::from_secs(10));
    assert!(screen.contains("icmpg-reopened-0"), "{screen}");

    let motion = read_bvh(&expected, &BvhReadOptions::default()).expect("the export reads back");
    assert!(motion.is_finite());
    // Three segments of at least a second each, at the export rate.
    assert!(motion.duration() > 3.0, "{} s", motion.duration());
    let joints = motion.joints();
    let lowest = joints
        .iter()
        .flat_map(|f| f.iter().map(|p| p.y))
        .fold(f32::INFINITY, f32::min);
    assert!(
        lowest > -0.1,
        "the body stays above the floor: lowest joint {lowest} m"
    );
}
