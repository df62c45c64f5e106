//! The real viewer binary under `xvfb-run`, for the tests that open a window.
//!
//! The status a test sees is the viewer's own, not `xvfb-run`'s. `xvfb-run` can exit 5 after the
//! viewer exited cleanly when it fails to remove its temporary directory ("problem while cleaning
//! up temporary directory"): seen once in CI, with the viewer's status 2 as the test expected. So
//! the viewer runs under `sh`, which writes its status to a file, and each run gets a fresh
//! `TMPDIR` of its own for `xvfb-run`'s files.

use std::path::Path;
use std::process::{Command, ExitStatus, Output, Stdio};
use std::time::{Duration, Instant};

/// One viewer at a time: `xvfb-run -a` races when two start together, and two viewers would
/// share the 2 cores.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// How long a viewer may run before the test fails.
const LIMIT: Duration = Duration::from_secs(240);

/// Runs `harmseg-viewer ARGS` under `xvfb-run` in `cwd` (the test's own directory when `None`)
/// and returns its output, with the viewer's exit status. Panics when `xvfb-run` is missing, when
/// the viewer runs past 240 s, or when it never ran (then `xvfb-run`'s own output is shown).
pub fn xvfb_run(cwd: Option<&Path>, args: &[&std::ffi::OsStr]) -> Output {
    let _guard = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let have = Command::new("sh").arg("-c").arg("command -v xvfb-run").output().map(|o| o.status.success());
    assert!(
        have.unwrap_or(false),
        "xvfb-run is missing: run crates/harmseg-viewer/install-deps.sh (Debian packages xvfb, xauth, mesa-vulkan-drivers)"
    );
    static RUN: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = RUN.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = std::env::temp_dir().join(format!("harmseg-xvfb-run-{}-{k}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).unwrap();
    let status_file = tmp.join("viewer-status");

    let t0 = Instant::now();
    let mut cmd = Command::new("xvfb-run");
    cmd.args(["-a", "-s", "-screen 0 1400x900x24", "sh", "-c", "\"$@\"; echo $? > \"$HARMSEG_TEST_STATUS\"", "sh"])
        .arg(env!("CARGO_BIN_EXE_harmseg-viewer"))
        .args(args)
        .env("TMPDIR", &tmp)
        .env("HARMSEG_TEST_STATUS", &status_file)
        // Wayland would be preferred if a compositor were around; force X11 under Xvfb.
        .env_remove("WAYLAND_DISPLAY")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    if let Some(dir) = cwd {
        cmd.current_dir(dir);
    }
    let mut child = cmd.spawn().expect("starting xvfb-run");
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if t0.elapsed() > LIMIT {
            let _ = child.kill();
            panic!("the viewer did not exit within {} s", LIMIT.as_secs());
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let mut out = child.wait_with_output().unwrap();
    let code = std::fs::read_to_string(&status_file).ok().and_then(|s| s.trim().parse::<i32>().ok());
    let _ = std::fs::remove_dir_all(&tmp);
    let Some(code) = code else {
        panic!(
            "the viewer never ran: xvfb-run exited with {}\nstdout:\n{}\nstderr:\n{}",
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    };
    // A wait status as the shell reports it: 128 + N after signal N.
    use std::os::unix::process::ExitStatusExt;
    out.status = if code > 128 { ExitStatus::from_raw(code - 128) } else { ExitStatus::from_raw(code << 8) };
    out
}
