//! Hostile and extreme input, signals and interrupted runs, end to end: every case ends
//! promptly with a clear error or a correct result, and no run loses or mixes data.
//!
//! Each test runs a chapter binary with a deadline (a run that would hang is killed and the
//! test fails), and those that could exhaust memory run under an address-space limit.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

#[allow(dead_code)]
mod scenes_for_tests;
use scenes_for_tests::inward_cube_obj;

const CH05: &str = env!("CARGO_BIN_EXE_ch05_mlt");

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("metropolis-rel-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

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

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn read_summary(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json written");
    serde_json::from_str(&text).expect("summary.json is valid JSON")
}

/// A scene folder: the inside of the cube [-1, 1]^3 with the material `mtl` on every wall,
/// the camera inside (or at `origin`).
fn box_scene(name: &str, mtl: &str) -> PathBuf {
    box_scene_with(name, mtl, &inward_cube_obj(), [0.1, -0.2, 0.3])
}

fn box_scene_with(name: &str, mtl: &str, obj: &str, origin: [f64; 3]) -> PathBuf {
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
    let o = run_limited(CH05, &compare, 120.0, 4);
    assert!(o.status.success(), "{}", stderr(&o));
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

#[test]
fn checking_a_chapter_twice_checks_it_once() {
    let o = Command::new(env!("CARGO_BIN_EXE_exercises"))
        .args(["ch01", "ch01"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("0 of 4 exercises pass"), "{text}");
    assert_eq!(text.matches("ch01 (").count(), 1, "{text}");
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
