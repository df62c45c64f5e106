//! The real binary under `xvfb-run`: it starts on the sample, cuts the head off (`--demo-cut`),
//! saves a screenshot of its window (`--screenshot`) and quits. The image must not be blank and
//! must show both parts' colors.
//!
//! Needs `xvfb-run` (Debian `xvfb`, `xauth`) and a Vulkan driver (`mesa-vulkan-drivers`):
//! `crates/harmseg-viewer/install-deps.sh` installs them. Without them the test fails.

use std::time::Instant;

mod common;
use common::xvfb_run;

/// Fraction of pixels whose chromaticity matches `c` (shading scales a color; the match is on
/// r:g:b ratios, for pixels neither too dark nor washed out).
fn color_fraction(img: &image::RgbaImage, c: [u8; 3]) -> f64 {
    let cs = c.map(|x| x as f32);
    let csum = cs[0] + cs[1] + cs[2];
    let cn = cs.map(|x| x / csum);
    let mut n = 0usize;
    for p in img.pixels() {
        let v = [p.0[0] as f32, p.0[1] as f32, p.0[2] as f32];
        let s = v[0] + v[1] + v[2];
        if s < 90.0 {
            continue;
        }
        let vn = v.map(|x| x / s);
        if (0..3).all(|k| (vn[k] - cn[k]).abs() < 0.035) {
            n += 1;
        }
    }
    n as f64 / (img.width() * img.height()) as f64
}

#[test]
fn real_binary_under_xvfb_takes_a_screenshot_with_the_mesh_colors() {
    let dir = std::env::temp_dir().join(format!("harmseg-xvfb-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("viewer.png");
    let _ = std::fs::remove_file(&png);
    let t0 = Instant::now();
    let out = xvfb_run(None, &["--screenshot".as_ref(), png.as_os_str(), "--demo-cut".as_ref()]);
    let status = out.status;
    let stderr = String::from_utf8_lossy(&out.stderr);
    println!("viewer exited with {status} after {:.1} s", t0.elapsed().as_secs_f64());
    assert!(
        status.success(),
        "the viewer failed: {status}\nstdout:\n{}\nstderr:\n{stderr}",
        String::from_utf8_lossy(&out.stdout)
    );
    let img = image::open(&png)
        .unwrap_or_else(|e| panic!("no screenshot at {}: {e}\nstderr:\n{stderr}", png.display()))
        .to_rgba8();
    assert!(img.width() >= 640 && img.height() >= 400, "{}x{}", img.width(), img.height());

    // Not blank: many distinct colors and a spread of brightness.
    let mut distinct = std::collections::HashSet::new();
    let (mut lo, mut hi) = (255u8, 0u8);
    for p in img.pixels() {
        distinct.insert([p.0[0] >> 3, p.0[1] >> 3, p.0[2] >> 3]);
        let l = ((p.0[0] as u32 + p.0[1] as u32 + p.0[2] as u32) / 3) as u8;
        lo = lo.min(l);
        hi = hi.max(l);
    }
    assert!(distinct.len() > 200, "the screenshot looks blank ({} colors)", distinct.len());
    assert!(hi - lo > 100, "no contrast ({lo}..{hi})");

    // The mesh's colors: the body (part 0) and the cut-off head (part 1).
    let body = color_fraction(&img, harmseg_viewer::palette::part_color_u8(0));
    let head = color_fraction(&img, harmseg_viewer::palette::part_color_u8(1));
    println!("part colors: body {:.2}% of pixels, head {:.2}%", body * 100.0, head * 100.0);
    assert!(body > 0.02, "the body's color covers only {:.3}% of the screenshot", body * 100.0);
    assert!(head > 0.005, "the head's color covers only {:.3}% of the screenshot", head * 100.0);
}
