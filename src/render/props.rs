//! The props a motion uses (a seat, a box), drawn as the edges of their boxes.

use crate::llm::Prop;
use glam::Vec3;

/// The twelve edges of `prop`'s box, world metres.
pub fn edges(prop: &Prop) -> [(Vec3, Vec3); 12] {
    let centre = Vec3::from_array(prop.position);
    let half = Vec3::from_array(prop.size) * 0.5;
    let corner = |i: usize| {
        let sign = |bit: usize| if i & bit == 0 { -1.0 } else { 1.0 };
        centre + half * Vec3::new(sign(1), sign(2), sign(4))
    };
    // Corners differing in one bit share an edge.
    let mut out = [(Vec3::ZERO, Vec3::ZERO); 12];
    let mut n = 0;
    for i in 0..8 {
        for bit in [1, 2, 4] {
            if i & bit == 0 {
                out[n] = (corner(i), corner(i | bit));
                n += 1;
            }
        }
    }
    out
}
