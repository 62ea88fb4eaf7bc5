//! The BVH reader: hierarchy and motion into a [`BvhClip`].

use super::clip::{BvhClip, BvhError, BvhJoint, Channel};
use glam::Vec3;
use std::path::Path;

/// Reads and parses a BVH file into its own rig (no retargeting).
pub fn read_clip(path: &Path) -> Result<BvhClip, BvhError> {
    let text = std::fs::read(path).map_err(|source| BvhError::Read {
        path: path.display().to_string(),
        source,
    })?;
    parse_clip(&String::from_utf8_lossy(&text), &path.display().to_string())
}

/// Whitespace-separated words with the line each is on (1-based).
struct Words<'a> {
    file: &'a str,
    lines: std::iter::Peekable<std::iter::Enumerate<std::str::Lines<'a>>>,
    current: std::vec::IntoIter<&'a str>,
    line: usize,
}

impl<'a> Words<'a> {
    fn new(text: &'a str, file: &'a str) -> Self {
        Words {
            file,
            lines: text.lines().enumerate().peekable(),
            current: Vec::new().into_iter(),
            line: 0,
        }
    }

    fn error(&self, message: impl Into<String>) -> BvhError {
        BvhError::Syntax {
            file: self.file.to_string(),
            line: self.line.max(1),
            message: message.into(),
        }
    }

    fn next(&mut self) -> Option<&'a str> {
        loop {
            if let Some(w) = self.current.next() {
                return Some(w);
            }
            let (i, line) = self.lines.next()?;
            self.line = i + 1;
            self.current = line.split_whitespace().collect::<Vec<_>>().into_iter();
        }
    }

    fn expect_word(&mut self, what: &str) -> Result<&'a str, BvhError> {
        self.next()
            .ok_or_else(|| self.error(format!("file ends where {what} was expected")))
    }

    fn expect(&mut self, keyword: &str) -> Result<(), BvhError> {
        let w = self.expect_word(keyword)?;
        if w.eq_ignore_ascii_case(keyword) {
            Ok(())
        } else {
            Err(self.error(format!("expected `{keyword}`, found `{}`", shown(w))))
        }
    }

    fn number(&mut self, what: &str) -> Result<f32, BvhError> {
        let w = self.expect_word(what)?;
        parse_number(w).ok_or_else(|| self.error(format!("{what}: `{}` is not a number", shown(w))))
    }

    fn vec3(&mut self, what: &str) -> Result<Vec3, BvhError> {
        Ok(Vec3::new(
            self.number(what)?,
            self.number(what)?,
            self.number(what)?,
        ))
    }
}

/// The most characters of one word of the file an error message shows.
const WORD_SHOWN: usize = 32;

/// A word of the file as an error message shows it: cut at `WORD_SHOWN`
/// characters and its control characters escaped, so that a binary file
/// given by mistake neither floods nor garbles the terminal.
fn shown(word: &str) -> String {
    let mut out: String = word
        .chars()
        .take(WORD_SHOWN)
        .flat_map(char::escape_debug)
        .collect();
    if word.chars().nth(WORD_SHOWN).is_some() {
        out.push('…');
    }
    out
}

fn parse_number(w: &str) -> Option<f32> {
    w.parse::<f32>().ok().filter(|v| v.is_finite())
}

fn parse_channel(w: &str) -> Option<Channel> {
    let lower = w.to_ascii_lowercase();
    let axis = match lower.as_bytes().first()? {
        b'x' => 0,
        b'y' => 1,
        b'z' => 2,
        _ => return None,
    };
    match &lower[1..] {
        "position" => Some(Channel::Position(axis)),
        "rotation" => Some(Channel::Rotation(axis)),
        _ => None,
    }
}

