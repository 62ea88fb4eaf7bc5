//! The balance feedback on the leg targets: with it the legs, not the pelvis
//! assist, hold the body up on the fixed walk, and standing stays clean.

use crate::mean;
use icmpg::motion::Motion;
use icmpg::physics::{PhysicsSettings, Rollout, Simulator, gait};

fn roll(balance: f32, m: &Motion) -> Rollout {
    let sim = Simulator::new(&PhysicsSettings {
        balance,
        ..PhysicsSettings::default()
    });
    crate::roll(&sim, m)
}

#[test]
fn balance_feedback_takes_work_off_the_assist_and_tracks_better() {
    let walk = gait::reference_walk(6.0);
    let on = roll(PhysicsSettings::default().balance, &walk);
    let off = roll(0.0, &walk);
    let (r_on, r_off) = (mean(&on.rewards), mean(&off.rewards));
    let (a_on, a_off) = (mean(&on.assist), mean(&off.assist));
    eprintln!(
        "walk: balance on mean R {r_on:.3} assist share {a_on:.3}; off mean R {r_off:.3} assist share {a_off:.3}"
    );
    assert!(!on.fell && !off.fell);
    assert!(
        a_on < a_off,
        "assist share {a_on} with balance, {a_off} without"
    );
    assert!(r_on > r_off, "mean R {r_on} with balance, {r_off} without");

    // Standing still needs almost no help either way.
    let stand = roll(PhysicsSettings::default().balance, &Motion::standing(90));
    assert!(!stand.fell);
    assert!(
        mean(&stand.assist) < 0.1,
        "standing assist {}",
        mean(&stand.assist)
    );
}
