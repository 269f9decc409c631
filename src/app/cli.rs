//! What every chapter binary shares: the common flags, the output folder, progress bars and
//! checks of flag values.
//!
//! Each chapter's `main.rs` flattens [`CommonArgs`] into its own clap parser, so every binary
//! has `--seed` (fixed by default, so outputs are reproducible) and `--out` (by default
//! `out/<binary name>/`).

use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressStyle};

use crate::app::signals::Interrupt;
use crate::figures::output::{OutputDir, SUMMARY};

/// The default seed of every chapter: outputs are reproducible unless `--seed` changes it.
pub const DEFAULT_SEED: u64 = 2026;

/// Flags every chapter binary has.
#[derive(clap::Args, Clone, Debug)]
pub struct CommonArgs {
    /// Seed of all random streams; the same seed gives the same outputs.
    #[arg(long, default_value_t = DEFAULT_SEED)]
    pub seed: u64,

    /// Output folder (default `out/<binary name>/`).
    #[arg(
        long,
        value_name = "DIR",
        help = "Output folder [default: out/<binary name>/]"
    )]
    pub out: Option<PathBuf>,

    /// Do not draw progress bars.
    #[arg(long)]
    pub quiet: bool,
}

impl CommonArgs {
    /// The output folder: `--out`, or `out/<binary>/`.
    pub fn out_path(&self, binary: &str) -> PathBuf {
        self.out
            .clone()
            .unwrap_or_else(|| PathBuf::from("out").join(binary))
    }

    /// A progress bar of `len` units with a message; hidden with `--quiet` (indicatif also
    /// hides it when stderr is not a terminal).
    pub fn progress(&self, len: u64, message: &str) -> ProgressBar {
        if self.quiet {
            return ProgressBar::hidden();
        }
        let bar = ProgressBar::new(len);
        bar.set_style(
            ProgressStyle::with_template("{msg:<28} [{bar:36}] {percent:>3}% {elapsed}/{eta}")
                .expect("valid template")
                .progress_chars("=> "),
        );
        bar.set_message(message.to_string());
        bar
    }
}

/// A chapter's flags: what clap parses (declared once, on the library config's fields) and
/// how they become the settings the chapter runs with, given the flags every binary has.
pub trait ChapterFlags: clap::Args {
    /// The settings the chapter runs with.
    type Config;
    /// The settings of these flags and `common` (its `--seed`), or which flags do not go
    /// together.
    fn config(self, common: &CommonArgs) -> Result<Self::Config, FlagsError>;
}

/// Flags whose values parse one by one but do not go together: which flags, and why.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{flags}: {why}")]
pub struct FlagsError {
    /// The flags, as the command line names them.
    pub flags: String,
    /// What is wrong with their values.
    pub why: String,
}

/// [`ChapterFlags`] for a chapter whose settings are its own flags, with the seed (its
/// `seed` field) from `--seed`.
macro_rules! flags_with_seed {
    ($config:ty) => {
        impl $crate::app::cli::ChapterFlags for $config {
            type Config = $config;
            fn config(
                self,
                common: &$crate::app::cli::CommonArgs,
            ) -> Result<$config, $crate::app::cli::FlagsError> {
                Ok(Self {
                    seed: common.seed,
                    ..self
                })
            }
        }
    };
}
pub(crate) use flags_with_seed;

/// A chapter binary's command line: the [`CommonArgs`] and the flags `C` of the chapter's
/// settings.
#[derive(clap::Parser, Clone, Debug)]
#[command(version, long_about = None, allow_negative_numbers = true)]
pub struct Cli<C: clap::Args> {
    /// The flags every binary has.
    #[command(flatten)]
    pub common: CommonArgs,
    /// The chapter's flags.
    #[command(flatten)]
    pub config: C,
}

impl<C: ChapterFlags> Cli<C> {
    /// Parses the command line of a binary whose `--help` starts with `about` into the
    /// common flags and the chapter's settings; on a bad flag prints the message and exits
    /// with status 2.
    pub fn parse_about(about: &'static str) -> (CommonArgs, C::Config) {
        use clap::{CommandFactory, FromArgMatches};
        let matches = Self::command().about(about).get_matches();
        let Cli { common, config } = Self::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
        match config.config(&common) {
            Ok(config) => (common, config),
            Err(e) => {
                eprintln!("error: {e}");
                std::process::exit(2);
            }
        }
    }
}

/// The settings `T` of an empty command line: the defaults its flags declare.
pub fn defaults<T: clap::Args>() -> T {
    let matches = T::augment_args(clap::Command::new("defaults")).get_matches_from(["defaults"]);
    T::from_arg_matches(&matches).expect("the flags' defaults parse")
}

/// An error of a chapter run, with a message saying what and where.
pub type Error = Box<dyn std::error::Error + Send + Sync>;

impl CommonArgs {
    // ANCHOR: run_chapter
    /// Runs a chapter's work the way every binary does: opens the output folder
    /// (`out/<binary>/` by default; see [`OutputDir::open`]), shows a progress bar of `work`
    /// units, calls `job` with the folder and a progress callback, prints the report it
    /// returns and where `summary.json` went. On an error it prints the message, takes back
    /// what the run wrote ([`OutputDir::discard`]) and exits with status 1.
    pub fn run_chapter(
        &self,
        binary: &str,
        work: u64,
        job: impl FnOnce(&Path, &(dyn Fn(u64) + Sync)) -> Result<String, Error>,
    ) {
        self.run_job(binary, work, None, job);
    }

