//! The real `harmseg` binary, end to end: a good run and the bad inputs, each with a clear
//! message on stderr and a non-zero exit code.

use harmseg::mesh::shapes::tube;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_harmseg"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("harmseg-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A capped tube with a neck at z = 2, written as OFF; returns its path and its two apex ids.
fn neck_mesh(dir: &Path) -> (PathBuf, usize, usize) {
    let m = tube(24, 60, 4.0, true, |z| 1.0 - 0.55 * (-((z - 2.0) / 0.35).powi(2)).exp());
    let p = dir.join("neck.off");
    m.save(&p).unwrap();
    (p, m.n_vertices() - 1, m.n_vertices() - 2)
}

fn run(cmd: &mut Command) -> (Output, String, String) {
    let o = cmd.output().expect("the binary runs");
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    (o, out, err)
}

#[test]
fn segment_writes_labels_parts_and_a_session_that_replays() {
    let d = scratch("good");
    let (mesh, top, bottom) = neck_mesh(&d);
    let out = d.join("out");
    let (o, stdout, stderr) =
        run(bin().args(["segment"]).arg(&mesh).args(["--stroke", &top.to_string(), &bottom.to_string(), "-o"]).arg(&out));
    assert!(o.status.success(), "stderr: {stderr}");
    assert!(stdout.contains("2 parts"), "{stdout}");
    assert!(stdout.contains("centre-ness"), "the score table is printed: {stdout}");
    let labels = harmseg::io::read_seg(&out.join("labels.seg")).unwrap();
    let m = harmseg::Mesh::load(&mesh).unwrap();
    assert_eq!(labels.len(), m.n_faces());
    // Each part file holds exactly that part's faces.
    for p in 0..2 {
        let (_, f) = harmseg::io::read_mesh(&out.join(format!("part_{p}.obj"))).unwrap();
        assert_eq!(f.len(), labels.iter().filter(|&&l| l == p).count());
    }
    let (v, f) = harmseg::io::read_mesh(&out.join("colored.ply")).unwrap();
    assert_eq!((v.len(), f.len()), (m.n_vertices(), m.n_faces()));
    // Replay gives the same labels.
    let out2 = d.join("replayed");
    let (o, _, stderr) = run(bin().arg("replay").arg(out.join("session.json")).arg("-o").arg(&out2));
    assert!(o.status.success(), "stderr: {stderr}");
    assert_eq!(harmseg::io::read_seg(&out2.join("labels.seg")).unwrap(), labels);
}

#[test]
fn points_snap_to_the_nearest_vertex() {
    let d = scratch("points");
    let (mesh, _, _) = neck_mesh(&d);
    let (o, stdout, stderr) = run(bin()
        .arg("segment")
        .arg(&mesh)
        .args(["--stroke", "0,0,4.4", "0,0,-0.4", "-o"])
        .arg(d.join("out")));
    assert!(o.status.success(), "stderr: {stderr}");
    assert!(stdout.contains("2 parts"));
}

#[test]
fn info_reports_counts() {
    let d = scratch("info");
    let (mesh, _, _) = neck_mesh(&d);
    let (o, stdout, _) = run(bin().arg("info").arg(&mesh));
    assert!(o.status.success());
    for want in ["vertices: 1466", "faces: 2928", "components: 1", "boundary edges: 0", "euler characteristic: 2"] {
        assert!(stdout.contains(want), "missing '{want}' in {stdout}");
    }
}

fn expect_failure(args: &[&str], mesh: Option<&Path>, words: &[&str]) {
    let mut c = bin();
    c.arg(args[0]);
    if let Some(m) = mesh {
        c.arg(m);
    }
    c.args(&args[1..]);
    let (o, _, stderr) = run(&mut c);
    assert!(!o.status.success(), "{args:?} should fail");
    assert_ne!(o.status.code(), Some(0));
    for w in words {
        assert!(stderr.to_lowercase().contains(&w.to_lowercase()), "{args:?}: stderr lacks '{w}': {stderr}");
    }
}

