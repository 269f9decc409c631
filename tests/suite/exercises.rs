//! The `exercises` program end to end, on a folder of answers made for the purpose: chapter 1
//! solved (the reference solutions), chapter 2 with one wrong answer, chapter 3 that does not
//! compile, chapter 4 with an answer that never returns and one that aborts, chapter 5 as
//! the learner finds it. One build of the five checker programs serves every run: the runs
//! go side by side, and cargo's lock on the build directory lets the first build them while
//! the others wait and then find them built.
//!
//! The runs build the checkers as `cargo test --workspace` (the README's test command) builds
//! the library, same profile and the workspace's features, so that they reuse that build:
//! run these tests alone as `cargo test --workspace --test suite exercises::`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

use metropolis::exercises::chapters;

/// How long one exercise may run here: the checks of these answers take milliseconds, and
/// the answer that never returns is stopped after this.
const TIMEOUT: &str = "3";

/// The learners' folder in the repository.
fn stubs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("chapters/exercises")
}

/// `text` with `from` replaced once, which must be there.
fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "{from}");
    text.replacen(from, to, 1)
}

/// The folder of answers described above, written once per test run.
fn answers() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("exercises-e2e");
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let stub = |name: &str| std::fs::read_to_string(stubs().join(name)).unwrap();
        let solutions = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/exercise_solutions");
        std::fs::copy(solutions.join("ch01.rs"), dir.join("ch01.rs")).unwrap();
        let ch02 = edit(
            &stub("ch02.rs"),
            r#"todo!("exercise 2.1: T2(x -> y)")"#,
            "if (y - x).abs() < width { 1.0 / width } else { 0.0 }",
        );
        let ch03 = edit(
            &stub("ch03.rs"),
            r#"todo!("exercise 3.1: the colour a sample adds")"#,
            "l[0]",
        );
        let ch04 = edit(
            &stub("ch04.rs"),
            r#"todo!("exercise 4.1: the step length")"#,
            "loop { std::thread::sleep(std::time::Duration::from_millis(20)) }",
        );
        let ch04 = edit(
            &ch04,
            r#"todo!("exercise 4.2: the offset's density")"#,
            "std::process::abort()",
        );
        for (name, text) in [("ch02.rs", ch02), ("ch03.rs", ch03), ("ch04.rs", ch04)] {
            std::fs::write(dir.join(name), text).unwrap();
        }
        std::fs::copy(stubs().join("ch05.rs"), dir.join("ch05.rs")).unwrap();
        dir
    })
}

/// The profile this test was built with, so the checkers reuse its build of the library.
fn profile() -> &'static str {
    if cfg!(debug_assertions) {
        "test"
    } else {
        "release"
    }
}

/// Runs `exercises` on the folder of [`answers`] with `args`.
fn exercises(args: &[&str]) -> Output {
    let dir = answers();
    Command::new(env!("CARGO_BIN_EXE_exercises"))
        .arg("--dir")
        .arg(dir)
        .args(["--profile", profile(), "--workspace", "--timeout", TIMEOUT])
        .args(args)
        .output()
        .unwrap()
}

/// Runs `exercises` with `args` alone.
fn exercises_plain(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_exercises"))
        .args(args)
        .output()
        .unwrap()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The line of exercise `id` in a text report, and the lines under it up to the next
/// exercise or chapter.
fn block<'a>(text: &'a str, id: &str) -> &'a str {
    let start = text
        .find(&format!(" {id} "))
        .unwrap_or_else(|| panic!("no {id} in\n{text}"));
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let rest = &text[line_start..];
    let end = rest[1..]
        .find("\n  done")
        .into_iter()
        .chain(rest[1..].find("\n  not yet"))
        .chain(rest[1..].find("\n  does not"))
        .chain(rest[1..].find("\nch0"))
        .chain(rest[1..].find("\n\n"))
        .min()
        .map_or(rest.len(), |i| i + 2);
    &rest[..end]
}

