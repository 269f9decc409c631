//! The chapter binaries end to end at a small budget: they run, write a valid
//! `summary.json` with the documented keys and their figures, and reject bad flags with a
//! message and a non-zero exit.

use std::process::Command;

use crate::common::cli::{out_dir, read_summary, run_into};

/// Runs a chapter 3 or 4 binary on a 32 × 24 image with the budgets `spp`, reference and
/// study samples per pixel, quietly into `out`, with `extra` flags.
fn run_32x24(
    bin: &str,
    [spp, reference, study]: [&str; 3],
    extra: &[&str],
    out: &std::path::Path,
) -> std::process::Output {
    Command::new(bin)
        .args(["--width", "32", "--height", "24", "--spp", spp])
        .args(["--reference-spp", reference, "--study-spp", study])
        .args(["--quiet", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

/// [`run_32x24`] at 1 sample per pixel (a 4-spp reference, a 1-spp study).
fn run_small_image(bin: &str, extra: &[&str], out: &std::path::Path) -> std::process::Output {
    run_32x24(bin, ["1", "4", "1"], extra, out)
}

#[test]
fn ch01_runs_and_writes_its_summary() {
    let out = out_dir("ch01");
    let status = run_into(
        env!("CARGO_BIN_EXE_ch01_two_state"),
        &[
            "--steps", "20000", "--chains", "2", "--quiet", "--seed", "5", "--out",
        ],
        &out,
    );
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let stdout = String::from_utf8_lossy(&status.stdout);
    assert!(stdout.contains("a(a->b) = 0.111111"), "{stdout}");
    let report = std::fs::read_to_string(out.join("report.txt")).unwrap();
    assert!(
        report.len() > 200 && stdout.starts_with(&report),
        "report.txt is not what it printed: {report}"
    );
    let s = read_summary(&out);
    assert_eq!(s["chapter"], "ch01_two_state");
    assert_eq!(s["seed"], 5);
    assert!(s["seconds"].as_f64().unwrap() > 0.0);
    let ms = s["mutations"].as_array().unwrap();
    assert_eq!(ms.len(), 3);
    for m in ms {
        for key in [
            "name",
            "steps",
            "acceptance_rate",
            "ess",
            "fraction_a",
            "error",
            "acceptance_rate_plain",
            "tau_plain",
            "ess_plain",
        ] {
            assert!(!m[key].is_null(), "missing {key} in {m}");
        }
        assert_eq!(m["steps"], 20000);
        let f = m["fraction_a"].as_f64().unwrap();
        assert!((f - 0.9).abs() < 0.05, "{f}");
    }
    assert!((ms[0]["acceptance"]["a->b"].as_f64().unwrap() - 1.0 / 9.0).abs() < 1e-12);
    assert_eq!(ms[1]["acceptance"]["a->b"], 1.0);
    assert!((ms[2]["acceptance"]["a->b"].as_f64().unwrap() - 8.0 / 9.0).abs() < 1e-12);
    for fig in [
        "fraction_a.svg",
        "error_vs_steps.svg",
        "error_vs_seconds.svg",
        "error_vs_seconds.png",
    ] {
        assert!(out.join(fig).is_file(), "{fig}");
    }
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn ch01_is_reproducible_for_a_seed() {
    let run = |name: &str| {
        let out = out_dir(name);
        let st = run_into(
            env!("CARGO_BIN_EXE_ch01_two_state"),
            &["--steps", "5000", "--chains", "1", "--quiet", "--out"],
            &out,
        )
        .status;
        assert!(st.success());
        let s = read_summary(&out);
        std::fs::remove_dir_all(&out).unwrap();
        s["mutations"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| m["fraction_a"].as_f64().unwrap())
            .collect::<Vec<_>>()
    };
    assert_eq!(run("rep1"), run("rep2"));
}

#[test]
fn ch02_runs_and_writes_its_summary_csvs_and_figures() {
    let out = out_dir("ch02");
    let status = run_into(
        env!("CARGO_BIN_EXE_ch02_one_dimension"),
        &[
            "--mutations",
            "2000",
            "--long",
            "5000",
            "--max-steps",
            "20000",
            "--repeats",
            "2",
            "--quiet",
            "--out",
        ],
        &out,
    );
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let s = read_summary(&out);
    assert_eq!(s["chapter"], "ch02_one_dimension");
    assert!(s["seed"].is_u64());
    let st = s["strategies"].as_array().unwrap();
    assert_eq!(st.len(), 8);
    for e in st {
        for key in ["name", "steps", "acceptance_rate", "ess", "tv_distance"] {
            assert!(!e[key].is_null(), "missing {key} in {e}");
        }
        assert!(e.get("chi_square_p").is_some());
    }
    let csv = std::fs::read_to_string(out.join("hist_mutate1_2000_ev.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("bin_lo,bin_hi,density"));
    assert_eq!(lines.count(), 50);
    for fig in [
        "hist_mix_10_90_2000_plain.svg",
        "hist_mutate2_only_5000_ev.svg",
        "tv_vs_mutations.svg",
        "tv_vs_seconds.svg",
        "trace_mix_10_90.svg",
        "trace_mutate2_only.svg",
    ] {
        assert!(out.join(fig).is_file(), "{fig}");
    }
    assert!(!out.join("trace_mutate1.svg").exists());
    // The trace of the chain that starts below 0.5 and only takes small steps
    let trace = std::fs::read_to_string(out.join("trace_mutate2_only.svg")).unwrap();
    assert!(trace.contains("x = 0.5"), "no middle line in the trace");
    assert_eq!(s["error_curves"].as_array().unwrap().len(), 3);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn bad_flags_are_rejected_with_a_message() {
    for (bin, args) in [
        (env!("CARGO_BIN_EXE_ch01_two_state"), vec!["--steps", "0"]),
        (env!("CARGO_BIN_EXE_ch01_two_state"), vec!["--steps=-3"]),
        (env!("CARGO_BIN_EXE_ch01_two_state"), vec!["--chains", "0"]),
        (
            env!("CARGO_BIN_EXE_ch02_one_dimension"),
            vec!["--p1", "1.5"],
        ),
        (
            env!("CARGO_BIN_EXE_ch02_one_dimension"),
            vec!["--width", "NaN"],
        ),
        (
            env!("CARGO_BIN_EXE_ch02_one_dimension"),
            vec!["--bins", "1"],
        ),
    ] {
        let o = Command::new(bin).args(&args).output().unwrap();
        assert!(!o.status.success(), "{args:?} accepted");
        let err = String::from_utf8_lossy(&o.stderr);
        let flag = args[0].split('=').next().unwrap();
        assert!(
            err.contains("error") && err.contains(flag),
            "{args:?}: {err}"
        );
    }
}

#[test]
fn an_unwritable_output_folder_is_a_clear_error() {
    let tmp = tempfile::Builder::new()
        .prefix("metropolis-cli-file-")
        .tempdir()
        .unwrap();
    let file = tmp.path().join("not-a-folder");
    std::fs::write(&file, b"not a folder").unwrap();
    let o = run_into(
        env!("CARGO_BIN_EXE_ch01_two_state"),
        &["--steps", "100", "--quiet", "--out"],
        &file,
    );
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&*file.to_string_lossy()), "{err}");
}

fn run_ch03(out: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let extra: Vec<&str> = ["--chains", "4"].iter().chain(extra).copied().collect();
    run_32x24(
        env!("CARGO_BIN_EXE_ch03_motion_blur"),
        ["1,4", "16", "2"],
        &extra,
        out,
    )
}

#[test]
fn ch03_runs_writes_its_summary_and_reuses_the_cached_reference() {
    let out = out_dir("ch03");
    let o = run_ch03(&out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("(rendered)"), "{stdout}");
    let s = read_summary(&out);
    assert_eq!(s["chapter"], "ch03_motion_blur");
    assert_eq!(s["seed"], 2026);
    assert_eq!(s["reference_spp"], 16);
    assert!(s["seconds"].as_f64().unwrap() > 0.0);
    let es = s["estimators"].as_array().unwrap();
    // Two budgets × (stratified, Metropolis), then the three perturbation sizes
    assert_eq!(es.len(), 7, "{es:?}");
    for e in es {
        for key in ["name", "samples", "seconds", "rmse", "spp"] {
            assert!(!e[key].is_null(), "missing {key} in {e}");
        }
        let rmse = e["rmse"].as_f64().unwrap();
        assert!(rmse.is_finite() && rmse > 0.0, "{e}");
        if e["name"].as_str().unwrap().starts_with("metropolis") {
            for key in ["b", "b_std_error"] {
                assert!(e[key].as_f64().unwrap().is_finite(), "{key} in {e}");
            }
            for m in ["new sample", "perturbation"] {
                let a = e["acceptance_rate"][m].as_f64().unwrap();
                assert!((0.0..=1.0).contains(&a), "{m} in {e}");
            }
            // The same budget as stratified sampling, give or take the chains' rounding
            let spp = e["spp"].as_u64().unwrap();
            let budget = spp * 32 * 24;
            let n = e["samples"].as_u64().unwrap();
            assert!(n <= budget && budget - n < 4, "{n} samples for {budget}");
        }
    }
    let strat: Vec<_> = es.iter().filter(|e| e["name"] == "stratified").collect();
    assert_eq!(strat[0]["samples"], 32 * 24);
    assert_eq!(strat[1]["samples"], 4 * 32 * 24);
    assert!(
        strat[1]["rmse"].as_f64().unwrap() < strat[0]["rmse"].as_f64().unwrap(),
        "{strat:?}"
    );
    // The three study sizes, with the too-small steps accepted most often
    let study: Vec<_> = es.iter().filter(|e| e["study"] == true).collect();
    assert_eq!(study.len(), 3);
    let rate = |e: &serde_json::Value| e["acceptance_rate"]["perturbation"].as_f64().unwrap();
    assert!(rate(study[2]) > rate(study[1]) && rate(study[1]) > rate(study[0]));
    for f in [
        "reference.png",
        "stratified_4spp.png",
        "stratified_4spp.exr",
        "metropolis_4spp.png",
        "metropolis_4spp.exr",
        "metropolis_4spp_crop.png",
        "metropolis_4spp_error.png",
        "metropolis_4spp_error_crop.png",
        "stratified_4spp_error.png",
        "stratified_4spp_error_crop.png",
        "reference_crop.png",
        "metropolis_2spp_80px.png",
        "metropolis_2spp_80px_error.png",
        "metropolis_2spp_0.5px_error_crop.png",
        "metropolis_2spp_0.5px.exr",
        "rmse_vs_samples.svg",
        "rmse_vs_samples.png",
        "rmse_vs_seconds.svg",
        "rmse_vs_seconds.png",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    // The crops: two fifths of each side (12 × 9 pixels), each pixel three times
    let crop = image::open(out.join("metropolis_4spp_crop.png")).unwrap();
    assert_eq!((crop.width(), crop.height()), (36, 27));
    let crop = image::open(out.join("metropolis_4spp_error_crop.png")).unwrap();
    assert_eq!((crop.width(), crop.height()), (36, 27));
    // The error images: full at a quarter of the mean luminance at 256 spp, sqrt(256 / n)
    // times it at n; Metropolis errs more than stratified sampling, so its image is brighter
    let s = read_summary(&out);
    let scales = s["error_images"].as_array().unwrap();
    assert_eq!(scales.len(), 2, "{scales:?}");
    for (scale, spp) in scales.iter().zip([4.0, 2.0]) {
        assert_eq!(scale["spp"].as_f64().unwrap(), spp);
        let f = scale["full_over_mean"].as_f64().unwrap();
        assert!((f - 0.25 * (256.0 / spp).sqrt()).abs() < 1e-12, "{scale}");
        assert!(scale["full"].as_f64().unwrap() > 0.0, "{scale}");
    }
    let brightness = |f: &str| {
        let im = image::open(out.join(f)).unwrap().to_rgb8();
        im.pixels().map(|p| p[0] as f64 + p[2] as f64).sum::<f64>() / im.pixels().len() as f64
    };
    let (m, st) = (
        brightness("metropolis_4spp_error.png"),
        brightness("stratified_4spp_error.png"),
    );
    assert!(m > 2.0 * st && m > 1.0, "Metropolis {m}, stratified {st}");
    // A second run reads the reference instead of rendering it again
    let reference = out.join("reference_32x24_16_seed2026.exr");
    let before = std::fs::metadata(&reference).unwrap().modified().unwrap();
    let o = run_ch03(&out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("(cached)"), "{stdout}");
    assert_eq!(read_summary(&out)["reference_cached"], true);
    let after = std::fs::metadata(&reference).unwrap().modified().unwrap();
    assert_eq!(before, after);
    // A corrupt cache is an error naming the file
    std::fs::write(&reference, b"not an EXR").unwrap();
    let o = run_ch03(&out, &[]);
    assert!(!o.status.success());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("reference_32x24_16_seed2026.exr"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn ch03_bad_flags_are_rejected_with_a_message() {
    let bin = env!("CARGO_BIN_EXE_ch03_motion_blur");
    for (args, needle) in [
        (vec!["--width", "0"], "--width"),
        (vec!["--height=-3"], "--height"),
        (vec!["--spp", "1,0,4"], "--spp"),
        (vec!["--reference-spp", "1.5"], "--reference-spp"),
        (vec!["--chains", "0"], "--chains"),
        (vec!["--p-new", "NaN"], "--p-new"),
        (vec!["--du=-8"], "--du"),
        (vec!["--dt", "inf"], "--dt"),
        (vec!["--filter", "gauss"], "--filter"),
        (vec!["--error-scale", "0"], "--error-scale"),
    ] {
        let o = Command::new(bin).args(&args).output().unwrap();
        assert!(!o.status.success(), "{args:?} accepted");
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
    }
    // More chains than the smallest budget has mutations for: rejected before any render,
    // rather than spending more samples than the budget under its name
    let out = out_dir("ch03-too-many-chains");
    let o = run_small_image(bin, &["--chains", "100000"], &out);
    assert!(!o.status.success());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("--chains 100000") && stderr.contains("at most 384"),
        "{stderr}"
    );
    assert!(!out.join("summary.json").exists());
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn ch04_runs_its_study_and_writes_its_summary() {
    let out = out_dir("ch04");
    let o = run_into(
        env!("CARGO_BIN_EXE_ch04_exponential"),
        &[
            "--width",
            "32",
            "--height",
            "24",
            "--spp",
            "1,4",
            "--reference-spp",
            "16",
            "--study-spp",
            "2",
            "--chains",
            "4",
            "--quiet",
            "--out",
        ],
        &out,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = read_summary(&out);
    assert_eq!(s["chapter"], "ch04_exponential");
    assert_eq!(s["reference_spp"], 16);
    // Chapter 3's keys are all there
    for key in [
        "seed",
        "seconds",
        "width",
        "height",
        "reference_cached",
        "chains",
        "p_new",
        "du",
        "dt",
        "recording",
        "filter",
        "study_spp",
        "estimators",
    ] {
        assert!(!s[key].is_null(), "missing {key}");
    }
    // The chosen ranges are valid and come from the study's rows
    let c = &s["chosen"];
    let (r_min, r_max) = (c["r_min"].as_f64().unwrap(), c["r_max"].as_f64().unwrap());
    assert!(r_min > 0.0 && r_min <= r_max, "{c}");
    let es = s["estimators"].as_array().unwrap();
    let study: Vec<_> = es.iter().filter(|e| e["study"] == true).collect();
    // Six space ranges, then three more time ranges (the first is the space study's)
    assert_eq!(study.len(), 9, "{study:?}");
    let best = study
        .iter()
        .min_by(|a, b| {
            a["rmse"]
                .as_f64()
                .unwrap()
                .total_cmp(&b["rmse"].as_f64().unwrap())
        })
        .unwrap();
    // The pick is the study's lowest RMSE overall (the time study includes the best space range)
    for key in ["r_min", "r_max", "t_min", "t_max"] {
        assert_eq!(best[key], c[key], "{best} vs {c}");
    }
    // Two budgets x (stratified, three fixed, three exponential)
    assert_eq!(es.len() - study.len(), 14);
    for e in es {
        let rmse = e["rmse"].as_f64().unwrap();
        assert!(rmse.is_finite() && rmse > 0.0, "{e}");
        assert!(e.get("ess").is_some(), "no ess in {e}");
        if e["name"] != "stratified" {
            let budget = e["spp"].as_u64().unwrap() * 32 * 24;
            let n = e["samples"].as_u64().unwrap();
            assert!(n <= budget && budget - n < 4, "{n} samples for {budget}");
        }
    }
    // Every error image at the largest budget's scale
    let scales = s["error_images"].as_array().unwrap();
    assert_eq!(scales.len(), 1, "{scales:?}");
    assert_eq!(scales[0]["spp"], 4);
    assert_eq!(scales[0]["full_over_mean"], 0.25 * 8.0);
    // The book's table: one row per method, at the largest budget
    let table = s["table"].as_array().unwrap();
    assert_eq!(table.len(), 7);
    for row in table {
        for key in [
            "method",
            "samples",
            "seconds",
            "rmse",
            "acceptance_rate",
            "ess",
        ] {
            assert!(row.get(key).is_some(), "missing {key} in {row}");
        }
    }
    for f in [
        "reference.png",
        "stratified_4spp.exr",
        "exponential_4spp.png",
        "exponential_4spp_crop.png",
        "exponential_4spp_error.png",
        "exponential_4spp_error_crop.png",
        "stratified_4spp_error.png",
        "metropolis_4spp_80px_error.png",
        "exponential_4spp.exr",
        "metropolis_4spp_8px.png",
        "step_lengths.svg",
        "acceptance_by_step_length.svg",
        "rmse_vs_seconds.svg",
        "reference_32x24_16_seed2026.exr",
    ] {
        assert!(out.join(f).exists(), "{f} not written");
    }
    std::fs::remove_dir_all(&out).unwrap();
}

/// A perturbation of 1e300 pixels is valid (every proposal leaves the image and is
/// rejected): the run finishes and its study image gets a short file name.
#[test]
fn ch03_with_a_huge_perturbation_runs_and_names_its_files_shortly() {
    let out = out_dir("ch03-huge-du");
    let o = run_small_image(
        env!("CARGO_BIN_EXE_ch03_motion_blur"),
        &["--du", "1e300"],
        &out,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("metropolis_1spp_1e300px.png").exists());
    assert_eq!(read_summary(&out)["du"], 1e300);
    std::fs::remove_dir_all(&out).unwrap();
}

/// With no perturbations (`--p-new 1`) there is no acceptance-by-step-length figure to draw:
/// the run says so and still writes its summary, rather than failing at the end.
#[test]
fn ch04_without_perturbations_skips_that_figure_and_still_writes_its_summary() {
    let out = out_dir("ch04-p-new-1");
    let bin = env!("CARGO_BIN_EXE_ch04_exponential");
    let o = run_small_image(bin, &["--chains", "4", "--p-new", "1"], &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("acceptance_by_step_length: not drawn"));
    assert_eq!(read_summary(&out)["p_new"], 1.0);
    assert!(!out.join("acceptance_by_step_length.svg").exists());
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn ch05_renders_the_cornell_box_and_writes_its_summary_and_images() {
    let out = out_dir("ch05");
    let o = run_into(
        env!("CARGO_BIN_EXE_ch05_mlt"),
        &[
            "--integrator",
            "path",
            "--width",
            "16",
            "--height",
            "16",
            "--spp",
            "4",
            "--quiet",
            "--seed",
            "3",
            "--out",
        ],
        &out,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = read_summary(&out);
    assert_eq!(s["chapter"], "ch05_mlt");
    assert_eq!(s["integrator"], "path");
    assert_eq!(s["spp"], 4);
    assert_eq!(s["seed"], 3);
    assert_eq!(
        (s["width"].as_u64(), s["height"].as_u64()),
        (Some(16), Some(16))
    );
    assert_eq!(s["samples"], 16 * 16 * 4);
    assert_eq!(s["interrupted"], false);
    assert!(s["scene"].as_str().unwrap().contains("cornell"));
    assert!(s["seconds"].as_f64().unwrap() > 0.0);
    assert!(s["rays_per_second"].as_f64().unwrap() > 0.0);
    assert!(s["rays"].as_u64().unwrap() >= 16 * 16 * 4);
    for f in ["image.png", "image.exr"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let bdpt = run_into(
        env!("CARGO_BIN_EXE_ch05_mlt"),
        &[
            "--integrator",
            "bdpt",
            "--width",
            "4",
            "--height",
            "4",
            "--quiet",
            "--out",
        ],
        &out,
    );
    assert!(
        bdpt.status.success(),
        "{}",
        String::from_utf8_lossy(&bdpt.stderr)
    );
    let s = read_summary(&out);
    assert_eq!(s["integrator"], "bdpt");
    assert!(s["rays_per_second"].as_f64().unwrap() > 0.0);
    assert!(s["rays"].as_u64().unwrap() >= 4 * 4 * 64);
    // MLT is the default.
    let mlt = run_into(
        env!("CARGO_BIN_EXE_ch05_mlt"),
        &[
            "--width",
            "16",
            "--height",
            "16",
            "--mutations-per-pixel",
            "32",
            "--chains",
            "8",
            "--bootstrap",
            "2000",
            "--quiet",
            "--out",
        ],
        &out,
    );
    assert!(
        mlt.status.success(),
        "{}",
        String::from_utf8_lossy(&mlt.stderr)
    );
    let s = read_summary(&out);
    assert_eq!(s["integrator"], "mlt");
    assert_eq!(s["mutations"], 16 * 16 * 32);
    assert_eq!(s["bootstrap"], 2000);
    assert_eq!(s["chains"], 8);
    let b = s["b"].as_f64().unwrap();
    let se = s["b_std_error"].as_f64().unwrap();
    assert!(b > 0.0 && se > 0.0 && se < b, "b = {b} ± {se}");
    let rate = s["acceptance_rate"]["bidirectional"].as_f64().unwrap();
    assert!(rate > 0.0 && rate < 1.0, "{rate}");
    assert!(s["mutations_per_second"].as_f64().unwrap() > 0.0);
    for bad in [
        ["--chains", "0"],
        ["--mutations-per-pixel=-1", ""],
        ["--bidirectional", "nan"],
        ["--bootstrap", "0"],
        ["--bootstrap", "1"],
    ] {
        let bad: Vec<&str> = bad.iter().copied().filter(|a| !a.is_empty()).collect();
        let o = Command::new(env!("CARGO_BIN_EXE_ch05_mlt"))
            .args(&bad)
            .args(["--quiet", "--out"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(!o.status.success(), "{bad:?} accepted");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains(bad[0].split('=').next().unwrap()),
            "{bad:?}"
        );
    }
    let none = run_into(
        env!("CARGO_BIN_EXE_ch05_mlt"),
        &[
            "--bidirectional",
            "0",
            "--lens",
            "0",
            "--caustic",
            "0",
            "--lens-subpath",
            "0",
            "--width",
            "4",
            "--height",
            "4",
            "--quiet",
            "--out",
        ],
        &out,
    );
    assert!(!none.status.success());
    assert!(String::from_utf8_lossy(&none.stderr).contains("all mutation probabilities are zero"));
    // Weights each finite but summing to infinity: an error before any work, not an empty
    // image reported as interrupted
    let huge_out = out_dir("ch05-huge-weights");
    let huge = run_into(
        env!("CARGO_BIN_EXE_ch05_mlt"),
        &[
            "--bidirectional",
            "1e308",
            "--lens",
            "1e308",
            "--width",
            "4",
            "--height",
            "4",
            "--quiet",
            "--out",
        ],
        &huge_out,
    );
    assert!(!huge.status.success());
    let err = String::from_utf8_lossy(&huge.stderr);
    assert!(err.contains("finite sum"), "{err}");
    assert!(!huge_out.join("image.png").exists());
    let _ = std::fs::remove_dir_all(&huge_out);
    let missing = run_into(
        env!("CARGO_BIN_EXE_ch05_mlt"),
        &["--scene", "/no/such/scene.json", "--quiet", "--out"],
        &out,
    );
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("/no/such/scene.json"));
    std::fs::remove_dir_all(&out).unwrap();
}

/// A path or BDPT render measured against an independent reference writes its error image
/// beside it: black where it agrees with the reference (here itself, at the same seed),
/// coloured where it does not (another seed), and its RMSE and error scale in the summary.
#[test]
fn ch05_writes_the_error_image_of_a_render_against_a_reference() {
    let out = out_dir("ch05-error-image");
    let small = ["--width", "32", "--height", "32", "--spp", "4"];
    let reference = out.join("reference");
    let path_1 = ["--integrator", "path", "--seed", "1"];
    run_ch05(&[&small[..], &path_1].concat(), &reference);
    std::fs::copy(reference.join("image.exr"), reference.join("reference.exr")).unwrap();
    let against = ["--mitsuba-reference", reference.to_str().unwrap()];
    // Red or blue: the brightest channel of an error pixel, over the pixels not greyed out
    let error_brightness = |dir: &std::path::Path| -> u32 {
        let im = image::open(dir.join("error.png")).unwrap().to_rgb8();
        (im.pixels())
            .filter(|p| !(p[0] == p[1] && p[1] == p[2] && p[0] > 0))
            .map(|p| u32::from(p[0].max(p[2])))
            .sum()
    };
    for integrator in ["path", "bdpt"] {
        for seed in ["1", "2"] {
            let dir = out.join(format!("{integrator}-{seed}"));
            let args = [
                &small[..],
                &against,
                &["--integrator", integrator, "--seed", seed],
            ];
            let s = run_ch05(&args.concat(), &dir);
            assert!(dir.join("reference.png").is_file(), "{integrator}");
            assert!(s["error_image"]["full"].as_f64().unwrap() > 0.0, "{s}");
            let rmse = s["rmse"].as_f64().unwrap();
            let same = integrator == "path" && seed == "1";
            // The reference went through the EXR's 32-bit floats: equal up to their rounding
            if same {
                assert!(rmse < 1e-6, "{rmse}");
                assert_eq!(error_brightness(&dir), 0);
            } else {
                assert!(rmse > 1e-3, "{integrator} seed {seed}: {rmse}");
                assert!(error_brightness(&dir) > 0, "{integrator} seed {seed}");
            }
        }
    }
    std::fs::remove_dir_all(&out).unwrap();
}

#[cfg(unix)]
#[test]
fn ch05_ctrl_c_stops_the_render_and_still_writes_the_image() {
    let out = out_dir("ch05-ctrl-c");
    // A render far too long to finish; SIGINT (what Ctrl-C sends) after a second.
    let child = Command::new(env!("CARGO_BIN_EXE_ch05_mlt"))
        .args([
            "--integrator",
            "path",
            "--width",
            "16",
            "--height",
            "16",
            "--spp",
            "1000000",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1000));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    // The shell's status for SIGINT, after the image is written
    assert_eq!(o.status.code(), Some(130), "{:?}", o.status);
    assert!(String::from_utf8_lossy(&o.stdout).contains("interrupted"));
    let s = read_summary(&out);
    assert_eq!(s["interrupted"], true);
    let samples = s["samples"].as_u64().unwrap();
    assert!(samples > 0 && samples < 16 * 16 * 1_000_000, "{samples}");
    for f in ["image.png", "image.exr"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn every_binary_has_help_naming_its_chapter() {
    for (bin, first) in [
        (env!("CARGO_BIN_EXE_ch01_two_state"), "Chapter 1"),
        (env!("CARGO_BIN_EXE_ch02_one_dimension"), "Chapter 2"),
        (env!("CARGO_BIN_EXE_ch03_motion_blur"), "Chapter 3"),
        (env!("CARGO_BIN_EXE_ch04_exponential"), "Chapter 4"),
        (env!("CARGO_BIN_EXE_ch05_mlt"), "Chapter 5"),
        (env!("CARGO_BIN_EXE_exercises"), "Check your answers"),
    ] {
        let o = Command::new(bin).arg("--help").output().unwrap();
        assert!(o.status.success(), "{bin} --help failed");
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(text.starts_with(first), "{bin}: {text}");
        assert!(
            text.contains("--seed") || first.starts_with("Check"),
            "{bin}: {text}"
        );
    }
}

/// Runs ch05_mlt quietly into `out` with `args` and reads its summary.
fn run_ch05(args: &[&str], out: &std::path::Path) -> serde_json::Value {
    let o = Command::new(env!("CARGO_BIN_EXE_ch05_mlt"))
        .args(args)
        .args(["--quiet", "--out"])
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    read_summary(out)
}

/// The cases where MLT cannot do its job are counted in summary.json, not hidden: chains
/// that never accept and paths no mutation can change (only the caustic perturbation, on
/// a box without caustics), large steps that propose a path of no light, and a scene whose
/// light reaches nothing (b = 0: a black image, no chain run), for MLT and for PSSMLT.
#[test]
fn ch05_counts_stuck_and_immobile_chains_zero_proposals_and_no_light_in_its_summary() {
    let out = out_dir("ch05-bad-cases");
    let small = [
        "--width",
        "16",
        "--height",
        "16",
        "--chains",
        "8",
        "--bootstrap",
        "2000",
    ];
    let mut args = small.to_vec();
    args.extend([
        "--mutations-per-pixel",
        "2",
        "--bidirectional",
        "0",
        "--lens",
        "0",
    ]);
    args.extend(["--lens-subpath", "0", "--caustic", "1"]);
    let s = run_ch05(&args, &out);
    assert_eq!(
        (s["stuck_chains"].as_u64(), s["immobile_chains"].as_u64()),
        (Some(8), Some(8))
    );
    assert_eq!(s["no_light"], false);
    let mut args = small.to_vec();
    args.extend(["--mutations-per-pixel", "8", "--large-step", "1"]);
    let s = run_ch05(&args, &out);
    let large = s["per_mutation"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == "large step")
        .expect("the large step is counted");
    let (zero, proposals) = (
        large["zero_contribution"].as_u64(),
        large["proposals"].as_u64(),
    );
    assert!(zero.unwrap() > 0 && zero < proposals, "{large}");
    assert_eq!(s["stuck_chains"], 0);
    // One emitting square facing away from the camera, and nothing else
    let scene = out_dir("ch05-no-light-scene");
    std::fs::create_dir_all(&scene).unwrap();
    let files = [
        (
            "scene.json",
            r#"{"obj": "away.obj", "resolution": [8, 8], "camera": {"origin": [0, 0, 3.9], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_degrees": 39.3}}"#,
        ),
        (
            "away.obj",
            "mtllib away.mtl\nusemtl light\nv -0.5 -0.5 0\nv -0.5 0.5 0\nv 0.5 0.5 0\nv 0.5 -0.5 0\nf 1 2 3 4\n",
        ),
        ("away.mtl", "newmtl light\nKd 0.5 0.5 0.5\nKe 10 10 10\n"),
    ];
    for (name, text) in files {
        std::fs::write(scene.join(name), text).unwrap();
    }
    let dir = scene.to_str().unwrap();
    for integrator in ["mlt", "pssmlt"] {
        let args = [
            "--scene",
            dir,
            "--integrator",
            integrator,
            "--bootstrap",
            "2000",
        ];
        let s = run_ch05(&args, &out);
        assert_eq!(
            (s["b"].as_f64(), s["mutations"].as_u64()),
            (Some(0.0), Some(0)),
            "{s}"
        );
        // Black: the direct pass's light samples lie on the plane of the points the camera
        // sees, which receive nothing from them, and nothing else lights the image
        assert!(
            s["mean_radiance"]
                .as_array()
                .unwrap()
                .iter()
                .all(|c| c == 0.0),
            "{s}"
        );
    }
    assert_eq!(
        run_ch05(&["--scene", dir, "--bootstrap", "2000"], &out)["no_light"],
        true
    );
    std::fs::remove_dir_all(&out).unwrap();
    std::fs::remove_dir_all(&scene).unwrap();
}

/// On a scene where few bootstrap samples carry light (the door-ajar scene), the summary
/// says how many chains ran of those asked for, and why: the bootstrap's light-carrying and
/// effective samples.
#[test]
fn ch05_reports_the_chains_the_bootstrap_leaves() {
    let out = out_dir("ch05-chain-cap");
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/door-ajar");
    let args = [
        "--scene",
        scene,
        "--width",
        "16",
        "--height",
        "16",
        "--chains",
        "512",
        "--bootstrap",
        "2000",
        "--mutations-per-pixel",
        "4",
    ];
    let s = run_ch05(&args, &out);
    let (run, asked) = (
        s["chains"].as_u64().unwrap(),
        s["chains_requested"].as_u64(),
    );
    assert_eq!(asked, Some(512));
    let light = s["bootstrap_light_samples"].as_u64().unwrap();
    let effective = s["bootstrap_effective_samples"].as_f64().unwrap();
    assert!(light > 0 && light < 2000, "{s}");
    assert!(effective > 0.0 && effective <= light as f64, "{s}");
    assert_eq!(run, (4.0 * effective).ceil() as u64, "{s}");
    assert!(run < 512, "{s}");
}

/// Each primary-sample integrator takes its own small step unless told otherwise (PSSMLT
/// offsets up to 1/16, MMLT Kelemen's up to 1/64), the flags replace either end, the
/// summary reports the sizes used, and a range that is none is refused naming the
/// integrator whose range it breaks.
#[test]
fn ch05_small_steps_default_per_integrator_and_bad_ranges_are_refused() {
    let out = out_dir("ch05-small-step");
    let tiny = [
        "--width",
        "8",
        "--height",
        "8",
        "--mutations-per-pixel",
        "4",
        "--chains",
        "4",
    ];
    let small_step = |extra: &[&str]| -> [f64; 2] {
        let args: Vec<&str> = tiny.iter().chain(extra).copied().collect();
        let s = run_ch05(&args, &out);
        let v: Vec<f64> = s["small_step"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        [v[0], v[1]]
    };
    assert_eq!(
        small_step(&["--integrator", "pssmlt"]),
        [1.0 / 1024.0, 1.0 / 16.0]
    );
    assert_eq!(
        small_step(&["--integrator", "mmlt"]),
        [1.0 / 1024.0, 1.0 / 64.0]
    );
    assert_eq!(
        small_step(&["--integrator", "mmlt", "--small-step-max", "0.1"]),
        [1.0 / 1024.0, 0.1]
    );
    // Above MMLT's largest offset but below PSSMLT's: a range for PSSMLT only
    assert_eq!(
        small_step(&["--integrator", "pssmlt", "--small-step-min", "0.02"]),
        [0.02, 1.0 / 16.0]
    );
    for (bad, says) in [
        (
            &["--integrator", "mmlt", "--small-step-min", "0.02"][..],
            "mmlt",
        ),
        (
            &["--integrator", "pssmlt", "--small-step-min", "0.07"][..],
            "pssmlt",
        ),
        (&["--small-step-max", "0.6"][..], "--small-step-max"),
        (&["--small-step-min", "0"][..], "--small-step-min"),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_ch05_mlt"))
            .args(tiny)
            .args(bad)
            .args(["--quiet", "--out"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(!o.status.success(), "{bad:?} accepted");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(says), "{bad:?}: {err}");
    }
    std::fs::remove_dir_all(&out).unwrap();
}

/// The tests' output folders: removed when the test that made one ends, kept (and named on
/// standard error) when it fails.
#[test]
fn output_folders_are_removed_unless_the_test_fails() {
    let passed = out_dir("guard-passed");
    std::fs::create_dir_all(passed.join("sub")).unwrap();
    let path = passed.to_path_buf();
    drop(passed);
    assert!(!path.exists(), "{}", path.display());
    let failed = std::panic::catch_unwind(|| {
        let out = out_dir("guard-failed");
        std::fs::create_dir_all(&out).unwrap();
        let path = out.to_path_buf();
        std::panic::panic_any(path);
    });
    let path = *failed
        .unwrap_err()
        .downcast::<std::path::PathBuf>()
        .unwrap();
    assert!(path.is_dir(), "{}", path.display());
    // The kept folder is `out` inside the test's temporary folder: both go
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
}
