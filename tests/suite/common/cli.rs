//! Running the chapter binaries in the end-to-end tests: an output folder of the test's
//! own (removed when the test ends), the run, its summary and its messages.

use std::ffi::OsStr;
use std::ops::Deref;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A test's own output folder, not yet created (the binaries under test make it), inside a
/// temporary folder that is removed when the test ends. A failing test (one that panics)
/// keeps it for a look and names it on standard error.
pub struct OutDir {
    path: PathBuf,
    parent: Option<tempfile::TempDir>,
}

impl Drop for OutDir {
    fn drop(&mut self) {
        if std::thread::panicking() {
            if let Some(parent) = self.parent.take() {
                let _ = parent.keep();
            }
            eprintln!(
                "the failed test's output folder is kept: {}",
                self.path.display()
            );
        }
    }
}

impl Deref for OutDir {
    type Target = Path;

    fn deref(&self) -> &Path {
        &self.path
    }
}

impl AsRef<Path> for OutDir {
    fn as_ref(&self) -> &Path {
        &self.path
    }
}

impl AsRef<OsStr> for OutDir {
    fn as_ref(&self) -> &OsStr {
        self.path.as_os_str()
    }
}

/// An output folder for the test `name`, `out` inside a fresh temporary folder named for the
/// calling file and the test.
#[track_caller]
pub fn out_dir(name: &str) -> OutDir {
    let file = Path::new(std::panic::Location::caller().file());
    let stem = file.file_stem().unwrap_or_default().to_string_lossy();
    let parent = tempfile::Builder::new()
        .prefix(&format!("metropolis-{stem}-{name}-"))
        .tempdir()
        .unwrap();
    OutDir {
        path: parent.path().join("out"),
        parent: Some(parent),
    }
}

/// Runs `bin` with `args` (which end with `--out`) and then the folder `out`.
pub fn run_into(bin: &str, args: &[&str], out: &Path) -> Output {
    Command::new(bin).args(args).arg(out).output().unwrap()
}

/// The `summary.json` a run wrote into `dir`, parsed.
pub fn read_summary(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json written");
    serde_json::from_str(&text).expect("summary.json is valid JSON")
}

/// A run's standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
