//! glTF 2.0 out: the skeleton as a node hierarchy with a skin, one animation
//! (a rotation channel per joint, a translation channel on the root, LINEAR,
//! one key a frame), and a mannequin of one box per bone rigidly weighted to
//! its joint, so the file shows a body where it is opened. Metres, Y-up,
//! facing +Z, as glTF has it and as the tool works, so nothing is converted.

use super::rig::Armature;
use crate::motion::skeleton::PARENTS;
use crate::motion::{JOINTS, Motion};
use base64::Engine as _;
use glam::{Quat, Vec3};
use gltf_json as json;
use json::validation::Checked::Valid;
use json::validation::USize64;

/// What goes into the file besides skeleton and animation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GltfOptions {
    /// The box-per-bone mannequin mesh.
    pub mesh: bool,
}

/// The binary buffer and the document that describes it, built together.
struct Builder {
    root: json::Root,
    bin: Vec<u8>,
}

fn floats(values: impl IntoIterator<Item = f32>) -> Vec<u8> {
    values.into_iter().flat_map(f32::to_le_bytes).collect()
}

impl Builder {
    fn accessor(
        &mut self,
        bytes: &[u8],
        count: usize,
        component: json::accessor::ComponentType,
        kind: json::accessor::Type,
        target: Option<json::buffer::Target>,
        bounds: Option<(Vec<f32>, Vec<f32>)>,
    ) -> json::Index<json::Accessor> {
        // Every view starts 4-byte aligned, as accessors of floats need.
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let view = self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64::from(bytes.len()),
            byte_offset: Some(USize64::from(self.bin.len())),
            byte_stride: None,
            name: None,
            target: target.map(Valid),
            extensions: None,
            extras: Default::default(),
        });
        self.bin.extend_from_slice(bytes);
        let (min, max) = match bounds {
            Some((min, max)) => (Some(json::Value::from(min)), Some(json::Value::from(max))),
            None => (None, None),
        };
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(count),
            component_type: Valid(json::accessor::GenericComponentType(component)),
            extensions: None,
            extras: Default::default(),
            type_: Valid(kind),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    fn vec3s(
        &mut self,
        values: &[Vec3],
        target: Option<json::buffer::Target>,
        bounds: bool,
    ) -> json::Index<json::Accessor> {
        let bounds = bounds.then(|| {
            let min = values.iter().fold(Vec3::INFINITY, |a, v| a.min(*v));
            let max = values.iter().fold(Vec3::NEG_INFINITY, |a, v| a.max(*v));
            (min.to_array().to_vec(), max.to_array().to_vec())
        });
        self.accessor(
            &floats(values.iter().flat_map(|v| v.to_array())),
            values.len(),
            json::accessor::ComponentType::F32,
            json::accessor::Type::Vec3,
            target,
            bounds,
        )
    }
}

/// Where each joint stands in the bind pose: the armature's rest, standing
/// on the floor.
fn bind_positions(armature: &Armature) -> [Vec3; JOINTS] {
    let mut rest = armature.skeleton.rest_positions();
    let lift = armature.skeleton.standing_pelvis_height();
    for p in &mut rest {
        p.y += lift;
    }
    rest
}

