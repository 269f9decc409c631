//! The `exercises` program: checks the learner's answers chapter by chapter.
//!
//! Each chapter's answers compile into a checker program of their own, `exercises-chNN`
//! (package `chapters/exercises/checkers/`), so a stub that does not compile breaks only its
//! chapter. [`build`] builds the selected chapters' checkers in one `cargo build
//! --keep-going` and reads cargo's JSON messages: each chapter gets its executable or the
//! compiler's first error. [`run_exercise`] then runs one exercise per process, so a crash or
//! an endless loop in one answer (stopped after a timeout) costs only that exercise.
//! [`Report`] gathers the outcomes, prints them as text or JSON and names the next exercise.

use std::collections::HashMap;
use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde::Serialize;

use super::{Chapter, CheckOutcome, ExerciseInfo, chapters};

/// Why the runner cannot check anything: a target it does not know, or cargo could not
/// build the checkers (the message says which and why).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RunnerError {
    /// A chapter or exercise that does not exist, with the names that do.
    #[error("{0}")]
    UnknownTarget(String),
    /// Cargo could not run, or could not build a checker for a reason other than the
    /// learner's code.
    #[error("{0}")]
    Cargo(String),
}

/// Where the answers are and how to build and run their checkers.
#[derive(Clone, Debug)]
pub struct RunnerConfig {
    /// The folder holding the learner's `chNN.rs` files (absolute).
    pub dir: PathBuf,
    /// That folder as messages name it.
    pub shown_dir: String,
    /// The cargo to build the checkers with.
    pub cargo: PathBuf,
    /// The cargo profile to build them with.
    pub profile: String,
    /// Resolve the checkers' dependencies with the whole workspace's features, as `cargo
    /// test --workspace` builds the library (the book's dependencies enable a few more
    /// features of shared crates), so that the checkers reuse that build of it.
    pub workspace: bool,
    /// The longest one exercise's checker may run.
    pub timeout: Duration,
}

/// The checkers' package manifest.
pub fn manifest() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("chapters/exercises/checkers/Cargo.toml")
}

/// The learners' folder in the repository.
pub fn default_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("chapters/exercises")
}

/// The cargo profile this program was built with, as far as it can tell: the checkers are
/// built the same way, so they reuse its build of the library.
pub fn default_profile() -> &'static str {
    if cfg!(debug_assertions) {
        "dev"
    } else {
        "release"
    }
}

/// The exercises to check: for each chapter (its index in [`chapters`]), the indices of its
/// selected exercises, in the book's order, each once.
pub type Selection = Vec<(usize, Vec<usize>)>;

/// Reads `targets` (chapters such as `ch03`, exercises such as `1.2`; all if empty) into a
/// [`Selection`]. A chapter or exercise named twice is checked once.
pub fn select(chapters: &[Chapter], targets: &[String]) -> Result<Selection, RunnerError> {
    let mut chosen: Vec<Vec<bool>> = chapters
        .iter()
        .map(|c| vec![targets.is_empty(); c.exercises.len()])
        .collect();
    for t in targets {
        if let Some(k) = chapters.iter().position(|c| c.name == t) {
            chosen[k].iter_mut().for_each(|x| *x = true);
        } else if let Some((k, i)) = find_exercise(chapters, t) {
            chosen[k][i] = true;
        } else {
            return Err(RunnerError::UnknownTarget(format!(
                "no chapter or exercise named '{t}': give a chapter ({}) or an exercise \
                 ({})",
                chapter_names(chapters),
                exercise_range(chapters)
            )));
        }
    }
    Ok(chosen
        .iter()
        .enumerate()
        .map(|(k, c)| (k, (0..c.len()).filter(|&i| c[i]).collect::<Vec<_>>()))
        .filter(|(_, e)| !e.is_empty())
        .collect())
}

fn find_exercise(chapters: &[Chapter], id: &str) -> Option<(usize, usize)> {
    chapters
        .iter()
        .enumerate()
        .find_map(|(k, c)| c.exercises.iter().position(|e| e.id == id).map(|i| (k, i)))
}

fn chapter_names(chapters: &[Chapter]) -> String {
    match (chapters.first(), chapters.last()) {
        (Some(a), Some(b)) => format!("{} to {}", a.name, b.name),
        _ => "none".into(),
    }
}

