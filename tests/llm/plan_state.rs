//! Plans keep the body's posture, sides, counts and every clause: the offline
//! planner on the built-in action set, and a model's plan over a loopback
//! server checked and repaired by the same rules.

use crate::common::llm_server::{Answer, Server, completion};
use icmpg::library::actions::ActionSet;
use icmpg::llm::client::ChatClient;
use icmpg::llm::offline::{ActionIndex, OfflinePlanner};
use icmpg::llm::prompt::Templates;
use icmpg::llm::remote::OpenAiPlanner;
use icmpg::llm::{BackendKind, LlmError, LlmSettings, Plan, Planner, Posture, PropKind, Side};
use std::sync::Arc;

fn offline() -> OfflinePlanner {
    OfflinePlanner::new(ActionIndex::from_action_set(ActionSet::builtin()))
}

fn actions(plan: &Plan) -> Vec<&str> {
    plan.segments.iter().map(|s| s.action.as_str()).collect()
}

/// Every segment starts in the posture the one before ended in, from standing.
fn assert_chained(plan: &Plan) {
    let mut at = Posture::Standing;
    for s in &plan.segments {
        assert_eq!(s.detail.start_posture, at, "{}: {plan:?}", s.action);
        at = s.detail.end_posture;
    }
}

#[test]
fn waits_hold_the_posture_and_standing_up_starts_from_it() {
    let p = offline();
    for (prompt, want) in [
        (
            "sit down, wait, then stand up",
            &["sit_down", "sit_idle", "stand_up"][..],
        ),
        (
            "kneel, stay there, then get up and walk away",
            &["kneel", "kneel_idle", "rise_from_kneel", "walk_forward"],
        ),
        ("lie down, then get up", &["lie_down", "get_up_from_lying"]),
        (
            "lie on the ground, then get back up",
            &["lie_down", "get_up_from_lying"],
        ),
        (
            "sits on the floor, rests, then rises",
            &["sit_down", "sit_idle", "stand_up"],
        ),
        ("kneel, hold it, then stand", &["kneel", "kneel_idle"]),
    ] {
        let plan = p.plan_text(prompt).unwrap();
        let got = actions(&plan);
        assert!(got.starts_with(want), "{prompt}: {got:?}");
        assert_chained(&plan);
        assert!(plan.segments.iter().all(|s| !s.detail.inserted), "{prompt}");
    }
    let plan = p
        .plan_text("sit down on a chair, wait, then stand up and stretch")
        .unwrap();
    assert_eq!(
        &actions(&plan)[..3],
        ["sit_chair", "sit_chair_idle", "rise_from_chair"]
    );
    assert!(actions(&plan)[3].ends_with("stretch"), "{plan:?}");
    for s in &plan.segments[..3] {
        assert_eq!(
            s.detail.prop.map(|p| p.kind),
            Some(PropKind::Seat),
            "{}",
            s.action
        );
    }
    let floor = p.plan_text("sits on the floor").unwrap();
    assert_eq!(floor.segments[0].detail.prop, None, "the floor is no seat");
    // A box is fitted under the feet that step onto it, not to a box carried.
    let prop = |text: &str| {
        let plan = p.plan_text(text).unwrap();
        let s = &plan.segments[0];
        (s.action.clone(), s.detail.prop.map(|p| p.kind))
    };
    assert_eq!(
        prop("he climbs onto a box"),
        ("step_up".to_string(), Some(PropKind::Box))
    );
    assert_eq!(prop("he steps up onto the step").1, Some(PropKind::Box));
    let (lifted, carried) = prop("he lifts a heavy box");
    assert!(
        lifted != "step_up" && carried.is_none(),
        "{lifted} {carried:?}"
    );
    let plan = p.plan_text("sit down, then wave").unwrap();
    assert_eq!(actions(&plan), ["sit_down", "stand_up", "wave"]);
    assert!(plan.segments[1].detail.inserted);
    assert_chained(&plan);
}

#[test]
fn side_count_and_duration_are_fields_not_words() {
    let p = offline();
    let plan = p.plan_text("a person waves with the left hand").unwrap();
    let wave = &plan.segments[0];
    assert_eq!(
        (wave.action.as_str(), wave.text.as_str()),
        ("wave", "he waves")
    );
    assert_eq!(wave.detail.side, Some(Side::Left));
    let kick = &p.plan_text("kicks with the left foot").unwrap().segments[0];
    assert_eq!(
        (kick.action.as_str(), kick.detail.side),
        ("kick", Some(Side::Left))
    );
    let plan = p
        .plan_text("jump three times, then walk forward for 4 seconds")
        .unwrap();
    assert_eq!(plan.segments[0].detail.count, Some(3));
    assert_eq!(plan.segments[1].detail.seconds, Some(4.0));
    let once = p.plan_text("jump").unwrap().segments[0].frames;
    assert!(plan.segments[0].frames >= 3 * once - 8, "{plan:?}");
    assert_eq!(plan.segments[1].frames, 120);
    // One arm named is the one-armed raise, on that side; both stay both.
    for (prompt, action, side) in [
        ("raises the right arm", "raise_arm", Some(Side::Right)),
        ("raise your left hand", "raise_arm", Some(Side::Left)),
        ("raises both arms", "raise_arms", None),
        ("he raises his arms above his head", "raise_arms", None),
    ] {
        let s = &p.plan_text(prompt).unwrap().segments[0];
        assert_eq!(
            (s.action.as_str(), s.detail.side),
            (action, side),
            "{prompt}"
        );
    }
    // A side-less action takes no side even where one is named.
    let squat = &p.plan_text("squat on the left").unwrap().segments[0];
    assert_eq!(squat.detail.side, None);
}

