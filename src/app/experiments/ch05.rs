//! Chapter 5's experiment: render an OBJ scene (by default the embedded Cornell box) with a
//! path-space integrator and write the image (PNG for viewing, EXR with linear radiance for
//! comparisons) and `summary.json`. The integrators: Metropolis light transport
//! ([`crate::mlt::driver`], the default), and the two references it is measured against,
//! unidirectional path tracing with next-event estimation ([`crate::render::integrators::path_tracer`]) and
//! bidirectional path tracing ([`crate::render::integrators::bdpt`]).

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use clap::builder::TypedValueParser as _;
use serde_json::Value;

use super::ch05_compare::{CompareConfig, read_independent_reference, reference_mask};
use super::ch05_summary::{
    AgainstReference, ChainSummary, DiagnosisSummary, MltSummary, RenderSummary, diagnostics,
    finite_or_zero, mutation_stats, pss_summary,
};
pub use super::{Error, Progress};
use crate::app::cli::{
    FlagsError, parse_count, parse_positive, parse_probability, parse_size, parse_spp,
};
use crate::app::memory;
use crate::figures::error_image::{ErrorScale, error_image};
use crate::figures::output;
use crate::film::rmse;
use crate::mcmc::recording::Recording;
use crate::mlt::diagnosis::ErrorProbe;
use crate::mlt::driver;
use crate::mlt::driver::{MltConfig, MutationMix, render_mlt_with};
use crate::mlt::primary_sample::{SmallStep, parse_offset};
use crate::mlt::pssmlt::{ChainPaths, PssConfig, render_mmlt, render_pssmlt};
use crate::render::bsdf;
use crate::render::integrators::bdpt::Bdpt;
use crate::render::integrators::image_render::{self, Render, render};
use crate::render::integrators::path_tracer::PathTracer;
use crate::render::scene::{Scene, SceneDescription};

/// The integrators of chapter 5 (the values of `--integrator`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Integrator {
    /// Unidirectional path tracing with next-event estimation and MIS.
    Path,
    /// Bidirectional path tracing with MIS over all strategies.
    Bdpt,
    /// Metropolis light transport (Veach and Guibas), the default.
    Mlt,
    /// Primary-sample-space MLT on BDPT (Kelemen et al.).
    Pssmlt,
    /// Multiplexed primary-sample-space MLT, chains per path depth (Hachisuka et al.).
    Mmlt,
}

impl Integrator {
    /// The name used on the command line and in `summary.json`.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Path => "path",
            Integrator::Bdpt => "bdpt",
            Integrator::Mlt => "mlt",
            Integrator::Pssmlt => "pssmlt",
            Integrator::Mmlt => "mmlt",
        }
    }

    // ANCHOR: default_chains
    /// The number of chains each Markov chain integrator uses unless told otherwise, chosen
    /// by measuring many short chains against few long ones at equal time
    /// (`tools/chain_trade.sh`); 0 for the integrators without chains.
    pub fn default_chains(self) -> usize {
        match self {
            Integrator::Path | Integrator::Bdpt => 0,
            Integrator::Mlt => MLT_CHAINS,
            Integrator::Pssmlt => PSSMLT_CHAINS,
            Integrator::Mmlt => MMLT_CHAINS,
        }
    }
    // ANCHOR_END: default_chains
}

// ANCHOR: default_bootstrap
/// The bootstrap's size unless told otherwise: an eighth of the mutations, from 10,000 to
/// 100,000 samples, so that its error in `b` and its time stay in proportion to the
/// chains' (chapter 5, *How many chains, how large a bootstrap*, gives the sweep).
pub fn default_bootstrap(mutations: u64) -> usize {
    (mutations / 8).clamp(10_000, 100_000) as usize
}
// ANCHOR_END: default_bootstrap

