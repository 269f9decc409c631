//! Time to equal error: the path tracer against Mitsuba 3 on chapter 5's two Cornell boxes
//! (the embedded one, 36 triangles, and `scenes/cornell-glass`, 1,304), 128 × 128, all
//! threads, measured in one run.
//!
//! 1. *Reference.* The independent Mitsuba 3 reference that `tools/mitsuba_reference.py`
//!    renders (16,384 spp in passes) from `~/.cache/metropolis/mitsuba/<scene>-128x128/`
//!    (or from the folder `MITSUBA_REFERENCES` names), with its own noise estimated from
//!    its two halves of passes. Without it, our own: path traced at `REF_SPP` (default
//!    8192) in two halves with seeds no timed render uses, cached under
//!    `target/bench-cache/`.
//! 2. *Mask.* The `--compare` mask (`ch05_compare::reference_mask`): pixels where the
//!    reference is as bright as a light, dilated by two pixels, and a two-pixel border are
//!    left out of every RMSE.
//! 3. *Ours* at 256 and 1024 spp with each of [`SEEDS`]: wall-clock and CPU seconds (the
//!    whole process's, from `/proc/self/stat`: less disturbed than wall-clock time when
//!    other work shares the cores), rays per second, RMSE (the root of the mean squared
//!    error over the seeds) and per-channel means.
//! 4. *Mitsuba 3*, only if `MITSUBA_PYTHON` names a Python with Mitsuba 3 installed (CI
//!    never does this): `tools/mitsuba_cornell.py` renders the same scene at 1024 spp with
//!    the seeds [`MITSUBA_SEEDS`] (not the reference's) with `llvm_ad_rgb` (its vectorised
//!    JIT variant; needs `DRJIT_LIBLLVM_PATH` or an LLVM it finds) and with `scalar_rgb`,
//!    timed the same way. Our 1024-spp renders are then timed again, so our time brackets
//!    Mitsuba's; the range is printed.
//! 5. *Equal error.* The time our path tracer needs to reach Mitsuba's 1024-spp RMSE, from
//!    the Monte Carlo law: at `n` spp the squared error is the reference's own squared
//!    noise plus `c / n`, so the time to a squared error `m` is our 1024-spp time times
//!    `(ours - ref²) / (m - ref²)`, set against Mitsuba's time (wall-clock and CPU).
//!
//! Where a path sample's time goes: callgrind, `ch05_mlt --integrator path` at 64 × 64
//! with 16 spp on one thread, millions of instructions of the whole process, each
//! instruction charged to the source it came from (inlined code included: a line of the
//! triangle test, the light sampler, the random numbers and the stratified sampler, the
//! BSDF, or the film to that part; any other line to the function it runs in, so the BVH's
//! queries to "BVH traversal"), before the four-wide BVH (049e9aa) and now (with the
//! stratified first numbers of 5c32077, measured on 219e5ee):
//!
//! | part                     | box before | box now | glass before | glass now |
//! | ------------------------ | ---------: | ------: | -----------: | --------: |
//! | BVH traversal, all rays  |      487.3 |   293.1 |        767.3 |     373.3 |
//! | triangle tests           |       94.4 |    48.7 |         72.6 |      41.9 |
//! | path tracer's arithmetic |       79.3 |    77.5 |         82.9 |      80.4 |
//! | shading, BSDF sampling   |       53.4 |    39.7 |         55.0 |      41.3 |
//! | light sampling, RNG      |       46.8 |    46.3 |         47.3 |      46.7 |
//! | film, render loop        |        2.0 |     1.9 |          2.0 |       1.9 |
//! | load, output, threads    |        6.7 |    11.0 |         18.6 |      20.9 |
//! | total                    |      770.0 |   518.2 |       1045.7 |     606.4 |
//!
//! On the box that is 1,055 instructions per query (324,132 closest-hit and shadow rays
//! together), and the stratified sampler's scrambles about 140 per sample (the light
//! sampling and RNG row, 36.9 before it).
//!
//! Run it as
//!
//! ```text
//! cargo bench --bench render
//! MITSUBA_PYTHON=python3 DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM-19.so \
//!     cargo bench --bench render
//! ```
//!
//! `RENDER_SCENES=cornell-box` (a comma-separated list of `cornell-box`, `cornell-glass`)
//! measures only those scenes. With `RENDER_SUMMARY` naming a file, the figures printed
//! are also written there as JSON (the date, the load average before and after, each
//! series and each equal-error comparison), for the book's speed appendix to quote.

