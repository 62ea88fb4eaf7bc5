//! The physics reward on clean and broken motion: the humanoid tracks a clean
//! walk and standing, and every kind of physical cheating costs R_phy.

use glam::{Quat, Vec3};
use icmpg::motion::{Motion, joint};
use icmpg::physics::{
    PhysicsSettings, Rollout, Simulator, gait, kinematic_metrics, r_phy, token_rewards,
};
use icmpg::tokens::FRAMES_PER_TOKEN;

use crate::{light, mean, roll};

const GAMMA: f32 = 0.95;

/// R_phy over the whole clip, one token at a time.
fn clip_r_phy(r: &Rollout) -> f32 {
    r_phy(&token_rewards(&r.rewards, FRAMES_PER_TOKEN), GAMMA)
}

fn phys_err(m: &Motion) -> f32 {
    kinematic_metrics(&m.joints(), m.fps).total
}

fn edited(m: &Motion, edit: impl Fn(usize, &mut Vec3, &mut [Quat; 22])) -> Motion {
    let mut out = m.clone();
    for (i, (root, pose)) in out
        .root
        .iter_mut()
        .zip(out.rotations.iter_mut())
        .enumerate()
    {
        edit(i, root, pose);
    }
    out
}

#[test]
fn standing_still_scores_at_least_095() {
    let sim = Simulator::new(&PhysicsSettings::default());
    let r = roll(&sim, &Motion::standing(90));
    let low = r.rewards.iter().copied().fold(f32::INFINITY, f32::min);
    eprintln!(
        "standing: mean R {:.3}, lowest {low:.3}, mean assist {:.3}",
        mean(&r.rewards),
        mean(&r.assist)
    );
    assert!(!r.fell);
    assert!(mean(&r.rewards) >= 0.95, "mean R {}", mean(&r.rewards));
    assert!(clip_r_phy(&r) >= 0.95, "R_phy {}", clip_r_phy(&r));
}

#[test]
fn every_broken_walk_scores_below_the_clean_one() {
    let sim = Simulator::new(&PhysicsSettings::default());
    let clean = gait::reference_walk(4.0);
    let clean_run = roll(&sim, &clean);
    let (clean_r, clean_err) = (clip_r_phy(&clean_run), phys_err(&clean));
    eprintln!(
        "clean walk: R_phy {clean_r:.3}, mean R {:.3}, assist {:.3}, Phys-Err {clean_err:.1} mm",
        mean(&clean_run.rewards),
        mean(&clean_run.assist)
    );
    assert!(!clean_run.fell, "the clean walk must not fall");

    let fps = clean.fps;
    let broken: [(&str, Motion); 5] = [
        ("floating 20 cm", edited(&clean, |_, r, _| r.y += 0.2)),
        (
            "feet sliding at 1 m/s",
            edited(&clean, |i, r, _| r.z += i as f32 / fps),
        ),
        ("sunk 10 cm", edited(&clean, |_, r, _| r.y -= 0.1)),
        (
            "root teleporting",
            // 40 cm sideways and back, every other second.
            edited(&clean, |i, r, _| {
                if (i / 30) % 2 == 1 {
                    r.x += 0.4;
                }
            }),
        ),
        (
            "knees bent backwards",
            edited(&clean, |_, _, p| {
                for k in [joint::L_KNEE, joint::R_KNEE] {
                    p[k] *= Quat::from_rotation_x(-0.9);
                }
            }),
        ),
    ];
    for (name, m) in broken {
        let run = roll(&sim, &m);
        let (r, err) = (clip_r_phy(&run), phys_err(&m));
        eprintln!(
            "{name}: R_phy {r:.3}, mean R {:.3}, assist {:.3}, fell {}, Phys-Err {err:.1} mm",
            mean(&run.rewards),
            mean(&run.assist),
            run.fell
        );
        assert!(
            r < clean_r,
            "{name}: R_phy {r} not below the clean {clean_r}"
        );
        assert!(
            err > clean_err,
            "{name}: Phys-Err {err} not above the clean {clean_err}"
        );
    }
}

