//! The chapter binaries end to end at a small budget: they run, write a valid
//! `summary.json` with the documented keys and their figures, and reject bad flags with a
//! message and a non-zero exit.

use std::path::PathBuf;
use std::process::Command;

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("metropolis-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn read_summary(dir: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json written");
    serde_json::from_str(&text).expect("summary.json is valid JSON")
}

#[test]
fn ch01_runs_and_writes_its_summary() {
    let out = out_dir("ch01");
    let status = Command::new(env!("CARGO_BIN_EXE_ch01_two_state"))
        .args([
            "--steps", "20000", "--chains", "2", "--quiet", "--seed", "5", "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let stdout = String::from_utf8_lossy(&status.stdout);
    assert!(stdout.contains("a(a->b) = 0.111111"), "{stdout}");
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
        let st = Command::new(env!("CARGO_BIN_EXE_ch01_two_state"))
            .args(["--steps", "5000", "--chains", "1", "--quiet", "--out"])
            .arg(&out)
            .status()
            .unwrap();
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
    let status = Command::new(env!("CARGO_BIN_EXE_ch02_one_dimension"))
        .args([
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
        ])
        .arg(&out)
        .output()
        .unwrap();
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
    ] {
        assert!(out.join(fig).is_file(), "{fig}");
    }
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
    let file = std::env::temp_dir().join(format!("metropolis-cli-file-{}", std::process::id()));
    std::fs::write(&file, b"not a folder").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_ch01_two_state"))
        .args(["--steps", "100", "--quiet", "--out"])
        .arg(&file)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&*file.to_string_lossy()), "{err}");
    std::fs::remove_file(&file).unwrap();
}

#[test]
fn the_exercise_runner_reports_unfinished_stubs() {
    let o = Command::new(env!("CARGO_BIN_EXE_exercises"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("FAIL  1.1"), "{out}");
    assert!(out.contains("not done yet"), "{out}");
    assert!(out.contains("0 of 9 exercises pass"), "{out}");
}
