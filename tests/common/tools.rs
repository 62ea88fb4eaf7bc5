//! The Python packages, tmux and Blender the tests talk to, set up by the
//! tests themselves the first time and reused after: a Python environment
//! under target/ holding `tests/requirements-python.txt`, and tmux and
//! Blender from apt when running as root. A file lock keeps parallel test threads and test binaries
//! from setting up at once.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// What the Python environment must hold; a change re-installs it.
const REQUIREMENTS: &str = include_str!("../requirements-python.txt");

/// A Python interpreter that imports everything in the requirements file.
#[derive(Debug)]
pub struct Python {
    exe: PathBuf,
    /// Set when the packages were installed with `pip install --target`
    /// because no venv could be made.
    site: Option<PathBuf>,
}

impl Python {
    /// `python` ready to run, with the packages importable.
    pub fn command(&self) -> Command {
        let mut c = Command::new(&self.exe);
        if let Some(site) = &self.site {
            c.env("PYTHONPATH", site);
        }
        c
    }

    /// ONNX Runtime's shared library inside the `onnxruntime` package.
    pub fn ort_library(&self) -> Result<PathBuf, String> {
        let code = "import onnxruntime, os; print(os.path.dirname(onnxruntime.__file__))";
        let out = run(self.command().args(["-c", code]))?;
        let capi = PathBuf::from(out.trim()).join("capi");
        std::fs::read_dir(&capi)
            .map_err(|e| format!("{}: {e}", capi.display()))?
            .flatten()
            .map(|entry| entry.path())
            .find(|p| {
                p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with("libonnxruntime.so"))
            })
            .ok_or_else(|| format!("no libonnxruntime in {}", capi.display()))
    }
}

/// The tests' Python, set up on first use; `None` after saying why it cannot be had.
pub fn python() -> Option<&'static Python> {
    static PYTHON: OnceLock<Result<Python, String>> = OnceLock::new();
    match PYTHON.get_or_init(set_up_python) {
        Ok(python) => Some(python),
        Err(why) => {
            super::skip(format!("no Python with the test packages: {why}"));
            None
        }
    }
}

/// True when tmux runs (installed from apt first when root); otherwise says why.
pub fn require_tmux() -> bool {
    static TMUX: OnceLock<Result<(), String>> = OnceLock::new();
    require_debian(&TMUX, "tmux", &["-V"], &["tmux"])
}

/// True when Debian's Blender runs with numpy for its glTF importer
/// (installed from apt first when root); otherwise says why.
pub fn require_blender() -> bool {
    static BLENDER: OnceLock<Result<(), String>> = OnceLock::new();
    require_debian(&BLENDER, "blender", &["-v"], &["blender", "python3-numpy"])
}

/// Whether `program probe` runs, installing `packages` from apt the first
/// time it does not; the answer is kept in `ready`.
fn require_debian(
    ready: &OnceLock<Result<(), String>>,
    program: &str,
    probe: &[&str],
    packages: &[&str],
) -> bool {
    let ready = ready.get_or_init(|| {
        let works = || {
            Command::new(program)
                .args(probe)
                .output()
                .is_ok_and(|o| o.status.success())
        };
        if works() {
            return Ok(());
        }
        let _lock = lock(&tools_dir()?.join("apt.lock"))?;
        if !works() {
            for package in packages {
                apt_install(package)?;
            }
        }
        works()
            .then_some(())
            .ok_or_else(|| format!("{program} does not run"))
    });
    match ready {
        Ok(()) => true,
        Err(why) => {
            super::skip(format!("no {program}: {why}"));
            false
        }
    }
}

fn tools_dir() -> Result<PathBuf, String> {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("tools");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    Ok(dir)
}