/// The mannequin: a box along each bone (parent to joint) weighted to the
/// parent, and one past each end joint (head, hands, feet) weighted to it.
/// Returns positions, the joint of each vertex, and triangle indices.
fn mannequin(armature: &Armature) -> (Vec<Vec3>, Vec<u8>, Vec<u16>) {
    let bind = bind_positions(armature);
    let mut bones: Vec<(Vec3, Vec3, usize, f32)> = Vec::new();
    for j in 1..JOINTS {
        let parent = PARENTS[j].unwrap_or(0);
        bones.push((bind[parent], bind[j], parent, 0.035));
        if armature.skeleton.children(j).next().is_none() {
            let along = if j == crate::motion::joint::HEAD {
                Vec3::Y * 0.2
            } else {
                armature.skeleton.offsets[j].normalize_or(Vec3::Y) * 0.1
            };
            bones.push((bind[j], bind[j] + along, j, 0.045));
        }
    }
    let (mut positions, mut joints, mut indices) = (Vec::new(), Vec::new(), Vec::new());
    // Corner k of a box: bit 0 the end, bit 1 the side along u, bit 2 along v.
    const FACES: [[u16; 4]; 6] = [
        [0, 2, 6, 4],
        [1, 3, 7, 5],
        [0, 1, 5, 4],
        [2, 3, 7, 6],
        [0, 1, 3, 2],
        [4, 5, 7, 6],
    ];
    for (start, end, joint, half) in bones {
        let axis = (end - start).normalize_or(Vec3::Y);
        let (u, v) = axis.any_orthonormal_pair();
        let first = positions.len() as u16;
        for k in 0..8u16 {
            let base = if k & 1 == 0 { start } else { end };
            let su = if k & 2 == 0 { -half } else { half };
            let sv = if k & 4 == 0 { -half } else { half };
            positions.push(base + u * su + v * sv);
            joints.extend([joint as u8, 0, 0, 0]);
        }
        let centre = 0.5 * (start + end);
        for [a, b, c, d] in FACES {
            for [p, q, r] in [[a, b, c], [a, c, d]] {
                let (pp, pq, pr) = (
                    positions[(first + p) as usize],
                    positions[(first + q) as usize],
                    positions[(first + r) as usize],
                );
                // Counter-clockwise seen from outside, as glTF's front faces are.
                let outward = (pq - pp).cross(pr - pp).dot((pp + pq + pr) / 3.0 - centre) > 0.0;
                let tri = if outward { [p, q, r] } else { [p, r, q] };
                indices.extend(tri.map(|i| first + i));
            }
        }
    }
    (positions, joints, indices)
}