#[test]
fn bad_input_gives_a_clear_message_and_a_non_zero_exit() {
    let d = scratch("bad");
    let (mesh, top, _) = neck_mesh(&d);
    let out = d.join("out");
    let out = out.to_str().unwrap();
    expect_failure(&["segment", "--stroke", "1", "2", "-o", out], Some(&d.join("missing.off")), &["missing.off", "no such file"]);
    expect_failure(&["segment", "--stroke", "1", "99999", "-o", out], Some(&mesh), &["99999", "out of range"]);
    let t = top.to_string();
    expect_failure(&["segment", "--stroke", &t, &t, "-o", out], Some(&mesh), &["same vertex"]);
    expect_failure(&["segment", "--stroke", "1,2", "3", "-o", out], Some(&mesh), &["x,y,z"]);
    let garbage = d.join("garbage.off");
    std::fs::write(&garbage, "OFF\n3 1 0\n0 0 0\n1 0 0\n").unwrap();
    expect_failure(&["info"], Some(&garbage), &["garbage.off"]);
    expect_failure(&["replay", "-o", out], Some(&d.join("nope.json")), &["nope.json"]);
    // clap's own usage errors are non-zero too.
    expect_failure(&["segment", "-o", out], Some(&mesh), &["--stroke"]);
}

#[test]
fn refine_and_exact_write_the_refined_mesh() {
    let d = scratch("refine");
    let (mesh, top, bottom) = neck_mesh(&d);
    let m = harmseg::Mesh::load(&mesh).unwrap();
    for flag in [vec!["--refine", "1"], vec!["--exact"]] {
        let out = d.join(flag[0].trim_start_matches('-'));
        let (o, stdout, stderr) = run(bin()
            .arg("segment")
            .arg(&mesh)
            .args(["--stroke", &top.to_string(), &bottom.to_string()])
            .args(&flag)
            .arg("-o")
            .arg(&out));
        assert!(o.status.success(), "{flag:?}: {stderr}");
        assert!(stdout.contains("refined mesh"), "{stdout}");
        let (v, f) = harmseg::io::read_mesh(&out.join("refined/colored.ply")).unwrap();
        // (The exact split may add nothing where the isoline runs through a ring of vertices.)
        assert!(v.len() >= m.n_vertices() && f.len() >= m.n_faces());
        if flag[0] == "--refine" {
            assert!(f.len() > m.n_faces());
        }
        assert_eq!(harmseg::io::read_seg(&out.join("refined/labels.seg")).unwrap().len(), f.len());
        assert_eq!(harmseg::io::read_seg(&out.join("labels.seg")).unwrap().len(), m.n_faces());
        // The session replays to the same labels, boundary mode included.
        let (o, _, stderr) = run(bin().arg("replay").arg(out.join("session.json")).arg("-o").arg(out.join("again")));
        assert!(o.status.success(), "{stderr}");
        assert_eq!(
            harmseg::io::read_seg(&out.join("again/labels.seg")).unwrap(),
            harmseg::io::read_seg(&out.join("labels.seg")).unwrap()
        );
    }
    expect_failure(&["segment", "--stroke", "1", "2", "--refine", "1", "--exact", "-o", "x"], Some(&mesh), &["cannot be used"]);
}

/// The neck tube with defects: an unreferenced vertex, a duplicate face, a zero-area face.
fn defective_mesh(dir: &Path) -> (PathBuf, usize, usize) {
    let m = tube(24, 60, 4.0, true, |z| 1.0 - 0.55 * (-((z - 2.0) / 0.35).powi(2)).exp());
    let mut v = m.vertices().to_vec();
    let mut f = m.faces().to_vec();
    f.push(f[10]);
    let mid = {
        let (a, b) = (v[f[0][0]], v[f[0][1]]);
        [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0, (a[2] + b[2]) / 2.0]
    };
    v.push(mid);
    f.push([f[0][0], v.len() - 1, f[0][1]]);
    v.push([9.0, 9.0, 9.0]);
    let p = dir.join("defects.off");
    harmseg::io::write_mesh(&p, &v, &f).unwrap();
    (p, m.n_vertices() - 1, m.n_vertices() - 2)
}

