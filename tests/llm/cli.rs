//! `icmpg doctor` and `icmpg library export-sft`, run as the real binary.

use crate::common::icmpg;
use crate::common::llm_server::{Answer, Server, refused_url};
use serde_json::{Value, json};
use std::process::Output;

fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

#[tokio::test(flavor = "multi_thread")]
async fn doctor_lists_the_servers_models_and_onnx_runtime() {
    let server = Server::start(|_, _| {
        Answer::Json(
            200,
            json!({"object": "list", "data": [{"id": "llama3.1"}, {"id": "qwen2.5"}]}),
        )
    })
    .await;
    let home = crate::common::temp_home();
    let url = server.base_url.clone();
    let out = tokio::task::spawn_blocking(move || {
        icmpg(
            home.path(),
            &[
                "doctor",
                "--llm",
                "openai",
                "--base-url",
                &url,
                "--model",
                "qwen2.5",
            ],
        )
    })
    .await
    .unwrap();
    let shown = text(&out);
    assert!(out.status.success(), "{shown}");
    assert!(shown.contains("models: llama3.1, qwen2.5"), "{shown}");
    assert!(shown.contains("ONNX Runtime: "), "{shown}");
    assert!(!shown.contains("warning"), "{shown}");
    assert_eq!(server.seen()[0].path, "/v1/models");
}

#[tokio::test(flavor = "multi_thread")]
async fn doctor_fails_clearly_when_the_configured_server_is_down() {
    let url = refused_url().await;
    let home = crate::common::temp_home();
    let config = home.path().join("settings.toml");
    std::fs::write(
        &config,
        format!("[llm]\nbackend = \"openai\"\nbase_url = \"{url}\"\nretries = 0\n"),
    )
    .unwrap();
    let config = config.to_string_lossy().to_string();
    let out =
        tokio::task::spawn_blocking(move || icmpg(home.path(), &["--config", &config, "doctor"]))
            .await
            .unwrap();
    let shown = text(&out);
    assert!(!out.status.success(), "{shown}");
    assert!(
        shown.contains("no server answered") && shown.contains("--llm offline"),
        "{shown}"
    );
}

#[test]
fn doctor_with_the_offline_backend_still_reports_and_succeeds() {
    let home = crate::common::temp_home();
    let out = icmpg(
        home.path(),
        &["doctor", "--base-url", "http://127.0.0.1:9/v1"],
    );
    let shown = text(&out);
    assert!(out.status.success(), "{shown}");
    assert!(shown.contains("LLM backend: offline"), "{shown}");
    assert!(
        shown.contains("Server: no server answered at http://127.0.0.1:9/v1"),
        "{shown}"
    );
}

#[test]
fn export_sft_writes_planner_and_generator_pairs_that_read_back() {
    let home = crate::common::temp_home();
    let file = home.path().join("pairs.jsonl");
    let out = icmpg(
        home.path(),
        &["library", "export-sft", file.to_str().unwrap()],
    );
    assert!(out.status.success(), "{}", text(&out));
    let written = std::fs::read_to_string(&file).unwrap();
    let (mut planner, mut generator) = (0, 0);
    for line in written.lines() {
        let pair: Value = serde_json::from_str(line).unwrap();
        let messages = pair["messages"].as_array().unwrap();
        assert_eq!(messages.len(), 2);
        assert_eq!(
            (messages[0]["role"].as_str(), messages[1]["role"].as_str()),
            (Some("user"), Some("assistant"))
        );
        let reply = messages[1]["content"].as_str().unwrap();
        if let Ok(plan) = icmpg::llm::parse::planner_reply(reply) {
            let verbs: Vec<String> = icmpg::library::actions::ActionSet::builtin()
                .iter()
                .map(|a| format!("he {}", a.verb))
                .collect();
            assert!(
                plan.motions.iter().all(|m| verbs.contains(m)),
                "{:?}",
                plan.motions
            );
            planner += 1;
        } else {
            let read = icmpg::llm::parse::generator_reply(reply, 4096).unwrap();
            assert_eq!(read.candidates.len(), 1);
            assert!((1..=4).contains(&read.candidates[0].len()));
            generator += 1;
        }
    }
    let clips = icmpg::library::Library::builtin().clips.len();
    assert_eq!(planner, clips, "one planner pair per labelled clip");
    assert!(generator > planner, "{generator} generator pairs");
    assert!(text(&out).contains(&format!("{planner} planner, {generator} generator")));
    let bad = icmpg(
        home.path(),
        &["library", "export-sft", "/no/such/dir/pairs.jsonl"],
    );
    assert!(!bad.status.success());
    assert!(
        text(&bad).contains("/no/such/dir/pairs.jsonl"),
        "{}",
        text(&bad)
    );
}