/// The motion on `armature` as a glTF document and its binary buffer.
fn build(motion: &Motion, armature: &Armature, opts: GltfOptions) -> Builder {
    let mut b = Builder {
        root: json::Root {
            asset: json::Asset {
                generator: Some(format!("icmpg {}", env!("CARGO_PKG_VERSION"))),
                ..Default::default()
            },
            ..Default::default()
        },
        bin: Vec::new(),
    };
    let poses: Vec<_> = motion
        .rotations
        .iter()
        .map(|p| armature.local_pose(p))
        .collect();
    let first_root = motion.root.first().copied().unwrap_or(Vec3::ZERO);
    for j in 0..JOINTS {
        let children: Vec<json::Index<json::Node>> = armature
            .skeleton
            .children(j)
            .map(|c| json::Index::new(c as u32))
            .collect();
        let rotation = poses.first().map_or(Quat::IDENTITY, |p| p[j]);
        b.root.push(json::Node {
            name: Some(armature.names[j].to_string()),
            translation: Some(if j == 0 {
                first_root.to_array()
            } else {
                armature.skeleton.offsets[j].to_array()
            }),
            rotation: Some(json::scene::UnitQuaternion(rotation.to_array())),
            children: (!children.is_empty()).then_some(children),
            ..Default::default()
        });
    }
    let mut scene_nodes = vec![json::Index::new(0)];

    // The skin and the mannequin it deforms.
    let bind = bind_positions(armature);
    let inverse_bind: Vec<f32> = bind
        .iter()
        .flat_map(|p| glam::Mat4::from_translation(-*p).to_cols_array())
        .collect();
    let ibm = b.accessor(
        &floats(inverse_bind),
        JOINTS,
        json::accessor::ComponentType::F32,
        json::accessor::Type::Mat4,
        None,
        None,
    );
    let skin = b.root.push(json::Skin {
        extensions: None,
        extras: Default::default(),
        inverse_bind_matrices: Some(ibm),
        joints: (0..JOINTS as u32).map(json::Index::new).collect(),
        name: Some("skeleton".to_string()),
        skeleton: Some(json::Index::new(0)),
    });
    if opts.mesh {
        let (positions, joints, indices) = mannequin(armature);
        let target = Some(json::buffer::Target::ArrayBuffer);
        let position = b.vec3s(&positions, target, true);
        let joint_ids = b.accessor(
            &joints,
            positions.len(),
            json::accessor::ComponentType::U8,
            json::accessor::Type::Vec4,
            target,
            None,
        );
        let weights = b.accessor(
            &floats(positions.iter().flat_map(|_| [1.0, 0.0, 0.0, 0.0])),
            positions.len(),
            json::accessor::ComponentType::F32,
            json::accessor::Type::Vec4,
            target,
            None,
        );
        let index_bytes: Vec<u8> = indices.iter().flat_map(|i| i.to_le_bytes()).collect();
        let index = b.accessor(
            &index_bytes,
            indices.len(),
            json::accessor::ComponentType::U16,
            json::accessor::Type::Scalar,
            Some(json::buffer::Target::ElementArrayBuffer),
            None,
        );
        let attributes = [
            (json::mesh::Semantic::Positions, position),
            (json::mesh::Semantic::Joints(0), joint_ids),
            (json::mesh::Semantic::Weights(0), weights),
        ]
        .into_iter()
        .map(|(s, a)| (Valid(s), a))
        .collect();
        let mesh = b.root.push(json::Mesh {
            extensions: None,
            extras: Default::default(),
            name: Some("mannequin".to_string()),
            primitives: vec![json::mesh::Primitive {
                attributes,
                extensions: None,
                extras: Default::default(),
                indices: Some(index),
                material: None,
                mode: Valid(json::mesh::Mode::Triangles),
                targets: None,
            }],
            weights: None,
        });
        scene_nodes.push(b.root.push(json::Node {
            name: Some("mannequin".to_string()),
            mesh: Some(mesh),
            skin: Some(skin),
            ..Default::default()
        }));
    }

    // The animation: one key a frame.
    let times: Vec<f32> = (0..motion.len()).map(|f| f as f32 / motion.fps).collect();
    let last = times.last().copied().unwrap_or(0.0);
    let input = b.accessor(
        &floats(times.iter().copied()),
        times.len(),
        json::accessor::ComponentType::F32,
        json::accessor::Type::Scalar,
        None,
        Some((vec![0.0], vec![last])),
    );
    let mut samplers = Vec::with_capacity(JOINTS + 1);
    let mut channels = Vec::with_capacity(JOINTS + 1);
    let mut channel = |output, node: usize, path| {
        channels.push(json::animation::Channel {
            sampler: json::Index::new(samplers.len() as u32),
            target: json::animation::Target {
                extensions: None,
                extras: Default::default(),
                node: json::Index::new(node as u32),
                path: Valid(path),
            },
            extensions: None,
            extras: Default::default(),
        });
        samplers.push(json::animation::Sampler {
            extensions: None,
            extras: Default::default(),
            input,
            interpolation: Valid(json::animation::Interpolation::Linear),
            output,
        });
    };
    let translation = b.vec3s(&motion.root, None, false);
    channel(translation, 0, json::animation::Property::Translation);
    for j in 0..JOINTS {
        // Neighbouring keys on one side of the sphere, so players blend the short way.
        let mut previous = Quat::IDENTITY;
        let keys: Vec<f32> = poses
            .iter()
            .flat_map(|p| {
                let q = if p[j].dot(previous) < 0.0 {
                    -p[j]
                } else {
                    p[j]
                };
                previous = q;
                q.to_array()
            })
            .collect();
        let output = b.accessor(
            &floats(keys),
            poses.len(),
            json::accessor::ComponentType::F32,
            json::accessor::Type::Vec4,
            None,
            None,
        );
        channel(output, j, json::animation::Property::Rotation);
    }
    b.root.push(json::Animation {
        extensions: None,
        extras: Default::default(),
        channels,
        name: Some("motion".to_string()),
        samplers,
    });
    let scene = b.root.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: None,
        nodes: scene_nodes,
    });
    b.root.scene = Some(scene);
    b
}

fn pad(bytes: &mut Vec<u8>, with: u8) {
    while !bytes.len().is_multiple_of(4) {
        bytes.push(with);
    }
}

/// The motion as a binary glTF (.glb) file's bytes.
pub fn to_glb(motion: &Motion, armature: &Armature, opts: GltfOptions) -> Vec<u8> {
    let mut b = build(motion, armature, opts);
    b.root.push(json::Buffer {
        byte_length: USize64::from(b.bin.len()),
        name: None,
        uri: None,
        extensions: None,
        extras: Default::default(),
    });
    // Serialising a document of plain numbers and strings cannot fail.
    let mut text = b.root.to_vec().unwrap_or_default();
    pad(&mut text, b' ');
    pad(&mut b.bin, 0);
    let total = 12 + 8 + text.len() + 8 + b.bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&text);
    out.extend_from_slice(&(b.bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&b.bin);
    out
}

