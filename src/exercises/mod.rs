//! Checkers for the learners' exercises, and the program that runs them.
//!
//! Each chapter's exercises are functions with fixed signatures that a learner fills in
//! (`chapters/exercises/chNN.rs`). A chapter module here declares its exercises once, in
//! order ([`ch01::EXERCISES`], ...): the number, the title, the learner's function, a hint
//! and a checker, which tries the learner's function on cases whose answers the library
//! knows and returns a [`Verdict`]: `Ok` or a precise message naming the first case that is
//! wrong, what was returned and what was expected. [`chapters`] lists the chapters.
//!
//! Each chapter's answers compile into a checker program of their own
//! (`chapters/exercises/checkers/`, whose `main` is [`checker_main`]), so a stub that does not
//! compile breaks only its chapter; the `exercises` program ([`runner`]) builds them, runs one
//! exercise per process and reports. Every checker is tested against a reference solution
//! (`tests/exercise_solutions/`, compiled only into this crate's tests) and against known-wrong
//! answers, so a checker cannot silently accept everything.

pub mod ch01;
pub mod ch02;
pub mod ch03;
pub mod ch04;
pub mod ch05;
pub mod cli;
pub mod runner;

use serde::{Deserialize, Serialize};

use crate::exponential::ExponentialError;
use crate::motion_blur::image_chain::ImageChainError;
use crate::motion_blur::scene::MotionSceneError;
use crate::render::scene::SceneError;
use crate::stats::StatsError;