mod common;

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use metropolis::app::experiments::ch05_compare::{read_independent_reference, reference_mask};
use metropolis::film::{self, Film};
use metropolis::render::integrators::image_render::render;
use metropolis::render::integrators::path_tracer::PathTracer;
use metropolis::render::scene::Scene;

use common::{load_average, today, write_summary};

/// Image side.
const SIDE: usize = 128;
/// Seeds of our timed renders.
const SEEDS: [u64; 3] = [1, 2, 3];
/// Seeds of Mitsuba's timed renders (its reference used 0..15).
const MITSUBA_SEEDS: [u64; 3] = [1001, 1002, 1003];
/// Our budgets; the last is Mitsuba's.
const BUDGETS: [usize; 2] = [256, 1024];
/// Mitsuba's variants, the vectorised one first.
const VARIANTS: [&str; 2] = ["llvm_ad_rgb", "scalar_rgb"];
/// Seeds of our own reference's halves (used only without the independent one).
const REF_SEEDS: [u64; 2] = [0x5EED_0001, 0x5EED_0002];

/// Seconds of wall-clock and of CPU time (all threads of this process).
#[derive(Clone, Copy, Debug, Default)]
struct Time {
    wall: f64,
    cpu: f64,
}

/// The CPU time of this process so far (user and system, all threads), in seconds.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // The fields after the command name (in parentheses): utime and stime are the 12th
    // and 13th, in clock ticks of 1/100 s.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let ticks: Vec<f64> = rest
        .split_whitespace()
        .skip(11)
        .take(2)
        .filter_map(|t| t.parse().ok())
        .collect();
    ticks.iter().sum::<f64>() / 100.0
}

/// One timed render of `spp` samples per pixel with `seed`: the film, its time and rays.
fn timed_render(scene: &Scene, spp: usize, seed: u64) -> (Film, Time, u64) {
    let (wall, cpu) = (Instant::now(), cpu_seconds());
    let tracer = PathTracer::new(scene, None, seed);
    let r = render(&tracer, spp, &|_| {}, &AtomicBool::new(false));
    let time = Time {
        wall: wall.elapsed().as_secs_f64(),
        cpu: cpu_seconds() - cpu,
    };
    assert!(r.complete, "nothing cancels this render");
    (r.film, time, r.rays)
}

/// A scene with what its figures are measured against.
struct Case {
    name: &'static str,
    /// Its name for tools/mitsuba_cornell.py and for the reference folder.
    arg: &'static str,
    folder: &'static str,
    scene: Scene,
    reference: Film,
    /// The reference's own RMSE.
    ref_noise: f64,
    mask: Vec<bool>,
}

/// The figures of one series of renders (one renderer, one budget, several seeds).
#[derive(Clone, Debug)]
struct Series {
    label: String,
    spp: usize,
    /// Per seed.
    times: Vec<Time>,
    rays: u64,
    /// The mean squared error over the seeds, and the mean image's channel means.
    mse: f64,
    means: [f64; 3],
}

impl Series {
    fn new(label: &str, spp: usize, renders: Vec<(Film, Time, u64)>, case: &Case) -> Series {
        let n = renders.len() as f64;
        let mut mse = 0.0;
        let mut means = [0.0; 3];
        for (film, _, _) in &renders {
            let e = film::rmse(film, &case.reference, Some(&case.mask)).expect("same size");
            mse += e * e / n;
            let m = film.mean();
            for c in 0..3 {
                means[c] += m[c] / n;
            }
        }
        Series {
            label: label.into(),
            spp,
            times: renders.iter().map(|r| r.1).collect(),
            rays: renders.iter().map(|r| r.2).sum(),
            mse,
            means,
        }
    }

    fn mean_time(&self) -> Time {
        let n = self.times.len() as f64;
        Time {
            wall: self.times.iter().map(|t| t.wall).sum::<f64>() / n,
            cpu: self.times.iter().map(|t| t.cpu).sum::<f64>() / n,
        }
    }