fn exercise_range(chapters: &[Chapter]) -> String {
    let first = chapters.first().and_then(|c| c.exercises.first());
    let last = chapters.last().and_then(|c| c.exercises.last());
    match (first, last) {
        (Some(a), Some(b)) => format!("{} to {}", a.id, b.id),
        _ => "none".into(),
    }
}

/// The hint of exercise `id`, with where to answer it.
pub fn hint(id: &str) -> Result<String, RunnerError> {
    let chapters = chapters();
    let (k, i) = find_exercise(&chapters, id).ok_or_else(|| {
        RunnerError::UnknownTarget(format!(
            "no exercise named '{id}': give one of {}",
            exercise_range(&chapters)
        ))
    })?;
    let (c, e) = (&chapters[k], &chapters[k].exercises[i]);
    Ok(format!(
        "{} {} (fn {} in {}):\n{}",
        e.id,
        e.title,
        e.function,
        c.file(),
        wrap(e.hint, 92, "  ")
    ))
}

/// `text` broken into lines of at most `width` characters, each after `indent`.
fn wrap(text: &str, width: usize, indent: &str) -> String {
    let mut lines = vec![String::new()];
    for word in text.split_whitespace() {
        let line = lines.last_mut().expect("one line at least");
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            lines.push(word.to_string());
        } else {
            if !line.is_empty() {
                line.push(' ');
            }
            line.push_str(word);
        }
    }
    lines
        .iter()
        .map(|l| format!("{indent}{l}"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// What building one chapter's checker gave.
#[derive(Clone, Debug, PartialEq)]
pub enum Build {
    /// The checker program.
    Built(PathBuf),
    /// The compiler's first error.
    DoesNotCompile(String),
    /// The learner's file is not in the folder.
    Missing,
}

/// The checker program of chapter `name`.
pub fn checker_name(name: &str) -> String {
    format!("exercises-{name}")
}

/// Builds the checkers of `names` in one `cargo build --keep-going`, the learner's folder
/// passed in `METROPOLIS_EXERCISES_DIR`. Cargo's progress goes to stderr; its JSON messages
/// give each chapter its executable or its first compile error. `Err` if cargo cannot run or
/// fails for a reason other than a chapter's compile error (the library does not build).
pub fn build(config: &RunnerConfig, names: &[&str]) -> Result<HashMap<String, Build>, RunnerError> {
    let mut builds = HashMap::new();
    let mut args: Vec<String> = vec![
        "build".into(),
        "--manifest-path".into(),
        manifest().display().to_string(),
        "--profile".into(),
        config.profile.clone(),
        "--keep-going".into(),
        "--message-format=json".into(),
    ];
    if config.workspace {
        args.push("--workspace".into());
    }
    for &name in names {
        if config.dir.join(format!("{name}.rs")).is_file() {
            args.push("--bin".into());
            args.push(checker_name(name));
        } else {
            builds.insert(name.to_string(), Build::Missing);
        }
    }
    if builds.len() == names.len() {
        return Ok(builds);
    }
    let mut child = Command::new(&config.cargo)
        .args(&args)
        .env("METROPOLIS_EXERCISES_DIR", &config.dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .spawn()
        .map_err(|e| RunnerError::Cargo(format!("cannot run {}: {e}", config.cargo.display())))?;
    let stdout = child.stdout.take().expect("stdout is piped");
    for line in std::io::BufReader::new(stdout).lines() {
        let line =
            line.map_err(|e| RunnerError::Cargo(format!("cannot read cargo's output: {e}")))?;
        if let Some((name, b)) = read_message(&line, names) {
            match (builds.get(&name), &b) {
                // Keep the first error of a chapter
                (Some(Build::DoesNotCompile(_)), _) => {}
                _ => {
                    builds.insert(name, b);
                }
            }
        }
    }
    let status = child
        .wait()
        .map_err(|e| RunnerError::Cargo(format!("cargo did not finish: {e}")))?;
    let shown = |b: Build| match b {
        Build::DoesNotCompile(e) => Build::DoesNotCompile(shorten_paths(&e, config)),
        b => b,
    };
    let builds: HashMap<String, Build> = builds.into_iter().map(|(n, b)| (n, shown(b))).collect();
    if let Some(name) = names.iter().find(|n| !builds.contains_key(**n)) {
        return Err(RunnerError::Cargo(format!(
            "cargo could not build the checker of {name} ({status}); its messages are above"
        )));
    }
    Ok(builds)
}

/// The chapter and build result one line of cargo's JSON output tells, if any: an
/// executable, or an error, of one of the checkers of `names`.
fn read_message(line: &str, names: &[&str]) -> Option<(String, Build)> {
    let m: serde_json::Value = serde_json::from_str(line).ok()?;
    let target = m["target"]["name"].as_str()?;
    let name = names.iter().find(|n| checker_name(n) == target)?;
    match m["reason"].as_str()? {
        "compiler-artifact" => {
            let exe = m["executable"].as_str()?;
            Some((name.to_string(), Build::Built(PathBuf::from(exe))))
        }
        "compiler-message" if m["message"]["level"] == "error" => {
            let rendered = m["message"]["rendered"].as_str()?;
            Some((
                name.to_string(),
                Build::DoesNotCompile(rendered.trim_end().to_string()),
            ))
        }
        _ => None,
    }
}

/// `text` with the learner's folder named as the user named it.
fn shorten_paths(text: &str, config: &RunnerConfig) -> String {
    let dir = config.dir.display().to_string();
    text.replace(&format!("{dir}/"), &format!("{}/", config.shown_dir))
}

/// Runs exercise `id` in the checker program `exe` and waits for its outcome, at most
/// [`RunnerConfig::timeout`]. What the learner's code prints goes to stderr.
pub fn run_exercise(
    config: &RunnerConfig,
    exe: &Path,
    id: &str,
) -> (Result<CheckOutcome, Failure>, f64) {
    let start = Instant::now();
    // The checker writes its outcome into a folder of its own, removed when this returns
    let result = tempfile::Builder::new()
        .prefix("metropolis-exercise-")
        .tempdir()
        .map_err(|e| Failure::Crashed(format!("cannot make a folder for its verdict: {e}")))
        .and_then(|dir| run_checker(config, exe, id, &dir.path().join(format!("{id}.json"))));
    (result, start.elapsed().as_secs_f64())
}

/// Why a checker program gave no outcome.
#[derive(Clone, Debug, PartialEq)]
pub enum Failure {
    /// It ran longer than the timeout and was stopped.
    TimedOut(f64),
    /// It ended without writing an outcome (an abort, a stack overflow, `process::exit`).
    Crashed(String),
}

fn run_checker(
    config: &RunnerConfig,
    exe: &Path,
    id: &str,
    file: &Path,
) -> Result<CheckOutcome, Failure> {
    let _ = std::fs::remove_file(file);
    let mut child = Command::new(exe)
        .arg(id)
        .arg(file)
        .stdin(Stdio::null())
        .stdout(Stdio::from(std::io::stderr()))
        .spawn()
        .map_err(|e| Failure::Crashed(format!("cannot start {}: {e}", exe.display())))?;
    let start = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break status,
            Ok(None) if start.elapsed() > config.timeout => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(Failure::TimedOut(config.timeout.as_secs_f64()));
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(10)),
            Err(e) => return Err(Failure::Crashed(format!("cannot wait for it: {e}"))),
        }
    };
    let text = std::fs::read_to_string(file).map_err(|_| {
        Failure::Crashed(format!("the checker stopped without a verdict ({status})"))
    })?;
    serde_json::from_str(&text).map_err(|e| Failure::Crashed(format!("unreadable verdict: {e}")))
}

