//! Sided actions: the left version is the mirror image of the right one, and
//! the built-in library holds every action in all its variations.

use icmpg::library::authored::{ActionParams, Side, generate, variations};
use icmpg::library::{ActionSet, Library};
use icmpg::motion::skeleton::MIRROR;

#[test]
fn left_is_the_mirror_of_right() {
    let sided: Vec<_> = ActionSet::builtin().iter().filter(|a| a.sided).collect();
    assert!(sided.len() >= 8, "{} sided actions", sided.len());
    for action in sided {
        let side = |side| {
            let p = ActionParams {
                side,
                ..ActionParams::default()
            };
            generate(&action.name, &p).expect("generates").joints()
        };
        let (right, left) = (side(Side::Right), side(Side::Left));
        assert_eq!(right.len(), left.len());
        let mut worst = 0.0f32;
        for (r, l) in right.iter().zip(&left) {
            for j in 0..r.len() {
                let m = l[MIRROR[j]];
                let mirrored = glam::Vec3::new(-m.x, m.y, m.z);
                worst = worst.max((r[j] - mirrored).length());
            }
        }
        assert!(
            worst < 0.01,
            "{}: left and right differ by {worst} m beyond a mirror",
            action.name
        );
        let moved = right
            .iter()
            .zip(&left)
            .any(|(r, l)| (r[20] - l[20]).length() > 0.05 || (r[7] - l[7]).length() > 0.05);
        assert!(moved, "{}: the two sides look the same", action.name);
    }
}

#[test]
fn builtin_library_holds_every_action_and_variation() {
    let lib = Library::builtin();
    let set = ActionSet::builtin();
    let expected: usize = set.iter().map(|a| variations(a).len()).sum();
    assert_eq!(lib.clips.len(), expected, "every variation generates");
    let mut names = std::collections::BTreeSet::new();
    for clip in &lib.clips {
        assert!(
            names.insert(clip.name.clone()),
            "duplicate clip {}",
            clip.name
        );
        let action = clip
            .action
            .as_deref()
            .and_then(|a| set.get(a))
            .expect("labelled with an action");
        assert!(
            action.phrasings.contains(&clip.text),
            "{}: `{}`",
            clip.name,
            clip.text
        );
        assert_eq!(clip.motion.fps, 30.0);
    }
    for action in set.iter() {
        let n = lib
            .clips
            .iter()
            .filter(|c| c.action.as_deref() == Some(&action.name))
            .count();
        assert!(n >= 3, "{} has {n} clips", action.name);
    }
    assert_eq!(
        lib.content_hash(),
        Library::builtin().content_hash(),
        "deterministic"
    );
}
