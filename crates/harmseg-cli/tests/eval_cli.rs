//! `harmseg eval` end to end on two models of a small benchmark folder (the PSB layout), and its
//! bad inputs.

use harmseg::mesh::shapes::tube;
use std::path::PathBuf;
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_harmseg"))
}

/// Two models (ids 1 and 21: categories Human and Cup), each with two human segmentations of a
/// tube with two necks.
fn tiny_psb(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("harmseg-cli-eval-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    let m = tube(24, 90, 6.0, true, |z| {
        1.0 - 0.5 * (-((z - 1.5) / 0.3).powi(2)).exp() - 0.5 * (-((z - 4.5) / 0.3).powi(2)).exp()
    });
    let v = m.vertices();
    let zs: Vec<f64> = m
        .faces()
        .iter()
        .map(|t| (v[t[0]][2] + v[t[1]][2] + v[t[2]][2]) / 3.0)
        .collect();
    let three: Vec<usize> = zs
        .iter()
        .map(|&z| {
            if z < 1.5 {
                0
            } else if z < 4.5 {
                1
            } else {
                2
            }
        })
        .collect();
    let two: Vec<usize> = zs.iter().map(|&z| (z >= 4.5) as usize).collect();
    for id in [1usize, 21] {
        std::fs::create_dir_all(d.join("off")).unwrap();
        let sd = d.join("seg").join(id.to_string());
        std::fs::create_dir_all(&sd).unwrap();
        m.save(d.join("off").join(format!("{id}.off"))).unwrap();
        harmseg::io::write_seg(&sd.join(format!("{id}_0.seg")), &three).unwrap();
        harmseg::io::write_seg(&sd.join(format!("{id}_1.seg")), &two).unwrap();
    }
    d
}

#[test]
fn eval_runs_end_to_end_on_two_models() {
    let psb = tiny_psb("e2e");
    let mut outs = Vec::new();
    for (run, jobs) in [("a", "1"), ("b", "2")] {
        let out = psb.join(format!("out-{run}"));
        let o = bin()
            .args(["eval", "--psb"])
            .arg(&psb)
            .args([
                "--ids",
                "1,21",
                "--variant",
                "default,paper",
                "--protocol",
                "corrective",
                "--jobs",
                jobs,
                "-o",
            ])
            .arg(&out)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{stderr}");
        assert!(stderr.contains("100% models"), "a progress bar: {stderr}");
        outs.push(out);
    }
    let read = |p: &PathBuf, n: &str| std::fs::read_to_string(p.join(n)).unwrap();
    for n in ["results.csv", "models.csv", "categories.csv", "summary.md"] {
        // The same files whatever the number of threads.
        assert_eq!(read(&outs[0], n), read(&outs[1], n), "{n}");
    }
    let results = read(&outs[0], "results.csv");
    let head: Vec<&str> = results.lines().next().unwrap().split(',').collect();
    assert_eq!(
        &head[..5],
        ["model", "category", "seg", "variant", "protocol"]
    );
    assert_eq!(
        results.lines().count(),
        1 + 2 * 2 * 2,
        "models x segmentations x variants"
    );
    let ri = head.iter().position(|&c| c == "rand_index_error").unwrap();
    let nos = head.iter().position(|&c| c == "nos90").unwrap();
    for line in results.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        let x: f64 = cells[ri].parse().unwrap();
        assert!((0.0..=1.0).contains(&x), "{line}");
        let n: f64 = cells[nos].parse().unwrap();
        assert!((1.0..=5.0).contains(&n), "{line}");
    }
    let summary = read(&outs[0], "summary.md");
    assert!(
        summary.contains("2 models, 4 human segmentations, protocol `corrective`"),
        "{summary}"
    );
    assert!(
        summary.contains("| Human |") && summary.contains("| Cup |"),
        "{summary}"
    );
    let _ = std::fs::remove_dir_all(&psb);
}

#[test]
fn eval_refuses_unknown_variants_protocols_and_missing_data() {
    let psb = tiny_psb("bad");
    let out = psb.join("out");
    for (args, msg) in [
        (vec!["--variant", "nonsense"], "unknown variant 'nonsense'"),
        (vec!["--variant", "paper:kind=cubic"], "cubic"),
        (vec!["--ids", "7"], "7.off"),
    ] {
        let o = bin()
            .args(["eval", "--psb"])
            .arg(&psb)
            .args(&args)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && stderr.contains(msg),
            "{args:?}: {stderr}"
        );
    }
    let o = bin()
        .args(["eval", "--psb"])
        .arg(&psb)
        .args(["--protocol", "two-strokes", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let _ = std::fs::remove_dir_all(&psb);
}
