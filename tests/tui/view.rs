//! Snapshots of the screen in its main states, drawn on ratatui's
//! TestBackend, and checks of what the snapshots cannot show (colour).

use crate::states::*;
use icmpg::tui::app::Panel;
use icmpg::tui::{Action, KeyCommand, Theme, update};
use insta::assert_snapshot;

#[test]
fn empty_screen_invites_a_prompt() {
    let screen = render(&new_state(), 120, 36);
    assert!(screen.contains("Type what the body should do"));
    assert!(screen.contains("F1 help"), "the way to help is on screen");
    assert_snapshot!("empty", screen);
}

#[test]
fn planning() {
    let mut state = new_state();
    type_text(&mut state, PROMPT);
    update(&mut state, Action::Key(KeyCommand::Run));
    let screen = render(&state, 120, 36);
    assert!(screen.contains("Planning"));
    assert_snapshot!("planning", screen);
}

#[test]
fn mid_step_with_candidates() {
    let screen = render(&mid_step_state(), 160, 48);
    assert!(screen.contains("6/10 scored"));
    assert!(screen.contains("scoring…"));
    assert!(screen.contains("re-trigger 1"));
    assert!(screen.contains("generating"));
    assert_snapshot!("mid_step", screen);
}

#[test]
fn finished() {
    let mut state = finished_state();
    state.focus = Panel::Segments;
    let screen = render(&state, 160, 48);
    assert!(screen.contains("finished"));
    assert!(screen.contains("flagged"));
    assert!(screen.contains("x export"));
    assert_snapshot!("finished", screen);
}

#[test]
fn finished_at_the_smallest_size() {
    let mut state = finished_state();
    state.focus = Panel::Segments;
    let screen = render(&state, 80, 24);
    assert!(screen.contains("he walks forward"));
    assert_snapshot!("finished_80x24", screen);
}

#[test]
fn help_lists_every_key() {
    let mut state = new_state();
    state.focus = Panel::Segments;
    update(&mut state, Action::Key(KeyCommand::Help));
    let screen = render(&state, 120, 48);
    for command in KeyCommand::ALL {
        assert!(
            screen.contains(command.help()),
            "help lists {}",
            command.name()
        );
    }
    assert_snapshot!("help", screen);
    // On the smallest screen every key is still there, in two columns.
    let small = render(&state, 80, 24);
    for key in [
        "Enter",
        " a ",
        " r ",
        " t ",
        " e ",
        "p/Space",
        " x ",
        " s ",
        " o ",
        " L ",
        " q ",
        "Alt+Enter",
        "Esc",
    ] {
        assert!(small.contains(key), "{key:?} on the 80x24 help:\n{small}");
    }
    assert_snapshot!("help_80x24", small);
}

#[test]
fn export_dialog() {
    let mut state = finished_state();
    state.focus = Panel::Segments;
    update(&mut state, Action::Key(KeyCommand::Export));
    let screen = render(&state, 120, 36);
    assert!(screen.contains("BVH") && screen.contains("NPZ") && screen.contains("JSON"));
    assert!(screen.contains("/tmp/exports/he-walks-forward-then-jumps-then.bvh"));
    assert!(screen.contains("Enter writes"));
    assert_snapshot!("export_dialog", screen);
}

#[test]
fn tiny_terminal_gets_a_message() {
    let screen = render(&mid_step_state(), 60, 16);
    assert!(screen.contains("needs a bigger terminal"));
    assert!(screen.contains("60x16"));
    assert_snapshot!("tiny", screen);
}

#[test]
fn rewards_and_the_candidate_are_coloured() {
    use ratatui::Terminal;
    use ratatui::backend::TestBackend;
    let mut state = mid_step_state();
    // A decoded candidate drawn over the chosen motion.
    let mut lifted = icmpg::motion::Motion::standing(8);
    for r in lifted.root.iter_mut() {
        r.x += 0.5;
    }
    update(
        &mut state,
        Action::CandidatePreview {
            segment: 1,
            step: 0,
            index: 0,
            motion: lifted,
        },
    );
    let theme = Theme::default();
    let keymap = icmpg::tui::Keymap::default();
    let mut terminal = Terminal::new(TestBackend::new(160, 48)).expect("backend");
    terminal
        .draw(|f| {
            icmpg::tui::view::draw(
                &icmpg::tui::view::ViewContext {
                    state: &state,
                    theme: &theme,
                    keymap: &keymap,
                    picker: None,
                },
                f,
            )
        })
        .expect("draw");
    let buf = terminal.backend().buffer();
    let count = |colour| {
        buf.content()
            .iter()
            .filter(|c| c.fg == colour && c.symbol() != " ")
            .count()
    };
    assert!(
        count(theme.candidate) > 10,
        "the candidate is drawn in its colour"
    );
    assert!(
        count(theme.skeleton) > 10,
        "the chosen motion in the skeleton colour"
    );
    assert!(
        count(theme.good) > 0 && count(theme.poor) > 0,
        "rewards are coloured by value"
    );
}

#[test]
fn a_candidate_proposed_again_says_which_it_repeats_and_shares_its_scores() {
    use icmpg::mpg::Event;
    let mut state = planned_state();
    let mut actions = vec![Action::Engine(Event::StepStarted {
        segment: 0,
        step: 0,
    })];
    // Candidate 7 is candidate 2 proposed again: it was left out of the top-K.
    let mut again = candidate(1);
    again.in_top_k = false;
    again.r_sem = 0.0;
    again.r_total = again.r_phy;
    for i in 0..8 {
        let c = if i == 7 { again.clone() } else { candidate(i) };
        actions.push(Action::Engine(Event::CandidateScored {
            segment: 0,
            step: 0,
            index: i,
            candidate: c,
        }));
    }
    feed(&mut state, actions);
    let screen = render(&state, 160, 48);
    let row = |n: usize| {
        screen
            .lines()
            .find(|l| l.contains(&format!(" {n} mt")))
            .unwrap_or_else(|| panic!("no row {n} in\n{screen}"))
            .to_string()
    };
    let (first, copy) = (row(2), row(8));
    assert!(copy.contains("same as #2"), "{copy}");
    assert!(!first.contains("same as"), "{first}");
    // The copy shows the R_sem and R_total its first showing was scored with.
    let r_sem = format!("{:>5.2}", candidate(1).r_sem);
    let r_total = format!("{:>5.2}", candidate(1).r_total);
    assert!(copy.contains(&format!("{r_sem} {r_total}")), "{copy}");
    // A candidate of its own that missed the top-K has none.
    assert!(row(7).contains("–"), "{}", row(7));
}
