//! Rays per second of the path tracer on the Cornell box at 128 × 128, and the time it
//! takes to reach a given error against a converged reference.
//!
//! 1. *Reference.* The embedded Cornell box path traced at high spp, in two halves with
//!    two seeds that no timed render uses (a render with fewer samples is a prefix of one
//!    with more for the same seed, so a reference with the timed renders' seed would share
//!    their noise). The reference is the mean of the halves. Each half is cached as an EXR
//!    under `target/bench-cache/`, named by its spp and seed, so later runs reuse it. The
//!    reference's own noise adds to every RMSE measured against it: the two halves are
//!    independent, so their RMSE is √2 times the noise of one half and twice the noise of
//!    their mean, which is reported.
//! 2. *Emitter mask.* Pixels whose centre camera ray hits an emitting triangle first are
//!    left out of the RMSE (as in the Mitsuba figure): their value is the light's
//!    `Ke`, far above the rest, and says nothing about light transport. Pixels the light's
//!    border crosses stay in and, being partly covered by a very bright emitter, carry
//!    much of the error; a stricter mask that also drops them (any of a 3 × 3 grid of
//!    points over the pixel sees an emitter) gives a second RMSE column for comparison.
//! 3. *Timed renders* at 4 … 128 spp with the default settings (unbounded paths with
//!    Russian roulette, next-event estimation with MIS, all threads), each with four
//!    seeds: mean seconds, rays per second, and the RMSE against the reference with the
//!    mask (the root of the mean squared error over the seeds) ([`film::rmse`]: the root of the
//!    mean over kept pixels and the three channels of the squared difference). The time at
//!    which the RMSE first reaches [`TARGET_RMSE`] is interpolated in log–log between the
//!    bracketing budgets and compared with the Mitsuba 3 time.
//!
//! 4. *A Gaussian column* (RMSE-gauss): both images blurred by a σ = 0.5 px Gaussian
//!    before the RMSE, an estimate of how much a renderer whose default reconstruction
//!    filter is such a Gaussian (Mitsuba 3's) would report lower errors for the same noise.
//!
//! 5. *Mitsuba 3 in the same run*, only if `MITSUBA_PYTHON` names a Python with Mitsuba 3
//!    installed (`pip install mitsuba`; CI never does this): `tools/mitsuba_cornell.py`
//!    renders the same Cornell box (`mitsuba.cornell_box()`) at the same budgets and seeds
//!    with a box filter and unbounded depth, timed; its RMSEs against *our* reference and
//!    mask, and the time our path tracer takes to reach the RMSE Mitsuba reaches at 64
//!    spp, set against Mitsuba's 64-spp time. It also renders Mitsuba's shipped setting
//!    (Gaussian filter, max_depth 8) at 64 spp against Mitsuba's own 1024-spp reference of
//!    that setting, the kind of figure the issue quotes.
//!
//! `REF_SPP=4096` (or any even number) in the environment forces the reference's spp;
//! otherwise a cached 8192 (then 4096) reference is reused, else 8192 is rendered if a
//! pilot render predicts it finishes within three minutes, else 4096.
//!
//!     cargo bench --bench render
//!     MITSUBA_PYTHON=python3 cargo bench --bench render   # with Mitsuba 3 beside it

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use metropolis::film::{self, Film};
use metropolis::render::integrators::image_render::render;
use metropolis::render::integrators::path_tracer::PathTracer;
use metropolis::render::scene::Scene;

/// Image side.
const SIDE: u32 = 128;
/// Seeds of the two reference halves (no timed render uses them).
const REF_SEEDS: [u64; 2] = [0x5EED_0001, 0x5EED_0002];
/// Seeds of the timed renders: each budget is rendered once per seed, and the figures are
/// means over them (seconds, and squared errors before the root), since one seed's RMSE
/// swings by a quarter with the luck of a few bright paths.
const SEEDS: [u64; 4] = [1, 2, 3, 4];
/// Sample budgets of the timed renders.
const BUDGETS: [usize; 6] = [4, 8, 16, 32, 64, 128];
/// The RMSE to reach: the figure for Mitsuba 3 at 64 spp.
const TARGET_RMSE: f64 = 0.006;
/// Mitsuba 3 (scalar RGB, 64 spp, 2 cores) time as quoted in issue 5: not measured here.
const MITSUBA_SECONDS: f64 = 1.1;
/// The largest time the reference may take before the smaller one is used.
const REF_BUDGET_SECONDS: f64 = 180.0;