#[test]
fn info_reports_repairs_and_strict_refuses() {
    let d = scratch("repairs");
    let (mesh, _, _) = defective_mesh(&d);
    let (o, stdout, stderr) = run(bin().arg("info").arg(&mesh));
    assert!(o.status.success(), "{stderr}");
    for want in ["faces: 2930", "unreferenced vertices: 2", "duplicate faces: 1", "degenerate faces: 1", "repaired mesh: 1466 vertices, 2928 faces"] {
        assert!(stdout.contains(want), "missing '{want}' in {stdout}");
    }
    expect_failure(&["info", "--strict"], Some(&mesh), &["invalid mesh"]);
}

#[test]
fn labels_of_a_repaired_file_address_its_triangles() {
    let d = scratch("repaired-labels");
    let (mesh, top, bottom) = defective_mesh(&d);
    let out = d.join("out");
    let (o, stdout, stderr) =
        run(bin().arg("segment").arg(&mesh).args(["--stroke", &top.to_string(), &bottom.to_string(), "-o"]).arg(&out));
    assert!(o.status.success(), "stderr: {stderr}");
    assert!(stdout.contains("repaired:"), "{stdout}");
    let labels = harmseg::io::read_seg(&out.join("labels.seg")).unwrap();
    assert_eq!(labels.len(), 2930, "one label per triangle of the file");
    // The duplicate takes its twin's label.
    assert_eq!(labels[2928], labels[10]);
    let (v, f) = harmseg::io::read_mesh(&out.join("colored.ply")).unwrap();
    assert_eq!((v.len(), f.len()), (1468, 2930), "the export is the file's own triangles");
    let out2 = d.join("replayed");
    let (o, _, stderr) = run(bin().arg("replay").arg(out.join("session.json")).arg("-o").arg(&out2));
    assert!(o.status.success(), "stderr: {stderr}");
    assert_eq!(harmseg::io::read_seg(&out2.join("labels.seg")).unwrap(), labels);
    expect_failure(&["segment", "--strict", "--stroke", "0", "5", "-o", "x"], Some(&mesh), &["invalid mesh"]);
}

#[test]
fn negative_coordinates_are_stroke_points() {
    let d = scratch("negative");
    let (mesh, _, _) = neck_mesh(&d);
    let (o, stdout, stderr) = run(bin()
        .arg("segment")
        .arg(&mesh)
        .args(["--stroke", "-0.1,0,4.4", "-0.1,-0.2,-0.4", "-o"])
        .arg(d.join("out")));
    assert!(o.status.success(), "stderr: {stderr}");
    assert!(stdout.contains("2 parts"), "{stdout}");
}

/// Every file triangle around one of `vs` has label `label`.
fn around_have(m: &harmseg::Mesh, labels: &[usize], vs: &[usize], label: usize) -> bool {
    m.file_faces().iter().zip(labels).all(|(t, &l)| !t.iter().any(|v| vs.contains(v)) || l == label)
}

