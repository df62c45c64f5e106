//! Solver routes for about a million vertices (issue 8 item 4; docs/BENCHMARKS.md "A million
//! vertices: routes measured"). Each route runs in its own process (its peak memory is its own)
//! and writes its fields; `compare` cuts every field and compares it with the exact one.
//!
//!     cargo run --release -p harmseg --example million_routes -- exact OUT FINE.off
//!     cargo run --release -p harmseg --example million_routes -- mg OUT COARSEST.off ... FINE.off
//!     cargo run --release -p harmseg --example million_routes -- compare OUT FINE.off
//!
//! The meshes: PSB 161 and its loop subdivisions (benchmarks/bench_speed.py, `igl.loop`), which
//! keep the coarser vertices first. Strokes as in bench_speed.py: 8732 -> 13695, then the vertex
//! of largest x among the first 13,826 to the one nearest their centroid. Parameters:
//! `Params::paper()` (least squares, W = 1000, concavity weights, the strokes' ends constrained).
//! "first stroke" = everything after the mesh is loaded (weights, assembly, ordering or hierarchy,
//! factor, solve); "later stroke" = the second stroke with what does not depend on the stroke kept.

use harmseg::cut::cut_of_field;
use harmseg::field::{stroke_constraints, SolveMethod};
use harmseg::field::multilevel::MultilevelSolver;
use harmseg::{FieldSolver, Mesh, Params};
use std::io::Write;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

#[path = "shared/bench.rs"]
mod bench;
use bench::{bench_strokes, peak_mib};

fn write_field(path: &Path, u: &[f64]) {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    for x in u {
        f.write_all(&x.to_le_bytes()).unwrap();
    }
}

fn read_field(path: &Path) -> Option<Vec<f64>> {
    let b = std::fs::read(path).ok()?;
    Some(b.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect())
}

fn load(path: &str) -> Arc<Mesh> {
    let t = Instant::now();
    let m = Mesh::load(path).unwrap();
    eprintln!("loaded {path}: {} vertices ({:.0} ms)", m.n_vertices(), t.elapsed().as_secs_f64() * 1e3);
    Arc::new(m)
}

const RECORD: [usize; 11] = [0, 1, 2, 3, 4, 6, 8, 12, 16, 24, 32];

