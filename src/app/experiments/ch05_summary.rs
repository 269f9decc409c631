//! The `summary.json` files of chapter 5, one typed struct per object, each key documented
//! once on its field: a render's ([`RenderSummary`]) and the comparison's
//! ([`CompareSummary`]). The book quotes these keys (see chapter 5 and its appendix).

use std::collections::BTreeMap;

use serde::Serialize;

use crate::figures::error_image::ErrorScale;
use crate::figures::output::number;
use crate::mcmc::chain::MutationStats;
use crate::mlt::diagnosis::{Diagnosis, class_name};
use crate::mlt::pssmlt::{PssConfig, PssRender};
use crate::stats::autocorr::Iat;

/// `summary.json` of a chapter 5 render.
#[derive(Serialize)]
pub struct RenderSummary {
    /// "ch05_mlt".
    pub chapter: &'static str,
    /// The scene's name.
    pub scene: String,
    /// The integrator's name.
    pub integrator: &'static str,
    /// The seed of every stream.
    pub seed: u64,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Path tracing and BDPT: the samples per pixel asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spp: Option<usize>,
    /// The largest number of bounces (`null`: unbounded).
    pub max_depth: Option<u32>,
    /// Path tracing and BDPT: the samples taken.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub samples: Option<u64>,
    /// Path tracing and BDPT: the passes over all pixels completed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spp_done: Option<usize>,
    /// Whether a signal stopped the render.
    pub interrupted: bool,
    /// Rays traced.
    pub rays: u64,
    /// Seconds the render took.
    pub seconds: f64,
    /// Rays per second.
    pub rays_per_second: f64,
    /// The image's mean, per channel.
    pub mean_radiance: [f64; 3],
    /// The scene's warnings.
    pub warnings: Vec<String>,
    /// With `--mitsuba-reference`: what the RMSE is measured against.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference: Option<&'static str>,
    /// With `--mitsuba-reference`: the image's RMSE against it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rmse: Option<f64>,
    /// With `--mitsuba-reference`, path tracing, BDPT, PSSMLT and MMLT: the scale of
    /// `error.png` (an MLT render has it in `against_reference`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error_image: Option<ErrorScale>,
    /// The Markov chain integrators' measurements.
    #[serde(flatten)]
    pub chains: Option<ChainSummary>,
    /// The Markov chain integrators: mutations per second.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mutations_per_second: Option<f64>,
    /// An MLT render with `--mitsuba-reference`: where its error comes from.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub against_reference: Option<AgainstReference>,
}

/// The measurements of MLT, or of PSSMLT and MMLT.
#[derive(Serialize)]
#[serde(untagged)]
pub enum ChainSummary {
    /// MLT.
    Mlt(MltSummary),
    /// PSSMLT or MMLT.
    Pss(PssSummary),
}

/// An MLT render's measurements.
#[derive(Serialize)]
pub struct MltSummary {
    /// Mutations of all chains.
    pub mutations: u64,
    /// Mutations per pixel asked for.
    pub mutations_per_pixel: f64,
    /// Chains run.
    pub chains: usize,
    /// Chains asked for.
    pub chains_requested: usize,
    /// Bootstrap samples.
    pub bootstrap: usize,
    /// Bootstrap samples that carried light.
    pub bootstrap_light_samples: usize,
    /// Their effective number (as equally bright ones).
    pub bootstrap_effective_samples: f64,
    /// The bootstrap's estimate of the image's brightness b.
    pub b: f64,
    /// Its standard error.
    pub b_std_error: f64,
    /// Each mutation's acceptance rate.
    pub acceptance_rate: BTreeMap<String, f64>,
    /// Each mutation's counts.
    pub per_mutation: Vec<MutationCounts>,
    /// Chains that never accepted a proposal.
    pub stuck_chains: usize,
    /// Chains on a path no mutation of the mix applies to.
    pub immobile_chains: usize,
    /// Chains that could not start.
    pub unstarted_chains: usize,
    /// Whether no bootstrap path carried light (b = 0).
    pub no_light: bool,
    /// Integrated autocorrelation times in the first chains.
    pub diagnostics: Vec<Option<Diagnostic>>,
    /// Samples per pixel of direct lighting rendered by the path tracer on the side (`null`:
    /// none).
    pub separate_direct: Option<usize>,
    /// Expected-values recording (or plain).
    pub expected_values: bool,
}

