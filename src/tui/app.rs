//! The UI state: what the screen shows, folded from actions by `update`.

use crate::io::ExportSettings;
use crate::io::export::MotionSource;
use crate::io::rig::Rig;
use crate::motion::Motion;
use crate::mpg::{Candidate, MpgSettings, SegmentState, SegmentStatus, Session, Summary};
use crate::render::camera::Camera;
use crate::tokens::FRAMES_PER_TOKEN;
pub use crate::tui::action::Backend;
use crate::tui::action::{ExportFormat, SessionEntry};
use ratatui_textarea::TextArea;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// The panels Tab cycles through.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Panel {
    Prompt,
    Segments,
    Candidates,
    Preview,
}

impl Panel {
    pub fn next(self) -> Panel {
        match self {
            Panel::Prompt => Panel::Segments,
            Panel::Segments => Panel::Candidates,
            Panel::Candidates => Panel::Preview,
            Panel::Preview => Panel::Prompt,
        }
    }
}

/// Where the run stands.
#[derive(Debug, Clone, PartialEq)]
pub enum Phase {
    /// Nothing run yet: the prompt is waiting.
    Idle,
    /// Loading the parts and asking the planner.
    Planning,
    Generating,
    Paused,
    Finished(Summary),
    Failed(String),
}

impl Phase {
    pub fn is_running(&self) -> bool {
        matches!(self, Phase::Planning | Phase::Generating | Phase::Paused)
    }
}

/// How a segment row reads, from the engine's status plus what the user did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SegmentLook {
    Planned,
    Generating,
    Chosen,
    Accepted,
    Rejected,
    Flagged,
}

impl SegmentLook {
    pub fn label(self) -> &'static str {
        match self {
            SegmentLook::Planned => "planned",
            SegmentLook::Generating => "generating",
            SegmentLook::Chosen => "chosen",
            SegmentLook::Accepted => "accepted",
            SegmentLook::Rejected => "rejected",
            SegmentLook::Flagged => "flagged",
        }
    }
}

/// A segment as the UI tracks it.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentRow {
    pub segment: SegmentState,
    /// Rejected by the user and not yet started again.
    pub rejected: bool,
}

impl SegmentRow {
    pub fn look(&self) -> SegmentLook {
        if self.rejected {
            return SegmentLook::Rejected;
        }
        match self.segment.status {
            SegmentStatus::Accepted => SegmentLook::Accepted,
            _ if self.segment.flagged => SegmentLook::Flagged,
            SegmentStatus::Pending => SegmentLook::Planned,
            SegmentStatus::Running => SegmentLook::Generating,
            SegmentStatus::Done => SegmentLook::Chosen,
        }
    }
}

/// The step in flight (or the last one) and its candidates as they arrive.
#[derive(Debug, Clone, PartialEq)]
pub struct StepView {
    pub segment: usize,
    pub step: usize,
    /// Slot `i` is candidate `i`, `None` until its score arrives.
    pub candidates: Vec<Option<Candidate>>,
    /// The index and the candidate the engine kept. After the re-triggers
    /// run out it may come from an earlier attempt than the one listed.
    pub chosen: Option<(usize, Candidate)>,
    /// Re-triggers of this step so far: attempt and reason.
    pub retriggers: Vec<(usize, String)>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    Info,
    Warning,
    Error,
}

#[derive(Debug, Clone, PartialEq)]
pub struct LogLine {
    /// Seconds since the UI started.
    pub at: f32,
    pub level: Level,
    pub text: String,
}

/// The skeleton preview: the chosen motion playing, the highlighted
/// candidate over it.
#[derive(Debug, Clone, PartialEq)]
pub struct Preview {
    pub motion: Option<Motion>,
    /// (segment, step, index) of the decoded candidate and its motion.
    pub candidate: Option<((usize, usize, usize), Motion)>,
    /// What the simulated body did over each kept step, by (segment, step),
    /// as the engine reported it.
    pub simulated: BTreeMap<(usize, usize), Motion>,
    /// Draw the simulated body over the kinematic target.
    pub show_physics: bool,
    /// Playhead, seconds into `motion`.
    pub time: f32,
    pub playing: bool,
    /// Playback speed factor.
    pub speed: f32,
    /// 1 frames a standing body to fill most of the panel; below 1 is closer.
    pub zoom: f32,
    /// Direction and lens (the framing places it).
    pub camera: Camera,
}

/// Where a frame of the chosen motion falls: segment, step, frame within it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StepFrame {
    pub segment: usize,
    pub step: usize,
    pub offset: usize,
}

/// The export dialog.
#[derive(Debug, Clone)]
pub struct ExportDialog {
    pub format: ExportFormat,
    pub path: TextArea<'static>,
    /// The file's options: frame rate, in-place, rig and the motion
    /// (kinematic or simulated) are chosen here, the rest come from `[export]`.
    pub options: ExportSettings,
    /// The choice Up/Down changes; Tab moves to the next.
    pub field: ExportField,
    /// Written, waiting for the result.
    pub writing: bool,
}

/// The choices of the export dialog.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportField {
    Format,
    Fps,
    InPlace,
    Rig,
    Motion,
}

