//! numpy reads the NPZ export: keys, shapes and dtypes as documented, and FK of
//! `poses` + `trans` on the tool's skeleton (done in numpy) gives `joints`.

use glam::{Quat, Vec3};
use icmpg::io::npz::{NpzExtras, write_npz};
use icmpg::llm::{Prop, PropKind};
use icmpg::motion::skeleton::PARENTS;
use icmpg::motion::{Motion, Skeleton, joint};

const CHECK: &str = r#"
import sys, json
import numpy as np
path, skel = sys.argv[1], json.loads(sys.argv[2])
d = np.load(path)
want = {"joints", "poses", "trans", "mocap_framerate", "betas", "gender", "text", "tokens", "props", "prop_kinds"}
assert set(d.files) == want, sorted(d.files)
T = skel["frames"]
assert d["joints"].shape == (T, 22, 3) and d["joints"].dtype == np.float32, d["joints"].shape
assert d["poses"].shape == (T, 66) and d["poses"].dtype == np.float32
assert d["trans"].shape == (T, 3)
assert d["betas"].shape == (10,) and not d["betas"].any()
assert float(d["mocap_framerate"]) == 30.0
assert str(d["gender"]) == "neutral", d["gender"]
assert str(d["text"]) == "he squats, then waves", d["text"]
assert d["tokens"].dtype == np.uint16 and d["tokens"].tolist() == [0, 17, 65535]
assert d["props"].shape == (2, 6) and d["props"].dtype == np.float32
assert np.allclose(d["props"][1], [1.0, 0.1, 2.0, 0.6, 0.2, 0.5]), d["props"]
assert d["prop_kinds"].tolist() == ["seat", "box"], d["prop_kinds"]

def rodrigues(v):
    theta = np.linalg.norm(v)
    if theta < 1e-12:
        return np.eye(3)
    k = v / theta
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(theta) * K + (1 - np.cos(theta)) * K @ K

offsets, parents = np.array(skel["offsets"]), skel["parents"]
worst = 0.0
for t in range(T):
    aa = d["poses"][t].astype(np.float64).reshape(22, 3)
    R, P = [None] * 22, np.zeros((22, 3))
    for j in range(22):
        local = rodrigues(aa[j])
        if parents[j] < 0:
            R[j], P[j] = local, d["trans"][t]
        else:
            p = parents[j]
            R[j], P[j] = R[p] @ local, P[p] + R[p] @ offsets[j]
    worst = max(worst, np.abs(P - d["joints"][t]).max())
assert worst < 1e-3, f"FK differs from joints by {worst * 1000:.3f} mm"
print(f"ok {worst * 1000:.4f} mm")
"#;

#[test]
fn numpy_loads_the_export_and_fk_of_poses_gives_joints() {
    let Some(python) = crate::common::python() else {
        return;
    };
    let mut m = Motion::standing(40);
    for f in 0..m.len() {
        let t = f as f32 / 10.0;
        let pose = &mut m.rotations[f];
        pose[0] = Quat::from_rotation_y(2.5 * t) * Quat::from_rotation_x(0.3);
        pose[joint::L_HIP] = Quat::from_rotation_x(-1.4 * t.sin());
        pose[joint::L_KNEE] = Quat::from_rotation_x(2.0 * t.sin().abs());
        // Past 180 degrees the axis-angle form wraps; it must still be right.
        pose[joint::R_SHOULDER] =
            Quat::from_axis_angle(Vec3::new(0.3, 0.4, 0.87).normalize(), 3.0 + t);
        pose[joint::SPINE2] = Quat::from_rotation_z(0.4 * t);
        m.root[f] += Vec3::new(0.1 * t, -0.2 * t.sin().abs(), 0.5 * t);
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("export.npz");
    let extras = NpzExtras {
        text: Some("he squats, then waves".into()),
        tokens: Some(vec![0, 17, 65535]),
        props: vec![
            Prop {
                kind: PropKind::Seat,
                position: [0.1, 0.2, -0.4],
                size: [0.36, 0.4, 0.36],
            },
            Prop {
                kind: PropKind::Box,
                position: [1.0, 0.1, 2.0],
                size: [0.6, 0.2, 0.5],
            },
        ],
    };
    write_npz(&path, &m, &extras).unwrap();
    let skel = Skeleton::smpl22();
    let info = serde_json::json!({
        "frames": m.len(),
        "offsets": skel.offsets.iter().map(|o| o.to_array()).collect::<Vec<_>>(),
        "parents": PARENTS.iter().map(|p| p.map_or(-1, |p| p as i64)).collect::<Vec<_>>(),
    });
    let out = python
        .command()
        .args(["-c", CHECK])
        .arg(&path)
        .arg(info.to_string())
        .output()
        .expect("python runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "numpy check failed:\n{stdout}\n{stderr}"
    );
    assert!(stdout.starts_with("ok"), "{stdout}");
    println!("numpy: {stdout}");
}