/// Whether an exercise is done.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Every case passed.
    Done,
    /// Not started, wrong, or the code panicked, crashed or took too long.
    NotYet,
    /// The chapter's file does not compile (or is missing).
    DoesNotCompile,
}

/// Why an exercise is not done.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Reason {
    /// The stub is still unfinished (its `todo` macro panicked).
    Todo,
    /// A case failed.
    Wrong,
    /// The learner's code panicked.
    Panicked,
    /// The checker program ended without a verdict.
    Crashed,
    /// The checker program ran longer than the timeout.
    TimedOut,
    /// The chapter's file does not compile.
    CompileError,
    /// The chapter's file is missing.
    MissingFile,
}

/// The verdict on one exercise.
#[derive(Clone, Debug, Serialize)]
pub struct ExerciseReport {
    /// Its chapter, "ch01", ...
    pub chapter: &'static str,
    /// The exercise as listed.
    #[serde(flatten)]
    pub exercise: ExerciseInfo,
    /// The file to answer it in.
    pub file: String,
    /// Done or not.
    pub status: Status,
    /// Why not, if not.
    pub reason: Option<Reason>,
    /// The checker's verdict, the panic's message or what went wrong.
    pub message: Option<String>,
    /// How long its checker ran.
    pub seconds: Option<f64>,
}