/// A PSSMLT or MMLT render's measurements.
#[derive(Serialize)]
pub struct PssSummary {
    /// Mutations of all chains.
    pub mutations: u64,
    /// Mutations per pixel asked for.
    pub mutations_per_pixel: f64,
    /// Chains run (over all depths).
    pub chains: u64,
    /// Bootstrap samples.
    pub bootstrap: usize,
    /// Seconds of the bootstrap.
    pub bootstrap_seconds: f64,
    /// The part of b from paths longer than the largest depth.
    pub b_beyond_max_depth: f64,
    /// The part of b no chain can start from.
    pub b_without_start: f64,
    /// The bootstrap's estimate of the image's brightness b.
    pub b: f64,
    /// Its standard error.
    pub b_std_error: f64,
    /// The probability of a large step.
    pub p_large: f64,
    /// Whether the large steps were also counted as BDPT samples (multiple importance
    /// sampling with the chains' samples).
    pub large_step_mis: bool,
    /// Whether the chains' start points were counted as BDPT samples of the same MIS.
    pub bootstrap_mis: bool,
    /// The start points (with light or not) so counted.
    pub uniform_points: u64,
    /// The small step's smallest and largest offsets.
    pub small_step: [f64; 2],
    /// Each mutation's acceptance rate.
    pub acceptance_rate: BTreeMap<String, f64>,
    /// Each mutation's counts.
    pub per_mutation: Vec<MutationCounts>,
    /// The parts (path depths) that carry light.
    pub parts: Vec<Part>,
    /// The number of parts without light.
    pub parts_without_light: usize,
    /// Proposals of no contribution.
    pub zero_contribution_proposals: u64,
    /// Proposals of a non-finite target.
    pub invalid_proposals: u64,
    /// Bootstrap samples of a non-finite target.
    pub bootstrap_invalid: u64,
    /// Bootstrap samples without light.
    pub bootstrap_zero: u64,
    /// Chains that never accepted a proposal.
    pub stuck_chains: usize,
    /// Integrated autocorrelation times in the first chains.
    pub diagnostics: Vec<Option<Diagnostic>>,
    /// Expected-values recording (or plain).
    pub expected_values: bool,
    /// Samples per pixel of direct lighting rendered by the path tracer on the side (`null`:
    /// none).
    pub separate_direct: Option<usize>,
    /// The paths the chains render: "all", or "specular" (those with a specular vertex; the
    /// path tracer on the side renders the others with `separate_direct` samples per pixel).
    pub chain_paths: &'static str,
}

/// A part (path depth) of a PSSMLT or MMLT render.
#[derive(Serialize)]
pub struct Part {
    /// The part.
    pub name: String,
    /// Its brightness.
    pub b: f64,
    /// Its standard error.
    pub b_std_error: f64,
    /// Its chains.
    pub chains: u64,
    /// Their mutations.
    pub mutations: u64,
}

/// One mutation's counts.
#[derive(Serialize)]
pub struct MutationCounts {
    /// The mutation.
    pub name: String,
    /// Its proposals.
    pub proposals: u64,
    /// Those accepted.
    pub accepted: u64,
    /// Those of a non-finite target.
    pub invalid: u64,
    /// Those that did not apply to the path.
    pub not_applicable: u64,
    /// Those of no contribution.
    pub zero_contribution: u64,
    /// The fraction accepted.
    pub acceptance_rate: f64,
}

/// The integrated autocorrelation time of a statistic in one chain.
#[derive(Serialize)]
pub struct Diagnostic {
    /// The statistic.
    pub statistic: &'static str,
    /// Its integrated autocorrelation time, in steps.
    pub tau: f64,
    /// The effective sample size.
    pub ess: f64,
    /// Steps.
    pub steps: usize,
    /// Whether the estimate is reliable.
    pub reliable: bool,
}

/// An MLT render measured against an independent reference.
#[derive(Serialize)]
pub struct AgainstReference {
    /// RMSE against the reference.
    pub rmse: f64,
    /// The scale of `error.png`.
    pub error_image: ErrorScale,
    /// Where the error comes from.
    pub diagnosis: DiagnosisSummary,
}