#[test]
fn caption_phrasings_of_the_newer_actions_plan_them() {
    let p = offline();
    for (prompt, action) in [
        ("a person wipes the table", "wipe"),
        ("he swings a golf club", "golf_swing"),
        ("a person plays the violin", "play_violin"),
        ("he plays the guitar", "play_guitar"),
        ("someone drinks from a cup", "drink"),
        ("a person talks on the phone", "phone_call"),
        ("he throws a ball overhand", "throw_overhand"),
        ("a person catches a ball", "catch"),
        ("a person swims", "swim"),
        ("he crawls on his hands and knees", "crawl"),
        ("a person does a cartwheel", "cartwheel"),
        ("he rolls forward", "forward_roll"),
        ("a person pushes a heavy box", "push"),
        ("he pulls a rope", "pull"),
        ("a person stomps his left foot", "stomp"),
        ("he salutes", "salute"),
        ("a person claps above the head", "clap_overhead"),
    ] {
        let plan = p.plan_text(prompt).unwrap();
        let chosen: Vec<&str> = plan
            .segments
            .iter()
            .filter(|s| !s.detail.inserted)
            .map(|s| s.action.as_str())
            .collect();
        assert_eq!(chosen, [action], "{prompt}: {plan:?}");
    }
    // Being pushed is still answered by steps, not by pushing.
    let plan = p.plan_text("a person is pushed back").unwrap();
    assert_eq!(actions(&plan), ["walk_backward"]);
}

#[test]
fn no_clause_is_dropped_and_approximations_say_so() {
    let p = offline();
    let plan = p.plan_text("do a cartwheel").unwrap();
    assert_eq!(actions(&plan), ["cartwheel"]);
    assert!(plan.segments[0].detail.warnings.is_empty(), "{plan:?}");
    let plan = p.plan_text("he juggles three balls, then bows").unwrap();
    assert_eq!(actions(&plan), ["throw", "bow"]);
    assert!(
        plan.segments[0].detail.warnings[0].contains("juggles"),
        "{plan:?}"
    );
    assert!(plan.segments[1].detail.warnings.is_empty());
    let plan = p.plan_text("walk forward, then he jumsp twice").unwrap();
    assert_eq!(actions(&plan), ["walk_forward", "jump_in_place"]);
    let read = &plan.segments[1].detail.warnings;
    assert!(
        read.len() == 1 && read[0].starts_with("read \"jumsp\" as \"jump"),
        "{read:?}"
    );
    assert_eq!(plan.segments[1].detail.count, Some(2));
    assert!(matches!(
        p.plan_text("the sky is blue"),
        Err(LlmError::NoAction(_))
    ));
}

#[tokio::test]
async fn a_model_plan_that_breaks_the_posture_rules_is_repaired_and_flagged() {
    let reply = r#"{"CoT": "sit, wait, walk", "Motions": "he sits down, he stands still, he walks forward"}"#;
    let server = Server::start(move |_, _| Answer::Json(200, completion(&[reply]))).await;
    let settings = LlmSettings {
        backend: BackendKind::Openai,
        base_url: server.base_url.clone(),
        model: "test-model".to_string(),
        api_key_env: "ICMPG_TEST_NO_SUCH_KEY".to_string(),
        timeout_secs: 2.0,
        retries: 0,
        ..LlmSettings::default()
    };
    let planner = OpenAiPlanner::new(
        Arc::new(ChatClient::new(&settings).unwrap()),
        Arc::new(Templates::shipped()),
        offline(),
        settings.temperature,
        settings.top_p,
    );
    let plan = planner
        .plan("sit down, wait, then walk away")
        .await
        .unwrap();
    assert_eq!(
        actions(&plan),
        ["sit_down", "sit_idle", "stand_up", "walk_forward"]
    );
    let inserted: Vec<bool> = plan.segments.iter().map(|s| s.detail.inserted).collect();
    assert_eq!(inserted, [false, false, true, false]);
    assert!(
        plan.segments[2].detail.warnings[0].contains("inserted"),
        "{plan:?}"
    );
    assert!(plan.cot.contains("inserted"), "{}", plan.cot);
    assert_chained(&plan);
    assert_eq!(server.seen().len(), 1);
}
