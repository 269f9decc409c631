//! Checkers for the learners' exercises.
//!
//! Each chapter's exercises are functions with fixed signatures that a learner fills in
//! (`chapters/exercises/chNN.rs`, run with `cargo run --bin exercises`). A checker here
//! takes the learner's function, tries it on cases whose answers the library knows, and
//! returns a [`Verdict`]: `Ok` or a precise message naming the first case that is wrong,
//! what was returned and what was expected. Every checker is tested twice in this crate:
//! against the reference solution (it must pass) and against a known-wrong answer (it must
//! fail), so a checker cannot silently accept everything.

pub mod ch01;
pub mod ch02;
pub mod ch03;
pub mod ch04;
pub mod ch05;

/// The outcome of checking one exercise: `Err` explains what is wrong.
pub type Verdict = Result<(), String>;

/// One exercise: its number, its title and a checker bound to the learner's answer.
pub struct Exercise {
    /// "1.1", "2.3", ...
    pub id: &'static str,
    /// What the learner implements.
    pub title: &'static str,
    /// Runs the checker on the learner's answer.
    pub check: Box<dyn Fn() -> Verdict>,
}

/// Checks that `got` is within `tol` (relative to max(1, |want|)) of `want`.
pub fn close(what: &str, got: f64, want: f64, tol: f64) -> Verdict {
    if got.is_nan() || (got - want).abs() > tol * want.abs().max(1.0) {
        Err(format!("{what}: you returned {got}, expected {want}"))
    } else {
        Ok(())
    }
}

/// Runs `check` and turns a panic inside the learner's code (such as the `todo` macro of an
/// unfinished stub) into a verdict instead of a crash.
pub fn run_guarded(check: &dyn Fn() -> Verdict) -> Verdict {
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(check));
    std::panic::set_hook(hook);
    match result {
        Ok(v) => v,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "a panic".into());
            if msg.starts_with("not yet implemented") {
                Err(format!("not done yet ({msg})"))
            } else {
                Err(format!("your code panicked: {msg}"))
            }
        }
    }
}

/// Runs the exercises, prints one line per exercise (and the reason for each failure),
/// and returns how many passed.
pub fn report(exercises: &[Exercise]) -> usize {
    let mut passed = 0;
    for e in exercises {
        match run_guarded(&*e.check) {
            Ok(()) => {
                passed += 1;
                println!("  ok    {} {}", e.id, e.title);
            }
            Err(why) => {
                println!("  FAIL  {} {}", e.id, e.title);
                for line in why.lines() {
                    println!("          {line}");
                }
            }
        }
    }
    passed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn close_and_guard() {
        assert!(close("x", 1.0, 1.0 + 1e-12, 1e-9).is_ok());
        assert!(close("x", 1.1, 1.0, 1e-9).is_err());
        assert!(close("x", f64::NAN, 1.0, 1e-9).is_err());
        // What the `todo` macro of an unfinished stub panics with
        let v = run_guarded(&|| -> Verdict { panic!("not yet implemented: write accept") });
        assert!(v.unwrap_err().contains("not done yet"));
        let v = run_guarded(&|| -> Verdict { panic!("boom") });
        assert!(v.unwrap_err().contains("boom"));
    }
}
