//! The log file in the data dir: `--log-level` and `[log] level` decide what
//! reaches it, and `icmpg doctor` says where it is.

use crate::common::{icmpg, temp_home};

fn read(path: &std::path::Path) -> String {
    std::fs::read_to_string(path).unwrap_or_default()
}

#[test]
fn the_log_level_decides_what_reaches_the_log_file_doctor_names() {
    let home = temp_home();
    let log = home.path().join("data/icmpg.log");
    let doctor = icmpg(home.path(), &["doctor"]);
    let shown = String::from_utf8_lossy(&doctor.stdout);
    assert!(
        shown.contains(&format!("Log: {}", log.display())),
        "{shown}"
    );
    assert!(
        read(&log).is_empty(),
        "at the default level only warnings are logged"
    );

    let run = icmpg(home.path(), &["--log-level", "info", "config", "path"]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let after_flag = read(&log);
    assert!(
        after_flag.contains("INFO") && after_flag.contains("started: --log-level info config path"),
        "{after_flag}"
    );

    let settings = home.path().join("config/config.toml");
    std::fs::create_dir_all(settings.parent().unwrap()).unwrap();
    std::fs::write(&settings, "[log]\nlevel = \"info\"\n").unwrap();
    icmpg(home.path(), &["config", "path"]);
    let after_setting = read(&log);
    assert!(
        after_setting.len() > after_flag.len() && after_setting.ends_with("started: config path\n"),
        "{after_setting}"
    );
    icmpg(home.path(), &["--log-level", "off", "config", "path"]);
    assert_eq!(read(&log), after_setting, "the flag wins over the setting");

    let bad = icmpg(home.path(), &["--log-level", "loud", "config", "path"]);
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("loud") && err.contains("trace"), "{err}");
}