/// The integrated autocorrelation times of `statistic` in the first chains, as
/// `summary.json` reports them (`null` where it could not be estimated).
pub fn diagnostics(d: &[Option<Iat>], statistic: &'static str) -> Vec<Option<Diagnostic>> {
    d.iter()
        .map(|d| {
            d.as_ref().map(|iat| Diagnostic {
                statistic,
                tau: iat.tau,
                ess: iat.ess(),
                steps: iat.n,
                reliable: iat.reliable(),
            })
        })
        .collect()
}

/// A chain's counts per mutation as `summary.json` reports them: the acceptance rate of
/// each, and each one's counts.
pub fn mutation_stats(
    stats: &[(String, MutationStats)],
) -> (BTreeMap<String, f64>, Vec<MutationCounts>) {
    let acceptance = acceptance_rates(stats);
    let per_mutation = stats
        .iter()
        .map(|(name, s)| MutationCounts {
            name: name.clone(),
            proposals: s.proposals,
            accepted: s.accepted,
            invalid: s.invalid,
            not_applicable: s.impossible,
            zero_contribution: s.zero,
            acceptance_rate: s.acceptance_rate(),
        })
        .collect();
    (acceptance, per_mutation)
}

/// The `summary.json` fields of a PSSMLT or MMLT render.
pub fn pss_summary(
    r: &PssRender,
    cfg: &super::ch05::LightTransportConfig,
    pss: &PssConfig,
) -> PssSummary {
    let (acceptance_rate, per_mutation) = mutation_stats(&r.stats);
    PssSummary {
        mutations: r.mutations,
        mutations_per_pixel: cfg.mutations_per_pixel,
        chains: r.parts.iter().map(|p| p.chains).sum::<u64>(),
        bootstrap: r.bootstrap,
        bootstrap_seconds: r.bootstrap_seconds,
        b_beyond_max_depth: r.b_beyond,
        b_without_start: r.b_without_start,
        b: r.b,
        b_std_error: r.b_std_error,
        p_large: cfg.p_large,
        large_step_mis: cfg.large_step_mis,
        bootstrap_mis: cfg.bootstrap_mis,
        uniform_points: r.uniform_points,
        small_step: {
            let s = cfg.small_step();
            [s.s1, s.s2]
        },
        acceptance_rate,
        per_mutation,
        parts: r
            .parts
            .iter()
            .filter(|p| p.b > 0.0)
            .map(|p| Part {
                name: p.name.to_string(),
                b: p.b,
                b_std_error: p.b_std_error,
                chains: p.chains,
                mutations: p.mutations,
            })
            .collect(),
        parts_without_light: r.parts.iter().filter(|p| p.b <= 0.0).count(),
        zero_contribution_proposals: r.stats.iter().map(|(_, s)| s.zero).sum::<u64>(),
        invalid_proposals: r.stats.iter().map(|(_, s)| s.invalid).sum::<u64>(),
        bootstrap_invalid: r.bootstrap_invalid,
        bootstrap_zero: r.bootstrap_zero,
        stuck_chains: r.stuck_chains,
        diagnostics: diagnostics(&r.diagnostics, "share in the top half"),
        expected_values: cfg.expected_values,
        separate_direct: pss.direct_spp,
        chain_paths: pss.chain_paths.name(),
    }
}

/// Each mutation's acceptance rate, by name.
pub fn acceptance_rates(stats: &[(String, MutationStats)]) -> BTreeMap<String, f64> {
    stats
        .iter()
        .map(|(name, s)| (name.clone(), s.acceptance_rate()))
        .collect()
}

/// A number as the report prints a summary's value: 0 where the summary holds `null` (a
/// value that is not finite).
pub fn finite_or_zero(x: f64) -> f64 {
    if x.is_finite() { x } else { 0.0 }
}

impl ChainSummary {
    /// The bootstrap's estimate of the image's brightness b and its standard error.
    pub fn b(&self) -> (f64, f64) {
        match self {
            ChainSummary::Mlt(s) => (s.b, s.b_std_error),
            ChainSummary::Pss(s) => (s.b, s.b_std_error),
        }
    }