    /// A name without spaces for selecting the series in JSON: `ours`, `ours_again`, or
    /// Mitsuba's variant.
    fn key(&self) -> String {
        let label = self.label.strip_prefix("Mitsuba ").unwrap_or(&self.label);
        label.replace(", ", "_")
    }

    /// The figures as JSON: mean seconds, per-seed wall-clock range, rays, RMSE, means.
    fn json(&self) -> serde_json::Value {
        let t = self.mean_time();
        let walls = self.times.iter().map(|t| t.wall);
        let rays_per_s = if self.rays > 0 {
            serde_json::json!(self.rays as f64 / (t.wall * self.times.len() as f64))
        } else {
            serde_json::Value::Null
        };
        serde_json::json!({
            "renderer": self.key(),
            "spp": self.spp,
            "seconds": t.wall,
            "seconds_min": walls.clone().fold(f64::INFINITY, f64::min),
            "seconds_max": walls.fold(0.0, f64::max),
            "cpu_seconds": t.cpu,
            "rays_per_second": rays_per_s,
            "rmse": self.mse.sqrt(),
            "means": self.means,
        })
    }

    fn print(&self) {
        let t = self.mean_time();
        let (lo, hi) = self
            .times
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(l, h), t| {
                (l.min(t.wall), h.max(t.wall))
            });
        let rays = if self.rays > 0 {
            format!(
                "{:.2}",
                self.rays as f64 / (t.wall * self.times.len() as f64) / 1e6
            )
        } else {
            "-".into()
        };
        println!(
            "{:<22} {:>5} {:>8.3} {:>15} {:>8.3} {:>9} {:>9.5}  [{:.5}, {:.5}, {:.5}]",
            self.label,
            self.spp,
            t.wall,
            format!("{lo:.2}-{hi:.2}"),
            t.cpu,
            rays,
            self.mse.sqrt(),
            self.means[0],
            self.means[1],
            self.means[2],
        );
    }
}

/// Where our own reference half of `spp` samples with `seed` is cached.
fn cache_path(folder: &str, spp: usize, seed: u64) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("target/bench-cache")
        .join(format!("{folder}-spp{spp}-seed{seed:x}.exr"))
}

/// Our own reference: two halves, read from the cache or rendered and cached.
fn own_reference(scene: &Scene, folder: &str) -> (Film, Film) {
    let spp = std::env::var("REF_SPP")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
        .filter(|&s| s >= 2)
        .unwrap_or(8192);
    let [a, b] = REF_SEEDS.map(|seed| {
        let path = cache_path(folder, spp / 2, seed);
        if let Ok(film) = Film::read_exr(&path, SIDE, SIDE) {
            return film;
        }
        println!(
            "  rendering our reference half: {} spp, seed {seed:#x}",
            spp / 2
        );
        let (film, _, _) = timed_render(scene, spp / 2, seed);
        std::fs::create_dir_all(path.parent().expect("a folder"))
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        film.write_exr(&path)
            .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.message));
        Film::read_exr(&path, SIDE, SIDE).unwrap_or_else(|e| panic!("{}", e.message))
    });
    (a, b)
}

/// The mean of two films.
fn mean_of(a: &Film, b: &Film) -> Film {
    Film::from_fn(SIDE, SIDE, |x, y| {
        let (p, q) = (a.get(x, y).unwrap(), b.get(x, y).unwrap());
        std::array::from_fn(|c| 0.5 * (p[c] + q[c]))
    })
    .expect("valid size")
}