/// A render of `spp` samples per pixel with `seed`: the film, seconds and rays traced.
fn timed_render(scene: &Scene, spp: usize, seed: u64) -> (Film, f64, u64) {
    let start = Instant::now();
    let tracer = PathTracer::new(scene, None, seed);
    let render = render(&tracer, spp, &|_| {}, &AtomicBool::new(false));
    let seconds = start.elapsed().as_secs_f64();
    assert!(render.complete, "nothing cancels this render");
    (render.film, seconds, render.rays)
}

/// Where the reference half of `spp` samples with `seed` is cached.
fn cache_path(spp: usize, seed: u64) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("target")
        .join("bench-cache")
        .join(format!("cornell-{SIDE}x{SIDE}-spp{spp}-seed{seed:x}.exr"))
}

/// One reference half: read from the cache, or rendered (and timed) and cached. The film
/// is always the one read back from the EXR, so a cached run sees the same values.
fn reference_half(scene: &Scene, spp: usize, seed: u64) -> Film {
    let path = cache_path(spp, seed);
    if let Ok(film) = Film::read_exr(&path, SIDE as usize, SIDE as usize) {
        println!("  {spp} spp, seed {seed:#x}: cached ({})", path.display());
        return film;
    }
    let (film, seconds, rays) = timed_render(scene, spp, seed);
    println!(
        "  {spp} spp, seed {seed:#x}: rendered in {seconds:.1} s ({:.2} M rays/s)",
        rays as f64 / seconds / 1e6
    );
    let dir = path.parent().expect("the cache path has a folder");
    std::fs::create_dir_all(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    film.write_exr(&path)
        .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.message));
    Film::read_exr(&path, SIDE as usize, SIDE as usize)
        .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.message))
}

// ANCHOR: emitter_mask
/// The pixels to keep: false where the camera ray through any of `points` (offsets inside
/// the pixel, in pixels) hits an emitting triangle first (whichever side it hits).
fn emitter_mask(scene: &Scene, points: &[(f64, f64)]) -> Vec<bool> {
    let mut keep = Vec::with_capacity((SIDE * SIDE) as usize);
    for py in 0..SIDE {
        for px in 0..SIDE {
            let sees_emitter = points.iter().any(|&(du, dv)| {
                let ray = scene.camera.generate_ray(px as f64 + du, py as f64 + dv);
                scene
                    .intersect(&ray, f64::INFINITY)
                    .is_some_and(|hit| scene.material(scene.triangle(&hit)).is_emitter())
            });
            keep.push(!sees_emitter);
        }
    }
    keep
}
// ANCHOR_END: emitter_mask

/// The reference's spp: from `REF_SPP`, else 8192 if cached or predicted to take at most
/// [`REF_BUDGET_SECONDS`], else 4096. A pilot render supplies the prediction.
fn reference_spp(scene: &Scene) -> usize {
    if let Ok(v) = std::env::var("REF_SPP") {
        match v.parse::<usize>() {
            Ok(spp) if spp >= 2 && spp.is_multiple_of(2) => {
                println!("reference: {spp} spp (from REF_SPP)");
                return spp;
            }
            _ => {
                eprintln!("error: REF_SPP={v}: expected an even whole number of at least 2");
                std::process::exit(2);
            }
        }
    }
    if REF_SEEDS.iter().all(|&s| cache_path(4096, s).is_file()) {
        println!("reference: 8192 spp (cached)");
        return 8192;
    }
    if REF_SEEDS.iter().all(|&s| cache_path(2048, s).is_file()) {
        println!("reference: 4096 spp (cached; delete target/bench-cache to try 8192 again)");
        return 4096;
    }
    let pilot = 16;
    let (_, seconds, _) = timed_render(scene, pilot, 0x9170_7000);
    let predicted = seconds * 8192.0 / pilot as f64;
    if predicted <= REF_BUDGET_SECONDS {
        println!("reference: 8192 spp (predicted {predicted:.0} s from a {pilot}-spp pilot)");
        8192
    } else {
        println!(
            "reference: 4096 spp (8192 would take about {predicted:.0} s > {REF_BUDGET_SECONDS:.0} s)"
        );
        4096
    }
}

