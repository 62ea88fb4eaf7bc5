//! A private tmux server that runs the real binary in a pane, for tests that
//! drive the TUI by keys as a person would.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

/// A tmux server of our own, killed when the test ends however it ends.
pub struct Tmux {
    socket: String,
}

impl Tmux {
    /// A server named after the test and this process.
    pub fn new(name: &str) -> Tmux {
        Tmux {
            socket: format!("icmpg-{name}-{}", std::process::id()),
        }
    }

    pub fn run(&self, args: &[&str]) -> std::process::Output {
        Command::new("tmux")
            .arg("-L")
            .arg(&self.socket)
            .args(args)
            .output()
            .expect("tmux runs")
    }

    /// Starts `command` in a detached 160x48 pane, in `cwd` when given;
    /// fails the test when tmux cannot.
    pub fn start(&self, command: &str, cwd: Option<&Path>) {
        let cwd = cwd.map(|d| d.display().to_string());
        let mut args = vec!["new-session", "-d", "-s", "e2e", "-x", "160", "-y", "48"];
        if let Some(dir) = &cwd {
            args.extend(["-c", dir.as_str()]);
        }
        args.push(command);
        let started = self.run(&args);
        assert!(
            started.status.success(),
            "tmux new-session: {}",
            String::from_utf8_lossy(&started.stderr)
        );
    }

    pub fn screen(&self) -> String {
        String::from_utf8_lossy(&self.run(&["capture-pane", "-p", "-t", "e2e"]).stdout).into_owned()
    }

    pub fn keys(&self, keys: &[&str]) {
        let mut args = vec!["send-keys", "-t", "e2e"];
        args.extend_from_slice(keys);
        assert!(self.run(&args).status.success(), "send-keys {keys:?}");
    }

    pub fn type_text(&self, text: &str) {
        assert!(
            self.run(&["send-keys", "-t", "e2e", "-l", text])
                .status
                .success()
        );
    }

    /// Waits until the screen shows `text`; fails with the screen if it never does.
    pub fn wait_for(&self, text: &str, timeout: Duration) -> String {
        let start = Instant::now();
        loop {
            let screen = self.screen();
            if screen.contains(text) {
                return screen;
            }
            assert!(
                start.elapsed() < timeout,
                "waited {timeout:?} for {text:?}; the screen shows:\n{screen}"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = self.run(&["kill-server"]);
    }
}

pub fn shell_quote(path: &Path) -> String {
    format!("'{}'", path.display().to_string().replace('\'', "'\\''"))
}