#[test]
fn inside_and_outside_marks_end_on_their_side_and_replay() {
    let d = scratch("marks");
    let (mesh, top, bottom) = neck_mesh(&d);
    let m = harmseg::Mesh::load(&mesh).unwrap();
    // Ring k of the neck tube is at z = 4k / 60, its vertex j is k * 24 + j. The stroke runs from
    // the top apex to the bottom one: the new part is above the neck at z = 2. `low` is below the
    // neck (the cut misses it), `high` and `high2` just above it (the cut takes them).
    let (low, high, high2) = (25 * 24, 36 * 24 + 6, 36 * 24 + 7);
    let (t, b) = (top.to_string(), bottom.to_string());
    let plain = d.join("plain");
    let (o, _, stderr) = run(bin().arg("segment").arg(&mesh).args(["--stroke", &t, &b, "-o"]).arg(&plain));
    assert!(o.status.success(), "stderr: {stderr}");
    let l0 = harmseg::io::read_seg(&plain.join("labels.seg")).unwrap();
    assert!(around_have(&m, &l0, &[low], 0) && around_have(&m, &l0, &[high, high2], 1), "without marks: the other sides");

    // A painted outside mark above the neck, where the cut took it, stays out.
    let only = d.join("outside");
    let painted = format!("{high},{high2}");
    let (o, _, stderr) =
        run(bin().arg("segment").arg(&mesh).args(["--stroke", &t, &b, "--outside", &painted, "-o"]).arg(&only));
    assert!(o.status.success(), "stderr: {stderr}");
    let l1 = harmseg::io::read_seg(&only.join("labels.seg")).unwrap();
    assert!(around_have(&m, &l1, &[high, high2], 0), "the outside mark stays in the rest");

    // A click below the neck goes to the new part (with an outside mark further down); a second
    // stroke, on the rest from the bottom apex up, has its own outside mark.
    let out = d.join("out");
    let lower = format!("{},{}", 15 * 24 + 6, 15 * 24 + 7);
    let (o, stdout, stderr) = run(bin()
        .arg("segment")
        .arg(&mesh)
        .args(["--stroke", &t, &b, "--inside", &low.to_string(), "--outside", &lower])
        .args(["--stroke", &b, &(15 * 24).to_string(), "--outside", &(12 * 24 + 12).to_string(), "-o"])
        .arg(&out));
    assert!(o.status.success(), "stderr: {stderr}");
    assert!(stdout.contains("1 inside and 1 outside marks"), "{stdout}");
    let labels = harmseg::io::read_seg(&out.join("labels.seg")).unwrap();
    assert!(around_have(&m, &labels, &[low], 1), "the inside click is on the new part");
    assert!(around_have(&m, &labels, &[15 * 24 + 6, 15 * 24 + 7], 0), "the outside mark is not");
    assert!(around_have(&m, &labels, &[12 * 24 + 12], 0), "the second cut's outside mark stays in the rest");
    assert_eq!(labels.iter().max(), Some(&2));
    // The session records each cut's marks, and replays to the same labels.
    let doc = std::fs::read_to_string(out.join("session.json")).unwrap();
    let s = harmseg::session::Session::load(&out.join("session.json")).unwrap();
    assert_eq!(s.cuts.len(), 2, "{doc}");
    assert_eq!((s.cuts[0].inside.clone(), s.cuts[0].outside.clone()), (vec![vec![low]], vec![vec![15 * 24 + 6, 15 * 24 + 7]]));
    assert_eq!((s.cuts[1].inside.clone(), s.cuts[1].outside.clone()), (vec![], vec![vec![12 * 24 + 12]]));
    let again = d.join("replayed");
    let (o, _, stderr) = run(bin().arg("replay").arg(out.join("session.json")).arg("-o").arg(&again));
    assert!(o.status.success(), "stderr: {stderr}");
    assert_eq!(harmseg::io::read_seg(&again.join("labels.seg")).unwrap(), labels);

    // Several flags are several marks; --snap takes the snapping cut with its parameters.
    let snap = d.join("snap");
    let (o, _, stderr) = run(bin()
        .arg("segment")
        .arg(&mesh)
        .args(["--stroke", &t, &b, "--inside", &low.to_string(), "--inside", &(24 * 24 + 12).to_string()])
        .args(["--snap", "--reach", "1.5", "-o"])
        .arg(&snap));
    assert!(o.status.success(), "stderr: {stderr}");
    let s = harmseg::session::Session::load(&snap.join("session.json")).unwrap();
    assert_eq!(s.cuts[0].inside, vec![vec![low], vec![24 * 24 + 12]]);
    let p = s.cuts[0].params.as_ref().unwrap();
    assert_eq!(p.boundary, "snap");
    assert_eq!(p.snap.unwrap().reach, 1.5);
    let labels = harmseg::io::read_seg(&snap.join("labels.seg")).unwrap();
    assert!(around_have(&m, &labels, &[low, 24 * 24 + 12], 1));
}

