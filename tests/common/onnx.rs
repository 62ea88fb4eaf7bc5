//! The ONNX tests' runtime and tiny models, both from the tests' Python.

use std::path::Path;
use std::sync::OnceLock;

/// True when ONNX Runtime is loaded: the test Python's `onnxruntime` wheel
/// becomes the process-wide runtime, so models loaded after this use it.
/// Otherwise says why in one line (a failure in CI).
pub fn onnx_runtime() -> bool {
    static LOADED: OnceLock<Result<(), String>> = OnceLock::new();
    let Some(python) = super::python() else {
        return false;
    };
    let loaded = LOADED.get_or_init(|| {
        let library = python.ort_library()?;
        icmpg::text::onnx::environment(Some(&library))
            .map(drop)
            .map_err(|e| e.to_string())
    });
    match loaded {
        Ok(()) => true,
        Err(why) => {
            super::skip(format!("no ONNX Runtime: {why}"));
            false
        }
    }
}

/// Builds the test models with the `onnx` Python package into a temp dir.
pub fn models() -> Option<tempfile::TempDir> {
    let python = super::python()?;
    let dir = tempfile::tempdir().expect("temp dir");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/make_models.py");
    let out = python.command().arg(&script).arg(dir.path()).output();
    match out {
        Ok(o) if o.status.success() => Some(dir),
        other => {
            let why = match other {
                Ok(o) => String::from_utf8_lossy(&o.stderr).into_owned(),
                Err(e) => e.to_string(),
            };
            super::skip(format!("cannot make the test models: {why}"));
            None
        }
    }
}

/// Both of the above, or `None` to skip.
pub fn setup() -> Option<tempfile::TempDir> {
    if !onnx_runtime() {
        return None;
    }
    models()
}
