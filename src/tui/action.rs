//! Everything that changes the UI state ([`Action`]) and everything the UI
//! asks the outside world to do ([`Effect`]).

use crate::io::export::MotionSource;
use crate::motion::Motion;
use crate::physics::KinematicMetrics;
use ratatui_textarea::Input;
use std::path::PathBuf;

/// The commands a key can be bound to, in the order the help overlay lists them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum KeyCommand {
    Run,
    Accept,
    Reject,
    Retrigger,
    Edit,
    Prompt,
    Play,
    FrameBack,
    FrameForward,
    SegmentBack,
    SegmentForward,
    Slower,
    Faster,
    Physics,
    Up,
    Down,
    OrbitLeft,
    OrbitRight,
    ZoomIn,
    ZoomOut,
    NextPanel,
    Export,
    Save,
    Open,
    Log,
    Help,
    Quit,
}

impl KeyCommand {
    pub const ALL: &'static [KeyCommand] = &[
        KeyCommand::Run,
        KeyCommand::Accept,
        KeyCommand::Reject,
        KeyCommand::Retrigger,
        KeyCommand::Edit,
        KeyCommand::Prompt,
        KeyCommand::Play,
        KeyCommand::FrameBack,
        KeyCommand::FrameForward,
        KeyCommand::SegmentBack,
        KeyCommand::SegmentForward,
        KeyCommand::Slower,
        KeyCommand::Faster,
        KeyCommand::Physics,
        KeyCommand::Up,
        KeyCommand::Down,
        KeyCommand::OrbitLeft,
        KeyCommand::OrbitRight,
        KeyCommand::ZoomIn,
        KeyCommand::ZoomOut,
        KeyCommand::NextPanel,
        KeyCommand::Export,
        KeyCommand::Save,
        KeyCommand::Open,
        KeyCommand::Log,
        KeyCommand::Help,
        KeyCommand::Quit,
    ];

    /// The name in `assets/keymap.toml` and `[tui.keys]`.
    pub fn name(self) -> &'static str {
        match self {
            KeyCommand::Run => "run",
            KeyCommand::Accept => "accept",
            KeyCommand::Reject => "reject",
            KeyCommand::Retrigger => "retrigger",
            KeyCommand::Edit => "edit",
            KeyCommand::Prompt => "prompt",
            KeyCommand::Play => "play",
            KeyCommand::FrameBack => "frame_back",
            KeyCommand::FrameForward => "frame_forward",
            KeyCommand::SegmentBack => "segment_back",
            KeyCommand::SegmentForward => "segment_forward",
            KeyCommand::Slower => "slower",
            KeyCommand::Faster => "faster",
            KeyCommand::Physics => "physics",
            KeyCommand::Up => "up",
            KeyCommand::Down => "down",
            KeyCommand::OrbitLeft => "orbit_left",
            KeyCommand::OrbitRight => "orbit_right",
            KeyCommand::ZoomIn => "zoom_in",
            KeyCommand::ZoomOut => "zoom_out",
            KeyCommand::NextPanel => "next_panel",
            KeyCommand::Export => "export",
            KeyCommand::Save => "save",
            KeyCommand::Open => "open",
            KeyCommand::Log => "log",
            KeyCommand::Help => "help",
            KeyCommand::Quit => "quit",
        }
    }

    pub fn from_name(name: &str) -> Option<KeyCommand> {
        KeyCommand::ALL.iter().copied().find(|c| c.name() == name)
    }

    /// What the help overlay says the command does.
    pub fn help(self) -> &'static str {
        match self {
            KeyCommand::Run => "run the prompt (plan, then generate segment by segment)",
            KeyCommand::Accept => "accept the selected segment",
            KeyCommand::Reject => "reject the selected segment (it is generated again)",
            KeyCommand::Retrigger => "re-trigger the current step of the selected segment",
            KeyCommand::Edit => "edit the selected segment's text",
            KeyCommand::Prompt => "go to the prompt editor",
            KeyCommand::Play => "play / pause the preview",
            KeyCommand::FrameBack => "pause, one frame back",
            KeyCommand::FrameForward => "pause, one frame on",
            KeyCommand::SegmentBack => "previous segment in the preview",
            KeyCommand::SegmentForward => "next segment in the preview",
            KeyCommand::Slower => "half the playback speed",
            KeyCommand::Faster => "twice the playback speed",
            KeyCommand::Physics => "simulated body over the target",
            KeyCommand::Up => "previous segment or candidate",
            KeyCommand::Down => "next segment or candidate",
            KeyCommand::OrbitLeft => "orbit the camera left",
            KeyCommand::OrbitRight => "orbit the camera right",
            KeyCommand::ZoomIn => "zoom in",
            KeyCommand::ZoomOut => "zoom out",
            KeyCommand::NextPanel => "next panel",
            KeyCommand::Export => "export dialog (BVH, NPZ or JSON)",
            KeyCommand::Save => "save the session",
            KeyCommand::Open => "open a saved session",
            KeyCommand::Log => "show / hide the log",
            KeyCommand::Help => "this help",
            KeyCommand::Quit => "quit",
        }
    }
}