#[test]
fn bad_marks_give_a_message_naming_the_mark() {
    let d = scratch("bad-marks");
    let (mesh, top, bottom) = neck_mesh(&d);
    let out = d.join("out");
    let out = out.to_str().unwrap();
    let (t, b) = (top.to_string(), bottom.to_string());
    expect_failure(&["segment", "--inside", "5", "--stroke", &t, &b, "-o", out], Some(&mesh), &["--inside 5", "before any --stroke"]);
    expect_failure(&["segment", "--stroke", &t, &b, "--inside", "-1", "-o", out], Some(&mesh), &["inside mark 0", "not a vertex id"]);
    expect_failure(&["segment", "--stroke", &t, &b, "--outside", "3,x", "-o", out], Some(&mesh), &["outside mark 0", "'x'"]);
    expect_failure(
        &["segment", "--stroke", &t, &b, "--inside", "7", "--inside", "99999", "-o", out],
        Some(&mesh),
        &["stroke 1", "inside mark 1", "99999", "out of range"],
    );
    expect_failure(&["segment", "--stroke", &t, &b, "--inside", "300", "--outside", "300", "-o", out], Some(&mesh), &["both"]);
    expect_failure(&["segment", "--stroke", &t, &b, "--refine", "1", "--snap", "-o", out], Some(&mesh), &["--snap"]);
    expect_failure(&["segment", "--stroke", &t, &b, "--reach", "2", "-o", out], Some(&mesh), &["--snap"]);
}

/// The boundary mode: the library's default (the snapping cut) with the measured preset, the
/// isoline under `--preset paper` and with `--as-cut`, as each session records it; and the labels
/// are the library's for that mode.
#[test]
fn the_boundary_mode_follows_the_preset_and_the_flags() {
    let d = scratch("modes");
    let (mesh, top, bottom) = neck_mesh(&d);
    let m = std::sync::Arc::new(harmseg::Mesh::load(&mesh).unwrap());
    let cases: [(&[&str], harmseg::Boundary, harmseg::Params); 4] = [
        (&[], harmseg::Boundary::snap(), harmseg::Params::default()),
        (&["--as-cut"], harmseg::Boundary::AsCut, harmseg::Params::default()),
        (&["--preset", "paper"], harmseg::Boundary::AsCut, harmseg::Params::paper()),
        (&["--preset", "paper", "--snap"], harmseg::Boundary::snap(), harmseg::Params::paper()),
    ];
    for (i, (flags, boundary, params)) in cases.into_iter().enumerate() {
        let out = d.join(format!("out{i}"));
        let (o, _, stderr) = run(bin()
            .args(["segment"])
            .arg(&mesh)
            .args(["--stroke", &top.to_string(), &bottom.to_string()])
            .args(flags)
            .arg("-o")
            .arg(&out));
        assert!(o.status.success(), "{flags:?}: {stderr}");
        let session = harmseg::session::Session::load(&out.join("session.json")).unwrap();
        let r = session.replay().unwrap();
        assert_eq!(r.cuts()[0].boundary, boundary, "{flags:?}");
        let mut lib = harmseg::Segmenter::new(m.clone(), params).unwrap();
        lib.boundary = boundary;
        lib.add_stroke(&[top, bottom]).unwrap();
        assert_eq!(harmseg::io::read_seg(&out.join("labels.seg")).unwrap(), lib.labels(), "{flags:?}");
    }
    let (o, _, stderr) = run(bin().args(["segment"]).arg(&mesh).args(["--stroke", "0", "5", "--as-cut", "--snap", "-o"]).arg(d.join("x")));
    assert!(!o.status.success() && stderr.contains("--as-cut"), "{stderr}");
}