fn set_up_python() -> Result<Python, String> {
    let dir = tools_dir()?;
    let _lock = lock(&dir.join("python.lock"))?;
    let venv = dir.join("venv");
    let site = dir.join("site");
    let stamp = dir.join("python-installed.txt");
    let python = |with_venv: bool| {
        if with_venv {
            Python {
                exe: venv.join("bin/python3"),
                site: None,
            }
        } else {
            Python {
                exe: "python3".into(),
                site: Some(site.clone()),
            }
        }
    };
    if std::fs::read_to_string(&stamp).is_ok_and(|s| s == REQUIREMENTS) {
        return Ok(python(venv.is_dir()));
    }
    let _ = std::fs::remove_file(&stamp);
    let (with_deps, bare) = requirements();
    let made = match make_venv(&venv) {
        Ok(()) => python(true),
        Err(why) => {
            eprintln!("note: no venv ({why}); installing with pip --target");
            let _ = std::fs::remove_dir_all(&venv);
            if run(Command::new("python3").args(["-m", "pip", "--version"])).is_err() {
                apt_install("python3-pip")?;
            }
            python(false)
        }
    };
    for (packages, extra) in [(with_deps, None), (bare, Some("--no-deps"))] {
        if packages.is_empty() {
            continue;
        }
        let mut pip = Command::new(&made.exe);
        pip.args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
        ])
        .args(["--retries", "2", "--timeout", "30"])
        .args(extra)
        .args(&packages);
        if let Some(site) = &made.site {
            pip.arg("--upgrade").arg("--target").arg(site);
        }
        run(&mut pip)?;
    }
    std::fs::write(&stamp, REQUIREMENTS).map_err(|e| format!("{}: {e}", stamp.display()))?;
    Ok(made)
}

/// The requirement lines, split into those installed with their
/// dependencies and those marked `# no-deps`.
fn requirements() -> (Vec<&'static str>, Vec<&'static str>) {
    let mut with_deps = Vec::new();
    let mut bare = Vec::new();
    for line in REQUIREMENTS.lines() {
        let (package, comment) = line.split_once('#').unwrap_or((line, ""));
        let package = package.trim();
        if package.is_empty() {
            continue;
        }
        if comment.trim() == "no-deps" {
            bare.push(package);
        } else {
            with_deps.push(package);
        }
    }
    (with_deps, bare)
}

/// A venv with pip; Debian's python3 needs `python3-venv` for that.
fn make_venv(venv: &Path) -> Result<(), String> {
    let make = || {
        run(Command::new("python3")
            .args(["-m", "venv", "--clear"])
            .arg(venv))
    };
    make().or_else(|_| {
        apt_install("python3-venv")?;
        make()
    })?;
    Ok(())
}

/// Installs a Debian package when running as root.
fn apt_install(package: &str) -> Result<(), String> {
    let root = run(Command::new("id").arg("-u")).is_ok_and(|uid| uid.trim() == "0");
    if !root {
        return Err(format!(
            "not root, so not installed (apt-get install {package})"
        ));
    }
    let install = || {
        run(Command::new("apt-get").args([
            "install",
            "-y",
            "-qq",
            "-o",
            "DPkg::Lock::Timeout=600",
            package,
        ]))
    };
    install()
        .or_else(|_| {
            run(Command::new("apt-get").args(["update", "-qq"]))?;
            install()
        })
        .map(drop)
}

/// Runs `command`, giving its stdout, or the tail of its stderr on failure.
fn run(command: &mut Command) -> Result<String, String> {
    let shown = format!("{command:?}");
    let out = command.output().map_err(|e| format!("{shown}: {e}"))?;
    if out.status.success() {
        return Ok(String::from_utf8_lossy(&out.stdout).into_owned());
    }
    let stderr = String::from_utf8_lossy(&out.stderr);
    let tail: Vec<&str> = stderr.lines().rev().take(3).collect();
    let tail: Vec<&str> = tail.into_iter().rev().collect();
    Err(format!("{shown} failed: {}", tail.join(" / ")))
}

/// Holds an exclusive lock on `path` until dropped.
fn lock(path: &Path) -> Result<File, String> {
    let file = File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    file.lock()
        .map_err(|e| format!("lock {}: {e}", path.display()))?;
    Ok(file)
}
