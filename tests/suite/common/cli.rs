//! Running the chapter binaries in the end-to-end tests: an output folder of the test's
//! own (removed when the test ends), the run, its summary and its messages.

use std::ffi::OsStr;
use std::ops::Deref;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A test's own output folder, removed when the test ends. A failing test (one that
/// panics) keeps it for a look and names it on standard error.
pub struct OutDir(PathBuf);

impl Deref for OutDir {
    type Target = Path;

    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for OutDir {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<OsStr> for OutDir {
    fn as_ref(&self) -> &OsStr {
        self.0.as_os_str()
    }
}

impl Drop for OutDir {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!(
                "the failed test's output folder is kept: {}",
                self.0.display()
            );
        } else {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// An output folder for the test `name` under the temporary folder (named for the calling
/// file, so that two files' tests of the same name do not share it, and for the process, so
/// that parallel test runs do not), not yet created: the binaries under test make it.
#[track_caller]
pub fn out_dir(name: &str) -> OutDir {
    let file = Path::new(std::panic::Location::caller().file());
    let stem = file.file_stem().unwrap_or_default().to_string_lossy();
    let d = std::env::temp_dir().join(format!("metropolis-{stem}-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    OutDir(d)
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
