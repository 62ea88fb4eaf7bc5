//! The built-in library measured with PhysDiff's kinematic metrics, and (with
//! `ICMPG_RENDER_DIR` set) key frames of every action drawn to PNG for a look.

use icmpg::library::Clip;
use icmpg::library::authored::{ActionParams, generate, variations};
use icmpg::library::{ActionSet, Library};
use icmpg::motion::{JointPositions, Motion, Skeleton};
use icmpg::physics::metrics::{KinematicMetrics, kinematic_metrics, kinematic_metrics_on};
use icmpg::physics::props;

/// A clip's metrics on the prop its action is made for (the box a step-up
/// stands on is its floor), else on the bare floor.
fn clip_metrics(clip: &Clip) -> KinematicMetrics {
    let made_for: Vec<_> = clip
        .action
        .as_deref()
        .and_then(|a| ActionSet::builtin().get(a))
        .and_then(|a| props::fit(a.prop?, &clip.motion))
        .into_iter()
        .collect();
    kinematic_metrics_on(&clip.motion.joints(), clip.motion.fps, &made_for)
}
use std::collections::BTreeMap;

fn family_table(lib: &Library) -> BTreeMap<String, (f32, f32, f32, f32, usize)> {
    let set = ActionSet::builtin();
    let mut table: BTreeMap<String, (f32, f32, f32, f32, usize)> = BTreeMap::new();
    for clip in &lib.clips {
        let action = clip
            .action
            .as_deref()
            .and_then(|a| set.get(a))
            .expect("labelled");
        let k = clip_metrics(clip);
        let e = table.entry(action.category.clone()).or_default();
        e.0 += k.penetrate;
        e.1 += k.float;
        e.2 += k.skate;
        e.3 += k.total;
        e.4 += 1;
    }
    for e in table.values_mut() {
        let n = e.4 as f32;
        e.0 /= n;
        e.1 /= n;
        e.2 /= n;
        e.3 /= n;
    }
    table
}

#[test]
fn every_action_is_physically_sound() {
    let lib = Library::builtin();
    let mut worst = (0.0f32, String::new());
    for clip in &lib.clips {
        let k = clip_metrics(clip);
        println!(
            "{:32} pen {:6.2} float {:6.2} skate {:6.2} total {:6.2}",
            clip.name, k.penetrate, k.float, k.skate, k.total
        );
        if k.total > worst.0 {
            worst = (k.total, clip.name.clone());
        }
    }
    for (family, (p, f, s, t, n)) in family_table(&lib) {
        println!(
            "{family:12} clips {n:3} pen {p:6.2} float {f:6.2} skate {s:6.2} phys-err {t:6.2}"
        );
    }
    assert!(
        worst.0 < 15.0,
        "worst clip {} has Phys-Err {:.2} mm",
        worst.1,
        worst.0
    );
}

#[test]
fn render_key_frames_when_asked() {
    let Ok(dir) = std::env::var("ICMPG_RENDER_DIR") else {
        println!("set ICMPG_RENDER_DIR to draw key frames of every action");
        return;
    };
    let only = std::env::var("ICMPG_RENDER_ONLY").unwrap_or_default();
    for action in ActionSet::builtin().iter() {
        if !only.is_empty() && !only.split(',').any(|o| o == action.name) {
            continue;
        }
        let v = &variations(action)[0];
        let m = generate(&action.name, &v.params).expect("generates");
        let path = std::path::Path::new(&dir).join(format!("{}.png", action.name));
        draw(&m, &path);
        assert!(path.exists());
    }
    // Real clips beside them, to compare by eye.
    let real = std::env::var("ICMPG_RENDER_REAL").unwrap_or_default();
    for file in real.split(',').filter(|f| !f.is_empty()) {
        let file = std::path::Path::new(file);
        let m = icmpg::io::bvh::read_bvh(file, &Default::default())
            .expect("a readable BVH")
            .resample(30.0);
        let stem = file.file_stem().map(|s| s.to_string_lossy().to_string());
        let path =
            std::path::Path::new(&dir).join(format!("real_{}.png", stem.unwrap_or_default()));
        draw(&m, &path);
        assert!(path.exists());
    }
    let _ = ActionParams::default();
}