fn load_case(name: &'static str, arg: &'static str, folder: &'static str) -> Case {
    let scene = if arg == "embedded" {
        Scene::cornell_box([SIDE as u32; 2]).expect("the embedded Cornell box")
    } else {
        Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(arg)).expect("a scene")
    };
    let refs = std::env::var_os("MITSUBA_REFERENCES")
        .map(PathBuf::from)
        .or_else(|| {
            std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache/metropolis/mitsuba"))
        })
        .map(|d| d.join(format!("{folder}-{SIDE}x{SIDE}")));
    let independent = refs.as_deref().and_then(|dir| {
        read_independent_reference(dir, &scene)
            .ok()
            .map(|r| (dir.to_path_buf(), r))
    });
    let (reference, halves, source) = match independent {
        Some((dir, (reference, Some(a), Some(b)))) => {
            (reference, (a, b), format!("Mitsuba 3 ({})", dir.display()))
        }
        _ => {
            let (a, b) = own_reference(&scene, folder);
            let source = "ours (no independent reference found; see tools/mitsuba_reference.py)";
            (mean_of(&a, &b), (a, b), source.to_string())
        }
    };
    let mask = reference_mask(&reference);
    // Two independent halves: their RMSE is twice the noise of their mean.
    let ref_noise = film::rmse(&halves.0, &halves.1, Some(&mask)).expect("same size") / 2.0;
    println!(
        "{name}: reference {source}; its noise {ref_noise:.5}; the mask keeps {} of {} pixels",
        mask.iter().filter(|k| **k).count(),
        mask.len()
    );
    Case {
        name,
        arg,
        folder,
        scene,
        reference,
        ref_noise,
        mask,
    }
}

/// Our renders at `spp` with every seed.
fn ours(case: &Case, spp: usize, label: &str) -> Series {
    let renders = SEEDS
        .iter()
        .map(|&seed| timed_render(&case.scene, spp, seed))
        .collect();
    Series::new(label, spp, renders, case)
}

/// Mitsuba's renders of `case` at `spp` with `variant`, or why there are none.
fn mitsuba(python: &str, case: &Case, variant: &str, spp: usize) -> Result<Series, String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = root.join("target/bench-cache/mitsuba").join(case.folder);
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let script = root.join("tools/mitsuba_cornell.py");
    let seeds: Vec<String> = MITSUBA_SEEDS.iter().map(|s| s.to_string()).collect();
    let status = std::process::Command::new(python)
        .arg(&script)
        .arg(case.arg)
        .arg(&dir)
        .arg(variant)
        .arg(spp.to_string())
        .arg(seeds.join(","))
        .current_dir(root)
        .status()
        .map_err(|e| format!("cannot run {python}: {e}"))?;
    if !status.success() {
        return Err(format!(
            "{python} {} exited with {status}",
            script.display()
        ));
    }
    let times_path = dir.join(format!("{variant}-times.json"));
    let times: serde_json::Value = std::fs::read_to_string(&times_path)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .ok_or_else(|| format!("{}: unreadable", times_path.display()))?;
    let mut renders = Vec::new();
    for seed in MITSUBA_SEEDS {
        let name = format!("{variant}-spp{spp}-seed{seed}");
        let film = Film::read_exr(&dir.join(format!("{name}.exr")), SIDE, SIDE)
            .map_err(|e| format!("{name}: {}", e.message))?;
        let t = &times[&name];
        let time = Time {
            wall: t["seconds"].as_f64().ok_or("no seconds")?,
            cpu: t["cpu_seconds"].as_f64().ok_or("no CPU seconds")?,
        };
        renders.push((film, time, 0));
    }
    Ok(Series::new(
        &format!("Mitsuba {variant}"),
        spp,
        renders,
        case,
    ))
}

/// Our time to reach `theirs`' squared error, scaled from `ours` by the Monte Carlo law,
/// against theirs, printed and returned as JSON (`null` when there is none).
fn equal_error(case: &Case, ours: &[&Series], theirs: &Series) -> serde_json::Value {
    let r2 = case.ref_noise * case.ref_noise;
    let (m_ours, m_theirs) = (
        ours.iter().map(|s| s.mse).sum::<f64>() / ours.len() as f64,
        theirs.mse,
    );
    if m_theirs <= r2 || m_ours <= r2 {
        println!(
            "  {}: error within the reference's own noise; no equal-error time",
            theirs.label
        );
        return serde_json::Value::Null;
    }
    let factor = (m_ours - r2) / (m_theirs - r2);
    let t_theirs = theirs.mean_time();
    let walls: Vec<f64> = ours.iter().map(|s| s.mean_time().wall * factor).collect();
    let cpus: Vec<f64> = ours.iter().map(|s| s.mean_time().cpu * factor).collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let range = |v: &[f64]| {
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(l, h), x| (l.min(*x), h.max(*x)));
        format!("{:.2}-{:.2}", lo / t_theirs.wall, hi / t_theirs.wall)
    };
    let ratio = mean(&walls) / t_theirs.wall;
    println!(
        "  to {}'s {}-spp RMSE {:.5}: ours {:.2} s (x{factor:.3} our {}-spp time) vs {:.2} s: \
         ratio {ratio:.2} (range {}; target 1.0 {}); by CPU time {:.2} s vs {:.2} s: ratio {:.2}",
        theirs.label,
        theirs.spp,
        theirs.mse.sqrt(),
        mean(&walls),
        ours[0].spp,
        t_theirs.wall,
        range(&walls),
        if ratio <= 1.0 { "met" } else { "NOT met" },
        mean(&cpus),
        t_theirs.cpu,
        mean(&cpus) / t_theirs.cpu,
    );
    serde_json::json!({
        "against": theirs.key(),
        "rmse": theirs.mse.sqrt(),
        "factor": factor,
        "ours_seconds": mean(&walls),
        "theirs_seconds": t_theirs.wall,
        "ratio": ratio,
        "ours_cpu_seconds": mean(&cpus),
        "theirs_cpu_seconds": t_theirs.cpu,
        "ratio_cpu": mean(&cpus) / t_theirs.cpu,
    })
}