// ANCHOR: default_direct_spp
/// The samples per pixel that `integrator` renders on the side by the path tracer unless
/// told otherwise, at least 1, when its chains render `paths`: of the direct lighting
/// alone, MLT half its mutations per pixel, MMLT as many, PSSMLT twice as many (each of its
/// mutations is a whole BDPT sample); of every path without a specular vertex, sixteen
/// times as many. Chapter 5 gives the sweeps (*PSSMLT and multiplexed MLT in code*; *How
/// many chains, how large a bootstrap* for MLT).
pub fn default_direct_spp(
    integrator: Integrator,
    mutations_per_pixel: f64,
    paths: ChainPaths,
) -> usize {
    let per_mutation = match (integrator, paths) {
        (_, ChainPaths::Specular) => 16.0,
        (Integrator::Pssmlt, _) => 2.0,
        (Integrator::Mmlt, _) => 1.0,
        _ => 0.5,
    };
    ((mutations_per_pixel * per_mutation).round() as usize).max(1)
}
// ANCHOR_END: default_direct_spp

// ANCHOR: default_chain_paths
/// The paths `integrator`'s chains render unless told otherwise: PSSMLT's only those with
/// a specular vertex if `scene` has a specular surface (the path tracer on the side renders
/// the rest), every path otherwise and for the other integrators (chapter 5b, *PSSMLT and
/// multiplexed MLT in code*, measures the split against chains on every path).
pub fn default_chain_paths(integrator: Integrator, scene: &Scene) -> ChainPaths {
    let specular = scene
        .materials
        .iter()
        .any(|m| bsdf::is_specular(&m.surface));
    if integrator == Integrator::Pssmlt && specular {
        ChainPaths::Specular
    } else {
        ChainPaths::All
    }
}
// ANCHOR_END: default_chain_paths

// ANCHOR: default_small_step
/// The small step `integrator` takes unless told otherwise: PSSMLT's offsets reach 1/16,
/// four times Kelemen's largest, which did better at equal time on the three scenes (chapter
/// 5, *Primary sample space*, gives the sweep); MMLT keeps Kelemen's 1/1024 to 1/64.
pub fn default_small_step(integrator: Integrator) -> SmallStep {
    match integrator {
        Integrator::Pssmlt => SmallStep {
            s2: 1.0 / 16.0,
            ..SmallStep::KELEMEN
        },
        _ => SmallStep::KELEMEN,
    }
}
// ANCHOR_END: default_small_step

/// MLT's default number of chains.
const MLT_CHAINS: usize = 16_384;
/// PSSMLT's default number of chains.
const PSSMLT_CHAINS: usize = 1024;
/// Multiplexed MLT's default number of chains (over all depths).
const MMLT_CHAINS: usize = 16_384;