/// `segment` with one stroke from `top` to `bottom` and `flags` into `out`: the parameters its
/// session's replay cut with.
fn cut_params(mesh: &Path, top: usize, bottom: usize, flags: &[&str], out: &Path) -> harmseg::Params {
    let (o, _, stderr) = run(bin()
        .args(["segment"])
        .arg(mesh)
        .args(["--stroke", &top.to_string(), &bottom.to_string()])
        .args(flags)
        .arg("-o")
        .arg(out));
    assert!(o.status.success(), "{flags:?}: {stderr}");
    let session = harmseg::session::Session::load(&out.join("session.json")).unwrap();
    session.replay().unwrap().cuts()[0].params.clone()
}

/// `--sigma` and `--weight` refine the preset's weights and field (the paper's concavity weights,
/// least squares), and are refused where they would not apply, never ignored (issue 17).
#[test]
fn sigma_and_weight_apply_to_the_preset_or_are_refused() {
    let d = scratch("sigma");
    let (mesh, top, bottom) = neck_mesh(&d);
    let stroke = ["--stroke".to_string(), top.to_string(), bottom.to_string()];
    let params_of = |flags: &[&str], name: &str| cut_params(&mesh, top, bottom, flags, &d.join(name));
    let p = params_of(&["--preset", "paper", "--sigma", "0.3", "--weight", "50"], "a");
    assert_eq!(p.kind, harmseg::WeightKind::Concavity { sigma: 0.3 });
    assert_eq!(p.formulation, harmseg::Formulation::LeastSquares { weight: 50.0 });
    let p = params_of(&["--kind", "concavity", "--sigma", "0.2"], "b");
    assert_eq!(p.kind, harmseg::WeightKind::Concavity { sigma: 0.2 });
    for (flags, word) in [
        (&["--sigma", "0.3"][..], "--kind concavity"),
        (&["--preset", "paper", "--kind", "cotangent", "--sigma", "0.3"][..], "--kind concavity"),
        (&["--preset", "paper", "--formulation", "dirichlet", "--weight", "5"][..], "least_squares"),
    ] {
        let (o, _, stderr) = run(bin().args(["segment"]).arg(&mesh).args(&stroke).args(flags).arg("-o").arg(d.join("x")));
        assert!(!o.status.success() && stderr.contains(word), "{flags:?}: {stderr}");
    }
}