/// The film blurred by a Gaussian of standard deviation 0.5 pixel (a 5 × 5 kernel,
/// normalised, edges renormalised): an estimate of how much a renderer whose default
/// reconstruction filter is such a Gaussian (Mitsuba 3's `gaussian`, σ = 0.5 px) lowers the
/// RMSE it reports, since it averages each pixel with its neighbours. Blurring a box-filtered
/// image is not the same as filtering the samples, so this is a scale, not a match.
fn gaussian_blur(film: &Film) -> Film {
    let (w, h) = (film.width() as i64, film.height() as i64);
    let weight = |d: i64| (-(d * d) as f64 / (2.0 * 0.25)).exp();
    Film::from_fn(w as usize, h as usize, |x, y| {
        let (mut sum, mut total) = ([0.0; 3], 0.0);
        for dy in -2..=2i64 {
            for dx in -2..=2i64 {
                let (px, py) = (x as i64 + dx, y as i64 + dy);
                if px < 0 || py < 0 || px >= w || py >= h {
                    continue;
                }
                let k = weight(dx) * weight(dy);
                let p = film.get(px as usize, py as usize).expect("inside");
                for c in 0..3 {
                    sum[c] += k * p[c];
                }
                total += k;
            }
        }
        sum.map(|v| v / total)
    })
    .expect("valid size")
}

/// The time at which `rmse` first reaches `target`, interpolating `ln t` linearly in
/// `ln rmse` between the two bracketing budgets; `None` if it is never reached, and the
/// first time if it is already reached there.
fn time_to(target: f64, points: &[(f64, f64)]) -> Option<(f64, bool)> {
    let first = points.iter().position(|&(_, r)| r <= target)?;
    if first == 0 {
        return Some((points[0].0, false));
    }
    let (t0, r0) = points[first - 1];
    let (t1, r1) = points[first];
    let a = (target.ln() - r0.ln()) / (r1.ln() - r0.ln());
    Some(((t0.ln() + a * (t1.ln() - t0.ln())).exp(), true))
}

