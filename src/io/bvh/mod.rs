//! BVH files: the clip as the file describes it (its own rig and channel
//! values), the reader that parses any BVH from the wild (any rotation order,
//! 3- or 6-channel joints, End Sites, CRLF, tabs), and the writer of the tool's
//! skeleton. Turning a clip into the tool's skeleton is `io::retarget`'s work.

pub mod clip;
pub mod parse;
pub mod write;

pub use clip::{BvhClip, BvhError, BvhJoint, Channel};
pub use parse::{detect_position_semantics, parse_clip, read_clip};
pub use write::{BvhWriteOptions, to_bvh_string, write_bvh};
// The names callers read BVH files by: parse, then retarget onto SMPL-22.
pub use super::retarget::{BvhReadOptions, ReadError, parse_bvh, read_bvh};