/// Settings of chapter 5, and the flags of `ch05_mlt` that set them.
#[derive(Clone, Debug, clap::Args)]
pub struct LightTransportConfig {
    /// Seed of every random stream (the binary's `--seed`).
    #[arg(skip = crate::app::cli::DEFAULT_SEED)]
    pub seed: u64,
    /// A scene description (scene.json) or a folder holding one [default: the embedded
    /// Cornell box].
    #[arg(long, value_name = "PATH")]
    pub scene: Option<PathBuf>,
    /// Image width in pixels [default: the scene's].
    #[arg(long, value_parser = size)]
    pub width: Option<u32>,
    /// Image height in pixels [default: the scene's].
    #[arg(long, value_parser = size)]
    pub height: Option<u32>,
    /// Samples per pixel (path and bdpt).
    #[arg(long, default_value = "64", value_parser = parse_spp)]
    pub spp: usize,
    /// Largest number of bounces [default: unbounded, ended by Russian roulette].
    #[arg(long, value_parser = clap::value_parser!(u32).range(0..=100_000))]
    pub max_depth: Option<u32>,
    /// The integrator.
    #[arg(long, value_enum, default_value = "mlt")]
    pub integrator: Integrator,
    /// MLT: mutations per pixel, over all chains (all chains together make this times the
    /// pixel count).
    #[arg(long, default_value = "256", value_parser = parse_positive)]
    pub mutations_per_pixel: f64,
    /// MLT, PSSMLT and MMLT: the number of Markov chains (1 to 1,000,000) [default: the
    /// integrator's, as measured best at equal time].
    #[arg(long, value_parser = chains)]
    pub chains: Option<usize>,
    /// MLT, PSSMLT and MMLT: BDPT samples that estimate b and seed the chains (at least 2)
    /// [default: an eighth of the mutations, 10,000 to 100,000].
    #[arg(long, value_parser = bootstrap)]
    pub bootstrap: Option<usize>,
    /// MLT, PSSMLT and MMLT: render direct lighting (paths of one or two edges) separately
    /// by the path tracer with this many samples per pixel, and the rest by the chains (as
    /// Veach does);
    /// 0: the chains render every path [default: per mutation per pixel, MLT a half, MMLT
    /// one, PSSMLT two; at least 1].
    #[arg(long, value_parser = clap::value_parser!(u32).range(0..=1_000_000).map(|n| n as usize))]
    pub direct_spp: Option<usize>,
    /// PSSMLT: the paths the chains render: all, or only those with a specular vertex (a
    /// mirror, glass), the others then rendered by the path tracer on the side with
    /// --direct-spp samples per pixel (MMLT: all) [default: specular on a scene with a
    /// specular surface, else all; all with --direct-spp 0].
    #[arg(long, value_enum)]
    pub chain_paths: Option<ChainPaths>,
    /// Measure against an independent reference in DIR (`reference.exr` and its
    /// `pass-<i>.exr`, as tools/mitsuba_reference.py writes them): --compare uses it instead
    /// of the BDPT reference; a single render reports its RMSE against it, writes its error
    /// image error.png (at --error-scale) and the reference as reference.png (an MLT render
    /// also where the error comes from, per chain and path class).
    #[arg(long = "mitsuba-reference", value_name = "DIR")]
    pub reference: Option<PathBuf>,
    /// Error images (against a reference): full red or blue at an error of this fraction of
    /// the reference's mean luminance.
    #[arg(long, value_name = "FRACTION", default_value_t = ErrorScale::DEFAULT,
          value_parser = parse_positive)]
    pub error_scale: f64,
    /// MLT: the mutations' selection weights and sizes.
    #[command(flatten, next_help_heading = "MLT mutations")]
    pub mix: MutationMix,
    /// MLT: expected-values recording (true), or plain recording (the current path only).
    #[arg(long = "plain-recording", action = clap::ArgAction::SetFalse)]
    #[arg(
        help_heading = "MLT mutations",
        help = "Plain recording (the current path only) instead of expected values"
    )]
    pub expected_values: bool,
    /// The probability of a large step (all numbers drawn afresh).
    #[arg(long, default_value_t = PssConfig::new(0, 0).p_large, value_parser = parse_probability,
          help_heading = "PSSMLT and MMLT")]
    pub p_large: f64,
    /// Multiple importance sampling of the large steps (Kelemen et al.): each large step
    /// also counts as a BDPT sample, weighted against the chain's samples.
    #[arg(long, default_value_t = PssConfig::new(0, 0).large_step_mis,
          action = clap::ArgAction::Set, value_name = "BOOL", help_heading = "PSSMLT and MMLT")]
    pub large_step_mis: bool,
    /// The chains' start points counted as BDPT samples of the same MIS too (they are
    /// uniform points, evaluated already).
    #[arg(long, default_value_t = PssConfig::new(0, 0).bootstrap_mis,
          action = clap::ArgAction::Set, value_name = "BOOL", help_heading = "PSSMLT and MMLT")]
    pub bootstrap_mis: bool,
    /// The smallest offset of a small step [default: 0.0009765625 (1/1024)].
    #[arg(long, value_name = "SMALL_STEP_MIN", value_parser = parse_offset,
          help_heading = "PSSMLT and MMLT")]
    pub small_step_min: Option<f64>,
    /// The largest offset of a small step, at most 0.5 [default: PSSMLT 0.0625 (1/16),
    /// MMLT 0.015625 (1/64)].
    #[arg(long, value_name = "SMALL_STEP_MAX", value_parser = parse_offset,
          help_heading = "PSSMLT and MMLT")]
    pub small_step_max: Option<f64>,
    /// `--compare` and its settings.
    #[command(flatten, next_help_heading = "Comparison (--compare)")]
    pub compare: CompareConfig,
}

