//! Chapter 1's experiment: the acceptance tables of the three two-state mutations, a
//! detailed-balance check, and chains measured against the exact fraction 0.9 in a.

use std::collections::BTreeMap;
use std::path::Path;

use clap::builder::TypedValueParser as _;
use serde::Serialize;
use serde_json::Value;

pub use super::{Error, Progress};
use crate::figures::output;
use crate::figures::plot::{BarChart, BarGroup, LineChart, Series, with_power_law};
use crate::mcmc::recording::Recording;
use crate::two_state::{self, Study};

/// Settings of chapter 1.
#[derive(Clone, Debug, clap::Args)]
pub struct TwoStateConfig {
    /// Seed of every random stream (the binary's `--seed`).
    #[arg(skip = crate::app::cli::DEFAULT_SEED)]
    pub seed: u64,
    /// Steps per chain (e.g. 1000000 or 1e6).
    #[arg(long, default_value = "1000000", value_parser = crate::app::cli::parse_count)]
    pub steps: u64,
    /// Independent chains per mutation and recording mode (the error curves average them).
    #[arg(long, default_value = "16",
          value_parser = clap::value_parser!(u64).range(1..=100_000).map(|n| n as usize))]
    pub chains: usize,
}

crate::app::cli::flags_with_seed!(TwoStateConfig);

/// What the chapter prints and writes.
pub struct TwoStateOutcome {
    /// The text report (acceptance tables, detailed balance, measurements).
    pub report: String,
    /// The content of `summary.json`.
    pub summary: Value,
}

/// Units of progress `run` reports in total.
pub fn work(cfg: &TwoStateConfig) -> u64 {
    (2 * 3 * cfg.chains as u64).saturating_mul(cfg.steps)
}

/// Runs the chapter and writes `summary.json`, its report (`report.txt`) and its figures
/// into `out`.
pub fn run(cfg: &TwoStateConfig, out: &Path, progress: Progress) -> Result<TwoStateOutcome, Error> {
    let start = std::time::Instant::now();
    let mut report = String::new();
    let mut entries = Vec::new();
    let mut studies: Vec<Study> = Vec::new();
    for (k, m) in two_state::deck_mutations().iter().enumerate() {
        // The acceptance table and detailed balance
        let table = two_state::acceptance_table(m);
        let balance = two_state::detailed_balance_error(m, |x, y| two_state::acceptance(m, x, y));
        report.push_str(&format!(
            "mutation {} (P(propose a) = {:.4})\n",
            m.name, m.p_a
        ));
        for (key, a) in &table {
            report.push_str(&format!("  a({key}) = {a:.6}\n"));
        }
        report.push_str(&format!(
            "  detailed balance: largest relative violation {balance:.1e}\n"
        ));
        // Chains with both recording modes
        let mut per_mode = Vec::new();
        for (r, recording) in [Recording::Plain, Recording::ExpectedValues]
            .into_iter()
            .enumerate()
        {
            let stream0 = ((k * 2 + r) * cfg.chains) as u64;
            let s = two_state::study(
                m, recording, cfg.steps, cfg.chains, cfg.seed, stream0, progress,
            );
            report.push_str(&format!(
                "  {:<15} fraction in a {:.5} (error {:.1e}), acceptance rate {:.4},\n  {:<15} tau {:.3} (exact {:.3}), ESS {:.0} per chain\n",
                recording.name(),
                s.fraction_a,
                s.error,
                s.acceptance_rate,
                "",
                s.tau,
                s.tau_exact,
                s.ess
            ));
            per_mode.push(s.clone());
            studies.push(s);
        }
        let [plain, ev] = [&per_mode[0], &per_mode[1]];
        entries.push(MutationSummary {
            name: m.name.clone(),
            p_a: m.p_a,
            steps: cfg.steps,
            chains: cfg.chains,
            acceptance: table.iter().cloned().collect(),
            detailed_balance_error: balance,
            acceptance_rate: ev.acceptance_rate,
            ess: ev.ess,
            tau: ev.tau,
            tau_exact: ev.tau_exact,
            fraction_a: ev.fraction_a,
            error: ev.error,
            acceptance_rate_plain: plain.acceptance_rate,
            ess_plain: plain.ess,
            tau_plain: plain.tau,
            fraction_a_plain: plain.fraction_a,
            error_plain: plain.error,
            seconds: plain.seconds + ev.seconds,
            error_curve: curve(ev),
            error_curve_plain: curve(plain),
        });
    }
    write_figures(&studies, out)?;
    let summary = output::to_json(&Summary {
        chapter: "ch01_two_state",
        seed: cfg.seed,
        seconds: start.elapsed().as_secs_f64(),
        exact_fraction_a: two_state::FRACTION_A,
        mutations: entries,
    })?;
    output::write_json(&out.join("summary.json"), &summary)?;
    output::write_atomic(&out.join("report.txt"), report.as_bytes())?;
    Ok(TwoStateOutcome { report, summary })
}

