//! `icmpg convert IN OUT`: any clip the tool reads to any motion file it
//! writes, through the same retargeting and export as generated motion.

use super::GlobalArgs;
use super::generate::ExportArgs;
use anyhow::{Context, bail};
use icmpg::config::Config;
use icmpg::io::bvh::{BvhReadOptions, read_bvh};
use icmpg::io::export::{Body, Format, export};
use icmpg::io::npz::{HUMANML3D_FPS, NpzExtras, read_amass, read_humanml3d_joints, read_npz};
use icmpg::library::import::fit_rotations;
use icmpg::motion::Motion;
use icmpg::physics::Simulator;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The clip to read: .bvh (CMU, Bandai, Mixamo, iClone, 3ds Max and other
    /// known rigs), .npz (the tool's exports or AMASS) or .npy (HumanML3D new_joints).
    pub input: PathBuf,
    /// The file to write: .bvh, .npz, .glb or .gltf. The frame rate stays the
    /// clip's own unless --fps is given.
    pub output: PathBuf,
    #[command(flatten)]
    pub export: ExportArgs,
}

/// Reads any clip the tool knows as a motion on its skeleton, at the clip's
/// own frame rate.
pub fn read_clip(path: &Path) -> anyhow::Result<Motion> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let motion = match ext.as_deref() {
        Some("bvh") => read_bvh(path, &BvhReadOptions::default())?,
        Some("npz") if icmpg::io::npz::is_tool_export(path)? => read_npz(path)?,
        Some("npz") => read_amass(path)?,
        Some("npy") => fit_rotations(&read_humanml3d_joints(path)?, HUMANML3D_FPS),
        _ => bail!(
            "{}: unknown clip type; convert reads .bvh, .npz (the tool's exports or AMASS) and .npy (HumanML3D new_joints)",
            path.display()
        ),
    };
    if motion.is_empty() {
        bail!("{}: the file holds no frames", path.display());
    }
    Ok(motion)
}

pub fn run(global: &GlobalArgs, args: Args) -> anyhow::Result<()> {
    if !Format::of(&args.output)?.holds_motion() {
        bail!(
            "{}: convert writes motion files; name the output .bvh, .npz, .glb or .gltf",
            args.output.display()
        );
    }
    let config = Config::load(global.config.as_deref())?;
    // Every reader's error names the file.
    let motion = read_clip(&args.input)?;
    // A conversion keeps the clip's frames unless a rate is asked for.
    let mut settings = config.export.clone();
    settings.fps = motion.fps;
    let settings = args.export.apply(&settings);
    let body = Simulator::new(&config.physics);
    let written = export(
        &args.output,
        &motion,
        &NpzExtras::default(),
        None,
        &settings,
        Body::Simulate(&body),
    )
    .with_context(|| format!("writing {}", args.output.display()))?;
    writeln!(
        std::io::stdout().lock(),
        "wrote {} ({} frames at {} fps)",
        args.output.display(),
        written.map_or(0, |m| m.len()),
        settings.fps
    )?;
    Ok(())
}