/// Parses BVH text into its own rig and channel values (no retargeting).
pub fn parse_clip(text: &str, source_name: &str) -> Result<BvhClip, BvhError> {
    let mut w = Words::new(text, source_name);
    w.expect("HIERARCHY")?;
    let mut joints: Vec<BvhJoint> = Vec::new();
    // Joints whose `{` is open; `None` marks an End Site block.
    let mut open: Vec<Option<usize>> = Vec::new();
    let mut channel_count = 0;
    loop {
        let word = w.expect_word("a joint or MOTION")?;
        match word.to_ascii_uppercase().as_str() {
            "ROOT" | "JOINT" => {
                let is_root = word.eq_ignore_ascii_case("ROOT");
                if is_root != open.is_empty() {
                    return Err(w.error(if is_root {
                        "ROOT inside another joint".to_string()
                    } else {
                        "JOINT outside the ROOT's braces".to_string()
                    }));
                }
                if joints.iter().any(|j| j.parent.is_none()) && is_root {
                    return Err(w.error("a second ROOT; only one skeleton per file is read"));
                }
                let name = w.expect_word("a joint name")?.to_string();
                let parent = match open.last() {
                    Some(Some(p)) => Some(*p),
                    Some(None) => return Err(w.error("a JOINT inside an End Site")),
                    None => None,
                };
                w.expect("{")?;
                w.expect("OFFSET")?;
                let offset = w.vec3("OFFSET")?;
                w.expect("CHANNELS")?;
                let n = w.number("the channel count")?;
                if !(n == 0.0 || n == 3.0 || n == 6.0) {
                    return Err(w.error(format!(
                        "joint {} has {n} channels; 0, 3 or 6 expected",
                        shown(&name)
                    )));
                }
                let mut channels = Vec::with_capacity(n as usize);
                for _ in 0..n as usize {
                    let c = w.expect_word("a channel name")?;
                    channels.push(parse_channel(c).ok_or_else(|| {
                        w.error(format!(
                            "`{}` is not a channel (Xposition ... Zrotation)",
                            shown(c)
                        ))
                    })?);
                }
                joints.push(BvhJoint {
                    name,
                    parent,
                    offset,
                    first_channel: channel_count,
                    channels,
                    end_site: None,
                    adds_offset: false,
                });
                channel_count += n as usize;
                open.push(Some(joints.len() - 1));
            }
            "END" => {
                w.expect("Site")?;
                let Some(Some(owner)) = open.last().copied() else {
                    return Err(w.error("End Site outside a joint"));
                };
                w.expect("{")?;
                w.expect("OFFSET")?;
                joints[owner].end_site = Some(w.vec3("OFFSET")?);
                w.expect("}")?;
            }
            "}" => {
                if open.pop().is_none() {
                    return Err(w.error("unmatched `}`"));
                }
            }
            "MOTION" => {
                if !open.is_empty() {
                    return Err(
                        w.error(format!("MOTION before {} joint(s) were closed", open.len()))
                    );
                }
                break;
            }
            other => return Err(w.error(format!("unexpected `{}` in the hierarchy", shown(other)))),
        }
    }
    if joints.is_empty() {
        return Err(w.error("the hierarchy has no joints"));
    }
    w.expect("Frames:")?;
    let frame_count = w.number("the frame count")?;
    if frame_count < 0.0 || frame_count.fract() != 0.0 {
        return Err(w.error(format!("frame count {frame_count} is not a whole number")));
    }
    w.expect("Frame")?;
    w.expect("Time:")?;
    let frame_time = w.number("the frame time")?;
    if frame_time <= 0.0 {
        return Err(w.error(format!("frame time {frame_time} must be positive")));
    }
    let frame_count = frame_count as usize;
    // The count is the file's claim: reserve no more than its text could hold.
    let mut frames = Vec::with_capacity(frame_count.min(text.len()));
    for f in 0..frame_count {
        let mut values = Vec::with_capacity(channel_count);
        for _ in 0..channel_count {
            let what = format!("frame {} of {frame_count}", f + 1);
            values.push(w.number(&what)?);
        }
        frames.push(values);
    }
    if let Some(extra) = w.next() {
        return Err(w.error(format!(
            "`{extra}` after the last of {frame_count} frames ({channel_count} channels each)"
        )));
    }
    let mut clip = BvhClip {
        joints,
        frame_time,
        frames,
    };
    detect_position_semantics(&mut clip);
    Ok(clip)
}

