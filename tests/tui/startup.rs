//! Starting up as a person does: the real binary in tmux, typing at once.

use crate::tmux::{Tmux, shell_quote};
use std::path::Path;
use std::time::Duration;

#[test]
fn a_prompt_typed_50_ms_after_launch_lands_in_the_editor_in_order() {
    if !crate::common::require_tmux() {
        return;
    }
    let home = crate::common::temp_home();
    let tmux = Tmux::new("startup");
    let command = format!(
        "env ICMPG_HOME={} TERM=xterm-256color {}; sleep 600",
        shell_quote(home.path()),
        shell_quote(Path::new(crate::common::BIN))
    );
    tmux.start(&command, None);
    // Before the first frame is likely drawn: these keys wait in the
    // terminal and must come out in the editor, none lost, none reordered.
    std::thread::sleep(Duration::from_millis(50));
    tmux.type_text("he jumps");
    tmux.type_text(" ax");
    let screen = tmux.wait_for("he jumps ax", Duration::from_secs(20));
    // It is in the prompt editor, not run: the plan panel is still empty.
    assert!(
        screen.contains("The plan appears here"),
        "typed into the editor, nothing ran:\n{screen}"
    );
    assert!(
        !screen.contains("Type what the body should do"),
        "the placeholder gave way to the text:\n{screen}"
    );
}
