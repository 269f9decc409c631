//! Writing results: atomic files, output folders, `summary.json` and CSV tables.
//!
//! Every file is first written in full to a temporary name in the same folder and then
//! renamed over the target, so a reader (or a crash, or Ctrl-C) never sees half a file.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// An error writing an output, naming the file.
#[derive(Debug)]
pub struct OutputError {
    /// The file or folder that could not be written.
    pub path: PathBuf,
    /// What went wrong.
    pub message: String,
}

impl std::fmt::Display for OutputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "cannot write {}: {}", self.path.display(), self.message)
    }
}

impl std::error::Error for OutputError {}

fn err(path: &Path, e: impl std::fmt::Display) -> OutputError {
    OutputError {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

// ANCHOR: write_atomic
/// Writes `bytes` to `path` atomically: a temporary file in the same folder, flushed to
/// disk, then renamed over `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| err(path, "not a file name"))?
        .to_string_lossy();
    // A name unique to this process and call, so concurrent writers never share a temp file
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.join(format!(".{name}.tmp-{}-{n}", std::process::id()));
    let result = (|| -> io::Result<()> {
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(err(path, e));
    }
    Ok(())
}
// ANCHOR_END: write_atomic

/// Creates `dir` (and its parents) if needed.
pub fn create_dir(dir: &Path) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(|e| err(dir, e))?;
    if !dir.is_dir() {
        return Err(err(dir, "exists and is not a folder"));
    }
    Ok(())
}

/// Writes a JSON value, pretty-printed, atomically.
pub fn write_json(path: &Path, value: &serde_json::Value) -> Result<(), OutputError> {
    let mut text = serde_json::to_string_pretty(value).map_err(|e| err(path, e))?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}

/// Writes a CSV table with a header row, atomically. Numbers are written with full
/// precision (shortest representation that reads back exactly).
pub fn write_csv(path: &Path, header: &[&str], rows: &[Vec<f64>]) -> Result<(), OutputError> {
    let mut text = header.join(",");
    text.push('\n');
    for row in rows {
        if row.len() != header.len() {
            return Err(err(
                path,
                format!(
                    "a row has {} columns, the header {}",
                    row.len(),
                    header.len()
                ),
            ));
        }
        let cells: Vec<String> = row.iter().map(|v| format!("{v:?}")).collect();
        text.push_str(&cells.join(","));
        text.push('\n');
    }
    write_atomic(path, text.as_bytes())
}

/// A JSON number, or null for NaN and infinities (which JSON cannot hold).
pub fn number(x: f64) -> serde_json::Value {
    serde_json::Number::from_f64(x)
        .map(serde_json::Value::Number)
        .unwrap_or(serde_json::Value::Null)
}

/// A number as it goes into a file name: plain for everyday sizes (`8`, `0.5`, `80`), in
/// exponent form beyond them (`1e300`, `1e-9`), so that a name stays short whatever the
/// value.
pub fn file_label(x: f64) -> String {
    if x != 0.0 && !(1e-4..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_labels_stay_short() {
        assert_eq!(file_label(8.0), "8");
        assert_eq!(file_label(0.5), "0.5");
        assert_eq!(file_label(80.0), "80");
        assert_eq!(file_label(0.0), "0");
        assert_eq!(file_label(1e300), "1e300");
        assert_eq!(file_label(1e-9), "1e-9");
        assert_eq!(file_label(2.5e6), "2.5e6");
        // Every power of ten a user can type stays short
        for k in -300..=300 {
            let x: f64 = format!("1e{k}").parse().unwrap();
            assert!(file_label(x).len() <= 7, "{x}: {}", file_label(x));
        }
    }

    fn temp_dir(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("metropolis-output-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        create_dir(&d).unwrap();
        d
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp_file() {
        let d = temp_dir("atomic");
        let p = d.join("a.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let names: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn write_into_missing_folder_is_an_error_naming_the_file() {
        let p = std::env::temp_dir().join("metropolis-no-such-dir-xyz/sub/a.txt");
        let e = write_atomic(&p, b"x").unwrap_err();
        assert!(e.to_string().contains("a.txt"), "{e}");
    }

    #[test]
    fn csv_and_json() {
        let d = temp_dir("csv");
        let p = d.join("t.csv");
        write_csv(&p, &["x", "y"], &[vec![0.1, 2.0]]).unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "x,y\n0.1,2.0\n");
        assert!(write_csv(&p, &["x"], &[vec![1.0, 2.0]]).is_err());
        let j = d.join("s.json");
        write_json(
            &j,
            &serde_json::json!({"a": number(f64::NAN), "b": number(0.5)}),
        )
        .unwrap();
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&j).unwrap()).unwrap();
        assert!(v["a"].is_null());
        assert_eq!(v["b"], 0.5);
        std::fs::remove_dir_all(&d).unwrap();
    }
}