/// Why a check did not pass: the learner's answer is wrong, or the library could not set up
/// the case it is checked on (the learner sees either message as the exercise's verdict).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CheckError {
    /// The first wrong case: what was returned and what was expected.
    #[error("{0}")]
    Wrong(String),
    /// The library's chain kept no statistics for a mutation it ran: a broken invariant of
    /// the library, not a wrong answer.
    #[error("the chain has no {0} statistics")]
    NoMutationStatistics(&'static str),
    /// A statistic of the learner's samples could not be computed.
    #[error(transparent)]
    Stats(#[from] StatsError),
    /// Chapter 3's scene could not be built.
    #[error(transparent)]
    MotionScene(#[from] MotionSceneError),
    /// Chapter 3's image chain could not run.
    #[error(transparent)]
    ImageChain(#[from] ImageChainError),
    /// Chapter 4's perturbation could not be built.
    #[error(transparent)]
    Exponential(#[from] ExponentialError),
    /// Chapter 5's scene could not be built.
    #[error(transparent)]
    Scene(#[from] SceneError),
}

/// A wrong answer: the message says which case, what was returned and what was expected.
pub fn wrong<T>(message: String) -> Result<T, CheckError> {
    Err(CheckError::Wrong(message))
}

/// The outcome of checking one exercise: `Err` explains what is wrong.
pub type Verdict = Result<(), CheckError>;

/// One exercise of a chapter whose learner's answers are an `A`.
pub struct Exercise<A> {
    /// "1.1", "2.3", ...
    pub id: &'static str,
    /// The learner's function that answers it.
    pub function: &'static str,
    /// What the learner implements.
    pub title: &'static str,
    /// A nudge for a learner who is stuck (`exercises hint 1.1`).
    pub hint: &'static str,
    /// Runs the checker on the learner's answer.
    pub check: fn(&A) -> Verdict,
}

/// An exercise as the runner lists it, without its checker.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct ExerciseInfo {
    /// "1.1", "2.3", ...
    pub id: &'static str,
    /// The learner's function that answers it.
    pub function: &'static str,
    /// What the learner implements.
    pub title: &'static str,
    /// A nudge for a learner who is stuck.
    #[serde(skip)]
    pub hint: &'static str,
}

/// A chapter's exercises, as the runner lists them.
#[derive(Clone, Debug)]
pub struct Chapter {
    /// "ch01", ...: the learner's file is `chNN.rs`, its checker program `exercises-chNN`.
    pub name: &'static str,
    /// What the chapter is about.
    pub title: &'static str,
    /// Its exercises, in order.
    pub exercises: Vec<ExerciseInfo>,
}

impl Chapter {
    fn new<A>(name: &'static str, title: &'static str, exercises: &[Exercise<A>]) -> Chapter {
        let exercises = exercises
            .iter()
            .map(|e| ExerciseInfo {
                id: e.id,
                function: e.function,
                title: e.title,
                hint: e.hint,
            })
            .collect();
        Chapter {
            name,
            title,
            exercises,
        }
    }

    /// The learner's file, relative to the exercises folder.
    pub fn file(&self) -> String {
        format!("{}.rs", self.name)
    }
}

// ANCHOR: chapters
/// Every chapter with exercises, in the book's order.
pub fn chapters() -> Vec<Chapter> {
    vec![
        Chapter::new("ch01", "two states", ch01::EXERCISES),
        Chapter::new("ch02", "one dimension", ch02::EXERCISES),
        Chapter::new("ch03", "motion blur", ch03::EXERCISES),
        Chapter::new("ch04", "exponential perturbation sizes", ch04::EXERCISES),
        Chapter::new("ch05", "light paths", ch05::EXERCISES),
    ]
}
// ANCHOR_END: chapters

/// `x` as a verdict shows it: in full from 10⁻⁵ to 10¹⁶, in exponent form beyond (1e200,
/// not two hundred digits), and 0 without a sign.
pub fn show(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if !x.is_finite() || (1e-5..1e16).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Checks that `got` is within `tol` (relative to max(1, |want|)) of `want`.
pub fn close(what: &str, got: f64, want: f64, tol: f64) -> Verdict {
    if got.is_nan() || (got - want).abs() > tol * want.abs().max(1.0) {
        wrong(format!(
            "{what}: you returned {}, expected {}",
            show(got),
            show(want)
        ))
    } else {
        Ok(())
    }
}

/// What checking one exercise found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "outcome", content = "message", rename_all = "snake_case")]
pub enum CheckOutcome {
    /// The answer passed every case.
    Done,
    /// The stub is still unfinished: its `todo` macro panicked (the message).
    Todo(String),
    /// A case failed: the checker's verdict.
    Wrong(String),
    /// The learner's code panicked (its message).
    Panicked(String),
}

/// Runs `check` and turns a panic inside the learner's code (such as the `todo` macro of an
/// unfinished stub) into an outcome instead of a crash.
pub fn run_guarded(check: &dyn Fn() -> Verdict) -> CheckOutcome {
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(check));
    std::panic::set_hook(hook);
    match result {
        Ok(Ok(())) => CheckOutcome::Done,
        Ok(Err(why)) => CheckOutcome::Wrong(why.to_string()),
        Err(payload) => {
            let msg = payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "a panic".into());
            if msg.starts_with("not yet implemented") {
                CheckOutcome::Todo(msg)
            } else {
                CheckOutcome::Panicked(msg)
            }
        }
    }
}

/// The `main` of a chapter's checker program: `exercises-chNN ID OUTCOME_FILE` checks the
/// exercise ID against `answers` and writes its [`CheckOutcome`] to OUTCOME_FILE as JSON. The
/// learner's own output (a `println!` while debugging) goes to stdout and stderr as usual.
/// Exits with 0 once the outcome is written, 2 on bad arguments or an unwritable file.
pub fn checker_main<A>(exercises: &[Exercise<A>], answers: &A) -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [id, file] = args.as_slice() else {
        eprintln!("usage: exercises-chNN ID OUTCOME_FILE (run through the `exercises` program)");
        return std::process::ExitCode::from(2);
    };
    let Some(e) = exercises.iter().find(|e| e.id == id) else {
        eprintln!("no exercise {id} in this chapter");
        return std::process::ExitCode::from(2);
    };
    let outcome = run_guarded(&|| (e.check)(answers));
    let json = serde_json::to_string(&outcome).expect("an outcome serialises");
    if let Err(err) = std::fs::write(file, json) {
        eprintln!("cannot write {file}: {err}");
        return std::process::ExitCode::from(2);
    }
    std::process::ExitCode::SUCCESS
}

/// The whole of a chapter's checker program (`chapters/exercises/checkers/chNN.rs`), given
/// the chapter's module and answers type (`ch01::TwoStateAnswers`) and the learner's
/// functions: declares the learner's file as `mod answers` (through the module the checkers'
/// build script writes) and a `main` that binds each function to the field of the answers of
/// the same name and runs [`checker_main`].
#[macro_export]
macro_rules! exercise_checker {
    ($chapter:ident :: $answers:ident : $($function:ident),+ $(,)?) => {
        include!(concat!(env!("OUT_DIR"), "/", stringify!($chapter), ".rs"));

        fn main() -> std::process::ExitCode {
            let answers = $crate::exercises::$chapter::$answers {
                $($function: answers::$function),+
            };
            $crate::exercises::checker_main($crate::exercises::$chapter::EXERCISES, &answers)
        }
    };
}

/// Panics unless every exercise of `exercises` passes with `answers` (the reference
/// solutions), naming the first that does not.
#[cfg(test)]
fn assert_every_exercise_passes<A>(exercises: &[Exercise<A>], answers: &A) {
    for e in exercises {
        (e.check)(answers).unwrap_or_else(|why| panic!("{}: {why}", e.id));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn close_and_guard() {
        assert!(close("x", 1.0, 1.0 + 1e-12, 1e-9).is_ok());
        assert!(close("x", 1.1, 1.0, 1e-9).is_err());
        assert!(close("x", f64::NAN, 1.0, 1e-9).is_err());
        assert_eq!(
            close("x", 1e-10, 3e200, 1e-9).unwrap_err().to_string(),
            "x: you returned 1e-10, expected 3e200"
        );
        // The library's own failure reads as it did when it was a `Wrong`
        assert_eq!(
            CheckError::NoMutationStatistics("perturbation").to_string(),
            "the chain has no perturbation statistics"
        );
        assert_eq!(show(0.25), "0.25");
        assert_eq!(show(-0.0), "0");
        assert_eq!(show(-12345.5), "-12345.5");
        assert_eq!(show(f64::INFINITY), "inf");
        assert_eq!(run_guarded(&|| Ok(())), CheckOutcome::Done);
        assert_eq!(
            run_guarded(&|| wrong("case 3".into())),
            CheckOutcome::Wrong("case 3".into())
        );
        // The message the `todo` macro of an unfinished stub panics with
        let v = run_guarded(&|| -> Verdict { panic!("not yet implemented: write accept") });
        assert_eq!(
            v,
            CheckOutcome::Todo("not yet implemented: write accept".into())
        );
        let v = run_guarded(&|| -> Verdict { panic!("boom {}", 1) });
        assert_eq!(v, CheckOutcome::Panicked("boom 1".into()));
        let v = run_guarded(&|| -> Verdict { std::panic::panic_any(7) });
        assert_eq!(v, CheckOutcome::Panicked("a panic".into()));
    }

    #[test]
    fn outcomes_round_trip_through_json() {
        for o in [
            CheckOutcome::Done,
            CheckOutcome::Todo("t".into()),
            CheckOutcome::Wrong("w".into()),
            CheckOutcome::Panicked("p".into()),
        ] {
            let json = serde_json::to_string(&o).unwrap();
            assert_eq!(
                serde_json::from_str::<CheckOutcome>(&json).unwrap(),
                o,
                "{json}"
            );
        }
        assert_eq!(
            serde_json::to_string(&CheckOutcome::Wrong("a".into())).unwrap(),
            r#"{"outcome":"wrong","message":"a"}"#
        );
    }

    #[test]
    fn every_chapter_is_listed_once_with_unique_numbered_exercises() {
        let chapters = chapters();
        let mut ids = std::collections::HashSet::new();
        for (k, c) in chapters.iter().enumerate() {
            assert_eq!(c.name, format!("ch{:02}", k + 1));
            assert!(!c.exercises.is_empty(), "{}", c.name);
            for (i, e) in c.exercises.iter().enumerate() {
                assert_eq!(e.id, format!("{}.{}", k + 1, i + 1), "{}", c.name);
                assert!(ids.insert(e.id), "{} twice", e.id);
                assert!(!e.hint.is_empty() && !e.title.is_empty(), "{}", e.id);
            }
        }
    }
}
