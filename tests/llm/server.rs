//! The planner and generator against a real HTTP server on loopback.

use crate::common::llm_server::{
    Answer, Server, asked_n, completion, last_user_message, refused_url,
};
use icmpg::llm::client::ChatClient;
use icmpg::llm::offline::{ActionIndex, OfflinePlanner};
use icmpg::llm::prompt::Templates;
use icmpg::llm::remote::{OpenAiGenerator, OpenAiPlanner};
use icmpg::llm::{
    BackendKind, Demonstration, GenerateRequest, Generator, GeneratorMode, LlmError, LlmSettings,
    Plan, Planner, Segment,
};
use serde_json::json;
use std::sync::Arc;
use std::time::{Duration, Instant};

fn actions() -> ActionIndex {
    let mut actions = ActionIndex::new();
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    actions.add_action(
        "walk_forward",
        "walks forward",
        &s(&["strolls"]),
        &s(&["he walks forward"]),
        60,
        false,
    );
    actions.add_action(
        "jump",
        "jumps in place",
        &s(&["hops"]),
        &s(&["he jumps up"]),
        32,
        false,
    );
    actions.add_action("wave", "waves", &[], &s(&["he waves his hand"]), 48, true);
    actions
}

fn settings(base_url: &str) -> LlmSettings {
    LlmSettings {
        backend: BackendKind::Openai,
        base_url: base_url.to_string(),
        model: "test-model".to_string(),
        api_key_env: "ICMPG_TEST_NO_SUCH_KEY".to_string(),
        timeout_secs: 2.0,
        retries: 2,
        backoff_ms: 10,
        ..LlmSettings::default()
    }
}

fn planner(settings: &LlmSettings) -> OpenAiPlanner {
    let client = Arc::new(ChatClient::new(settings).unwrap());
    OpenAiPlanner::new(
        client,
        Arc::new(Templates::shipped()),
        OfflinePlanner::new(actions()),
        settings.temperature,
        settings.top_p,
    )
}

fn generator(settings: &LlmSettings, per_reply: usize) -> OpenAiGenerator {
    let client = Arc::new(ChatClient::new(settings).unwrap());
    OpenAiGenerator::new(
        client,
        Arc::new(Templates::shipped()),
        settings.generator_mode,
        per_reply,
    )
}

fn request(candidates: usize) -> GenerateRequest {
    GenerateRequest {
        plan: Plan {
            segments: vec![Segment::new("he jumps in place", "jump", 32)],
            cot: String::new(),
        },
        segment: 0,
        prefix: vec![],
        segment_tokens: vec![5],
        a_dem: vec![("jump".into(), vec![5, 6, 7, 8])],
        s_dem: vec![Demonstration {
            text: "he hops".into(),
            action: Some("jump".into()),
            side: None,
            tokens: vec![5, 6, 9],
        }],
        vocabulary: 16,
        candidates,
        horizon: 4,
        temperature: 0.6,
        top_p: 0.9,
        seed: 3,
    }
}

fn answer(content: &str) -> Answer {
    Answer::Json(200, completion(&[content]))
}

const GOOD_PLAN: &str =
    r#"{"CoT": "walk, then jump twice", "Motions": "he walks forward, he jumps in place twice"}"#;

#[tokio::test]
async fn a_good_plan_is_read_and_the_request_carries_model_knobs_and_key() {
    let server = Server::start(|_, _| answer(GOOD_PLAN)).await;
    // SAFETY: only this test reads this variable name.
    unsafe { std::env::set_var("ICMPG_TEST_KEY_GOOD_PLAN", "sk-test-42") };
    let settings = LlmSettings {
        api_key_env: "ICMPG_TEST_KEY_GOOD_PLAN".into(),
        ..settings(&server.base_url)
    };
    let plan = planner(&settings)
        .plan("walk forward and then jump two times")
        .await
        .unwrap();
    let actions: Vec<&str> = plan.segments.iter().map(|s| s.action.as_str()).collect();
    assert_eq!(actions, ["walk_forward", "jump"]);
    assert_eq!(plan.segments[1].frames, 64, "twice the jump's 32 frames");
    assert!(plan.segments.iter().all(|s| s.flag.is_none()), "{plan:?}");
    assert_eq!(plan.cot, "walk, then jump twice");
    let seen = server.seen();
    assert_eq!(seen.len(), 1);
    assert_eq!(
        (seen[0].method.as_str(), seen[0].path.as_str()),
        ("POST", "/v1/chat/completions")
    );
    assert_eq!(seen[0].authorization.as_deref(), Some("Bearer sk-test-42"));
    assert_eq!(seen[0].body["model"], "test-model");
    assert!((seen[0].body["temperature"].as_f64().unwrap() - 0.6).abs() < 1e-6);
    assert!((seen[0].body["top_p"].as_f64().unwrap() - 0.9).abs() < 1e-6);
    let prompt = last_user_message(&seen[0]);
    assert!(
        prompt.contains("- jump: he jumps in place")
            && prompt.contains("walk forward and then jump two times")
    );
}