fn main() {
    let scene = Scene::cornell_box([SIDE, SIDE]).expect("the embedded Cornell box loads");
    let threads = rayon::current_num_threads();
    println!("Cornell box {SIDE}x{SIDE}, {threads} threads");

    // 1. The reference, in two halves with their own seeds.
    let ref_spp = reference_spp(&scene);
    let halves: Vec<Film> = REF_SEEDS
        .iter()
        .map(|&seed| reference_half(&scene, ref_spp / 2, seed))
        .collect();
    let reference = Film::from_fn(SIDE as usize, SIDE as usize, |x, y| {
        let (a, b) = (halves[0].get(x, y).unwrap(), halves[1].get(x, y).unwrap());
        std::array::from_fn(|c| 0.5 * (a[c] + b[c]))
    })
    .expect("valid size");

    // 2. The emitter mask, and the reference's own noise on the kept pixels.
    let mask = emitter_mask(&scene, &[(0.5, 0.5)]);
    let dropped = mask.iter().filter(|k| !**k).count();
    // A stricter mask for comparison: also drop pixels the light's border crosses (any of
    // a 3 × 3 grid of points over the pixel, corners included, sees an emitter).
    let grid: Vec<(f64, f64)> = (0..9)
        .map(|k| ((k % 3) as f64 * 0.5, (k / 3) as f64 * 0.5))
        .collect();
    let edge_mask = emitter_mask(&scene, &grid);
    let edge_dropped = edge_mask.iter().filter(|k| !**k).count();
    let halves_rmse = film::rmse(&halves[0], &halves[1], Some(&mask)).expect("same size");
    let ref_noise = halves_rmse / 2.0;
    println!(
        "emitter pixels left out: {dropped} of {}",
        (SIDE * SIDE) as usize
    );
    let kept: Vec<f64> = reference
        .pixels()
        .iter()
        .zip(&mask)
        .filter(|(_, k)| **k)
        .map(|(p, _)| (p[0] + p[1] + p[2]) / 3.0)
        .collect();
    println!(
        "stricter mask (also the light's border pixels): {edge_dropped} left out, column RMSE-strict"
    );
    println!(
        "reference mean over kept pixels and channels: {:.4}",
        kept.iter().sum::<f64>() / kept.len() as f64
    );
    println!(
        "reference noise (RMSE of the two {}-spp halves / 2): {ref_noise:.5}",
        ref_spp / 2
    );

    // 3. The timed renders. A small render first starts the thread pool.
    let _ = timed_render(&scene, 1, SEEDS[0]);
    println!();
    let blurred_reference = gaussian_blur(&reference);
    println!(
        "{:>5} {:>9} {:>11} {:>9} {:>13} {:>13} {:>11}",
        "spp", "seconds", "M rays/s", "RMSE", "RMSE-ref.nse", "RMSE-strict", "RMSE-gauss"
    );
    let (mut points, mut corrected, mut strict) = (Vec::new(), Vec::new(), Vec::new());
    let (mut all_rays, mut all_seconds) = (0u64, 0.0);
    for spp in BUDGETS {
        let (mut seconds, mut rays) = (0.0, 0u64);
        let mut mse = [0.0; 3];
        for seed in SEEDS {
            let (film, s, r) = timed_render(&scene, spp, seed);
            seconds += s / SEEDS.len() as f64;
            rays += r;
            let errors = [
                film::rmse(&film, &reference, Some(&mask)),
                film::rmse(&film, &reference, Some(&edge_mask)),
                film::rmse(&gaussian_blur(&film), &blurred_reference, Some(&mask)),
            ];
            for (m, e) in mse.iter_mut().zip(errors) {
                *m += e.expect("same size").powi(2) / SEEDS.len() as f64;
            }
        }
        let [rmse, rmse_strict, rmse_gauss] = mse.map(f64::sqrt);
        // Independent errors add in square: take the reference's part out.
        let own = (rmse * rmse - ref_noise * ref_noise).max(0.0).sqrt();
        println!(
            "{spp:>5} {seconds:>9.3} {:>11.2} {rmse:>9.5} {own:>13.5} {rmse_strict:>13.5} {rmse_gauss:>11.5}",
            rays as f64 / (seconds * SEEDS.len() as f64) / 1e6
        );
        points.push((seconds, rmse));
        corrected.push((seconds, own));
        strict.push((seconds, rmse_strict));
        all_rays += rays;
        all_seconds += seconds * SEEDS.len() as f64;
    }
    println!(
        "overall: {:.2} M rays/s ({} rays in {all_seconds:.2} s)",
        all_rays as f64 / all_seconds / 1e6,
        all_rays
    );

    println!();
    println!(
        "Mitsuba 3 (issue 5's figure, NOT measured here): {MITSUBA_SECONDS} s to RMSE {TARGET_RMSE}"
    );
    for (label, pts) in [
        ("measured RMSE", &points),
        ("RMSE without the reference noise", &corrected),
        ("RMSE with the stricter mask", &strict),
    ] {
        match time_to(TARGET_RMSE, pts) {
            Some((t, interpolated)) => {
                let how = if interpolated {
                    "interpolated"
                } else {
                    "already at the smallest budget"
                };
                let verdict = if t <= MITSUBA_SECONDS {
                    "target met"
                } else {
                    "target NOT met"
                };
                println!(
                    "{label}: reaches {TARGET_RMSE} at {t:.3} s ({how}); ratio to 1.1 s: {:.2} ({verdict})",
                    t / MITSUBA_SECONDS
                );
            }
            None => {
                // Beyond the largest budget: RMSE ∝ 1/√spp and time ∝ spp from there.
                let (t, r) = pts[pts.len() - 1];
                let factor = (r / TARGET_RMSE).powi(2);
                println!(
                    "{label}: does not reach {TARGET_RMSE} within {} spp (target NOT met); \
                     extrapolated as 1/sqrt(spp) from the last budget: ~{:.0} spp, ~{:.1} s, \
                     ratio to 1.1 s ~{:.1}",
                    BUDGETS[BUDGETS.len() - 1],
                    BUDGETS[BUDGETS.len() - 1] as f64 * factor,
                    t * factor,
                    t * factor / MITSUBA_SECONDS
                );
            }
        }
    }

    // 5. Mitsuba 3 in the same run, if asked for.
    if let Ok(python) = std::env::var("MITSUBA_PYTHON") {
        mitsuba(&python, &reference, &mask, &points);
    }
}