/// `replay --mesh FILE` replays on another copy of the mesh (elsewhere, under another name); a
/// session whose labels differ in a few triangles opens with a warning that counts them, and
/// `--strict` refuses it.
#[test]
fn replay_on_another_copy_of_the_mesh_warns_of_differing_labels_and_strict_refuses() {
    let d = scratch("replay-mesh");
    let (mesh, top, bottom) = neck_mesh(&d);
    let out = d.join("out");
    let (o, _, stderr) =
        run(bin().args(["segment"]).arg(&mesh).args(["--stroke", &top.to_string(), &bottom.to_string(), "-o"]).arg(&out));
    assert!(o.status.success(), "stderr: {stderr}");
    let labels = harmseg::io::read_seg(&out.join("labels.seg")).unwrap();
    // The mesh moves away: the session's path no longer opens, --mesh gives the copy.
    let copy = d.join("elsewhere").join("copy.off");
    std::fs::create_dir_all(copy.parent().unwrap()).unwrap();
    std::fs::rename(&mesh, &copy).unwrap();
    let (o, _, stderr) = run(bin().arg("replay").arg(out.join("session.json")).arg("-o").arg(d.join("no")));
    assert!(!o.status.success(), "replayed without its mesh file");
    assert!(stderr.contains("neck.off"), "{stderr}");
    let again = d.join("again");
    let (o, _, stderr) = run(bin().arg("replay").arg(out.join("session.json")).arg("--mesh").arg(&copy).arg("-o").arg(&again));
    assert!(o.status.success(), "stderr: {stderr}");
    assert!(!stderr.contains("warning"), "an exact replay warns: {stderr}");
    assert_eq!(harmseg::io::read_seg(&again.join("labels.seg")).unwrap(), labels);
    // The session written again points at the copy.
    let written = harmseg::session::Session::load(&again.join("session.json")).unwrap();
    assert_eq!(written.mesh_path().unwrap().canonicalize().unwrap(), copy.canonicalize().unwrap());
    // A few triangles relabelled in the saved session: a warning with the count, or --strict refuses.
    let path = out.join("session.json");
    let mut json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let n = json["labels"].as_array().unwrap().len();
    for f in 0..3 {
        let l = json["labels"][f].as_u64().unwrap();
        json["labels"][f] = serde_json::json!(1 - l);
    }
    std::fs::write(&path, serde_json::to_string(&json).unwrap()).unwrap();
    let (o, _, stderr) = run(bin().arg("replay").arg(&path).arg("--mesh").arg(&copy).arg("-o").arg(d.join("warned")));
    assert!(o.status.success(), "stderr: {stderr}");
    assert!(stderr.contains(&format!("warning: 3 of {n} triangles")), "{stderr}");
    assert_eq!(harmseg::io::read_seg(&d.join("warned").join("labels.seg")).unwrap(), labels, "the replayed labels are written");
    let (o, _, stderr) = run(bin().arg("replay").arg(&path).arg("--mesh").arg(&copy).arg("--strict").arg("-o").arg(d.join("strict")));
    assert!(!o.status.success(), "--strict opened a differing replay");
    assert!(stderr.contains(&format!("3 of {n} triangles differ")), "{stderr}");
}

/// Every field of the library's `Params` has a flag, and each reaches the session's parameters
/// (the ones the replay uses); a bad value is refused with its name.
#[test]
fn every_params_field_has_a_flag_that_reaches_the_cut() {
    let d = scratch("params-flags");
    let (mesh, top, bottom) = neck_mesh(&d);
    let params_of = |flags: &[&str], name: &str| cut_params(&mesh, top, bottom, flags, &d.join(name));
    let base = params_of(&[], "base");
    assert_eq!(base, harmseg::Params::default());
    let p = params_of(
        &[
            "--isolines", "9", "--kind", "uniform", "--formulation", "dirichlet", "--t", "3.5", "--score-sigma", "1.5",
            "--exclude-ends=false", "--end-fraction", "0.2", "--marks-in-field",
        ],
        "all",
    );
    assert_eq!(p.n_isolines, 9);
    assert_eq!(p.kind, harmseg::WeightKind::Uniform);
    assert_eq!(p.formulation, harmseg::Formulation::Dirichlet);
    assert_eq!(p.t, Some(3.5));
    assert_eq!(p.score_sigma, 1.5);
    assert!(!p.exclude_ends && base.exclude_ends, "--exclude-ends=false did not override the preset");
    assert_eq!(p.end_fraction, 0.2);
    assert!(p.marks_in_field);
    let paper = params_of(&["--preset", "paper", "--exclude-ends"], "paper");
    assert!(paper.exclude_ends && !harmseg::Params::paper().exclude_ends);
    let out = d.join("bad");
    let out = out.to_str().unwrap();
    let (t, b) = (top.to_string(), bottom.to_string());
    expect_failure(&["segment", "--stroke", &t, &b, "--score-sigma", "0", "-o", out], Some(&mesh), &["score_sigma"]);
    expect_failure(&["segment", "--stroke", &t, &b, "--t", "nan", "-o", out], Some(&mesh), &["t must be finite"]);
}