/// Eight key frames side by side, side view (z to the right) above and front
/// view (x to the left) below, floor line at y = 0.
fn draw(m: &Motion, path: &std::path::Path) {
    use image::{Rgb, RgbImage};
    let keys = 8;
    let (cw, ch) = (160u32, 220u32);
    let mut img = RgbImage::from_pixel(cw * keys, ch * 2, Rgb([255, 255, 255]));
    let skel = Skeleton::smpl22();
    let joints = m.joints();
    for k in 0..keys as usize {
        let f = (k * (m.len() - 1)) / (keys as usize - 1);
        let j: &JointPositions = &joints[f];
        let c = j[0];
        for (row, view) in [(0u32, 0usize), (1, 1)] {
            let ox = (k as u32 * cw) as f32 + cw as f32 / 2.0;
            let oy = (row * ch + ch - 12) as f32;
            let scale = 100.0;
            let to2 = |p: glam::Vec3| {
                let h = if view == 0 { p.z - c.z } else { -(p.x - c.x) };
                (ox + h * scale, oy - p.y * scale)
            };
            for x in 0..cw {
                img.put_pixel(k as u32 * cw + x, oy as u32, Rgb([120, 120, 120]));
            }
            for b in 1..22 {
                let p = skel.parent(b).unwrap_or(0);
                let col = if [1, 4, 7, 10, 13, 16, 18, 20].contains(&b) {
                    Rgb([200, 40, 40])
                } else if [2, 5, 8, 11, 14, 17, 19, 21].contains(&b) {
                    Rgb([40, 40, 200])
                } else {
                    Rgb([20, 20, 20])
                };
                let (a, bb) = (to2(j[p]), to2(j[b]));
                for s in 0..=60 {
                    let t = s as f32 / 60.0;
                    let (x, y) = (a.0 + (bb.0 - a.0) * t, a.1 + (bb.1 - a.1) * t);
                    if x >= 0.0 && y >= 0.0 && (x as u32) < cw * keys && (y as u32) < ch * 2 {
                        img.put_pixel(x as u32, y as u32, col);
                    }
                }
            }
        }
    }
    img.save(path).expect("png written");
}

#[test]
fn library_is_no_worse_than_the_real_bandai_walk() {
    let Some(dir) = crate::common::mocap_dir() else {
        return;
    };
    let path = dir.join("bvh/bandai1_walk_normal_001.bvh");
    let walk = icmpg::io::bvh::read_bvh(&path, &icmpg::io::bvh::BvhReadOptions::default())
        .expect("the Bandai walk reads")
        .resample(icmpg::motion::TOOL_FPS)
        .canonicalized();
    let real = kinematic_metrics(&walk.joints(), walk.fps);
    println!(
        "bandai walk  frames {:4} pen {:6.2} float {:6.2} skate {:6.2} phys-err {:6.2}",
        walk.len(),
        real.penetrate,
        real.float,
        real.skate,
        real.total
    );
    let lib = Library::builtin();
    let table = family_table(&lib);
    for (family, (p, f, s, t, n)) in &table {
        println!(
            "{family:12} clips {n:3} pen {p:6.2} float {f:6.2} skate {s:6.2} phys-err {t:6.2}"
        );
        assert!(
            *t <= real.total,
            "{family}: Phys-Err {t:.2} mm is worse than the real walk's {:.2}",
            real.total
        );
    }
    let all: f32 =
        lib.clips.iter().map(|c| clip_metrics(c).total).sum::<f32>() / lib.clips.len() as f32;
    println!(
        "library      clips {:3} phys-err {all:6.2}",
        lib.clips.len()
    );
    assert!(all <= real.total);
    // Our own walk against the real one, the closest like for like.
    let ours = generate("walk_forward", &ActionParams::default()).expect("walks");
    let k = kinematic_metrics(&ours.joints(), ours.fps);
    assert!(
        k.total <= real.total,
        "walk_forward {k:?} vs bandai {real:?}"
    );
}