/// The frame rates the dialog steps through.
pub const EXPORT_RATES: [f32; 6] = [24.0, 25.0, 30.0, 50.0, 60.0, 120.0];

impl ExportDialog {
    pub fn new(path: &str, options: ExportSettings) -> ExportDialog {
        ExportDialog {
            format: ExportFormat::Bvh,
            path: prompt_editor(path),
            options,
            field: ExportField::Format,
            writing: false,
        }
    }

    /// Tab: the next choice.
    pub fn next_field(&mut self) {
        self.field = match self.field {
            ExportField::Format => ExportField::Fps,
            ExportField::Fps => ExportField::InPlace,
            ExportField::InPlace => ExportField::Rig,
            ExportField::Rig => ExportField::Motion,
            ExportField::Motion => ExportField::Format,
        };
    }

    /// Up (`forward` false) or Down on the current choice.
    pub fn step(&mut self, forward: bool) {
        fn cycle<T: Copy + PartialEq>(all: &[T], now: T, forward: bool) -> T {
            let n = all.len();
            let i = all.iter().position(|x| *x == now).unwrap_or(0);
            all[if forward {
                (i + 1) % n
            } else {
                (i + n - 1) % n
            }]
        }
        match self.field {
            ExportField::Format => {
                let old = self.format;
                self.format = cycle(&ExportFormat::ALL, old, forward);
                let path = self.path.lines().join("");
                if let Some(stem) = path.strip_suffix(&format!(".{}", old.extension())) {
                    self.path = prompt_editor(&format!("{stem}.{}", self.format.extension()));
                }
            }
            ExportField::Fps => {
                let fps = self.options.fps;
                self.options.fps = if forward {
                    EXPORT_RATES.into_iter().find(|r| *r > fps + 1e-3)
                } else {
                    EXPORT_RATES.into_iter().rev().find(|r| *r < fps - 1e-3)
                }
                .unwrap_or(fps);
            }
            ExportField::InPlace => self.options.in_place = !self.options.in_place,
            ExportField::Rig => self.options.rig = cycle(&Rig::ALL, self.options.rig, forward),
            ExportField::Motion => {
                self.options.motion = cycle(&MotionSource::ALL, self.options.motion, forward)
            }
        }
    }
}

/// What covers the panels, taking the keys.
#[derive(Debug, Clone)]
pub enum Overlay {
    None,
    Help,
    Export(ExportDialog),
    /// Editing a segment's text.
    Edit {
        segment: usize,
        text: TextArea<'static>,
    },
    /// The saved sessions; `None` while they are being listed. The files
    /// that could not be read are listed with why, not offered.
    Open {
        sessions: Option<Vec<SessionEntry>>,
        unreadable: Vec<String>,
        selected: usize,
    },
    /// Opening a session would end the run in progress.
    ConfirmOpen {
        id: String,
    },
    /// Quit asked with unsaved motion.
    ConfirmQuit,
}

/// Everything the screen shows.
#[derive(Debug, Clone)]
pub struct State {
    pub prompt: TextArea<'static>,
    /// The prompt of the current run (the editor may have changed since).
    pub run_prompt: Option<String>,
    pub focus: Panel,
    pub overlay: Overlay,
    pub phase: Phase,
    pub settings: MpgSettings,
    pub backend: Backend,
    pub cot: String,
    /// The session as the engine last saved it (id, settings, backends).
    pub session: Option<Box<Session>>,
    /// The id the running engine saves under.
    pub session_id: Option<String>,
    pub segments: Vec<SegmentRow>,
    pub selected_segment: usize,
    pub step: Option<StepView>,
    pub selected_candidate: usize,
    /// R_total of every chosen step, in order.
    pub rewards: Vec<f32>,
    pub log: Vec<LogLine>,
    pub show_log: bool,
    pub warnings: usize,
    pub preview: Preview,
    /// Seconds since the UI started, and since the run started.
    pub clock: f32,
    pub run_started: Option<f32>,
    /// The last thing that happened, for the status line.
    pub message: Option<(Level, String)>,
    /// Motion generated since the last export or save.
    pub unsaved: bool,
    /// Where the export dialog proposes to write.
    pub export_dir: PathBuf,
    /// What the export dialog starts from (`[export]`).
    pub export: ExportSettings,
    pub quit: bool,
}

impl State {
    pub fn new(settings: MpgSettings, backend: Backend, export_dir: PathBuf) -> State {
        State {
            prompt: prompt_editor(""),
            run_prompt: None,
            focus: Panel::Prompt,
            overlay: Overlay::None,
            phase: Phase::Idle,
            settings,
            backend,
            cot: String::new(),
            session: None,
            session_id: None,
            segments: Vec::new(),
            selected_segment: 0,
            step: None,
            selected_candidate: 0,
            rewards: Vec::new(),
            log: Vec::new(),
            show_log: false,
            warnings: 0,
            preview: Preview {
                motion: None,
                candidate: None,
                simulated: BTreeMap::new(),
                show_physics: false,
                time: 0.0,
                playing: true,
                speed: 1.0,
                zoom: 1.0,
                camera: Camera::default(),
            },
            clock: 0.0,
            run_started: None,
            message: None,
            unsaved: false,
            export_dir,
            export: ExportSettings::default(),
            quit: false,
        }
    }

