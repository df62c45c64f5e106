//! `main_with_args` and the real binary's `--stroke A,B --accept --session-out OUT.json` under
//! `xvfb-run` (what `harmseg_rs.view` runs): the scripted stroke's cut is accepted and the session
//! written when the window closes; without `--accept` the session is written with no cuts; a file
//! that cannot be opened exits non-zero and writes nothing.
//!
//! Needs `xvfb-run` and a Vulkan driver (`crates/harmseg-viewer/install-deps.sh`); without them the
//! binary tests fail.

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// One viewer at a time: `xvfb-run -a` races when two start together, and two viewers would
/// share the 2 cores.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn xvfb_run(args: &[&std::ffi::OsStr]) -> Output {
    let _guard = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let have = Command::new("sh").arg("-c").arg("command -v xvfb-run").output().map(|o| o.status.success());
    assert!(
        have.unwrap_or(false),
        "xvfb-run is missing: run crates/harmseg-viewer/install-deps.sh (Debian packages xvfb, xauth, mesa-vulkan-drivers)"
    );
    let t0 = Instant::now();
    let mut child = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1400x900x24", env!("CARGO_BIN_EXE_harmseg-viewer")])
        .args(args)
        .env_remove("WAYLAND_DISPLAY")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting xvfb-run");
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if t0.elapsed() > Duration::from_secs(240) {
            let _ = child.kill();
            panic!("the viewer did not exit within 240 s");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    child.wait_with_output().unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "status {}\nstdout:\n{}\nstderr:\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("harmseg-session-out-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn read_json(p: &Path) -> serde_json::Value {
    let t = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("no session at {}: {e}", p.display()));
    serde_json::from_str(&t).unwrap()
}

/// The demo stroke's ends on the sample (head front to belly front).
fn sample_stroke() -> (usize, usize) {
    let m = harmseg_viewer::sample::teddy();
    (
        harmseg_viewer::app::nearest_vertex(&m, [0.0, 1.62, 0.7]),
        harmseg_viewer::app::nearest_vertex(&m, [0.0, 0.2, 0.75]),
    )
}

#[test]
fn bad_arguments_return_a_failure_status_without_opening_a_window() {
    let args = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    assert_eq!(harmseg_viewer::main_with_args(args(&["--help"])), 0);
    assert_eq!(harmseg_viewer::main_with_args(args(&["--bogus"])), 1);
    assert_eq!(harmseg_viewer::main_with_args(args(&["--accept"])), 1, "--accept needs --stroke");
    assert_eq!(harmseg_viewer::main_with_args(args(&["--session-out"])), 1);
    assert_eq!(harmseg_viewer::main_with_args(args(&["--stroke", "3"])), 1);
    assert_eq!(harmseg_viewer::main_with_args(args(&["a.off", "b.off"])), 1);
}

#[test]
fn scripted_stroke_accepted_and_session_written_on_close() {
    let dir = scratch("accept");
    let out = dir.join("out.json");
    let (a, b) = sample_stroke();
    let ab = format!("{a},{b}");
    let o = xvfb_run(&["--stroke".as_ref(), ab.as_ref(), "--accept".as_ref(), "--session-out".as_ref(), out.as_os_str()]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("harmseg-viewer accepted: 2 parts"), "{}", text(&o));
    let s = read_json(&out);
    assert_eq!(s["format"], "harmseg-session");
    let cuts = s["cuts"].as_array().expect("cuts");
    assert_eq!(cuts.len(), 1, "{s}");
    let stroke: Vec<usize> = serde_json::from_value(cuts[0]["strokes"][0].clone()).unwrap();
    assert_eq!((stroke[0], *stroke.last().unwrap()), (a, b), "the cut's stroke runs from A to B");
    assert_eq!(s["parts"].as_array().map(|p| p.len()), Some(2));
    // Nothing but the session is left in the folder (the write is atomic).
    let names: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names, vec![std::ffi::OsString::from("out.json")]);
}

#[test]
fn without_accept_the_session_is_written_with_no_cuts() {
    let dir = scratch("noaccept");
    let out = dir.join("out.json");
    let (a, b) = sample_stroke();
    let ab = format!("{a},{b}");
    let o = xvfb_run(&["--stroke".as_ref(), ab.as_ref(), "--session-out".as_ref(), out.as_os_str()]);
    assert!(o.status.success(), "{}", text(&o));
    let s = read_json(&out);
    assert_eq!(s["cuts"].as_array().map(|c| c.len()), Some(0), "{s}");
}

#[test]
fn a_file_that_cannot_be_opened_exits_non_zero_and_writes_nothing() {
    let dir = scratch("missing");
    let out = dir.join("out.json");
    let missing = dir.join("no-such-mesh.off");
    let o = xvfb_run(&[missing.as_os_str(), "--stroke".as_ref(), "0,1".as_ref(), "--session-out".as_ref(), out.as_os_str()]);
    assert!(!o.status.success(), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no-such-mesh.off"), "{}", text(&o));
    assert!(!out.exists());
    let png = dir.join("shot.png");
    let o = xvfb_run(&[missing.as_os_str(), "--screenshot".as_ref(), png.as_os_str()]);
    assert!(!o.status.success(), "{}", text(&o));
    assert!(!png.exists());
}
