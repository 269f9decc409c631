//! The `exercises` program: its flags and what it does with them (the checks are
//! [`runner`](super::runner)'s).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use super::chapters;
use super::runner::{
    RunnerConfig, chapter_text, check, default_dir, default_profile, hint, select,
};

/// Check your answers to the book's exercises.
///
/// With no argument, checks every exercise, lists your progress (done, not yet, does not
/// compile) and names the next exercise to do. Each chapter's file compiles on its own: a
/// chapter that does not compile is reported with the compiler's first error, and the other
/// chapters are checked as usual.
#[derive(clap::Parser)]
#[command(
    version,
    args_conflicts_with_subcommands = true,
    after_help = "Exit status: 0 if every exercise checked is done, 1 if one is not (or does \
                  not compile), 2 on a usage error, 3 if the checkers could not be built."
)]
pub struct Args {
    /// `hint ID`.
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Chapters (ch01 to ch05) or exercises (1.1, 3.2, ...) to check; every exercise if none.
    pub targets: Vec<String>,
    /// Print a JSON report of every verdict instead of text (for autograders).
    #[arg(long)]
    pub json: bool,
    /// The folder holding the answers, ch01.rs to ch05.rs [default: chapters/exercises].
    #[arg(long, value_name = "DIR")]
    pub dir: Option<PathBuf>,
    /// The longest one exercise's check may run, in seconds.
    #[arg(long, value_name = "SECONDS", default_value_t = 600.0, value_parser = positive_seconds)]
    pub timeout: f64,
    /// The cargo profile to build the checkers with [default: release if this program is a
    /// release build, dev otherwise].
    #[arg(long, value_name = "NAME")]
    pub profile: Option<String>,
    /// Resolve the checkers' dependencies as `cargo test --workspace` does, to reuse its
    /// build of the library (for the tests of this program).
    #[arg(long, hide = true)]
    pub workspace: bool,
}

#[derive(clap::Subcommand)]
/// The subcommands.
pub enum Command {
    /// Print the hint for an exercise.
    Hint {
        /// The exercise, such as 1.2.
        id: String,
    },
}

/// A positive number of seconds (a flag's value).
fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(t) if t.is_finite() && t > 0.0 => Ok(t),
        _ => Err(format!("'{s}' is not a positive number of seconds")),
    }
}

/// Runs the `exercises` program on its parsed command line: hints, or the checks and their
/// report; returns its exit status.
pub fn run(args: Args) -> ExitCode {
    // `hint` after an option (`exercises --dir d hint 1.2`) reaches the targets
    let hint_id = match (&args.command, args.targets.as_slice()) {
        (Some(Command::Hint { id }), _) => Some(id.clone()),
        (None, [first, id]) if first == "hint" => Some(id.clone()),
        _ => None,
    };
    if let Some(id) = hint_id {
        return match hint(&id) {
            Ok(text) => {
                println!("{text}");
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(2)
            }
        };
    }
    let selection = match select(&chapters(), &args.targets) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let (dir, shown_dir) = match &args.dir {
        Some(d) => match std::path::absolute(d) {
            Ok(abs) => (abs, d.display().to_string()),
            Err(e) => {
                eprintln!("error: --dir {}: {e}", d.display());
                return ExitCode::from(2);
            }
        },
        None => (default_dir(), "chapters/exercises".to_string()),
    };
    if !dir.is_dir() {
        eprintln!("error: --dir {shown_dir}: not a folder");
        return ExitCode::from(2);
    }
    let config = RunnerConfig {
        dir,
        shown_dir,
        cargo: std::env::var_os("CARGO").map_or_else(|| "cargo".into(), PathBuf::from),
        profile: args
            .profile
            .unwrap_or_else(|| default_profile().to_string()),
        timeout: Duration::from_secs_f64(args.timeout),
        workspace: args.workspace,
    };
    let json = args.json;
    let result = check(&config, &selection, &mut |chapter, entries| {
        if !json {
            print!("{}", chapter_text(chapter, entries.iter()));
        }
    });
    match result {
        Ok(report) => {
            if json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&report).expect("a report serialises")
                );
            } else {
                print!("{}", report.summary());
            }
            ExitCode::from(report.exit_code())
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(3)
        }
    }
}