    /// [`CommonArgs::run_chapter`] for a job that a signal can stop (`interrupt`'s flag):
    /// once it returns, the binary exits with the signal's status (130 for SIGINT, 143 for
    /// SIGTERM), after writing what the job kept.
    pub fn run_interruptible(
        &self,
        binary: &str,
        work: u64,
        interrupt: &Interrupt,
        job: impl FnOnce(&Path, &(dyn Fn(u64) + Sync)) -> Result<String, Error>,
    ) {
        self.run_job(binary, work, Some(interrupt), job);
    }
    // ANCHOR_END: run_chapter

    fn run_job(
        &self,
        binary: &str,
        work: u64,
        interrupt: Option<&Interrupt>,
        job: impl FnOnce(&Path, &(dyn Fn(u64) + Sync)) -> Result<String, Error>,
    ) {
        let out = match OutputDir::open(&self.out_path(binary)) {
            Ok(out) => out,
            Err(e) => {
                eprintln!("error: {e}");
                std::process::exit(1);
            }
        };
        let bar = self.progress(work, binary);
        let result = job(out.path(), &|n| bar.inc(n));
        bar.finish_and_clear();
        let signal = interrupt.and_then(Interrupt::exit_status);
        match result {
            Ok(report) => {
                // A closed stdout (`| head`) is not an error of the chapter: its outputs are
                // written.
                use std::io::Write;
                let mut stdout = std::io::stdout().lock();
                let _ = write!(stdout, "{report}");
                let _ = writeln!(stdout, "wrote {}", out.path().join(SUMMARY).display());
                if let Some(status) = signal {
                    let _ = stdout.flush();
                    std::process::exit(status);
                }
            }
            Err(e) => {
                eprintln!("error: {e}");
                out.discard();
                std::process::exit(signal.unwrap_or(1));
            }
        }
    }
}

/// The largest count a flag takes: 1e15 (at a billion a second, twelve days of work; larger
/// counts are typing errors, and their products with other counts must not overflow).
pub const MAX_COUNT: u64 = 1_000_000_000_000_000;

/// Parses a count such as `10000`, `1e7` or `300_000` (a clap value parser), rejecting zero,
/// fractions, negative and non-finite values and counts above [`MAX_COUNT`] with a message.
pub fn parse_count(s: &str) -> Result<u64, String> {
    let t = s.trim().replace('_', "");
    let bad = || format!("'{s}' must be a whole number between 1 and 1e15");
    if let Ok(n) = t.parse::<u64>() {
        return match n {
            0 => Err("must be at least 1".into()),
            n if n > MAX_COUNT => Err(bad()),
            n => Ok(n),
        };
    }
    let x: f64 = t
        .parse()
        .map_err(|_| format!("'{s}' is not a number of steps (e.g. 10000 or 1e7)"))?;
    if !x.is_finite() || x < 1.0 || x.fract() != 0.0 || x > MAX_COUNT as f64 {
        return Err(bad());
    }
    Ok(x as u64)
}

/// Parses an image side in pixels: 1 to 16,384.
pub fn parse_size(s: &str) -> Result<usize, String> {
    let n = parse_count(s)?;
    if n > 16_384 {
        return Err(format!("{n} pixels is more than the largest size, 16384"));
    }
    Ok(n as usize)
}

/// Parses a samples-per-pixel count: 1 to 1,048,576.
pub fn parse_spp(s: &str) -> Result<usize, String> {
    let n = parse_count(s)?;
    if n > 1 << 20 {
        return Err(format!("{n} samples per pixel is more than 1048576"));
    }
    Ok(n as usize)
}

/// Parses a probability in [0, 1] (a clap value parser).
pub fn parse_probability(s: &str) -> Result<f64, String> {
    let x: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number"))?;
    if !(0.0..=1.0).contains(&x) {
        return Err(format!("{x} is not a probability in [0, 1]"));
    }
    Ok(x)
}

/// Parses a finite, strictly positive number (a clap value parser).
pub fn parse_positive(s: &str) -> Result<f64, String> {
    let x: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number"))?;
    if !(x.is_finite() && x > 0.0) {
        return Err(format!("{x} must be a finite number greater than 0"));
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_parse_and_bad_ones_are_explained() {
        assert_eq!(parse_count("10000"), Ok(10000));
        assert_eq!(parse_count("1e7"), Ok(10_000_000));
        assert_eq!(parse_count("300_000"), Ok(300_000));
        assert_eq!(parse_count("1e15"), Ok(MAX_COUNT));
        assert_eq!(parse_count("1000000000000000"), Ok(MAX_COUNT));
        for bad in [
            "0",
            "-5",
            "1.5",
            "abc",
            "nan",
            "inf",
            "1e30",
            "1000000000000001",
            "18446744073709551615",
        ] {
            assert!(parse_count(bad).is_err(), "{bad}");
        }
        assert!(parse_probability("1.1").is_err());
        assert!(parse_probability("NaN").is_err());
        assert_eq!(parse_probability("0.1"), Ok(0.1));
        assert!(parse_positive("0").is_err());
        assert!(parse_positive("inf").is_err());
    }
}
