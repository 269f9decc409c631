//! Running the chapter binaries in the end-to-end tests: an output folder of the test's
//! own, the run, its summary and its messages.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// An empty output folder for the test `name` under the temporary folder (named for the
/// test crate and the process, so that parallel test runs do not share it).
pub fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "metropolis-{}-{name}-{}",
        env!("CARGO_CRATE_NAME"),
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    d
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
