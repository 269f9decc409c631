//! Writing results: atomic files, output folders, `summary.json` and CSV tables.
//!
//! Every file is first written in full to a temporary name in the same folder and then
//! renamed over the target (the `tempfile` crate makes the temporary file and removes it
//! on an error), so a reader (or a crash, or Ctrl-C) never sees half a file. A run's folder
//! is opened as an [`OutputDir`]: a summary found in a folder always describes the files
//! beside it, a killed run's temporary files are cleared by the next, and a run that fails
//! takes back what it wrote.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// An error writing an output, naming the file.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {}: {message}", path.display())]
pub struct OutputError {
    /// The file or folder that could not be written.
    pub path: PathBuf,
    /// What went wrong.
    pub message: String,
}

fn err(path: &Path, e: impl std::fmt::Display) -> OutputError {
    OutputError {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

// ANCHOR: write_atomic
/// Writes `bytes` to `path` atomically: a temporary file in the same folder (named after
/// `path` and this process, so that a later run can tell a leftover of a killed one),
/// flushed to disk, then renamed over `path`. On an error the temporary file is removed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| err(path, "not a file name"))?
        .to_string_lossy();
    let result = (|| -> io::Result<()> {
        let mut tmp = tempfile::Builder::new()
            .prefix(&format!(".{name}{TEMP_MARK}{}-", std::process::id()))
            .tempfile_in(dir)?;
        tmp.write_all(bytes)?;
        tmp.as_file().sync_all()?;
        tmp.persist(path).map_err(|e| e.error)?;
        Ok(())
    })();
    result.map_err(|e| err(path, e))?;
    written().push(path.to_path_buf());
    Ok(())
}
// ANCHOR_END: write_atomic

/// What marks a temporary file of [`write_atomic`]: `.<name>.tmp-<process id>-...`.
const TEMP_MARK: &str = ".tmp-";

/// The files this process has written (through [`write_atomic`]), so that a run that fails
/// can take them back.
fn written() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    static WRITTEN: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());
    WRITTEN.lock().unwrap_or_else(|e| e.into_inner())
}

/// Marks `path` (written by this run) as a cache for later runs: [`OutputDir::discard`]
/// keeps it.
pub fn keep(path: &Path) {
    written().retain(|p| p != path);
}

/// The summary file of a run: written last, so that it always describes the files beside it.
pub const SUMMARY: &str = "summary.json";

// ANCHOR: output_dir
/// A run's output folder. Opening it makes sure the run can write there before any work,
/// clears what killed runs left (temporary files) and the previous run's summary (so
/// that the summary found in a folder always describes the files beside it: a run writes
/// its own last).
#[derive(Debug)]
pub struct OutputDir {
    path: PathBuf,
    created: bool,
}

impl OutputDir {
    /// Opens `dir` for a run, creating it (and its parents) if needed.
    pub fn open(dir: &Path) -> Result<OutputDir, OutputError> {
        let created = !dir.exists();
        create_dir(dir)?;
        let out = OutputDir {
            path: dir.to_path_buf(),
            created,
        };
        // 1. A file can be made here.
        let probe = tempfile::Builder::new()
            .prefix(&format!(".probe{TEMP_MARK}{}-", std::process::id()))
            .tempfile_in(dir);
        if let Err(e) = probe {
            out.discard();
            return Err(err(dir, format!("cannot make files in it: {e}")));
        }
        // 2. What killed runs left, and the previous run's summary.
        for entry in std::fs::read_dir(dir).map_err(|e| err(dir, e))? {
            let entry = entry.map_err(|e| err(dir, e))?;
            let name = entry.file_name().to_string_lossy().into_owned();
            if is_stale_temp(&name) {
                let _ = std::fs::remove_file(entry.path());
            }
        }
        let summary = dir.join(SUMMARY);
        match std::fs::remove_file(&summary) {
            Err(e) if e.kind() != io::ErrorKind::NotFound => return Err(err(&summary, e)),
            _ => {}
        }
        Ok(out)
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Takes back what this run wrote into the folder after an error (caches marked with
    /// [`keep`] stay), and the folder itself if this run made it and it is empty now.
    pub fn discard(self) {
        let mine: Vec<PathBuf> = written()
            .iter()
            .filter(|p| p.starts_with(&self.path))
            .cloned()
            .collect();
        for p in mine {
            let _ = std::fs::remove_file(p);
        }
        if self.created {
            // Only succeeds if the folder is empty
            let _ = std::fs::remove_dir(&self.path);
        }
    }
}
// ANCHOR_END: output_dir

/// Whether `name` is a temporary file of [`write_atomic`] whose process no longer runs.
fn is_stale_temp(name: &str) -> bool {
    let Some((_, rest)) = name.strip_prefix('.').and_then(|n| n.split_once(TEMP_MARK)) else {
        return false;
    };
    let Some(pid) = rest.split('-').next().and_then(|p| p.parse::<u32>().ok()) else {
        return false;
    };
    pid != std::process::id() && !process_runs(pid)
}

/// Whether a process with this id runs (on systems without `/proc`: assumed so, and its
/// files are left alone).
fn process_runs(pid: u32) -> bool {
    let proc = Path::new("/proc");
    !proc.is_dir() || proc.join(pid.to_string()).exists()
}

/// Creates `dir` (and its parents) if needed.
pub fn create_dir(dir: &Path) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(|e| err(dir, e))?;
    if !dir.is_dir() {
        return Err(err(dir, "exists and is not a folder"));
    }
    Ok(())
}

/// A summary as a JSON value (non-finite numbers become `null`). Written by [`write_json`],
/// its keys come out sorted, whatever the order of the summary's fields.
pub fn to_json(summary: &impl serde::Serialize) -> Result<serde_json::Value, OutputError> {
    serde_json::to_value(summary).map_err(|e| err(Path::new("summary.json"), e))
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
    let mut table = csv::Writer::from_writer(Vec::new());
    table.write_record(header).map_err(|e| err(path, e))?;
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
        table
            .write_record(row.iter().map(|v| format!("{v:?}")))
            .map_err(|e| err(path, e))?;
    }
    let bytes = table.into_inner().map_err(|e| err(path, e.error()))?;
    write_atomic(path, &bytes)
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