/// Something that changes the UI state: a key, an engine event, the result
/// of an effect, or time passing.
#[derive(Debug, Clone)]
pub enum Action {
    Key(KeyCommand),
    /// Esc: close the overlay or leave the editor.
    Cancel,
    /// Enter inside a dialog.
    Confirm,
    /// Alt+Enter in the prompt editor.
    NewLine,
    /// A key typed into the focused text field.
    Input(Input),
    /// Time passed (drives the preview playhead and the clock).
    Tick {
        dt: f32,
    },
    Engine(crate::mpg::Event),
    /// The engine took the run, saving it under this id.
    RunStarted {
        session_id: String,
    },
    /// A saved session opened for viewing and export.
    SessionLoaded(Box<crate::mpg::Session>),
    /// The parts loaded: the names the status line shows.
    BackendReady(Backend),
    /// The motion chosen so far, decoded, for the preview.
    PreviewMotion(Motion),
    /// The highlighted candidate decoded after the chosen prefix.
    CandidatePreview {
        segment: usize,
        step: usize,
        index: usize,
        motion: Motion,
    },
    /// A file was written: which motion, and its Phys-Err as written
    /// (`None` for the JSON record).
    Exported {
        path: PathBuf,
        motion: MotionSource,
        phys_err: Option<KinematicMetrics>,
    },
    Saved {
        path: PathBuf,
    },
    /// The saved sessions, and the files that could not be read (with why).
    SessionsListed {
        sessions: Vec<SessionEntry>,
        unreadable: Vec<String>,
    },
    /// An effect failed; shown in the status line and the log.
    EffectFailed(String),
}

/// The names of the loaded parts, as the status line shows them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Backend {
    pub planner: String,
    pub generator: String,
    pub model: String,
    /// How the active libraries' parts were had ("library `studio`: built
    /// its codebook and index in 31.2 s"), shown once they are loaded.
    pub library: String,
}

/// A saved session as the open dialog lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionEntry {
    pub id: String,
    pub prompt: String,
    pub finished: bool,
}

/// The export formats the dialog offers: the export path's own.
pub use crate::io::export::Format as ExportFormat;

/// What the event loop does on the UI's behalf.
#[derive(Debug, Clone, PartialEq)]
pub enum Effect {
    /// Plan and generate this prompt with a fresh engine.
    Start {
        prompt: String,
    },
    /// Continue an opened, unfinished session where it stopped.
    Resume {
        session: Box<crate::mpg::Session>,
    },
    /// Load the parts (the codebook decodes an opened session for the
    /// preview and export) without starting a run.
    LoadParts,
    /// A command to the running engine.
    Engine(crate::mpg::Command),
    /// Decode the candidate `index` of this step after the chosen prefix.
    DecodeCandidate {
        segment: usize,
        step: usize,
        index: usize,
    },
    Export {
        format: ExportFormat,
        path: PathBuf,
        options: crate::io::ExportSettings,
    },
    Save,
    ListSessions,
    Open {
        id: String,
    },
    Quit,
}