#[test]
fn the_projection_plays_every_frame_and_stands_the_body_again_after_a_fall() {
    let sim = Simulator::new(&PhysicsSettings::default());
    // A clean walk: no reset, the body's own (cleaner) motion. Played frame
    // by frame, without the motion's joint velocities as feed-forward, it
    // lags the walk more than one rollout of it does (6 and 3 cm on average).
    let walk = gait::reference_walk(3.0);
    let clean = sim.project(&walk, &[]).unwrap();
    assert!(clean.resets.is_empty(), "resets at {:?}", clean.resets);
    assert_eq!(clean.motion.len(), walk.len());
    assert_eq!(clean.motion.fps, walk.fps);
    let lag: Vec<f32> = clean
        .motion
        .root
        .iter()
        .zip(&walk.root)
        .map(|(a, b)| a.distance(*b))
        .collect();
    assert!(
        mean(&lag) < 0.1,
        "the pelvis is {} m off the walk",
        mean(&lag)
    );
    // Sinking 10 cm into the floor: the body's feet stay on it.
    let sinking = edited(&Motion::standing(60), |i, root, _| {
        root.y -= 0.1 * (i as f32 / 20.0).min(1.0)
    });
    let penetrate = |m: &Motion| kinematic_metrics(&m.joints(), m.fps).penetrate;
    let held = sim.project(&sinking, &[]).unwrap();
    assert!(
        penetrate(&held.motion) < 0.1 * penetrate(&sinking),
        "penetrate {} mm simulated, {} mm asked",
        penetrate(&held.motion),
        penetrate(&sinking)
    );
    // Asked to float 60 cm up, the body falls behind; it is stood again in
    // the motion's pose and goes on to the last frame.
    let rising = edited(&Motion::standing(60), |i, root, _| {
        root.y += 0.6 * (i as f32 / 20.0).min(1.0)
    });
    let lifted = sim.project(&rising, &[]).unwrap();
    assert_eq!(lifted.motion.len(), rising.len());
    let first = *lifted.resets.first().expect("the body fell and was reset");
    assert!(first > 5, "reset at frame {first}");
    assert!(
        lifted.motion.root[first].distance(rising.root[first]) < 0.1,
        "after the reset the body starts from the motion's pose"
    );
}

#[test]
fn a_body_the_assist_holds_leaning_on_planted_feet_has_fallen() {
    let sim = Simulator::new(&PhysicsSettings::default());
    // The root glides 0.7 m forward while the standing pose keeps its feet
    // under it: friction holds the body's feet, the assist pulls its pelvis
    // along, and the body leans like a plank, about 38 degrees, with its
    // joints on average nearer the motion than the fall distance.
    let gliding = edited(&Motion::standing(75), |i, root, _| {
        root.z += 0.7 * (i as f32 / 20.0).min(1.0)
    });
    let r = roll(&sim, &gliding);
    assert!(r.fell, "a body leaning on its feet did not count as fallen");
    let last = r.simulated.len() - 1;
    let reference = gliding.joints();
    let simulated = r.simulated.joints();
    let gap = mean(
        &(0..22)
            .map(|j| simulated[last][j].distance(reference[last][j]))
            .collect::<Vec<f32>>(),
    );
    assert!(
        gap < PhysicsSettings::default().fall_distance,
        "the joints were {gap} m off: the distance test alone saw this fall"
    );
    // Played back, the body is stood again in the motion's pose.
    assert!(!sim.project(&gliding, &[]).unwrap().resets.is_empty());
}

#[test]
fn a_body_standing_on_a_box_plays_back_on_the_box() {
    use icmpg::llm::{Prop, PropKind};
    let sim = Simulator::new(&PhysicsSettings::default());
    // Standing still on a box 30 cm high, as the end of a step-up does.
    let on_box = edited(&Motion::standing(45), |_, root, _| root.y += 0.3);
    let the_box = Prop {
        kind: PropKind::Box,
        position: [0.0, 0.15, 0.0],
        size: [0.8, 0.3, 0.8],
    };
    let drop = |props: &[Prop]| {
        let played = sim.project(&on_box, props).unwrap();
        on_box.root[44].y - played.motion.root[44].y
    };
    let held = drop(std::slice::from_ref(&the_box));
    assert!(held.abs() < 0.03, "on the box the body sank {held} m");
    // With nothing under it the body falls to the floor.
    let fell = drop(&[]);
    assert!(fell > 0.2, "with no box the body dropped {fell} m");
}

#[test]
fn the_projection_lets_a_body_in_the_air_fall_as_the_tracking_assist_does_not() {
    let sim = Simulator::new(&PhysicsSettings::default());
    // Standing 40 cm above the floor: nothing holds the body up there, but
    // the assist of a rollout pulls it toward the motion with half its weight.
    let hovering = edited(&Motion::standing(12), |_, root, _| root.y += 0.4);
    // Frames 0 and 6 are the poses after the first and the seventh step.
    let drop = |m: &Motion| m.root[0].y - m.root[6].y;
    let fall = 0.5 * 9.81 * ((7.0f32 / 30.0).powi(2) - (1.0f32 / 30.0).powi(2));
    let projected = sim.project(&hovering, &[]).unwrap();
    assert!(
        drop(&projected.motion) > 0.9 * fall,
        "the projected body fell {} m in 0.2 s (free fall {fall} m)",
        drop(&projected.motion)
    );
    let held = roll(&sim, &hovering);
    assert!(
        drop(&held.simulated) < 0.7 * fall,
        "the tracked body fell {} m in 0.2 s",
        drop(&held.simulated)
    );
}