/// The motion as a text glTF (.gltf) file's bytes, the buffer embedded as base64.
pub fn to_gltf(motion: &Motion, armature: &Armature, opts: GltfOptions) -> Vec<u8> {
    let mut b = build(motion, armature, opts);
    let data = base64::engine::general_purpose::STANDARD.encode(&b.bin);
    b.root.push(json::Buffer {
        byte_length: USize64::from(b.bin.len()),
        name: None,
        uri: Some(format!("data:application/octet-stream;base64,{data}")),
        extensions: None,
        extras: Default::default(),
    });
    b.root.to_vec_pretty().unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::rig::{RestPose, Rig};
    use crate::motion::{forward_kinematics, joint};

    fn walk() -> Motion {
        let mut m = Motion::standing(10);
        for f in 0..m.len() {
            m.root[f].z += 0.05 * f as f32;
            m.rotations[f][joint::L_KNEE] = Quat::from_rotation_x(0.1 * f as f32);
            m.rotations[f][joint::R_SHOULDER] = Quat::from_rotation_z(0.9);
        }
        m
    }

    #[test]
    fn the_glb_reads_back_with_22_joints_a_key_a_frame_and_the_same_pose() {
        let m = walk();
        let arm = Armature::new(Rig::Mixamo, RestPose::TPose);
        let bytes = to_glb(&m, &arm, GltfOptions { mesh: true });
        let gltf = gltf::Gltf::from_slice(&bytes).unwrap();
        let blob = gltf.blob.as_deref().unwrap();
        let skin = gltf.skins().next().unwrap();
        assert_eq!(skin.joints().count(), JOINTS);
        let anim = gltf.animations().next().unwrap();
        assert_eq!(anim.channels().count(), JOINTS + 1);
        let nodes: Vec<_> = gltf.nodes().collect();
        // Rebuild frame 7's joints from the file's keys and rest offsets.
        let mut rotations = [Quat::IDENTITY; JOINTS];
        let mut root = Vec3::ZERO;
        for ch in anim.channels() {
            let reader = ch.reader(|_| Some(blob));
            let times: Vec<f32> = reader.read_inputs().unwrap().collect();
            assert_eq!(times.len(), m.len());
            let node = ch.target().node().index();
            match reader.read_outputs().unwrap() {
                gltf::animation::util::ReadOutputs::Rotations(r) => {
                    rotations[node] = Quat::from_array(r.into_f32().nth(7).unwrap())
                }
                gltf::animation::util::ReadOutputs::Translations(t) => {
                    root = Vec3::from_array(t.into_iter().nth(7).unwrap())
                }
                _ => panic!("only rotations and translations are animated"),
            }
        }
        let mut skel = arm.skeleton.clone();
        for (j, node) in nodes.iter().take(JOINTS).enumerate() {
            assert!(node.name().unwrap().starts_with("mixamorig:"));
            skel.offsets[j] = Vec3::from_array(node.transform().decomposed().0);
        }
        let got = forward_kinematics(&skel, root, &rotations);
        let want = m.frame_joints(7);
        for j in 0..JOINTS {
            assert!((got[j] - want[j]).length() < 1e-5, "joint {j}");
        }
        let plain = to_glb(&m, &arm, GltfOptions { mesh: false });
        assert_eq!(gltf::Gltf::from_slice(&plain).unwrap().meshes().count(), 0);
        assert!(plain.len() < bytes.len());
    }

    #[test]
    fn the_text_form_embeds_the_same_buffer() {
        let m = walk();
        let arm = Armature::new(Rig::Smpl, RestPose::Smpl);
        let text = to_gltf(&m, &arm, GltfOptions { mesh: true });
        let gltf = gltf::Gltf::from_slice(&text).unwrap();
        let uri = match gltf.buffers().next().unwrap().source() {
            gltf::buffer::Source::Uri(uri) => uri.to_string(),
            gltf::buffer::Source::Bin => panic!("the buffer is embedded"),
        };
        let data = uri
            .strip_prefix("data:application/octet-stream;base64,")
            .unwrap();
        let bin = base64::engine::general_purpose::STANDARD
            .decode(data)
            .unwrap();
        let glb = gltf::Gltf::from_slice(&to_glb(&m, &arm, GltfOptions { mesh: true })).unwrap();
        assert_eq!(glb.blob.as_deref().map(|b| &b[..bin.len()]), Some(&bin[..]));
    }
}