/// Runs `tools/mitsuba_cornell.py` with `python` and sets its renders beside ours
/// (`ours`: seconds and RMSE per budget): the RMSE of its box-filtered, unbounded renders
/// against our reference with our mask, its times, and how long our path tracer takes to
/// reach the RMSE Mitsuba reaches at 64 spp; then its shipped setting (Gaussian filter,
/// max_depth 8) at 64 spp against its own reference of the same setting.
fn mitsuba(python: &str, reference: &Film, mask: &[bool], ours: &[(f64, f64)]) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("target")
        .join("bench-cache")
        .join("mitsuba");
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let budgets: Vec<String> = BUDGETS.iter().map(|b| b.to_string()).collect();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/mitsuba_cornell.py");
    println!();
    println!(
        "Mitsuba 3 (scalar_rgb), measured in this run: {python} {}",
        script.display()
    );
    let status = std::process::Command::new(python)
        .arg(&script)
        .arg(&dir)
        .arg(SIDE.to_string())
        .arg(budgets.join(","))
        .arg(SEEDS.map(|s| s.to_string()).join(","))
        .arg("1024")
        .status();
    match status {
        Ok(s) if s.success() => {}
        Ok(s) => {
            eprintln!(
                "error: MITSUBA_PYTHON: {python} {} exited with {s} (is Mitsuba 3 installed? pip install mitsuba)",
                script.display()
            );
            std::process::exit(2);
        }
        Err(e) => {
            eprintln!("error: MITSUBA_PYTHON: cannot run {python}: {e}");
            std::process::exit(2);
        }
    }
    let times: serde_json::Value = std::fs::read_to_string(dir.join("times.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .expect("the script writes times.json");
    let read = |name: &str| {
        Film::read_exr(
            &dir.join(format!("{name}.exr")),
            SIDE as usize,
            SIDE as usize,
        )
        .unwrap_or_else(|e| panic!("{name}: {}", e.message))
    };
    println!(
        "{:>5} {:>9} {:>9}   (box filter, unbounded depth, against our reference)",
        "spp", "seconds", "RMSE"
    );
    let mut theirs = Vec::new();
    for spp in BUDGETS {
        let (mut seconds, mut mse) = (0.0, 0.0);
        for seed in SEEDS {
            let name = format!("box-spp{spp}-seed{seed}");
            seconds += times[&name].as_f64().expect("a time per render") / SEEDS.len() as f64;
            let e = film::rmse(&read(&name), reference, Some(mask)).expect("same size");
            mse += e * e / SEEDS.len() as f64;
        }
        let rmse = mse.sqrt();
        println!("{spp:>5} {seconds:>9.3} {rmse:>9.5}");
        theirs.push((spp, seconds, rmse));
    }
    let &(_, m_seconds, m_rmse) = theirs.iter().find(|t| t.0 == 64).expect("a 64-spp render");
    match time_to(m_rmse, ours) {
        Some((t, _)) => println!(
            "ours reaches Mitsuba's 64-spp RMSE {m_rmse:.5} at {t:.3} s; Mitsuba takes {m_seconds:.3} s: \
             ratio ours / Mitsuba {:.2} ({})",
            t / m_seconds,
            if t <= m_seconds {
                "target met"
            } else {
                "target NOT met"
            }
        ),
        None => {
            println!("ours does not reach Mitsuba's 64-spp RMSE {m_rmse:.5} within the budgets")
        }
    }
    let (a, b) = (read("default-ref-a"), read("default-ref-b"));
    let own = Film::from_fn(SIDE as usize, SIDE as usize, |x, y| {
        let (p, q) = (a.get(x, y).unwrap(), b.get(x, y).unwrap());
        std::array::from_fn(|c| 0.5 * (p[c] + q[c]))
    })
    .expect("valid size");
    let noise = film::rmse(&a, &b, Some(mask)).expect("same size") / 2.0;
    let (mut seconds, mut mse) = (0.0, 0.0);
    for seed in SEEDS {
        let name = format!("default-spp64-seed{seed}");
        seconds += times[&name].as_f64().expect("a time per render") / SEEDS.len() as f64;
        let e = film::rmse(&read(&name), &own, Some(mask)).expect("same size");
        mse += e * e / SEEDS.len() as f64;
    }
    println!(
        "Mitsuba as shipped (Gaussian filter, max_depth 8), 64 spp: {seconds:.3} s, RMSE {:.5} \
         against its own 1024-spp reference of that setting (reference noise {noise:.5})",
        mse.sqrt()
    );
}