#[tokio::test]
async fn no_key_variable_sends_no_authorization() {
    let server = Server::start(|_, _| answer(GOOD_PLAN)).await;
    planner(&settings(&server.base_url))
        .plan("walk")
        .await
        .unwrap();
    assert_eq!(server.seen()[0].authorization, None);
}

#[tokio::test]
async fn fenced_json_and_prose_around_json_are_read() {
    let fenced = format!("```json\n{GOOD_PLAN}\n```");
    let server = Server::start(move |_, _| answer(&fenced)).await;
    let plan = planner(&settings(&server.base_url))
        .plan("walk then jump")
        .await
        .unwrap();
    assert_eq!(plan.segments.len(), 2);
    assert_eq!(server.seen().len(), 1, "no re-ask for a fenced reply");

    let prose = "Let me think. The person jumps.\n{\"CoT\": \"jumping\", 'Candidate motion tokens': [['mt5','mt6','mt7','mt8'],]}\nHope this helps!";
    let server = Server::start(move |_, _| answer(prose)).await;
    let out = generator(&settings(&server.base_url), 1)
        .propose(&request(1))
        .await
        .unwrap();
    assert_eq!(out.candidates, vec![vec![5, 6, 7, 8]]);
    assert!(out.warnings.is_empty(), "{:?}", out.warnings);
}

#[tokio::test]
async fn garbage_is_re_asked_once_quoting_the_error_then_planned_offline() {
    let server = Server::start(|_, _| answer("I like turtles.")).await;
    let plan = planner(&settings(&server.base_url))
        .plan("walk forward, then wave")
        .await
        .unwrap();
    let seen = server.seen();
    assert_eq!(seen.len(), 2, "one re-ask");
    assert!(
        last_user_message(&seen[1]).contains("no JSON object"),
        "{}",
        last_user_message(&seen[1])
    );
    let actions: Vec<&str> = plan.segments.iter().map(|s| s.action.as_str()).collect();
    assert_eq!(actions, ["walk_forward", "wave"]);
    assert!(plan.segments.iter().all(|s| {
        s.flag
            .as_deref()
            .is_some_and(|f| f.contains("planned offline"))
    }));
}

#[tokio::test]
async fn a_re_ask_that_succeeds_is_used() {
    let server = Server::start(|_, i| {
        if i == 0 {
            answer("{\"CoT\": ")
        } else {
            answer(GOOD_PLAN)
        }
    })
    .await;
    let plan = planner(&settings(&server.base_url))
        .plan("walk then jump")
        .await
        .unwrap();
    assert_eq!(server.seen().len(), 2);
    assert!(plan.segments.iter().all(|s| s.flag.is_none()));
}

#[tokio::test]
async fn garbage_candidates_fall_back_to_the_offline_sampler_with_a_warning() {
    let server = Server::start(|_, _| answer("mt5 mt6 maybe?")).await;
    let out = generator(&settings(&server.base_url), 1)
        .propose(&request(3))
        .await
        .unwrap();
    assert_eq!(out.candidates.len(), 3);
    assert!(out.candidates.iter().flatten().all(|t| *t < 16));
    assert!(
        out.warnings.iter().any(|w| w.contains("sampled offline")),
        "{:?}",
        out.warnings
    );
    assert_eq!(
        server.seen().len(),
        1 + 2 + 1,
        "three replies asked for, then one re-ask"
    );
}

#[tokio::test]
async fn a_hallucinated_token_is_dropped_and_counted() {
    let reply = r#"{"CoT": "", "Candidate motion tokens": [["mt5", "mt99", "mt6", "mt7"]]}"#;
    let server = Server::start(move |_, _| answer(reply)).await;
    let out = generator(&settings(&server.base_url), 1)
        .propose(&request(1))
        .await
        .unwrap();
    assert_eq!(out.candidates, vec![vec![5, 6, 7]]);
    assert_eq!(out.dropped_tokens, 1);
    assert!(out.warnings.iter().any(|w| w.contains("mt99")));
}

#[tokio::test]
async fn a_planned_verb_outside_the_action_set_is_mapped_and_flagged() {
    let reply = r#"{"CoT": "", "Motions": ["he juggles", "he hops"]}"#;
    let server = Server::start(move |_, _| answer(reply)).await;
    let plan = planner(&settings(&server.base_url))
        .plan("juggle then hop")
        .await
        .unwrap();
    assert_eq!(plan.segments.len(), 2);
    assert!(
        plan.segments[0]
            .flag
            .as_deref()
            .is_some_and(|f| f.contains("not in the action set"))
    );
    assert_eq!(plan.segments[1].action, "jump");
    assert!(
        plan.segments[1]
            .flag
            .as_deref()
            .is_some_and(|f| f.contains("read as jump"))
    );
}

#[tokio::test]
async fn a_500_then_a_200_is_retried_and_a_429_too() {
    let server = Server::start(|_, i| match i {
        0 => Answer::Text(500, "{\"error\": \"overloaded\"}".into()),
        1 => Answer::Text(429, "{\"error\": \"slow down\"}".into()),
        _ => answer(GOOD_PLAN),
    })
    .await;
    let plan = planner(&settings(&server.base_url))
        .plan("walk then jump")
        .await
        .unwrap();
    assert_eq!(plan.segments.len(), 2);
    assert_eq!(server.seen().len(), 3);
}

