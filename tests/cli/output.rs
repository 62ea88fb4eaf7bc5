//! The binary's output when its reader goes away.

use std::process::Stdio;

/// `icmpg bench physics | head -1`: the reader has what it wanted and
/// closed the pipe; the run ends as a success with nothing said about it.
#[test]
fn a_closed_output_pipe_ends_the_run_quietly() {
    let home = crate::common::temp_home();
    let mut child = crate::common::command(home.path())
        .args(["bench", "physics", "--repeats", "1"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    // Closed before the first figure is written (the walk takes a while).
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("the binary ends");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{:?}: {err}", out.status);
    assert!(!err.contains("Broken pipe"), "{err}");
}

/// `icmpg config show | head -1` and the like, for commands that print at
/// once: they end as quietly as the long ones. The pipe's read end is closed
/// before the binary starts, so its very first write finds no reader.
#[test]
fn a_pipe_closed_before_the_first_line_ends_every_command_quietly() {
    let home = crate::common::temp_home();
    for args in [
        &["config", "show"][..],
        &["config", "path"],
        &["sessions"],
        &["library", "list"],
    ] {
        let (reader, writer) = std::io::pipe().expect("a pipe");
        drop(reader);
        let out = crate::common::command(home.path())
            .args(args)
            .stdout(writer)
            .output()
            .expect("the binary runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{args:?}: {:?}: {err}", out.status);
        assert!(err.is_empty(), "{args:?}: {err}");
    }
}
