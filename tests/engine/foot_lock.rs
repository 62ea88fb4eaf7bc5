//! `[export] foot_lock` on the real parts: the decoder pins planted feet
//! unless told not to, and `auto` locks the built-in library.

use icmpg::config::Config;
use icmpg::io::export::FootLock;
use icmpg::mpg::Parts;
use icmpg::physics::kinematic_metrics;
use icmpg::tokens::Token;
use std::path::Path;

#[test]
fn each_foot_lock_setting_changes_the_decoded_motion() {
    let cache = Path::new(env!("CARGO_TARGET_TMPDIR")).join("engine-tests-cache");
    let decode = |lock: FootLock| {
        let mut config = Config::default();
        config.export.foot_lock = lock;
        let parts = Parts::build(&config, &cache).expect("parts build");
        // Walking, running and turning joined token by token, as the loop
        // joins them.
        let tokens: Vec<Token> = parts
            .demonstrations
            .s_dem
            .iter()
            .filter(|d| {
                d.action
                    .as_deref()
                    .is_some_and(|a| ["walk_forward", "run", "turn_left"].contains(&a))
            })
            .flat_map(|d| d.tokens.iter().take(6).copied())
            .collect();
        assert!(tokens.len() >= 18, "{} tokens", tokens.len());
        parts.decode(&tokens)
    };
    let (auto, always, never) = (
        decode(FootLock::Auto),
        decode(FootLock::Always),
        decode(FootLock::Never),
    );
    assert_eq!(auto, always, "the built-in library stands on the floor");
    assert_ne!(always, never);
    // Pinning puts planted feet on the floor: nothing sinks and less floats.
    // Skate barely moves on these tokens (the swing feet skimming the floor
    // and a released foot catching up with its leg are left), so the total
    // is what must fall.
    let metrics = |m: &icmpg::motion::Motion| kinematic_metrics(&m.joints(), m.fps);
    let (locked, decoded) = (metrics(&always), metrics(&never));
    println!("locked {locked:?}\ndecoded {decoded:?}");
    assert!(
        locked.penetrate <= decoded.penetrate && locked.float < decoded.float,
        "{locked:?} vs {decoded:?}"
    );
    assert!(locked.total < decoded.total, "{locked:?} vs {decoded:?}");
}