#[tokio::test]
async fn a_400_is_not_retried_and_names_the_status() {
    let server =
        Server::start(|_, _| Answer::Text(400, "{\"error\": \"model not found\"}".into())).await;
    let err = planner(&settings(&server.base_url))
        .plan("walk")
        .await
        .unwrap_err();
    assert!(matches!(err, LlmError::Http { status: 400, .. }), "{err}");
    assert!(err.to_string().contains("model not found"));
    assert_eq!(server.seen().len(), 1);
}

#[tokio::test]
async fn a_hang_past_the_time_out_is_a_clear_error() {
    let server = Server::start(|_, _| Answer::Hang(Duration::from_secs(5))).await;
    let settings = LlmSettings {
        timeout_secs: 0.3,
        retries: 1,
        ..settings(&server.base_url)
    };
    let started = Instant::now();
    let err = planner(&settings).plan("walk").await.unwrap_err();
    assert!(
        started.elapsed() < Duration::from_secs(3),
        "{:?}",
        started.elapsed()
    );
    assert!(
        matches!(err, LlmError::Timeout { attempts: 2, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("timeout_secs"));
    assert_eq!(server.seen().len(), 2);
}

#[tokio::test]
async fn a_refused_connection_says_what_to_do() {
    let url = refused_url().await;
    let err = planner(&settings(&url)).plan("walk").await.unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, LlmError::Unreachable { .. }), "{text}");
    assert!(
        text.contains(&url) && text.contains("--llm offline"),
        "{text}"
    );
}

#[tokio::test]
async fn n_is_used_where_the_server_honours_it() {
    let server = Server::start(|seen, _| {
        let n = asked_n(seen);
        let contents: Vec<String> = (0..n)
            .map(|i| {
                format!(
                    r#"{{"Candidate motion tokens": [["mt{}", "mt6", "mt7", "mt8"]]}}"#,
                    i + 1
                )
            })
            .collect();
        let refs: Vec<&str> = contents.iter().map(String::as_str).collect();
        Answer::Json(200, completion(&refs))
    })
    .await;
    let out = generator(&settings(&server.base_url), 1)
        .propose(&request(4))
        .await
        .unwrap();
    assert_eq!(out.candidates.len(), 4);
    let seen = server.seen();
    assert_eq!(seen.len(), 1);
    assert_eq!(asked_n(&seen[0]), 4);
}

#[tokio::test]
async fn parallel_requests_make_up_for_a_server_that_ignores_n() {
    let server = Server::start(|_, i| {
        answer(&format!(
            r#"{{"Candidate motion tokens": [["mt{}", "mt6"], ["mt9", "mt8"]]}}"#,
            i % 16
        ))
    })
    .await;
    let generator = generator(&settings(&server.base_url), 2);
    let out = generator.propose(&request(6)).await.unwrap();
    assert_eq!(out.candidates.len(), 6);
    assert_eq!(
        server.seen().len(),
        3,
        "one with n = 3, then two single requests"
    );
    assert_eq!(asked_n(&server.seen()[0]), 3);
    assert!(last_user_message(&server.seen()[0]).contains("Propose 2 candidate"));
    generator.propose(&request(6)).await.unwrap();
    let later = &server.seen()[3..];
    assert_eq!(later.len(), 3);
    assert!(
        later.iter().all(|s| asked_n(s) == 1),
        "the server's n is remembered"
    );
}

#[tokio::test]
async fn the_fine_tuned_mode_asks_for_one_candidate_in_the_short_format() {
    let reply =
        r#"{"CoT": "", "Candidate motion tokens": [["mt6", "mt7", "mt8", "mt5"], ["mt1"]]}"#;
    let server = Server::start(move |_, _| answer(reply)).await;
    let settings = LlmSettings {
        generator_mode: GeneratorMode::FineTuned,
        ..settings(&server.base_url)
    };
    let out = generator(&settings, 1).propose(&request(10)).await.unwrap();
    assert_eq!(out.candidates, vec![vec![6, 7, 8, 5]]);
    let seen = server.seen();
    assert_eq!((seen.len(), asked_n(&seen[0])), (1, 1));
    assert!(
        last_user_message(&seen[0]).starts_with("Motion: he jumps in place\nTokens so far: mt5\n")
    );
}

#[tokio::test]
async fn the_server_lists_its_models() {
    let server = Server::start(|seen, _| {
        assert_eq!(
            (seen.method.as_str(), seen.path.as_str()),
            ("GET", "/v1/models")
        );
        Answer::Json(
            200,
            json!({"object": "list", "data": [{"id": "llama3.1"}, {"id": "qwen2.5"}]}),
        )
    })
    .await;
    let client = ChatClient::new(&settings(&server.base_url)).unwrap();
    assert_eq!(client.models().await.unwrap(), ["llama3.1", "qwen2.5"]);
}