#[test]
fn the_projection_steps_at_the_playback_rate_and_the_body_plays_cleaner() {
    // One clip of each built-in action that a foot slips or a sole sinks in
    // at the loop's rate.
    let lib = icmpg::library::Library::builtin();
    let actions = [
        "run", "sprint", "jog", "kick", "spin", "dance", "lunge", "hop",
    ];
    let clips: Vec<&Motion> = actions
        .iter()
        .map(|a| {
            let clip = lib.clips.iter().find(|c| c.action.as_deref() == Some(*a));
            &clip.expect("a built-in clip").motion
        })
        .collect();
    let at = |substeps: usize| {
        let sim = Simulator::new(&PhysicsSettings {
            playback_substeps: substeps,
            ..PhysicsSettings::default()
        });
        let errs: Vec<f32> = clips
            .iter()
            .map(|m| phys_err(&sim.project(m, &[]).unwrap().motion))
            .collect();
        mean(&errs)
    };
    let (loop_rate, playback) = (at(PhysicsSettings::default().substeps), at(8));
    eprintln!("mean Phys-Err played back at 4 substeps {loop_rate:.2} mm, at 8 {playback:.2} mm");
    assert_eq!(PhysicsSettings::default().playback_substeps, 8);
    assert!(playback < loop_rate, "{playback} mm against {loop_rate} mm");
}

#[test]
fn a_body_stood_again_in_a_running_motion_runs_on() {
    let sim = Simulator::new(&PhysicsSettings::default());
    // The standing pose carried forward at 3 m/s from the first frame: the
    // body starts at rest, falls behind and is stood again in the motion's
    // pose, moving at the motion's speed, so it is not left behind at once.
    let speed = 3.0;
    let gliding = edited(&Motion::standing(40), |i, root, _| {
        root.z += speed * i as f32 / 30.0
    });
    let played = sim.project(&gliding, &[]).unwrap();
    let first = *played.resets.first().expect("the body fell behind");
    let moved = played.motion.root[first + 1].z - played.motion.root[first].z;
    assert!(
        moved > 0.7 * speed / 30.0,
        "after the reset at frame {first} the pelvis moved {moved} m in a frame"
    );
}

#[test]
fn a_played_back_body_running_behind_a_sprint_has_not_fallen() {
    // The body cannot speed up as fast as a sprint that starts from a
    // standstill; played back, it holds the sprint's pose behind it. Its
    // joints are then farther from the motion's than a rollout's fall
    // distance, and it runs on (the neutral sprint: 0.88 m at most).
    let lib = icmpg::library::Library::builtin();
    let sim = Simulator::new(&PhysicsSettings::default());
    let fall = PhysicsSettings::default().fall_distance;
    let mut behind = 0;
    for clip in lib
        .clips
        .iter()
        .filter(|c| c.action.as_deref() == Some("sprint"))
    {
        // Held still in its first pose for a third of a second, then off.
        let mut m = clip.motion.slice(0..1);
        for _ in 0..10 {
            m.root.push(m.root[0]);
            m.rotations.push(m.rotations[0]);
        }
        m.root.extend_from_slice(&clip.motion.root);
        m.rotations.extend_from_slice(&clip.motion.rotations);
        let played = sim.project(&m, &[]).unwrap();
        let gap = |i: usize| {
            let (a, b) = (played.motion.frame_joints(i), m.frame_joints(i));
            (0..22).map(|j| a[j].distance(b[j])).sum::<f32>() / 22.0
        };
        let widest = (0..m.len()).map(gap).fold(0.0, f32::max);
        eprintln!(
            "{}: resets {:?}, widest gap {widest:.2} m",
            clip.name, played.resets
        );
        // (The energetic sprint's start also tips the body over: stood again.)
        if widest > fall && played.resets.is_empty() {
            behind += 1;
        }
    }
    assert!(behind > 0, "no sprint left the body behind and running on");
}

/// `[physics] humanoid = "light"`: the wrists (and the toes, collars and
/// neck) ride on their parents' bodies, turned exactly as the reference turns
/// them, and the walk tracks as well as on the full humanoid.
#[test]
fn the_light_humanoid_tracks_the_walk_turning_its_riding_joints_as_the_walk_does() {
    let walk = gait::reference_walk(4.0);
    let full = roll(&Simulator::new(&PhysicsSettings::default()), &walk);
    let light = roll(&Simulator::new(&light()), &walk);
    eprintln!(
        "walk: mean R full {:.3}, light {:.3}",
        mean(&full.rewards),
        mean(&light.rewards)
    );
    assert!(!full.fell && !light.fell);
    assert!(
        mean(&light.rewards) > mean(&full.rewards) - 0.03,
        "light {} against full {}",
        mean(&light.rewards),
        mean(&full.rewards)
    );
    let wrist_error = |r: &Rollout| {
        let frames = r.simulated.rotations.iter().zip(&walk.rotations);
        frames
            .map(|(sim, reference)| sim[joint::L_WRIST].angle_between(reference[joint::L_WRIST]))
            .fold(0.0, f32::max)
    };
    let (on_full, on_light) = (wrist_error(&full), wrist_error(&light));
    eprintln!("largest wrist error: full {on_full:.4} rad, light {on_light:.4} rad");
    assert!(on_light < 1e-3, "a riding wrist turned {on_light} rad off");
    assert!(
        on_full > on_light,
        "the full humanoid's wrist is a body the motor drives"
    );
}