impl crate::app::cli::ChapterFlags for LightTransportConfig {
    type Config = LightTransportConfig;
    /// The flags' settings with `--seed`; refuses a small-step range that is not one.
    fn config(
        self,
        common: &crate::app::cli::CommonArgs,
    ) -> Result<LightTransportConfig, FlagsError> {
        // The integrator's small step, and with --compare both primary-sample integrators'
        let compared: &[Integrator] = if self.compare.run {
            &[Integrator::Pssmlt, Integrator::Mmlt]
        } else {
            &[]
        };
        for &i in std::iter::once(&self.integrator).chain(compared) {
            let s = self.small_step_of(i);
            SmallStep::new(s.s1, s.s2).map_err(|e| FlagsError {
                flags: format!("--small-step-min/--small-step-max ({})", i.name()),
                why: e.to_string(),
            })?;
        }
        Ok(LightTransportConfig {
            seed: common.seed,
            ..self
        })
    }
}

/// An image side in pixels (a flag's value): 1 to 16,384.
fn size(s: &str) -> Result<u32, String> {
    parse_size(s).map(|n| n as u32)
}

/// A number of chains (a flag's value): 1 to 1,000,000.
fn chains(s: &str) -> Result<usize, String> {
    match parse_count(s)? {
        n if n <= 1_000_000 => Ok(n as usize),
        n => Err(format!("{n} chains is more than 1000000")),
    }
}

/// Bootstrap samples (a flag's value): at least two, so that b has a standard error.
fn bootstrap(s: &str) -> Result<usize, String> {
    match parse_count(s)? {
        n if n >= 2 => Ok(n as usize),
        n => Err(format!(
            "{n} bootstrap sample cannot estimate b and its standard error (need at least 2)"
        )),
    }
}

impl LightTransportConfig {
    /// The defaults (those of the flags): the embedded Cornell box at its own resolution,
    /// unbounded paths, MLT with 256 mutations per pixel in each integrator's default
    /// number of chains and bootstrap (64 spp for the other integrators).
    pub fn new(seed: u64) -> LightTransportConfig {
        LightTransportConfig {
            seed,
            ..crate::app::cli::defaults()
        }
    }

    /// The number of chains of the integrator.
    pub fn chains(&self) -> usize {
        self.chains_of(self.integrator)
    }

    /// The number of chains of `integrator`'s runs.
    pub fn chains_of(&self, integrator: Integrator) -> usize {
        self.chains.unwrap_or_else(|| integrator.default_chains())
    }

    /// The bootstrap of a run of `mutations` mutations.
    pub fn bootstrap_of(&self, mutations: u64) -> usize {
        self.bootstrap
            .unwrap_or_else(|| default_bootstrap(mutations))
    }

    /// The small step of `integrator`'s runs: the flags' sizes where given, else its
    /// default's.
    pub fn small_step_of(&self, integrator: Integrator) -> SmallStep {
        let d = default_small_step(integrator);
        SmallStep {
            s1: self.small_step_min.unwrap_or(d.s1),
            s2: self.small_step_max.unwrap_or(d.s2),
        }
    }

    /// The small step of the integrator.
    pub fn small_step(&self) -> SmallStep {
        self.small_step_of(self.integrator)
    }

    /// The samples per pixel of MLT's separate direct lighting, if any, on `scene`.
    pub fn direct_spp(&self, scene: &Scene) -> Option<usize> {
        self.direct_spp_of(self.integrator, self.mutations_per_pixel, scene)
    }