    /// The report's lines on the chains: no light, fewer chains than asked for, stuck,
    /// immobile and unstarted chains, autocorrelation times and each mutation's counts.
    pub fn report(&self) -> String {
        let mut report = String::new();
        let (b, _) = self.b();
        if b == 0.0 {
            report.push_str("  no bootstrap path carried light: b = 0, the image is black\n");
        }
        let (diagnostics, per_mutation, stuck) = match self {
            ChainSummary::Mlt(s) => (&s.diagnostics, &s.per_mutation, s.stuck_chains),
            ChainSummary::Pss(s) => (&s.diagnostics, &s.per_mutation, s.stuck_chains),
        };
        let taus: Vec<String> = diagnostics
            .iter()
            .map(|d| match d {
                Some(d) if d.tau.is_finite() => format!("{:.1}", d.tau),
                _ => "-".into(),
            })
            .collect();
        let (immobile, unstarted) = match self {
            ChainSummary::Mlt(s) => {
                if s.no_light {
                    report.push_str(
                        "  no bootstrap path carried light (b = 0): the image is black and no chain ran\n",
                    );
                }
                if s.chains < s.chains_requested && s.chains > 0 {
                    report.push_str(&format!(
                        "  {} chains of {}: the bootstrap's {} light-carrying samples count as {} equally bright ones, at most one chain each\n",
                        s.chains,
                        s.chains_requested,
                        s.bootstrap_light_samples,
                        finite_or_zero(s.bootstrap_effective_samples).round() as u64,
                    ));
                }
                (s.immobile_chains, s.unstarted_chains)
            }
            ChainSummary::Pss(_) => (0, 0),
        };
        for (n, what) in [
            (stuck, "never accepted a proposal"),
            (immobile, "sat on a path no mutation of the mix applies to"),
            (unstarted, "could not start (no bootstrap path)"),
        ] {
            if n > 0 {
                report.push_str(&format!("  {n} chains {what}\n"));
            }
        }
        report.push_str(&format!(
            "  integrated autocorrelation time of \"lands in the top half\" in the first chains: {} steps\n",
            taus.join(", ")
        ));
        for m in per_mutation {
            report.push_str(&format!(
                "  {}: {} proposals, acceptance rate {:.3}, {} not applicable, {} of zero contribution\n",
                m.name,
                m.proposals,
                finite_or_zero(m.acceptance_rate),
                m.not_applicable,
                m.zero_contribution,
            ));
        }
        if let ChainSummary::Pss(s) = self {
            report.push_str(&format!(
                "  proposals without light: {}; non-finite targets: {} proposals, {} bootstrap samples\n",
                s.zero_contribution_proposals, s.invalid_proposals, s.bootstrap_invalid,
            ));
            if s.bootstrap_mis {
                report.push_str(&format!(
                    "  start points counted as uniform samples: {}\n",
                    s.uniform_points
                ));
            }
        }
        report
    }
}

/// `summary.json` of the comparison (`ch05_mlt --compare`).
#[derive(Serialize)]
pub struct CompareSummary {
    /// "ch05_mlt".
    pub chapter: &'static str,
    /// The scene's name.
    pub scene: String,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// What the runs are measured against: `"independent (Mitsuba 3)"` or `"BDPT <n> spp"`.
    pub reference: String,
    /// Samples per pixel of the BDPT reference.
    pub reference_spp: usize,
    /// The reference's own estimated RMSE.
    pub reference_rmse: f64,
    /// The reference's mean, per channel.
    pub reference_mean: Vec<f64>,
    /// Repeats per budget.
    pub repeats: usize,
    /// The paths PSSMLT's chains render: "all", or "specular" (those with a specular
    /// vertex; the path tracer on the side renders the others).
    pub pssmlt_chain_paths: &'static str,
    /// Where the equal-time MLT run's error comes from (`null`: no MLT run).
    pub diagnosis: Option<DiagnosisSummary>,
    /// Pixels left out of the RMSE.
    pub masked_pixels: usize,
    /// The scale of the error images.
    pub error_image: ErrorScale,
    /// The budget of the equal-time images (seconds).
    pub equal_time_seconds: f64,
    /// Each method's run nearest the equal-time budget.
    pub equal_time: Vec<EqualTime>,
    /// Mutations per pixel of the mutation ablation.
    pub ablation_mutations_per_pixel: f64,
    /// MLT with each mutation left out in turn.
    pub ablation: Vec<AblationRow>,
    /// Mutations per pixel of the primary-sample ablation.
    pub ablation_pss_mutations_per_pixel: f64,
    /// PSSMLT and MMLT with small and large steps varied.
    pub ablation_pss: Vec<PssAblationRow>,
    /// Every run of every method.
    pub runs: Vec<RunSummary>,
}