#[test]
fn progress_lists_every_exercise_and_names_the_next() {
    let o = exercises(&[]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    let dir = answers().display().to_string();
    // Every exercise of every chapter, once, in order
    let ids: Vec<&str> = chapters()
        .iter()
        .flat_map(|c| c.exercises.iter().map(|e| e.id))
        .collect();
    let mut at = 0;
    for id in &ids {
        let found = out[at..]
            .find(&format!("  {id} "))
            .unwrap_or_else(|| panic!("{id} missing or out of order in\n{out}"));
        at += found + 1;
        assert_eq!(out.matches(&format!("  {id} ")).count(), 1, "{id}\n{out}");
    }
    assert!(
        out.starts_with(&format!(
            "ch01: two states ({dir}/ch01.rs)\n  done              1.1 the acceptance table"
        )),
        "{out}"
    );
    for id in ["1.1", "1.2", "1.3", "1.4"] {
        assert!(block(&out, id).starts_with("  done  "), "{out}");
    }
    // The wrong answer: the first wrong case, what it returned, what was expected
    assert_eq!(
        block(&out, "2.1"),
        "  not yet           2.1 the transition density of mutate2\n                      \
         T2(0.3 -> 0.36) with width 0.1: you returned 10, expected 0\n"
    );
    // An untouched stub is not yet, with no message
    assert_eq!(
        block(&out, "2.2"),
        "  not yet           2.2 the acceptance probability in the mix\n"
    );
    // The chapter that does not compile: each exercise, then the compiler's first error
    for id in ["3.1", "3.2", "3.3", "3.4", "3.5"] {
        assert!(block(&out, id).starts_with("  does not compile "), "{out}");
    }
    assert!(
        out.contains(&format!(
            "  The compiler's first error:\n    error[E0308]: mismatched types\n      --> \
             {dir}/ch03.rs:17:5\n"
        )),
        "{out}"
    );
    // The endless loop and the abort cost only their own exercises
    assert!(
        block(&out, "4.1").contains("the check took longer than 3 s and was stopped"),
        "{out}"
    );
    assert!(
        block(&out, "4.2").contains("the checker stopped without a verdict"),
        "{out}"
    );
    assert!(block(&out, "4.3").starts_with("  not yet "), "{out}");
    assert!(block(&out, "5.7").starts_with("  not yet "), "{out}");
    // Progress and the next exercise
    assert!(
        out.ends_with(&format!(
            "\n4 of {} exercises done.\nNext: 2.1 the transition density of mutate2: fn \
             mutate2_density in {dir}/ch02.rs\nStuck? exercises hint 2.1\n",
            ids.len()
        )),
        "{out}"
    );
}

#[test]
fn one_exercise_has_its_own_exit_status() {
    let o = exercises(&["1.2"]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(
        out.contains("  done              1.2 implement accept"),
        "{out}"
    );
    assert!(!out.contains("1.1"), "{out}");
    assert!(out.ends_with("\n1 of 1 exercises done.\n"), "{out}");
    // Wrong
    let o = exercises(&["2.1"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stdout(&o).contains("you returned 10, expected 0"));
    // In a chapter that does not compile
    let o = exercises(&["3.4"]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(
        out.contains("  does not compile  3.4 the perturbation's density"),
        "{out}"
    );
    assert!(out.contains("First make"), "{out}");
    // Not started
    let o = exercises(&["5.1"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stdout(&o).contains("  not yet           5.1 the geometry term"));
}

#[test]
fn a_chapter_named_twice_is_checked_once() {
    let o = exercises(&["ch01", "ch01", "1.3"]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert_eq!(out.matches("ch01: two states").count(), 1, "{out}");
    assert_eq!(out.matches("  done  ").count(), 4, "{out}");
    assert!(out.ends_with("\n4 of 4 exercises done.\n"), "{out}");
}

#[test]
fn the_json_report_has_every_verdict() {
    let o = exercises(&["--json"]);
    assert_eq!(o.status.code(), Some(1));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let total: usize = chapters().iter().map(|c| c.exercises.len()).sum();
    assert_eq!(report["total"], total);
    assert_eq!(report["done"], 4);
    assert_eq!(report["next"], "2.1");
    let entries = report["exercises"].as_array().unwrap();
    assert_eq!(entries.len(), total);
    let by_id = |id: &str| {
        entries
            .iter()
            .find(|e| e["id"] == id)
            .unwrap_or_else(|| panic!("{id}"))
    };
    let e = by_id("1.1");
    assert_eq!(e["status"], "done");
    assert_eq!(e["reason"], serde_json::Value::Null);
    assert_eq!(e["chapter"], "ch01");
    assert_eq!(e["function"], "acceptance");
    let e = by_id("2.1");
    assert_eq!(e["status"], "not_yet");
    assert_eq!(e["reason"], "wrong");
    assert_eq!(
        e["message"],
        "T2(0.3 -> 0.36) with width 0.1: you returned 10, expected 0"
    );
    let e = by_id("2.2");
    assert_eq!(e["reason"], "todo");
    assert_eq!(
        e["message"],
        "not yet implemented: exercise 2.2: a(x -> y) in the mix"
    );
    let e = by_id("3.1");
    assert_eq!(e["status"], "does_not_compile");
    assert!(
        e["message"]
            .as_str()
            .unwrap()
            .starts_with("error[E0308]: mismatched types"),
        "{e}"
    );
    assert_eq!(by_id("4.1")["reason"], "timed_out");
    assert_eq!(by_id("4.2")["reason"], "crashed");
    let ch03 = &report["chapters"][2];
    assert_eq!(ch03["name"], "ch03");
    assert_eq!(ch03["compiles"], false);
    assert_eq!(report["chapters"][0]["compiles"], true);
    // Only the report on stdout, also for one exercise
    let o = exercises(&["--json", "1.2"]);
    assert_eq!(o.status.code(), Some(0));
    let one: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(one["total"], 1);
    assert_eq!(one["exercises"][0]["status"], "done");
}

#[test]
fn hints_need_no_build() {
    let o = exercises_plain(&["hint", "1.2"]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(
        out.starts_with("1.2 implement accept(f(x), f(y), T(x->y), T(y->x)) (fn accept in ch01.rs):\n  Handle the edge cases first"),
        "{out}"
    );
    // After an option too
    let o = exercises_plain(&["--timeout", "5", "hint", "1.2"]);
    assert_eq!(stdout(&o), out);
    let o = exercises_plain(&["hint", "1.9"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no exercise named '1.9'"));
}

#[test]
fn unknown_targets_and_folders_are_usage_errors() {
    let o = exercises_plain(&["ch09"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no chapter or exercise named 'ch09': give a chapter (ch01 to ch05)"),
        "{err}"
    );
    let o = exercises_plain(&["--dir", "/nonexistent/answers"]);
    assert_eq!(o.status.code(), Some(2));
    let o = exercises_plain(&["--timeout", "0"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn a_missing_file_is_reported_without_building() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("exercises-empty");
    std::fs::create_dir_all(&dir).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_exercises"))
        .arg("--dir")
        .arg(&dir)
        .arg("ch02")
        .output()
        .unwrap();
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.contains("  does not compile  2.1"), "{out}");
    assert!(
        out.contains(&format!("{}/ch02.rs is missing", dir.display())),
        "{out}"
    );
}

#[test]
fn every_stub_is_a_todo_with_the_listed_name() {
    for c in chapters() {
        let text = std::fs::read_to_string(stubs().join(c.file())).unwrap();
        for e in &c.exercises {
            let at = text
                .find(&format!("pub fn {}(", e.function))
                .unwrap_or_else(|| panic!("{}: no fn {}", c.name, e.function));
            assert!(
                text[at..].contains(&format!("todo!(\"exercise {}:", e.id)),
                "{}: {}",
                c.name,
                e.id
            );
        }
        assert_eq!(
            text.matches("todo!(\"").count(),
            c.exercises.len(),
            "{}",
            c.name
        );
    }
}

#[test]
fn the_book_quotes_the_runner_as_it_prints() {
    let o = exercises(&["ch02"]);
    let out = stdout(&o).replace(&answers().display().to_string(), "chapters/exercises");
    let page = Path::new(env!("CARGO_MANIFEST_DIR")).join("book/pages/intro.md");
    let intro = std::fs::read_to_string(page).unwrap();
    assert!(
        intro.contains(&format!("```text\n{out}```\n")),
        "book/pages/intro.md should quote, in a text block:\n{out}"
    );
}