    /// The samples per pixel that `integrator` at `mutations_per_pixel` renders on the side
    /// by the path tracer on `scene`, if any.
    pub fn direct_spp_of(
        &self,
        integrator: Integrator,
        mutations_per_pixel: f64,
        scene: &Scene,
    ) -> Option<usize> {
        match self.direct_spp {
            Some(0) => None,
            Some(n) => Some(n),
            None => Some(default_direct_spp(
                integrator,
                mutations_per_pixel,
                self.chain_paths_of(integrator, scene),
            )),
        }
    }

    /// The paths `integrator`'s chains render on `scene`: every path but for PSSMLT; for
    /// PSSMLT the flag's, else every path without the path tracer on the side, else the
    /// default.
    pub fn chain_paths_of(&self, integrator: Integrator, scene: &Scene) -> ChainPaths {
        if integrator != Integrator::Pssmlt {
            return ChainPaths::All;
        }
        match (self.chain_paths, self.direct_spp) {
            (Some(paths), _) => paths,
            (None, Some(0)) => ChainPaths::All,
            (None, _) => default_chain_paths(integrator, scene),
        }
    }

    /// The number of bootstrap samples for `scene`.
    pub fn bootstrap(&self, scene: &Scene) -> usize {
        self.bootstrap_of(self.mutations(scene))
    }

    /// The total number of MLT mutations for `scene`.
    pub fn mutations(&self, scene: &Scene) -> u64 {
        let pixels = scene.camera.width() as f64 * scene.camera.height() as f64;
        (self.mutations_per_pixel * pixels).round() as u64
    }
}

/// What the chapter prints and writes.
pub struct LightTransportOutcome {
    /// The text report.
    pub report: String,
    /// The content of `summary.json`.
    pub summary: Value,
    /// The render.
    pub render: Render,
}

/// The largest image side chapter 5 renders (the `--width`/`--height` limit).
pub const MAX_SIDE: u32 = 16_384;

/// Loads the configured scene with the resolution overrides applied; errors if it cannot be
/// loaded or its image is larger than [`MAX_SIDE`] on a side.
pub fn load_scene(cfg: &LightTransportConfig) -> Result<Scene, Error> {
    let apply = |d: &mut SceneDescription| {
        if let Some(w) = cfg.width {
            d.resolution[0] = w;
        }
        if let Some(h) = cfg.height {
            d.resolution[1] = h;
        }
    };
    let scene = match &cfg.scene {
        None => {
            let mut d = Scene::cornell_box_description();
            apply(&mut d);
            Scene::cornell_box(d.resolution)?
        }
        Some(path) => {
            let file = if path.is_dir() {
                path.join("scene.json")
            } else {
                path.clone()
            };
            let mut d = SceneDescription::from_file(&file)?;
            apply(&mut d);
            let dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
            Scene::from_description(&d, &dir, &shown_path(&file))?
        }
    };
    let (w, h) = (scene.camera.width(), scene.camera.height());
    if w > MAX_SIDE || h > MAX_SIDE {
        return Err(format!(
            "{}: resolution {w} x {h} is larger than {MAX_SIDE} pixels on a side",
            scene.name
        )
        .into());
    }
    Ok(scene)
}

/// `path` as a reader of the outputs should see it: relative to the current folder when it
/// lies inside it (a scene given as an absolute path in the repository is named from the
/// repository), as given otherwise.
pub fn shown_path(path: &Path) -> String {
    let inside = std::env::current_dir()
        .ok()
        .and_then(|cwd| path.strip_prefix(cwd).ok().map(Path::to_path_buf));
    match inside {
        Some(rel) if path.is_absolute() => rel.display().to_string(),
        _ => path.display().to_string(),
    }
}

