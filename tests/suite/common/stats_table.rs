//! The statistics a test measured, written for the book's tables: with
//! `METROPOLIS_TEST_STATS` set to a folder (`tools/test_stats.sh` sets it), a test writes
//! what it computed there as `<name>.json`, and the book quotes those numbers instead of
//! typed copies. Unset, nothing is written. A test records its table after its assertions
//! passed, so a failing test writes none; `tools/test_stats.sh` keeps the book's tables
//! unchanged unless every test passed.

use std::path::PathBuf;

use serde_json::{Value, json};

/// The environment variable naming the folder.
pub const VAR: &str = "METROPOLIS_TEST_STATS";

/// Writes `value` as `<name>.json` in the folder `METROPOLIS_TEST_STATS` names, if it is
/// set (through a temporary file, so a reader never sees half a table).
pub fn record(name: &str, value: Value) {
    let Some(dir) = std::env::var_os(VAR) else {
        return;
    };
    let dir = PathBuf::from(dir);
    let path = dir.join(format!("{name}.json"));
    let tmp = dir.join(format!(".{name}.json.tmp"));
    let text = serde_json::to_string_pretty(&value).expect("a JSON value") + "\n";
    std::fs::create_dir_all(&dir)
        .and_then(|()| std::fs::write(&tmp, text))
        .and_then(|()| std::fs::rename(&tmp, &path))
        .unwrap_or_else(|e| panic!("{VAR}: cannot write {}: {e}", path.display()));
}

/// A test statistic against its distribution: the statistic, its degrees of freedom and
/// its p-value.
pub fn statistic(value: f64, dof: usize, p: f64) -> Value {
    json!({ "statistic": value, "dof": dof, "p": p })
}