/// One chapter of a report.
#[derive(Clone, Debug, Serialize)]
pub struct ChapterReport {
    /// "ch01", ...
    pub name: &'static str,
    /// What it is about.
    pub title: &'static str,
    /// The learner's file.
    pub file: String,
    /// False if the file does not compile or is missing.
    pub compiles: bool,
    /// The compiler's first error, or what is missing.
    pub error: Option<String>,
}

/// Every verdict of one run.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// The folder of the answers.
    pub dir: String,
    /// The chapters checked.
    pub chapters: Vec<ChapterReport>,
    /// Every exercise checked, in the book's order.
    pub exercises: Vec<ExerciseReport>,
    /// How many are done.
    pub done: usize,
    /// How many were checked.
    pub total: usize,
    /// The first exercise checked that is not done.
    pub next: Option<&'static str>,
}

impl Report {
    /// 0 if every exercise checked is done, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        u8::from(self.done < self.total)
    }

    /// The report for people: one line per exercise, the verdict under each that is wrong,
    /// the compiler's first error of a chapter that does not compile, and what to do next.
    pub fn text(&self) -> String {
        let mut out = String::new();
        for c in &self.chapters {
            out += &chapter_text(c, self.entries(c.name));
        }
        out += &self.summary();
        out
    }

    fn entries(&self, chapter: &str) -> impl Iterator<Item = &ExerciseReport> {
        self.exercises.iter().filter(move |e| e.chapter == chapter)
    }

    /// The last lines of [`Report::text`]: how many are done and the next exercise.
    pub fn summary(&self) -> String {
        let mut out = format!("\n{} of {} exercises done.\n", self.done, self.total);
        if let Some(e) = self
            .next
            .and_then(|id| self.exercises.iter().find(|e| e.exercise.id == id))
        {
            out += &format!(
                "Next: {} {}: fn {} in {}\n",
                e.exercise.id, e.exercise.title, e.exercise.function, e.file
            );
            out += &match e.status {
                Status::DoesNotCompile => {
                    format!(
                        "First make {} compile (its first error is above).\n",
                        e.file
                    )
                }
                _ => format!("Stuck? exercises hint {}\n", e.exercise.id),
            };
        }
        out
    }
}

/// One chapter's lines of a text report.
pub fn chapter_text<'a>(
    c: &ChapterReport,
    entries: impl Iterator<Item = &'a ExerciseReport>,
) -> String {
    let mut out = format!("{}: {} ({})\n", c.name, c.title, c.file);
    for e in entries {
        let status = match e.status {
            Status::Done => "done",
            Status::NotYet => "not yet",
            Status::DoesNotCompile => "does not compile",
        };
        out += &format!("  {status:<16}  {} {}\n", e.exercise.id, e.exercise.title);
        if let (Some(msg), Some(r)) = (&e.message, e.reason)
            && !matches!(r, Reason::Todo | Reason::CompileError | Reason::MissingFile)
        {
            out += &wrap(msg, 86, "                      ");
            out.push('\n');
        }
    }
    if let Some(err) = &c.error {
        let heading = if c.compiles {
            ""
        } else {
            "  The compiler's first error:\n"
        };
        out += heading;
        for line in err.lines() {
            out += &format!("    {line}\n");
        }
    }
    out
}