fn main() -> harmseg::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let mode = args[1].as_str();
    let out = Path::new(&args[2]);
    std::fs::create_dir_all(out).unwrap();
    // KIND=cotangent|uniform|concavity (default: the paper's concavity).
    let mut p = Params::paper();
    if let Ok(k) = std::env::var("KIND") {
        p.kind = harmseg::WeightKind::parse(&k, 0.5)?;
    }
    let tag = format!("{:?}", p.kind).chars().take(3).collect::<String>().to_lowercase();
    let weight = match p.formulation {
        harmseg::Formulation::LeastSquares { weight } => weight,
        _ => unreachable!(),
    };
    match mode {
        "exact" => {
            let mesh = load(&args[3]);
            let n = mesh.n_vertices();
            let base = peak_mib();
            let ss = bench_strokes(&mesh);
            let t = Instant::now();
            let mut solver = FieldSolver::new(&mesh, p.kind, p.formulation)?;
            solver.set_method(SolveMethod::Update);
            let t_sym = t.elapsed().as_secs_f64();
            solver.factorize(&harmseg::Progress::none())?;
            let t_fac = t.elapsed().as_secs_f64() - t_sym;
            let u1 = solver.solve(&stroke_constraints(&ss[..1]))?;
            let first = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let u2 = solver.solve(&stroke_constraints(&ss[1..]))?;
            let later = t.elapsed().as_secs_f64();
            println!(
                "exact n={n}: first {:.0} ms (assembly+ordering {:.0}, factor {:.0}), later {:.0} ms, factor {:.1}M entries, peak {:.0} MiB (+{:.0} over the loaded mesh)",
                first * 1e3, t_sym * 1e3, t_fac * 1e3, later * 1e3, solver.symbolic().factor_len() as f64 / 1e6, peak_mib(), peak_mib() - base
            );
            write_field(&out.join(format!("exact{tag}_{n}_0.bin")), &u1);
            write_field(&out.join(format!("exact{tag}_{n}_1.bin")), &u2);
        }
        "mg" => {
            let meshes: Vec<Arc<Mesh>> = args[3..].iter().map(|a| load(a)).collect();
            let fine = meshes.last().unwrap().clone();
            let n = fine.n_vertices();
            let base = peak_mib();
            let ss = bench_strokes(&fine);
            let refs: Vec<&Mesh> = meshes.iter().map(|m| m.as_ref()).collect();
            let t = Instant::now();
            let mut ml = MultilevelSolver::new(&refs, p.kind)?;
            if let Some(d) = std::env::var("ML_DEGREE").ok().and_then(|v| v.parse().ok()) {
                ml.degree = d;
            }
            if let Some(l) = std::env::var("ML_LOWER").ok().and_then(|v| v.parse().ok()) {
                ml.lower = l;
            }
            let t_setup = t.elapsed().as_secs_f64();
            println!("mg n={n}: levels {:?}, scales {:?}, setup {:.0} ms", refs.iter().map(|m| m.n_vertices()).collect::<Vec<_>>(), ml.scales(), t_setup * 1e3);
            for (k, s) in ss.iter().enumerate() {
                let t = Instant::now();
                let mut times = Vec::new();
                let mut fields = Vec::new();
                let (_, st) = ml.solve(&stroke_constraints(std::slice::from_ref(s)), weight, 0.0, 32, &RECORD, |it, u| {
                    times.push((it, t.elapsed().as_secs_f64()));
                    fields.push((it, u.to_vec()));
                })?;
                for (it, u) in &fields {
                    write_field(&out.join(format!("mg{tag}_{n}_{k}_{it}.bin")), u);
                }
                let tt: Vec<String> = times.iter().map(|(i, x)| format!("{i}:{:.0}", (x + if k == 0 { t_setup } else { 0.0 }) * 1e3)).collect();
                println!(
                    "  stroke {k}: time (ms, {}) at iterations {}; residuals {:?}",
                    if k == 0 { "first stroke, setup included" } else { "later stroke" },
                    tt.join(" "),
                    st.residuals.iter().map(|r| format!("{r:.1e}")).collect::<Vec<_>>()
                );
            }
            println!("  peak {:.0} MiB (+{:.0} over the loaded meshes)", peak_mib(), peak_mib() - base);
        }
        "compare" => {
            let mesh = load(&args[3]);
            let n = mesh.n_vertices();
            let ss = bench_strokes(&mesh);
            for k in 0..2 {
                let Some(ue) = read_field(&out.join(format!("exact{tag}_{n}_{k}.bin"))) else { continue };
                let se = cut_of_field(&mesh, ue.clone(), &ss[k..k + 1], &p)?;
                for it in RECORD.iter().copied().chain([99]) {
                    let Some(um) = read_field(&out.join(format!("mg{tag}_{n}_{k}_{it}.bin"))) else { continue };
                    let d = ue.iter().zip(&um).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                    let scale = ue.iter().fold(0.0f64, |m, a| m.max(a.abs()));
                    let sm = cut_of_field(&mesh, um, &ss[k..k + 1], &p)?;
                    let same = se.labels.iter().zip(&sm.labels).filter(|(a, b)| a == b).count();
                    println!(
                        "n={n} stroke {k} mg it {it:2}: max|du| {d:.2e} (rel {:.2e}), chosen {} (tau {:.4}) vs exact {} (tau {:.4}), labels {:.3}% identical",
                        d / scale,
                        sm.chosen,
                        sm.values[sm.chosen],
                        se.chosen,
                        se.values[se.chosen],
                        100.0 * same as f64 / se.labels.len() as f64
                    );
                }
            }
        }
        "onering" => {
            let mesh = load(&args[3]);
            let n = mesh.n_vertices();
            let base = peak_mib();
            let ss = bench_strokes(&mesh);
            let refine: Option<usize> = std::env::var("REFINE").ok().and_then(|v| v.parse().ok());
            let t = Instant::now();
            let mut solver = harmseg::field::onering::OneRingSolver::new(&mesh, p.kind)?;
            if let Some(r) = refine {
                solver.refine_steps = r;
            }
            let t_fac = t.elapsed().as_secs_f64();
            let u1 = solver.solve(&stroke_constraints(&ss[..1]), weight)?;
            let first = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let u2 = solver.solve(&stroke_constraints(&ss[1..]), weight)?;
            let later = t.elapsed().as_secs_f64();
            println!(
                "onering n={n} refine {}: first {:.0} ms (assembly+ordering+factor {:.0}), later {:.0} ms, factor {:.1}M entries, peak {:.0} MiB (+{:.0} over the loaded mesh)",
                solver.refine_steps, first * 1e3, t_fac * 1e3, later * 1e3, solver.factor_len() as f64 / 1e6, peak_mib(), peak_mib() - base
            );
            write_field(&out.join(format!("mg{tag}_{n}_0_99.bin")), &u1);
            write_field(&out.join(format!("mg{tag}_{n}_1_99.bin")), &u2);
        }
        "fill" => {
            // Factor entries (AMD, faer's symbolic Cholesky) of three patterns: the two-ring
            // L^T L (the exact route), the one-ring L + L^T, and the augmented least-squares
            // system [[I, L], [L^T, -W^2 C]] (2n unknowns, the quasi-definite route).
            let mesh = load(&args[3]);
            let n = mesh.n_vertices();
            let l = harmseg::laplacian(&mesh, p.kind)?;
            let mut cols: Vec<Vec<usize>> = vec![Vec::new(); 2 * n];
            let mut one: Vec<Vec<usize>> = vec![Vec::new(); n];
            for (i, row) in l.row_iter().enumerate() {
                for &j in row.col_indices() {
                    one[i].push(j);
                    one[j].push(i);
                    cols[n + j].push(i);
                    cols[i].push(n + j);
                }
                cols[i].push(i);
                cols[n + i].push(n + i);
            }
            let ltl = &l.transpose() * &l;
            let two: Vec<Vec<usize>> = ltl.row_iter().map(|r| r.col_indices().to_vec()).collect();
            for (name, mut pat) in [("two-ring L^T L", two), ("one-ring L + L^T", one), ("augmented [[I, L], [L^T, -W^2 C]]", cols)] {
                let m = pat.len();
                let mut cp = vec![0usize];
                let mut ri = Vec::new();
                for c in pat.iter_mut() {
                    c.sort_unstable();
                    c.dedup();
                    ri.extend_from_slice(c);
                    cp.push(ri.len());
                }
                let t = Instant::now();
                let sym = faer::sparse::SymbolicSparseColMat::new_checked(m, m, cp, None, ri);
                let an = faer::sparse::linalg::cholesky::factorize_symbolic_cholesky(sym.as_ref(), faer::Side::Lower, Default::default(), Default::default()).unwrap();
                println!(
                    "fill n={n} {name}: {m} unknowns, factor {:.1}M entries ({:.0} MiB), AMD + symbolic {:.0} ms",
                    an.len_val() as f64 / 1e6,
                    an.len_val() as f64 * 8.0 / (1u64 << 20) as f64,
                    t.elapsed().as_secs_f64() * 1e3
                );
            }
        }
        _ => panic!("mode: exact | mg | compare | fill"),
    }
    Ok(())
}
