//! `icmpg config init|path|show` on the real binary, in a throwaway ICMPG_HOME.

use crate::common::icmpg;
use std::process::Output;

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).trim().to_string()
}

#[test]
fn path_init_and_show_use_the_config_dir_under_icmpg_home() {
    let home = crate::common::temp_home();
    let want = home.path().join("config/config.toml");
    let path = icmpg(home.path(), &["config", "path"]);
    assert!(path.status.success());
    assert_eq!(stdout(&path), want.display().to_string());
    assert!(!want.exists(), "`path` only prints");

    let init = icmpg(home.path(), &["config", "init"]);
    assert!(
        init.status.success(),
        "{}",
        String::from_utf8_lossy(&init.stderr)
    );
    let written = std::fs::read_to_string(&want).unwrap();
    assert!(
        written.contains("[export]") && written.contains("fps = 30.0"),
        "{written}"
    );

    let again = icmpg(home.path(), &["config", "init"]);
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    assert!(
        icmpg(home.path(), &["config", "init", "--force"])
            .status
            .success()
    );

    let show = icmpg(home.path(), &["config", "show"]);
    assert!(show.status.success());
    assert!(stdout(&show).contains("bvh_units = \"m\""));
}

#[test]
fn a_broken_settings_file_is_an_error_naming_key_and_line() {
    let home = crate::common::temp_home();
    let file = home.path().join("mine.toml");
    std::fs::write(&file, "[export]\n\nbvh_units = \"inches\"\n").unwrap();
    let out = icmpg(
        home.path(),
        &["--config", file.to_str().unwrap(), "config", "show"],
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("mine.toml:3: key `export.bvh_units`"), "{err}");
    assert!(err.contains("inches"), "{err}");
}

/// `bench physics` steps the humanoid the settings file describes, and its
/// flags go over the file.
#[test]
fn bench_physics_runs_the_settings_files_humanoid() {
    let home = crate::common::temp_home();
    let file = home.path().join("light.toml");
    std::fs::write(&file, "[physics]\nhumanoid = \"light\"\nsubsteps = 3\n").unwrap();
    let file = file.to_str().unwrap();
    let first_figure = |args: &[&str]| -> serde_json::Value {
        let out = crate::common::ok(icmpg(home.path(), args));
        let line = stdout(&out).lines().next().unwrap_or_default().to_string();
        serde_json::from_str(&line).unwrap_or_else(|e| panic!("{line}: {e}"))
    };
    let bench = ["bench", "physics", "--repeats", "1", "--json"];
    let full = first_figure(&bench);
    let light = first_figure(&[&["--config", file][..], &bench].concat());
    let flagged =
        first_figure(&[&["--config", file][..], &bench, &["--humanoid", "full"]].concat());
    let shape = |f: &serde_json::Value| (f["bodies"].as_u64(), f["step_hz"].as_f64());
    assert_eq!(shape(&full), (Some(22), Some(120.0)), "{full}");
    assert_eq!(shape(&light), (Some(15), Some(90.0)), "{light}");
    assert_eq!(shape(&flagged), (Some(22), Some(90.0)), "{flagged}");
    assert_ne!(full["mean_reward"], light["mean_reward"]);
    assert_eq!(light["fell"], false);
}