/// Builds the checkers of `selection` and checks each selected exercise, calling
/// `on_chapter` once a chapter is checked (to print as it goes). `Err` if the checkers could
/// not be built at all.
pub fn check(
    config: &RunnerConfig,
    selection: &Selection,
    on_chapter: &mut dyn FnMut(&ChapterReport, &[ExerciseReport]),
) -> Result<Report, RunnerError> {
    let chapters = chapters();
    let names: Vec<&str> = selection.iter().map(|(k, _)| chapters[*k].name).collect();
    let builds = build(config, &names)?;
    let mut report = Report {
        dir: config.shown_dir.clone(),
        chapters: Vec::new(),
        exercises: Vec::new(),
        done: 0,
        total: 0,
        next: None,
    };
    for (k, picked) in selection {
        let c = &chapters[*k];
        let file = format!("{}/{}", config.shown_dir, c.file());
        let build = &builds[c.name];
        let error = match build {
            Build::Built(_) => None,
            Build::DoesNotCompile(e) => Some(e.clone()),
            Build::Missing => Some(format!("{file} is missing")),
        };
        let chapter = ChapterReport {
            name: c.name,
            title: c.title,
            file: file.clone(),
            compiles: error.is_none(),
            error,
        };
        let mut entries = Vec::new();
        for &i in picked {
            let exercise = c.exercises[i];
            let (status, reason, message, seconds) = match build {
                Build::Built(exe) => {
                    let (result, seconds) = run_exercise(config, exe, exercise.id);
                    let (status, reason, message) = judge(result);
                    (status, reason, message, Some(seconds))
                }
                Build::DoesNotCompile(_) => (
                    Status::DoesNotCompile,
                    Some(Reason::CompileError),
                    chapter.error.clone(),
                    None,
                ),
                Build::Missing => (
                    Status::DoesNotCompile,
                    Some(Reason::MissingFile),
                    chapter.error.clone(),
                    None,
                ),
            };
            entries.push(ExerciseReport {
                chapter: c.name,
                exercise,
                file: file.clone(),
                status,
                reason,
                message,
                seconds,
            });
        }
        on_chapter(&chapter, &entries);
        report.chapters.push(chapter);
        report.exercises.extend(entries);
    }
    report.total = report.exercises.len();
    report.done = report
        .exercises
        .iter()
        .filter(|e| e.status == Status::Done)
        .count();
    report.next = report
        .exercises
        .iter()
        .find(|e| e.status != Status::Done)
        .map(|e| e.exercise.id);
    Ok(report)
}