/// The MLT settings `cfg` gives for `scene`.
fn mlt_config(cfg: &LightTransportConfig, scene: &Scene) -> MltConfig {
    MltConfig {
        chains: cfg.chains(),
        bootstrap: cfg.bootstrap(scene),
        max_depth: cfg.max_depth,
        mix: cfg.mix,
        recording: if cfg.expected_values {
            Recording::ExpectedValues
        } else {
            Recording::Plain
        },
        direct_spp: cfg.direct_spp(scene),
        ..MltConfig::new(cfg.mutations(scene), cfg.seed)
    }
}

/// The memory a render of `scene` as `cfg` says takes at its peak, in bytes.
pub fn memory_needed(cfg: &LightTransportConfig, scene: &Scene) -> u64 {
    let (w, h) = (
        scene.camera.width() as usize,
        scene.camera.height() as usize,
    );
    match cfg.integrator {
        Integrator::Path => image_render::memory(w, h, false),
        Integrator::Bdpt => image_render::memory(w, h, true),
        // Primary-sample MLT has the same films and bootstrap as MLT
        Integrator::Mlt | Integrator::Pssmlt | Integrator::Mmlt => {
            driver::memory(w, h, &mlt_config(cfg, scene))
        }
    }
}

/// Checks, before any work, that `cfg` can render `scene`: an MLT budget of at least one
/// mutation, and the memory the render needs.
pub fn check(cfg: &LightTransportConfig, scene: &Scene) -> Result<(), Error> {
    let (w, h) = (scene.camera.width(), scene.camera.height());
    let chains = matches!(
        cfg.integrator,
        Integrator::Mlt | Integrator::Pssmlt | Integrator::Mmlt
    );
    if chains && cfg.mutations(scene) == 0 {
        return Err(format!(
            "--mutations-per-pixel {} gives no mutation at all on {w} x {h} pixels",
            cfg.mutations_per_pixel
        )
        .into());
    }
    let what = format!("a {w} x {h} {} render", cfg.integrator.name());
    memory::check(memory_needed(cfg, scene), &what)?;
    Ok(())
}

/// Units of progress `run` reports for `scene` (samples, or mutations for MLT).
pub fn work(scene: &Scene, cfg: &LightTransportConfig) -> u64 {
    match cfg.integrator {
        Integrator::Mlt | Integrator::Pssmlt | Integrator::Mmlt => cfg.mutations(scene),
        _ => scene.camera.width() as u64 * scene.camera.height() as u64 * cfg.spp as u64,
    }
}