/// Decides per joint whether position channels are absolute (most files: the
/// values repeat the offset, or the root's offset is zero) or add to the offset
/// (iClone exports: the root's offset holds the standing height and the channels
/// move around zero). Only the axes the offset mainly lies along are compared,
/// since the root's travel on the floor says nothing either way.
pub fn detect_position_semantics(clip: &mut BvhClip) {
    for j in &mut clip.joints {
        let size = j.offset.abs().max_element();
        if size <= 0.0 {
            continue;
        }
        let (mut misfit_absolute, mut misfit_delta) = (0.0f64, 0.0f64);
        for (k, c) in j.channels.iter().enumerate() {
            let Channel::Position(axis) = *c else {
                continue;
            };
            let o = j.offset[axis];
            if o.abs() < 0.5 * size {
                continue;
            }
            for values in &clip.frames {
                let v = values[j.first_channel + k];
                misfit_absolute += f64::from((v - o).abs());
                misfit_delta += f64::from(v.abs());
            }
        }
        j.adds_offset = misfit_delta < misfit_absolute;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TINY: &str = "HIERARCHY\r\nROOT Hips\r\n{\r\n\tOFFSET 0 0 0\r\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\r\n\tJOINT Chest\r\n\t{\r\n\t\tOFFSET 0 10 0\r\n\t\tCHANNELS 3 Xrotation Zrotation Yrotation\r\n\t\tEnd Site\r\n\t\t{\r\n\t\t\tOFFSET 0 5 0\r\n\t\t}\r\n\t}\r\n}\r\nMOTION\r\nFrames: 2\r\nFrame Time: 0.0333333\r\n1 2 3 0 0 0 0 0 0\r\n1 2 3 90 0 0 0 0 90\r\n";

    #[test]
    fn parses_crlf_tabs_and_per_joint_rotation_orders() {
        let clip = parse_clip(TINY, "tiny.bvh").unwrap();
        assert_eq!(clip.joints.len(), 2);
        assert_eq!(clip.fps(), 30.0);
        assert_eq!(clip.joints[1].end_site, Some(Vec3::new(0.0, 5.0, 0.0)));
        assert_eq!(
            clip.joints[1].channels,
            vec![
                Channel::Rotation(0),
                Channel::Rotation(2),
                Channel::Rotation(1)
            ]
        );
        let w = clip.world_transforms(1);
        assert!((w[0].0 - Vec3::new(1.0, 2.0, 3.0)).length() < 1e-6);
        // Hips turned 90 degrees about Z: the chest sits along -X.
        assert!(
            (w[1].0 - Vec3::new(-9.0, 2.0, 3.0)).length() < 1e-5,
            "{:?}",
            w[1].0
        );
        // The chest's own Y rotation, applied last, leaves its up axis alone.
        let up = w[1].1 * Vec3::Y;
        assert!((up - Vec3::new(-1.0, 0.0, 0.0)).length() < 1e-5, "{up:?}");
    }

    #[test]
    fn a_broken_file_names_the_file_and_line() {
        let broken = TINY.replace("1 2 3 90 0 0 0 0 90", "1 2 3 90 zero 0 0 0 90");
        let err = parse_clip(&broken, "walk.bvh").unwrap_err().to_string();
        assert!(err.starts_with("walk.bvh:20:"), "{err}");
        assert!(err.contains("`zero` is not a number"), "{err}");
        let short = TINY.replace("1 2 3 90 0 0 0 0 90\r\n", "1 2 3\r\n");
        let err = parse_clip(&short, "walk.bvh").unwrap_err().to_string();
        assert!(err.contains("file ends"), "{err}");
        let unclosed = TINY.replace("\t}\r\n}\r\nMOTION", "\t}\r\nMOTION");
        let err = parse_clip(&unclosed, "walk.bvh").unwrap_err().to_string();
        assert!(err.contains("MOTION before 1 joint"), "{err}");
    }

    #[test]
    fn a_binary_file_is_named_in_a_short_and_printable_message() {
        let mut binary = String::from("\u{1b}[2J\u{7}");
        binary.push_str(&"\u{fffd}".repeat(5000));
        let err = parse_clip(&binary, "clip.bvh").unwrap_err().to_string();
        assert!(
            err.starts_with("clip.bvh:1: expected `HIERARCHY`, found `"),
            "{err}"
        );
        assert!(!err.chars().any(char::is_control), "{err:?}");
        assert!(err.contains("\\u{1b}[2J"), "{err}");
        assert!(err.ends_with("…`"), "{err}");
        assert!(
            err.chars().count() < 120,
            "{} characters",
            err.chars().count()
        );
    }
}