/// A method's run nearest the equal-time budget.
#[derive(Serialize)]
pub struct EqualTime {
    /// The method.
    pub method: &'static str,
    /// Samples per pixel, or mutations per pixel for the Markov chain methods.
    pub effort: f64,
    /// Seconds (mean over the repeats).
    pub seconds: f64,
    /// RMSE against the reference.
    pub rmse: f64,
}

/// One run of the comparison.
#[derive(Serialize)]
pub struct RunSummary {
    /// The method.
    pub method: &'static str,
    /// Samples per pixel, or mutations per pixel for the Markov chain methods.
    pub effort: f64,
    /// Seconds (mean over the repeats).
    pub seconds: f64,
    /// RMSE against the reference (the root of the mean squared error over the repeats).
    pub rmse: f64,
    /// The smallest and largest RMSE of the repeats.
    pub rmse_range: [f64; 2],
    /// The image's mean over the repeats, per channel.
    pub mean: Vec<f64>,
    /// The run's budget in doublings from its method's equal-time run: 0 for that run, -1
    /// for the one at half its budget, 1 at twice. A sentence that quotes a run by this
    /// (or by `before_last`) names the same run on a slower or faster machine, where the
    /// budgets reached differ.
    pub from_equal_time: i32,
    /// How many of its method's runs come after it: 0 for the method's longest run.
    pub before_last: usize,
}

/// A row of the mutation ablation.
#[derive(Serialize)]
pub struct AblationRow {
    /// The mix ("all", "no bidirectional", ...).
    pub mix: &'static str,
    /// RMSE against the reference.
    pub rmse: f64,
    /// Seconds.
    pub seconds: f64,
    /// Each mutation's acceptance rate.
    pub acceptance_rate: BTreeMap<String, f64>,
}

/// A row of the primary-sample ablation.
#[derive(Serialize)]
pub struct PssAblationRow {
    /// The method and variant ("pssmlt, defaults", ...).
    pub variant: String,
    /// The probability of a large step.
    pub p_large: f64,
    /// Whether the large steps were weighted against the chains by MIS.
    pub large_step_mis: bool,
    /// Whether the start points were counted in the same MIS.
    pub bootstrap_mis: bool,
    /// The small step's smallest and largest offsets.
    pub small_step: [f64; 2],
    /// RMSE against the reference.
    pub rmse: f64,
    /// Seconds.
    pub seconds: f64,
    /// Each mutation's acceptance rate.
    pub acceptance_rate: BTreeMap<String, f64>,
}

/// The settings a cached BDPT reference was rendered with (`reference.json`).
#[derive(Serialize)]
pub struct ReferenceKey {
    /// The scene's name.
    pub scene: String,
    /// Image width in pixels.
    pub width: usize,
    /// Image height in pixels.
    pub height: usize,
    /// Samples per pixel (over both halves).
    pub spp: usize,
    /// The chapter's seed.
    pub seed: u64,
    /// "bdpt".
    pub integrator: &'static str,
}

/// Where an MLT render's error comes from.
#[derive(Serialize)]
pub struct DiagnosisSummary {
    /// Mutations per pixel of the render.
    pub mutations_per_pixel: f64,
    /// The image's squared error summed over the kept pixels and channels.
    pub squared_error: f64,
    /// The share of the chains' error terms held by the worst 1% of chains.
    pub worst_1_percent_of_chains_share: f64,
    /// The share of the squared error in the worst 1% of the kept pixels.
    pub worst_1_percent_of_pixels_share: f64,
    /// The path classes with at least 0.1% of the image or of the error.
    pub classes: Vec<ClassSummary>,
    /// The 10 chains with the largest error terms.
    pub worst_chains: Vec<WorstChain>,
}