// ANCHOR: run
/// Renders `scene` as `cfg` says and writes `image.png`, `image.exr` and then
/// `summary.json` to `out`. If `cancel` is set during the render, the image it has so far
/// is written (each pixel the mean of the samples it got, `spp_done` whole passes at
/// least) and the summary says `interrupted`; stopped before the first sample, nothing is
/// written and the result is an error.
pub fn run(
    cfg: &LightTransportConfig,
    scene: &Scene,
    out: &Path,
    progress: Progress,
    cancel: &AtomicBool,
) -> Result<LightTransportOutcome, Error> {
    let start = Instant::now();
    let mut mlt_summary = None;
    let mut diagnosis: Option<AgainstReference> = None;
    let render = match cfg.integrator {
        Integrator::Path => {
            let tracer = PathTracer::new(scene, cfg.max_depth, cfg.seed);
            render(&tracer, cfg.spp, progress, cancel)
        }
        Integrator::Bdpt => {
            let bdpt = Bdpt::new(scene, cfg.max_depth, cfg.seed);
            render(&bdpt, cfg.spp, progress, cancel)
        }
        Integrator::Mlt => {
            let mlt = mlt_config(cfg, scene);
            let reference = match &cfg.reference {
                Some(dir) => {
                    let r = super::ch05_compare::read_independent_reference(dir, scene)?.0;
                    let mask = super::ch05_compare::reference_mask(&r);
                    Some((r, mask))
                }
                None => None,
            };
            let probe = reference.as_ref().map(|(r, mask)| ErrorProbe {
                reference: r.pixels().to_vec(),
                mask: mask.clone(),
            });
            let r = render_mlt_with(scene, &mlt, probe.as_ref(), progress, cancel)
                .map_err(|e| e.to_string())?;
            if let (Some((reference, mask)), Some(d)) = (&reference, &r.diagnosis) {
                let scale = ErrorScale::of(reference, Some(mask), cfg.error_scale);
                error_image(&r.film, reference, Some(mask), &scale)?
                    .write_png(&out.join("error.png"), 0.0)?;
                reference.write_png(&out.join("reference.png"), 1.0)?;
                let e = crate::film::rmse(&r.film, reference, Some(mask))?;
                diagnosis = Some(AgainstReference {
                    rmse: e,
                    error_image: scale,
                    diagnosis: DiagnosisSummary::new(d, cfg.mutations_per_pixel),
                });
            }
            let (acceptance_rate, per_mutation) = mutation_stats(&r.stats);
            mlt_summary = Some(ChainSummary::Mlt(MltSummary {
                mutations: r.mutations,
                mutations_per_pixel: cfg.mutations_per_pixel,
                chains: r.chains,
                chains_requested: cfg.chains(),
                bootstrap: cfg.bootstrap(scene),
                bootstrap_light_samples: r.bootstrap_light_samples,
                bootstrap_effective_samples: r.bootstrap_effective_samples,
                b: r.b,
                b_std_error: r.b_std_error,
                acceptance_rate,
                per_mutation,
                stuck_chains: r.stuck_chains,
                immobile_chains: r.immobile_chains,
                unstarted_chains: r.unstarted_chains,
                no_light: r.no_light,
                diagnostics: diagnostics(&r.diagnostics, "lands in the top half"),
                separate_direct: cfg.direct_spp(scene),
                expected_values: cfg.expected_values,
            }));
            Render {
                film: r.film,
                rays: r.rays,
                samples: r.mutations,
                spp_done: 0,
                complete: r.complete,
            }
        }
        Integrator::Pssmlt | Integrator::Mmlt => {
            let pss = PssConfig {
                chains: cfg.chains(),
                bootstrap: cfg.bootstrap(scene),
                max_depth: cfg.max_depth,
                p_large: cfg.p_large,
                large_step_mis: cfg.large_step_mis,
                bootstrap_mis: cfg.bootstrap_mis,
                small: cfg.small_step(),
                recording: if cfg.expected_values {
                    Recording::ExpectedValues
                } else {
                    Recording::Plain
                },
                direct_spp: cfg.direct_spp(scene),
                chain_paths: cfg.chain_paths_of(cfg.integrator, scene),
                ..PssConfig::new(cfg.mutations(scene), cfg.seed)
            };
            let render = if cfg.integrator == Integrator::Pssmlt {
                render_pssmlt
            } else {
                render_mmlt
            };
            let r = render(scene, &pss, progress, cancel).map_err(|e| e.to_string())?;
            mlt_summary = Some(ChainSummary::Pss(pss_summary(&r, cfg, &pss)));
            Render {
                film: r.film,
                rays: r.rays,
                samples: r.mutations,
                spp_done: 0,
                complete: r.complete,
            }
        }
    };
    let seconds = start.elapsed().as_secs_f64();
    if !render.complete && render.samples == 0 {
        return Err("interrupted before the first sample: nothing written".into());
    }
    // Both images made before either is written: a value no image can hold is an error
    // that leaves the folder as it was
    let fail = |e: crate::film::FilmError| format!("cannot write the image: {e}");
    let png = render.film.encode_png(1.0).map_err(fail)?;
    let exr = render.film.encode_exr().map_err(fail)?;
    output::write_atomic(&out.join("image.png"), &png)?;
    output::write_atomic(&out.join("image.exr"), &exr)?;
    let rays_per_second = render.rays as f64 / seconds.max(1e-9);
    let mean = render.film.mean();
    let mut report = String::new();
    let mut against_mitsuba = None;
    let mut error_scale = None;
    if let Some(dir) = &cfg.reference {
        let (reference, _, _) = read_independent_reference(dir, scene)?;
        let mask = reference_mask(&reference);
        let e = rmse(&render.film, &reference, Some(&mask))?;
        // The render's error beside it, as the MLT diagnosis above writes its own
        if diagnosis.is_none() {
            let scale = ErrorScale::of(&reference, Some(&mask), cfg.error_scale);
            error_image(&render.film, &reference, Some(&mask), &scale)?
                .write_png(&out.join("error.png"), 0.0)?;
            reference.write_png(&out.join("reference.png"), 1.0)?;
            error_scale = Some(scale);
        }
        against_mitsuba = Some(e);
        report.push_str(&format!("RMSE against the independent reference: {e:.5}\n"));
    }
    let samples = mlt_summary.is_none();
    let typed = RenderSummary {
        chapter: "ch05_mlt",
        scene: scene.name.clone(),
        integrator: cfg.integrator.name(),
        seed: cfg.seed,
        width: scene.camera.width(),
        height: scene.camera.height(),
        spp: samples.then_some(cfg.spp),
        max_depth: cfg.max_depth,
        samples: samples.then_some(render.samples),
        spp_done: samples.then_some(render.spp_done),
        interrupted: !render.complete,
        rays: render.rays,
        seconds,
        rays_per_second,
        mean_radiance: mean,
        warnings: scene.warnings.iter().map(|w| w.to_string()).collect(),
        reference: against_mitsuba.map(|_| "independent (Mitsuba 3)"),
        rmse: against_mitsuba,
        error_image: error_scale,
        chains: mlt_summary,
        mutations_per_second: (!samples).then(|| render.samples as f64 / seconds.max(1e-9)),
        against_reference: diagnosis,
    };
    let summary = output::to_json(&typed)?;
    let effort = match &typed.chains {
        Some(chains) => {
            let (b, b_std_error) = chains.b();
            format!(
                "{} mutations, b = {:.5} ± {:.5}",
                render.samples,
                finite_or_zero(b),
                finite_or_zero(b_std_error)
            )
        }
        None => format!("{} spp", cfg.spp),
    };
    output::write_json(&out.join("summary.json"), &summary)?;
    report.push_str(&format!(
        "{}: {} x {} at {} ({}), {:.2} s, {:.3} Mrays/s, mean radiance [{:.4}, {:.4}, {:.4}]\n",
        scene.name,
        scene.camera.width(),
        scene.camera.height(),
        effort,
        cfg.integrator.name(),
        seconds,
        rays_per_second * 1e-6,
        mean[0],
        mean[1],
        mean[2],
    ));
    if let Some(chains) = &typed.chains {
        report.push_str(&chains.report());
    }
    if let Some(d) = &typed.against_reference {
        report.push_str(&d.diagnosis.report());
    }
    if !render.complete {
        report.push_str(&format!(
            "interrupted: wrote the image of the {} samples taken\n",
            render.samples
        ));
    }
    report.push_str(&format!("wrote {}\n", out.join("image.png").display()));
    Ok(LightTransportOutcome {
        report,
        summary,
        render,
    })
}
// ANCHOR_END: run

#[cfg(test)]
mod shown_path_tests {
    use super::shown_path;
    use std::path::Path;

    #[test]
    fn a_path_inside_the_current_folder_is_shown_relative_to_it() {
        let cwd = std::env::current_dir().unwrap();
        let inside = cwd.join("scenes/door-ajar/scene.json");
        assert_eq!(shown_path(&inside), "scenes/door-ajar/scene.json");
        assert_eq!(shown_path(Path::new("scenes/x")), "scenes/x");
        let outside = Path::new("/elsewhere/scene.json");
        assert_eq!(shown_path(outside), "/elsewhere/scene.json");
    }
}