fn curve(s: &Study) -> Vec<CurvePoint> {
    s.error_curve
        .iter()
        .map(|&(steps, seconds, rms_error)| CurvePoint {
            steps,
            seconds,
            rms_error,
        })
        .collect()
}

/// `summary.json` of chapter 1.
#[derive(Serialize)]
struct Summary {
    /// "ch01_two_state".
    chapter: &'static str,
    /// The seed of every chain.
    seed: u64,
    /// Seconds the whole run took.
    seconds: f64,
    /// The exact fraction of time in state a, f(a) / (f(a) + f(b)).
    exact_fraction_a: f64,
    /// One entry per mutation of the deck.
    mutations: Vec<MutationSummary>,
}

/// One mutation's entry: its acceptance table and its chains' measurements, with
/// expected-values recording (no suffix) and plain recording (`_plain`).
#[derive(Serialize)]
struct MutationSummary {
    /// The mutation's name.
    name: String,
    /// The probability that it proposes state a.
    p_a: f64,
    /// Steps per chain.
    steps: u64,
    /// Chains per recording mode.
    chains: usize,
    /// The acceptance probability of each transition ("a->b", ...).
    acceptance: BTreeMap<String, f64>,
    /// The largest relative violation of detailed balance.
    detailed_balance_error: f64,
    /// The fraction of proposals accepted.
    acceptance_rate: f64,
    /// Effective sample size of the chains' indicator of state a.
    ess: f64,
    /// Its integrated autocorrelation time, measured.
    tau: f64,
    /// Its integrated autocorrelation time, exact.
    tau_exact: f64,
    /// The fraction of time in state a the chains measured.
    fraction_a: f64,
    /// Its error against the exact fraction (RMS over the chains).
    error: f64,
    /// `acceptance_rate` of the plain runs.
    acceptance_rate_plain: f64,
    /// `ess` of the plain runs.
    ess_plain: f64,
    /// `tau` of the plain runs.
    tau_plain: f64,
    /// `fraction_a` of the plain runs.
    fraction_a_plain: f64,
    /// `error` of the plain runs.
    error_plain: f64,
    /// Seconds the mutation's runs took.
    seconds: f64,
    /// The error against steps and seconds.
    error_curve: Vec<CurvePoint>,
    /// The same of the plain runs.
    error_curve_plain: Vec<CurvePoint>,
}

/// A point of an error curve.
#[derive(Serialize)]
struct CurvePoint {
    /// Steps per chain so far.
    steps: u64,
    /// Seconds so far.
    seconds: f64,
    /// RMS error of the fraction in a over the chains.
    rms_error: f64,
}

/// Figure 1.1 (fraction in a per mutation), 1.2 (error against steps), 1.3 (against seconds).
fn write_figures(studies: &[Study], out: &Path) -> Result<(), Error> {
    let names: Vec<String> = two_state::deck_mutations()
        .iter()
        .map(|m| m.name.clone())
        .collect();
    let groups: Vec<BarGroup> = [Recording::Plain, Recording::ExpectedValues]
        .iter()
        .map(|&rec| BarGroup {
            name: rec.name().to_string(),
            values: studies
                .iter()
                .filter(|s| s.recording == rec)
                .map(|s| s.fraction_a)
                .collect(),
        })
        .collect();
    let bars = BarChart {
        title: "Fraction of time in state a",
        y_label: "fraction in a",
        categories: &names,
        groups: &groups,
        reference: Some(("exact 0.9", two_state::FRACTION_A)),
        y_range: Some((0.0, 1.05)),
        ..Default::default()
    };
    bars.write_svg_and_png(out, "fraction_a")?;
    let series = |secs: bool| -> Vec<Series> {
        studies
            .iter()
            .map(|s| {
                Series::new(
                    format!("{} ({})", s.name, s.recording.name()),
                    s.error_curve
                        .iter()
                        .map(|(n, t, e)| (if secs { *t } else { *n as f64 }, *e))
                        .collect(),
                )
            })
            .collect()
    };
    let by_steps = with_power_law(series(false), "1 / sqrt(steps)", -0.5);
    let by_secs = with_power_law(series(true), "1 / sqrt(seconds)", -0.5);
    for (file, title, x_label, data) in [
        (
            "error_vs_steps",
            "Error of the fraction in a against steps",
            "steps",
            &by_steps,
        ),
        (
            "error_vs_seconds",
            "Error of the fraction in a against time",
            "seconds",
            &by_secs,
        ),
    ] {
        let chart = LineChart {
            title,
            x_label,
            y_label: "RMS error of the fraction in a",
            series: data,
            log_x: true,
            log_y: true,
            ..Default::default()
        };
        chart.write_svg_and_png(out, file)?;
    }
    Ok(())
}