    /// A fresh folder for one test's files, removed when the test ends.
    fn temp_dir(name: &str) -> tempfile::TempDir {
        tempfile::Builder::new()
            .prefix(&format!("metropolis-output-{name}-"))
            .tempdir()
            .unwrap()
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp_file() {
        let tmp = temp_dir("atomic");
        let d = tmp.path();
        let p = d.join("a.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let names: Vec<_> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
    }

    #[test]
    fn opening_a_folder_clears_the_last_summary_and_the_temp_files_of_killed_runs() {
        let tmp = temp_dir("open");
        let d = tmp.path();
        // Process 4194399 cannot exist (ids stop at 2^22); process 1 always runs
        let stale = [".image.png.tmp-4194399-0", ".image.exr.tmp-4194399-abc123"];
        let alive = ".image.png.tmp-1-0";
        for name in stale
            .iter()
            .chain([&alive, &".hidden", &"image.png", &SUMMARY])
        {
            std::fs::write(d.join(name), b"x").unwrap();
        }
        let out = OutputDir::open(d).unwrap();
        let mut left: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        let mut expected = vec![".hidden", alive, "image.png"];
        if !Path::new("/proc").is_dir() {
            expected.extend(stale);
        }
        expected.sort();
        assert_eq!(left, expected);
        assert_eq!(out.path(), d);
    }

    #[test]
    fn a_failed_run_takes_back_its_files_and_the_folder_it_made() {
        let tmp = temp_dir("discard");
        let d = tmp.path();
        std::fs::write(d.join("earlier.txt"), b"x").unwrap();
        let out = OutputDir::open(d).unwrap();
        write_atomic(&d.join("a.txt"), b"a").unwrap();
        write_atomic(&d.join("cache.txt"), b"c").unwrap();
        keep(&d.join("cache.txt"));
        out.discard();
        assert!(!d.join("a.txt").exists());
        assert!(d.join("cache.txt").is_file() && d.join("earlier.txt").is_file());
        // A folder the run made goes too, once empty
        let new = d.join("new");
        let out = OutputDir::open(&new).unwrap();
        write_atomic(&new.join("b.txt"), b"b").unwrap();
        out.discard();
        assert!(!new.exists());
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn a_folder_where_no_file_can_be_made_is_refused_on_opening() {
        let e = OutputDir::open(Path::new("/proc")).unwrap_err();
        assert!(e.to_string().contains("/proc"), "{e}");
    }

    #[test]
    fn write_into_missing_folder_is_an_error_naming_the_file() {
        let p = std::env::temp_dir().join("metropolis-no-such-dir-xyz/sub/a.txt");
        let e = write_atomic(&p, b"x").unwrap_err();
        assert!(e.to_string().contains("a.txt"), "{e}");
    }

    #[test]
    fn csv_and_json() {
        let tmp = temp_dir("csv");
        let d = tmp.path();
        let p = d.join("t.csv");
        write_csv(&p, &["x", "y"], &[vec![0.1, 2.0]]).unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "x,y\n0.1,2.0\n");
        assert!(write_csv(&p, &["x"], &[vec![1.0, 2.0]]).is_err());
        // A header holding the separator or a quote is quoted
        write_csv(&p, &["a,b", "say \"hi\""], &[vec![1e-7, f64::NAN]]).unwrap();
        assert_eq!(
            std::fs::read_to_string(&p).unwrap(),
            "\"a,b\",\"say \"\"hi\"\"\"\n1e-7,NaN\n"
        );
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
    }
}