    pub fn prompt_text(&self) -> String {
        self.prompt.lines().join("\n").trim().to_string()
    }

    /// Tokens needed by the whole plan and chosen so far.
    pub fn progress(&self) -> (usize, usize) {
        self.segments.iter().fold((0, 0), |(done, needed), row| {
            let s = &row.segment;
            (
                done + s.token_count().min(s.tokens_needed()),
                needed + s.tokens_needed(),
            )
        })
    }

    /// Steps a segment takes at the current horizon.
    pub fn steps_of(&self, segment: &SegmentState) -> usize {
        segment
            .tokens_needed()
            .div_ceil(self.settings.horizon.max(1))
    }

    /// The candidate the cursor is on, if its score has arrived.
    pub fn highlighted_candidate(&self) -> Option<(usize, &Candidate)> {
        let step = self.step.as_ref()?;
        let c = step.candidates.get(self.selected_candidate)?.as_ref()?;
        Some((self.selected_candidate, c))
    }

    /// The first frame of each segment's generated motion in the chosen
    /// motion (what the preview plays).
    pub fn segment_starts(&self) -> Vec<usize> {
        let mut at = 0;
        self.segments
            .iter()
            .map(|row| {
                let start = at;
                at += row.segment.token_count() * FRAMES_PER_TOKEN;
                start
            })
            .collect()
    }

    /// The step a frame of the chosen motion was generated by.
    pub fn step_at(&self, frame: usize) -> Option<StepFrame> {
        let mut at = 0;
        for (segment, row) in self.segments.iter().enumerate() {
            for (step, record) in row.segment.steps.iter().enumerate() {
                let frames = record.tokens.len() * FRAMES_PER_TOKEN;
                if frame < at + frames {
                    return Some(StepFrame {
                        segment,
                        step,
                        offset: frame - at,
                    });
                }
                at += frames;
            }
        }
        None
    }

    /// The frame of the chosen motion under the playhead.
    pub fn playhead_frame(&self) -> Option<usize> {
        let motion = self.preview.motion.as_ref().filter(|m| !m.is_empty())?;
        Some(((self.preview.time * motion.fps).max(0.0) as usize) % motion.len())
    }

    pub fn log_line(&mut self, level: Level, text: impl Into<String>) {
        let text = text.into();
        self.log.push(LogLine {
            at: self.clock,
            level,
            text: text.clone(),
        });
        if level == Level::Warning {
            self.warnings += 1;
        }
        self.message = Some((level, text));
    }

    /// The default export path: the prompt's first words, in the export dir.
    pub fn default_export_path(&self, format: ExportFormat) -> PathBuf {
        let prompt = self
            .run_prompt
            .clone()
            .unwrap_or_else(|| self.prompt_text());
        self.export_dir
            .join(format!("{}.{}", slug(&prompt), format.extension()))
    }
}

/// A file name from a prompt: lowercase words joined by '-', at most six.
pub fn slug(text: &str) -> String {
    let words: Vec<String> = text
        .split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty())
        .take(6)
        .map(|w| w.to_lowercase())
        .collect();
    if words.is_empty() {
        "motion".to_string()
    } else {
        words.join("-")
    }
}

/// A one-line-or-more editor with the given text and the cursor at its end.
pub fn prompt_editor(text: &str) -> TextArea<'static> {
    let mut area = TextArea::new(text.lines().map(str::to_string).collect());
    area.move_cursor(ratatui_textarea::CursorMove::Bottom);
    area.move_cursor(ratatui_textarea::CursorMove::End);
    area
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slugs_are_file_names() {
        assert_eq!(
            slug("He walks forward, then waves!"),
            "he-walks-forward-then-waves"
        );
        assert_eq!(slug("  ...  "), "motion");
        assert_eq!(slug("a b c d e f g h"), "a-b-c-d-e-f");
    }
}

#[cfg(test)]
mod export_dialog_tests {
    use super::*;

    #[test]
    fn the_dialog_steps_rates_in_place_rigs_and_motion_from_the_settings() {
        let mut d = ExportDialog::new("/x/walk.bvh", ExportSettings::default());
        d.step(true);
        assert_eq!(d.format, ExportFormat::Npz);
        assert_eq!(d.path.lines().join(""), "/x/walk.npz");
        d.next_field();
        d.step(true);
        d.step(true);
        assert_eq!(d.options.fps, 60.0, "30 -> 50 -> 60");
        d.step(false);
        assert_eq!(d.options.fps, 50.0);
        d.next_field();
        d.step(true);
        assert!(d.options.in_place);
        d.next_field();
        d.step(true);
        assert_eq!(d.options.rig, Rig::Mixamo);
        d.next_field();
        d.step(true);
        assert_eq!(d.options.motion, MotionSource::Simulated);
        d.next_field();
        assert_eq!(d.field, ExportField::Format);
    }
}
