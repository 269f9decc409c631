//! Hostile and extreme input, signals and interrupted runs, end to end: every case ends
//! promptly with a clear error or a correct result, and no run loses or mixes data.
//!
//! Each test runs a chapter binary with a deadline (a run that would hang is killed and the
//! test fails), and those that could exhaust memory run under an address-space limit.

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::common::cli::{OutDir, out_dir, read_summary, stderr};
use crate::scenes_for_tests::inward_cube_obj;

const CH05: &str = env!("CARGO_BIN_EXE_ch05_mlt");

/// Waits for `child` at most `secs` seconds; kills it and fails the test if it runs longer.
fn wait_within(mut child: std::process::Child, secs: f64, what: &str) -> Output {
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if start.elapsed().as_secs_f64() > secs {
            let _ = child.kill();
            let o = child.wait_with_output().unwrap();
            panic!(
                "{what}: still running after {secs} s (killed); stderr: {}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Runs `bin` with `args`, at most `secs` seconds, its address space limited to `gib` GiB.
fn run_limited(bin: &str, args: &[&str], secs: f64, gib: u64) -> Output {
    let mut script = format!("ulimit -v {}; exec '{bin}'", gib << 20);
    for a in args {
        script.push_str(&format!(" '{a}'"));
    }
    let child = Command::new("sh")
        .args(["-c", &script])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_within(child, secs, &format!("{bin} {args:?}"))
}

fn spawn(bin: &str, args: &[&str]) -> std::process::Child {
    Command::new(bin)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn signal(child: &std::process::Child, sig: &str) {
    let kill = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
}

/// A scene folder: the inside of the cube [-1, 1]^3 with the material `mtl` on every wall,
/// the camera inside (or at `origin`).
fn box_scene(name: &str, mtl: &str) -> OutDir {
    box_scene_with(name, mtl, &inward_cube_obj(), [0.1, -0.2, 0.3])
}

fn box_scene_with(name: &str, mtl: &str, obj: &str, origin: [f64; 3]) -> OutDir {
    let dir = out_dir(&format!("scene-{name}"));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("furnace.obj"), obj).unwrap();
    std::fs::write(dir.join("furnace.mtl"), format!("newmtl wall\n{mtl}")).unwrap();
    let json = format!(
        r#"{{"obj": "furnace.obj", "resolution": [4, 4], "camera": {{"origin": [{}, {}, {}], "look_at": [0.5, 0.3, -1.0], "up": [0, 1, 0], "fov_degrees": 100}}}}"#,
        origin[0], origin[1], origin[2]
    );
    std::fs::write(dir.join("scene.json"), json).unwrap();
    dir
}

/// MLT flags for a small budget.
const SMALL_MLT: [&str; 6] = [
    "--bootstrap",
    "200",
    "--chains",
    "4",
    "--mutations-per-pixel",
    "8",
];

/// Renders the box scene `mtl` at 2 samples per pixel (a small MLT budget) with `extra`
/// flags, by each integrator, each within a minute and 4 GiB: (integrator, its output,
/// its summary if it wrote one).
fn render_box(
    name: &str,
    mtl: &str,
    extra: &[&str],
) -> Vec<(String, Output, Option<serde_json::Value>)> {
    let scene = box_scene(name, mtl);
    let out = out_dir(name);
    let mut runs = Vec::new();
    for integrator in ["path", "bdpt", "mlt"] {
        let mut args = vec!["--scene", scene.to_str().unwrap(), "--spp", "2"];
        args.extend(["--integrator", integrator, "--quiet"]);
        args.extend(SMALL_MLT);
        args.extend(extra);
        args.extend(["--out", out.to_str().unwrap()]);
        let o = run_limited(CH05, &args, 60.0, 4);
        let summary = out
            .join("summary.json")
            .is_file()
            .then(|| read_summary(&out));
        runs.push((integrator.to_string(), o, summary));
    }
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(&scene);
    runs
}

#[test]
fn a_closed_box_of_albedo_one_ends_in_bounded_time_with_a_warning() {
    // Radiance Le / (1 - 1) is infinite: no estimate converges, but every path must end.
    for (integrator, o, summary) in render_box("white", "Kd 1 1 1\nKe 1 1 1\n", &[]) {
        assert!(o.status.success(), "{integrator}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(
            err.contains("warning") && err.contains("reflects all"),
            "{integrator}: {err}"
        );
        let s = summary.unwrap();
        assert!(!s["warnings"].as_array().unwrap().is_empty(), "{s}");
    }
}

#[test]
fn a_closed_mirror_box_neither_hangs_nor_exhausts_memory() {
    // Perfect mirrors everywhere: every walk keeps its throughput one. Unbounded (Russian
    // roulette) and with a deep --max-depth (the MLT bootstrap's walks are unbounded then).
    let mirror = "Ks 1 1 1\nKe 1 1 1\nillum 3\n";
    for extra in [&[][..], &["--max-depth", "300"]] {
        for (integrator, o, _) in render_box("mirror", mirror, extra) {
            // A finished render, or a clean refusal; never an abort
            let code = o.status.code();
            assert!(
                code == Some(0) || code == Some(1),
                "{integrator} {extra:?}: {o:?}"
            );
            assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
        }
    }
}

#[test]
fn a_one_pixel_image_renders_with_mlt_and_compares() {
    let out = out_dir("1x1");
    let mut args = vec!["--width", "1", "--height", "1", "--quiet"];
    args.extend(SMALL_MLT);
    args.extend(["--out", out.to_str().unwrap()]);
    let o = run_limited(CH05, &args, 60.0, 4);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(read_summary(&out)["width"], 1);
    assert!(out.join("image.exr").is_file());
    let mut compare = args.clone();
    compare.extend(["--compare", "--reference-spp", "16", "--max-seconds", "0.2"]);
    compare.extend(["--equal-time", "0.1", "--ablation-mpp", "4"]);
    // The comparison runs, or is refused with a message (its measuring mask may select no
    // pixel of a one-pixel image); never a panic
    let o = run_limited(CH05, &compare, 120.0, 4);
    let code = o.status.code();
    assert!(code == Some(0) || code == Some(1), "{o:?}");
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    if code == Some(1) {
        assert!(stderr(&o).starts_with("error: "), "{}", stderr(&o));
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_huge_step_count_is_refused_or_runs_without_preallocating() {
    let ch01 = env!("CARGO_BIN_EXE_ch01_two_state");
    let out = out_dir("steps");
    let o = run_limited(
        ch01,
        &["--steps", "18446744073709551615", "--quiet"],
        10.0,
        4,
    );
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    assert!(stderr(&o).contains("--steps"), "{}", stderr(&o));
    // 1e15 steps is allowed: it runs in little memory and Ctrl-C ends it at once
    let child = spawn(
        ch01,
        &["--steps", "1e15", "--quiet", "--out", out.to_str().unwrap()],
    );
    std::thread::sleep(Duration::from_millis(1500));
    let status = std::fs::read_to_string(format!("/proc/{}/status", child.id()))
        .expect("still running after 1.5 s");
    let rss_kib: u64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.split_whitespace().next()?.parse().ok())
        .unwrap();
    assert!(rss_kib < 512 << 10, "{rss_kib} KiB resident");
    signal(&child, "-INT");
    let start = Instant::now();
    let o = wait_within(child, 5.0, "ch01 after SIGINT");
    assert!(
        start.elapsed() < Duration::from_secs(1),
        "{:?}",
        start.elapsed()
    );
    assert!(!o.status.success());
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn an_image_too_large_for_the_memory_is_refused_before_allocating() {
    let out = out_dir("huge");
    let args = ["--width", "16384", "--height", "16384", "--quiet", "--out"];
    let mut args = args.to_vec();
    args.push(out.to_str().unwrap());
    let o = run_limited(CH05, &args, 20.0, 8);
    assert_eq!(o.status.code(), Some(1), "{o:?}");
    let err = stderr(&o);
    assert!(err.contains("needs") && err.contains("GB"), "{err}");
    assert!(!out.exists(), "an empty folder was left");
}

/// A finished small path-traced render in `out`, as an earlier run left it.
fn earlier_run(out: &Path) -> (Vec<u8>, Vec<u8>) {
    let o = Command::new(CH05)
        .args(["--integrator", "path", "--width", "4", "--height", "4"])
        .args(["--spp", "1", "--quiet", "--out"])
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    (
        std::fs::read(out.join("image.png")).unwrap(),
        std::fs::read(out.join("summary.json")).unwrap(),
    )
}

#[test]
fn radiance_beyond_what_an_image_holds_is_an_error_at_load_naming_the_field() {
    let out = out_dir("ke");
    let (png, summary) = earlier_run(&out);
    for ke in ["1e39", "1e308", "1e-320"] {
        let scene = box_scene(
            &format!("ke{ke}"),
            &format!("Kd 0.5 0.5 0.5\nKe {ke} 1 1\n"),
        );
        let args = ["--scene", scene.to_str().unwrap(), "--quiet"];
        let mut args = args.to_vec();
        args.extend(SMALL_MLT);
        args.extend(["--out", out.to_str().unwrap()]);
        let o = run_limited(CH05, &args, 30.0, 4);
        assert_eq!(o.status.code(), Some(1), "{ke}: {o:?}");
        let err = stderr(&o);
        assert!(
            err.contains("furnace.mtl:3") && err.contains("Ke"),
            "{ke}: {err}"
        );
        // The earlier run's files are untouched
        assert_eq!(std::fs::read(out.join("image.png")).unwrap(), png);
        assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), summary);
        let _ = std::fs::remove_dir_all(&scene);
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn reflectance_above_one_is_an_error_at_load_naming_the_field() {
    for (mtl, field) in [
        ("Kd 2 2 2\nKe 1 1 1\n", "Kd"),
        ("Kd 0.5 0.5 1.0001\nKe 1 1 1\n", "Kd"),
        ("Ks 2 2 2\nKe 1 1 1\nillum 3\n", "Ks"),
    ] {
        let scene = box_scene("kd2", mtl);
        let o = run_limited(
            CH05,
            &["--scene", scene.to_str().unwrap(), "--integrator", "bdpt"],
            30.0,
            4,
        );
        assert_eq!(o.status.code(), Some(1), "{mtl}: {o:?}");
        let err = stderr(&o);
        assert!(
            err.contains("furnace.mtl:2") && err.contains(field),
            "{err}"
        );
        let _ = std::fs::remove_dir_all(&scene);
    }
}

#[cfg(target_os = "linux")]
#[test]
fn an_output_folder_that_cannot_be_written_is_an_error_before_the_render() {
    // /proc is a folder in which no file can be made, even by root.
    let o = run_limited(
        CH05,
        &[
            "--integrator",
            "path",
            "--spp",
            "1000000",
            "--quiet",
            "--out",
            "/proc",
        ],
        10.0,
        4,
    );
    assert_eq!(o.status.code(), Some(1), "{o:?}");
    assert!(stderr(&o).contains("/proc"), "{}", stderr(&o));
}

#[test]
fn a_budget_that_rounds_to_zero_mutations_is_an_error() {
    let out = out_dir("mpp");
    let o = run_limited(
        CH05,
        &[
            "--mutations-per-pixel",
            "1e-9",
            "--width",
            "8",
            "--height",
            "8",
            "--quiet",
            "--out",
        ]
        .iter()
        .copied()
        .chain([out.to_str().unwrap()])
        .collect::<Vec<_>>(),
        30.0,
        4,
    );
    assert_eq!(o.status.code(), Some(1), "{o:?}");
    assert!(
        stderr(&o).contains("--mutations-per-pixel"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());
}

/// Starts a long render into `out`, sends `sig` after `after_ms`, and returns its output
/// and how long it took to end after the signal.
fn interrupt(args: &[&str], out: &Path, sig: &str, after_ms: u64) -> (Output, Duration) {
    let mut args = args.to_vec();
    args.extend(["--quiet", "--out", out.to_str().unwrap()]);
    let child = spawn(CH05, &args);
    std::thread::sleep(Duration::from_millis(after_ms));
    signal(&child, sig);
    let start = Instant::now();
    let o = wait_within(child, 10.0, &format!("{args:?} after {sig}"));
    (o, start.elapsed())
}

#[cfg(unix)]
#[test]
fn sigterm_and_sigint_stop_the_render_write_it_and_exit_143_and_130() {
    let args = ["--integrator", "path", "--width", "16", "--height", "16"];
    let mut args = args.to_vec();
    args.extend(["--spp", "1000000"]);
    for (sig, code) in [("-TERM", 143), ("-INT", 130)] {
        let out = out_dir(&format!("sig{code}"));
        let (o, latency) = interrupt(&args, &out, sig, 1000);
        assert_eq!(o.status.code(), Some(code), "{sig}: {}", stderr(&o));
        assert!(latency < Duration::from_secs(1), "{sig}: {latency:?}");
        let s = read_summary(&out);
        assert_eq!(s["interrupted"], true);
        assert!(s["spp_done"].as_u64().unwrap() >= 1, "{s}");
        assert!(out.join("image.png").is_file() && out.join("image.exr").is_file());
        let _ = std::fs::remove_dir_all(&out);
    }
}

#[cfg(unix)]
#[test]
fn sigint_during_the_bootstrap_ends_the_run_within_a_second() {
    let out = out_dir("boot");
    let (o, latency) = interrupt(
        &["--bootstrap", "1000000000", "--width", "8", "--height", "8"],
        &out,
        "-INT",
        1000,
    );
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(latency < Duration::from_secs(1), "{latency:?}");
    // No image was made: nothing is written, and no empty folder is left
    assert!(
        !out.exists(),
        "{:?}",
        std::fs::read_dir(&out).map(|d| d.count())
    );
}

#[cfg(unix)]
#[test]
fn an_interrupted_bdpt_render_is_the_image_with_fewer_samples() {
    let size = ["--width", "32", "--height", "32"];
    let reference = out_dir("bdpt-full");
    let o = Command::new(CH05)
        .args(["--integrator", "bdpt", "--spp", "4", "--quiet", "--out"])
        .arg(&reference)
        .args(size)
        .output()
        .unwrap();
    assert!(o.status.success());
    let full: Vec<f64> = read_summary(&reference)["mean_radiance"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m.as_f64().unwrap())
        .collect();
    let out = out_dir("bdpt-cut");
    let mut args = vec!["--integrator", "bdpt", "--spp", "100000"];
    args.extend(size);
    let (o, _) = interrupt(&args, &out, "-INT", 1500);
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let s = read_summary(&out);
    assert!(s["spp_done"].as_u64().unwrap() >= 1, "{s}");
    // Every pixel has its samples: the mean is the scene's (the partial image of a
    // row-by-row render was ~70% of it), within the noise of a few samples per pixel
    for (c, m) in s["mean_radiance"].as_array().unwrap().iter().enumerate() {
        let m = m.as_f64().unwrap();
        assert!(
            (m / full[c] - 1.0).abs() < 0.15,
            "channel {c}: {m} vs {}",
            full[c]
        );
    }
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(&reference);
}

#[cfg(unix)]
#[test]
fn a_killed_run_leaves_no_summary_of_another_run_and_its_temp_files_are_cleaned() {
    let out = out_dir("kill9");
    earlier_run(&out);
    // What a run killed while writing leaves behind
    // (process 4194399 cannot exist: ids stop at 2^22)
    for stale in [".image.png.tmp-4194399-0", ".image.exr.tmp-4194399-x3Yz"] {
        std::fs::write(out.join(stale), b"half a file").unwrap();
    }
    let mut args = vec!["--integrator", "path", "--width", "16", "--height", "16"];
    args.extend([
        "--spp",
        "1000000",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    let child = spawn(CH05, &args);
    std::thread::sleep(Duration::from_millis(1000));
    signal(&child, "-KILL");
    let _ = child.wait_with_output().unwrap();
    // The earlier run's summary no longer sits beside this run's (partial) files
    assert!(!out.join("summary.json").exists());
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.contains(".tmp")), "{names:?}");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn coordinates_beyond_the_renderable_range_are_rejected_for_that_reason() {
    // A camera at 1e308: not "look-at equals origin"
    let scene = box_scene_with(
        "far-camera",
        "Kd 0.5 0.5 0.5\nKe 1 1 1\n",
        &inward_cube_obj(),
        [1e308, 0.0, 0.0],
    );
    let o = run_limited(CH05, &["--scene", scene.to_str().unwrap()], 10.0, 4);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(err.contains("1e30") && !err.contains("look-at"), "{err}");
    let _ = std::fs::remove_dir_all(&scene);
    // Triangles at 1e200: not "zero-area"
    let far: String = inward_cube_obj()
        .lines()
        .map(|l| match l.strip_prefix("v ") {
            Some(v) => {
                let c: Vec<f64> = v.split_whitespace().map(|x| x.parse().unwrap()).collect();
                format!(
                    "v {:e} {:e} {:e}\n",
                    c[0] * 1e200,
                    c[1] * 1e200,
                    c[2] * 1e200
                )
            }
            None => format!("{l}\n"),
        })
        .collect();
    let scene = box_scene_with(
        "far-box",
        "Kd 0.5 0.5 0.5\nKe 1 1 1\n",
        &far,
        [0.1, -0.2, 0.3],
    );
    let o = run_limited(CH05, &["--scene", scene.to_str().unwrap()], 10.0, 4);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(
        err.contains("furnace.obj:3") && err.contains("1e30") && !err.contains("zero-area"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&scene);
}

#[test]
fn a_chapter_that_fails_leaves_no_folder_behind() {
    let out = out_dir("ch03-fail");
    let o = Command::new(env!("CARGO_BIN_EXE_ch03_motion_blur"))
        .args([
            "--width", "4", "--height", "4", "--spp", "1", "--chains", "100000",
        ])
        .args(["--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{o:?}");
    assert!(!out.exists(), "an empty folder was left");
    // ch04 at one pixel: works, or is refused leaving nothing behind
    let out = out_dir("ch04-1x1");
    let o = Command::new(env!("CARGO_BIN_EXE_ch04_exponential"))
        .args(["--width", "1", "--height", "1", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    if o.status.success() {
        read_summary(&out);
    } else {
        assert_eq!(o.status.code(), Some(1), "{o:?}");
        assert!(!out.exists(), "a partial folder was left");
    }
    let _ = std::fs::remove_dir_all(&out);
}