fn main() {
    println!(
        "path tracer, 128 x 128, {} threads; seconds are means over {} seeds",
        rayon::current_num_threads(),
        SEEDS.len()
    );
    let load_before = load_average();
    let mut summary = Vec::new();
    let python = std::env::var("MITSUBA_PYTHON").ok();
    if python.is_none() {
        println!("MITSUBA_PYTHON is not set: Mitsuba 3 is NOT measured in this run");
    }
    let cases = [
        ("Cornell box", "embedded", "cornell-box"),
        (
            "Cornell box, glass sphere",
            "scenes/cornell-glass",
            "cornell-glass",
        ),
    ];
    // A small render starts the thread pool.
    let _ = timed_render(&Scene::cornell_box([16, 16]).expect("the box"), 4, 0);
    let only = std::env::var("RENDER_SCENES").ok();
    for (name, arg, folder) in cases {
        if only
            .as_deref()
            .is_some_and(|o| !o.split(',').any(|f| f.trim() == folder))
        {
            println!("{name}: not measured in this run (RENDER_SCENES)\n");
            continue;
        }
        let case = load_case(name, arg, folder);
        println!(
            "{:<22} {:>5} {:>8} {:>15} {:>8} {:>9} {:>9}  means (R, G, B; reference [{:.5}, {:.5}, {:.5}])",
            "renderer",
            "spp",
            "seconds",
            "range",
            "CPU s",
            "M rays/s",
            "RMSE",
            case.reference.mean()[0],
            case.reference.mean()[1],
            case.reference.mean()[2],
        );
        let mut series: Vec<Series> = BUDGETS
            .iter()
            .map(|&spp| ours(&case, spp, "ours"))
            .collect();
        for s in &series {
            s.print();
        }
        let spp = BUDGETS[BUDGETS.len() - 1];
        let mut theirs = Vec::new();
        if let Some(python) = &python {
            for variant in VARIANTS {
                match mitsuba(python, &case, variant, spp) {
                    Ok(s) => {
                        s.print();
                        theirs.push(s);
                    }
                    Err(e) => println!("Mitsuba {variant}: NOT measured ({e})"),
                }
            }
            let again = ours(&case, spp, "ours, again");
            again.print();
            series.push(again);
        }
        let ours_last: Vec<&Series> = series.iter().filter(|s| s.spp == spp).collect();
        println!("{}:", case.name);
        let equal: Vec<serde_json::Value> = theirs
            .iter()
            .map(|t| equal_error(&case, &ours_last, t))
            .collect();
        println!();
        summary.push(serde_json::json!({
            "scene": case.folder,
            "reference_noise": case.ref_noise,
            "series": series.iter().chain(&theirs).map(Series::json).collect::<Vec<_>>(),
            "equal_error": equal,
        }));
    }
    if let Some(path) = std::env::var_os("RENDER_SUMMARY") {
        let json = serde_json::json!({
            "date": today(),
            "threads": rayon::current_num_threads(),
            "side": SIDE,
            "seeds": SEEDS.len(),
            "load_average_before": load_before,
            "load_average_after": load_average(),
            "scenes": summary,
        });
        write_summary(Path::new(&path), &json);
    }
}