/// The status, reason and message of a checker's result.
fn judge(result: Result<CheckOutcome, Failure>) -> (Status, Option<Reason>, Option<String>) {
    match result {
        Ok(CheckOutcome::Done) => (Status::Done, None, None),
        Ok(CheckOutcome::Todo(m)) => (Status::NotYet, Some(Reason::Todo), Some(m)),
        Ok(CheckOutcome::Wrong(m)) => (Status::NotYet, Some(Reason::Wrong), Some(m)),
        Ok(CheckOutcome::Panicked(m)) => (
            Status::NotYet,
            Some(Reason::Panicked),
            Some(format!("your code panicked: {m}")),
        ),
        Err(Failure::Crashed(m)) => (Status::NotYet, Some(Reason::Crashed), Some(m)),
        Err(Failure::TimedOut(s)) => (
            Status::NotYet,
            Some(Reason::TimedOut),
            Some(format!(
                "the check took longer than {s} s and was stopped: does your code loop forever?"
            )),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strings(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn select_reads_chapters_and_exercises_once_each_in_order() {
        let c = chapters();
        let all = select(&c, &[]).unwrap();
        assert_eq!(all.len(), c.len());
        assert!(all.iter().all(|(k, e)| e.len() == c[*k].exercises.len()));
        // A chapter named twice is checked once
        assert_eq!(
            select(&c, &strings(&["ch01", "ch01"])).unwrap(),
            vec![(0, vec![0, 1, 2, 3])]
        );
        // Exercises in the book's order, whatever the order given, and inside a chapter
        // also named
        assert_eq!(
            select(&c, &strings(&["3.2", "1.2", "1.2", "ch01"])).unwrap(),
            vec![(0, vec![0, 1, 2, 3]), (2, vec![1])]
        );
        let e = select(&c, &strings(&["1.9"])).unwrap_err().to_string();
        assert!(
            e.starts_with("no chapter or exercise named '1.9': give a chapter (ch01 to ch05)"),
            "{e}"
        );
        assert!(select(&c, &strings(&["ch1"])).is_err());
    }

    #[test]
    fn hints_name_the_function_and_file() {
        let h = hint("1.2").unwrap();
        assert!(h.starts_with("1.2 implement accept"), "{h}");
        assert!(h.contains("(fn accept in ch01.rs):\n  "), "{h}");
        assert!(
            hint("ch01")
                .unwrap_err()
                .to_string()
                .starts_with("no exercise named 'ch01'")
        );
    }

    #[test]
    fn wrap_keeps_words_and_width() {
        let w = wrap("aa bb cc dd", 5, "> ");
        assert_eq!(w, "> aa bb\n> cc dd");
        // A word longer than the width gets a line of its own
        assert_eq!(wrap("abcdefgh x", 4, ""), "abcdefgh\nx");
    }

    #[test]
    fn cargo_messages_give_executables_and_first_errors() {
        let names = ["ch01", "ch03"];
        let artifact = r#"{"reason":"compiler-artifact","target":{"name":"exercises-ch01"},"executable":"/t/exercises-ch01","fresh":true}"#;
        assert_eq!(
            read_message(artifact, &names),
            Some(("ch01".into(), Build::Built("/t/exercises-ch01".into())))
        );
        let error = r#"{"reason":"compiler-message","target":{"name":"exercises-ch03"},"message":{"level":"error","rendered":"error[E0308]: mismatched types\n"}}"#;
        assert_eq!(
            read_message(error, &names),
            Some((
                "ch03".into(),
                Build::DoesNotCompile("error[E0308]: mismatched types".into())
            ))
        );
        // Warnings, other targets, other chapters and plain text say nothing
        let warning = error.replace(r#""level":"error""#, r#""level":"warning""#);
        assert_eq!(read_message(&warning, &names), None);
        let lib = artifact.replace("exercises-ch01", "metropolis");
        assert_eq!(read_message(&lib, &names), None);
        let other = artifact.replace("ch01", "ch02");
        assert_eq!(read_message(&other, &names), None);
        assert_eq!(read_message("Compiling metropolis", &names), None);
    }

    fn entry(
        chapter: &'static str,
        k: usize,
        i: usize,
        status: Status,
        reason: Option<Reason>,
    ) -> ExerciseReport {
        ExerciseReport {
            chapter,
            exercise: chapters()[k].exercises[i],
            file: format!("chapters/exercises/{chapter}.rs"),
            status,
            reason,
            message: reason.map(|r| format!("{r:?} message")),
            seconds: None,
        }
    }

    #[test]
    fn the_text_report_lists_each_verdict_and_the_next_exercise() {
        let report = Report {
            dir: "chapters/exercises".into(),
            chapters: vec![ChapterReport {
                name: "ch01",
                title: "two states",
                file: "chapters/exercises/ch01.rs".into(),
                compiles: true,
                error: None,
            }],
            exercises: vec![
                entry("ch01", 0, 0, Status::Done, None),
                entry("ch01", 0, 1, Status::NotYet, Some(Reason::Wrong)),
                entry("ch01", 0, 2, Status::NotYet, Some(Reason::Todo)),
            ],
            done: 1,
            total: 3,
            next: Some("1.2"),
        };
        let t = report.text();
        assert!(
            t.starts_with(
                "ch01: two states (chapters/exercises/ch01.rs)\n  done              1.1 "
            ),
            "{t}"
        );
        assert!(
            t.contains("\n  not yet           1.2 implement accept"),
            "{t}"
        );
        // The verdict of a wrong answer, not the todo's message
        assert!(t.contains("\n                      Wrong message\n"), "{t}");
        assert!(!t.contains("Todo message"), "{t}");
        assert!(
            t.ends_with(
                "\n1 of 3 exercises done.\nNext: 1.2 implement accept(f(x), f(y), T(x->y), \
                 T(y->x)): fn accept in chapters/exercises/ch01.rs\nStuck? exercises hint 1.2\n"
            ),
            "{t}"
        );
        assert_eq!(report.exit_code(), 1);
    }
}