/// A path class of the diagnosis.
#[derive(Serialize)]
pub struct ClassSummary {
    /// Its name in Heckbert's notation.
    pub class: String,
    /// Its share of the image's luminance.
    pub image_share: f64,
    /// Its share of the image's squared error.
    pub error_share: f64,
    /// Each mutation's proposals from paths of the class.
    pub mutations: Vec<ClassMutationSummary>,
}

/// A mutation's proposals from paths of one class.
#[derive(Serialize)]
pub struct ClassMutationSummary {
    /// The mutation.
    pub name: String,
    /// Its proposals.
    pub proposals: u64,
    /// Those that did not apply to the path.
    pub not_applicable: u64,
    /// The fraction accepted of those that applied.
    pub acceptance_when_applicable: f64,
}

/// One of the chains with the largest error terms.
#[derive(Serialize)]
pub struct WorstChain {
    /// The chain's index.
    pub chain: usize,
    /// Its share of the chains' error terms.
    pub error_share: f64,
    /// Steps made.
    pub steps: u64,
    /// The fraction of steps that moved the chain.
    pub acceptance_rate: f64,
    /// The class of its starting path.
    pub start_class: String,
    /// The class it spent most steps in.
    pub main_class: String,
}

impl DiagnosisSummary {
    /// The diagnosis of a render at `effort` mutations per pixel as `summary.json` holds it:
    /// the classes with at least 0.1% of the image or of the error, the 10 chains with the
    /// largest error terms, and the shares of the worst 1% of chains and pixels.
    pub fn new(d: &Diagnosis, effort: f64) -> DiagnosisSummary {
        DiagnosisSummary {
            mutations_per_pixel: effort,
            squared_error: d.squared_error,
            worst_1_percent_of_chains_share: d.worst_chains_share,
            worst_1_percent_of_pixels_share: d.worst_pixels_share,
            classes: d
                .classes
                .iter()
                .filter(|c| c.image_share >= 1e-3 || c.error_share >= 1e-3)
                .map(|c| ClassSummary {
                    class: c.name.clone(),
                    image_share: c.image_share,
                    error_share: c.error_share,
                    mutations: c
                        .mutations
                        .iter()
                        .map(|(n, s)| ClassMutationSummary {
                            name: n.clone(),
                            proposals: s.proposals,
                            not_applicable: s.not_applicable,
                            acceptance_when_applicable: s.accepted as f64
                                / (s.proposals - s.not_applicable).max(1) as f64,
                        })
                        .collect(),
                })
                .collect(),
            worst_chains: d
                .chains
                .iter()
                .take(10)
                .map(|(c, share)| WorstChain {
                    chain: c.chain,
                    error_share: *share,
                    steps: c.steps,
                    acceptance_rate: c.accepted as f64 / c.steps.max(1) as f64,
                    start_class: class_name(c.start_class),
                    main_class: class_name(c.main_class),
                })
                .collect(),
        }
    }

    /// The diagnosis as lines of the report.
    pub fn report(&self) -> String {
        let mut s = format!(
            "  where MLT's error comes from ({} mutations per pixel): worst 1% of chains {:.1}%, worst 1% of pixels {:.1}% of the squared error\n",
            number(self.mutations_per_pixel),
            100.0 * finite_or_zero(self.worst_1_percent_of_chains_share),
            100.0 * finite_or_zero(self.worst_1_percent_of_pixels_share),
        );
        for c in self.classes.iter().take(8) {
            let acc: Vec<String> = c
                .mutations
                .iter()
                .filter(|m| m.proposals > m.not_applicable)
                .map(|m| {
                    format!(
                        "{} {:.2}",
                        m.name,
                        finite_or_zero(m.acceptance_when_applicable)
                    )
                })
                .collect();
            s.push_str(&format!(
                "    {:<20} {:5.1}% of the image, {:5.1}% of the error; acceptance: {}\n",
                c.class,
                100.0 * finite_or_zero(c.image_share),
                100.0 * finite_or_zero(c.error_share),
                acc.join(", ")
            ));
        }
        s
    }
}
