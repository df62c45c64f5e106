//! Orderings of the one-ring matrix `M` (the field's factor from 100,000 vertices, METHOD.md 4
//! through `field/onering.rs`): fill, ordering time and numeric factorization time of faer's AMD
//! against nested dissection (`field/ordering.rs`) and against dissection down to pieces of
//! about LEAF vertices, each then ordered by AMD.
//!
//!     cargo run --release -p harmseg --features experiments --example ordering_fill -- MESH.off [LEAF...]
//!
//! `FILL_ONLY=1` skips the numeric factorizations; `ND_ONLY=1` skips AMD; `OURS_ONLY=1` times only ours, on all threads,
//! twice; `RELAX=N:Z,...` (`max` for no bound) sets faer's supernode amalgamation for the AMD
//! analysis (its default: `4:1.0,16:0.8,48:0.1,max:0.05`).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Par, Side};
use harmseg::Mesh;
use std::time::Instant;

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// The one-ring pattern (both triangles and the diagonal) and `M`'s values: the graph Laplacian
/// plus `mu` on the diagonal, positive definite, of the same pattern as the solver's.
fn one_ring(mesh: &Mesh) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
    let n = mesh.n_vertices();
    let (mut cp, mut ri, mut val) = (vec![0], Vec::new(), Vec::new());
    for i in 0..n {
        let nb = mesh.neighbours(i);
        let mut put = false;
        for &j in nb {
            if !put && j > i {
                ri.push(i);
                val.push(nb.len() as f64 + 1.0);
                put = true;
            }
            ri.push(j);
            val.push(-1.0);
        }
        if !put {
            ri.push(i);
            val.push(nb.len() as f64 + 1.0);
        }
        cp.push(ri.len());
    }
    (cp, ri, val)
}

/// `M * M` (`M` symmetric, CSC with both triangles): the two-ring pattern of the least-squares
/// normal matrix, for `TWO_RING=1`.
fn square(n: usize, cp: &[usize], ri: &[usize], val: &[f64]) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
    let (mut ocp, mut ori, mut oval) = (vec![0], Vec::new(), Vec::new());
    let mut acc = vec![0.0f64; n];
    let mut mark = vec![usize::MAX; n];
    let mut cols = Vec::new();
    for j in 0..n {
        cols.clear();
        for p in cp[j]..cp[j + 1] {
            let (k, a) = (ri[p], val[p]);
            for q in cp[k]..cp[k + 1] {
                let i = ri[q];
                if mark[i] != j {
                    mark[i] = j;
                    acc[i] = 0.0;
                    cols.push(i);
                }
                acc[i] += val[q] * a;
            }
        }
        cols.sort_unstable();
        for &i in &cols {
            ori.push(i);
            oval.push(acc[i]);
        }
        ocp.push(ori.len());
    }
    (ocp, ori, oval)
}

/// Multiply-adds of the factorization, about: the squares of the columns' counts below the diagonal.
fn gflop(sym: &SymbolicCholesky<usize>) -> f64 {
    let SymbolicCholeskyRaw::Supernodal(sn) = sym.raw() else { return f64::NAN };
    let mut f = 0.0;
    for s in 0..sn.n_supernodes() {
        let (w, p) = (sn.supernode_end()[s] - sn.supernode_begin()[s], sn.supernode(s).pattern().len());
        for j in 0..w {
            let below = (w - j - 1 + p) as f64;
            f += below * below;
        }
    }
    f / 1e9
}

fn numeric(sym: &SymbolicCholesky<usize>, pat: &SymbolicSparseColMat<usize>, val: &[f64]) -> String {
    if std::env::var("OURS_ONLY").is_ok() {
        return format!("ours {:.0} ms, {:.0} ms", ours(sym, pat, val, true), ours(sym, pat, val, true));
    }
    let mut out = Vec::new();
    for _ in 0..2 {
        out.push(format!(
            "faer {:.0} ms ({:.0} ms on one thread), ours {:.0} ms ({:.0} ms on one thread)",
            numeric_with(sym, pat, val, Par::rayon(0)),
            numeric_with(sym, pat, val, Par::Seq),
            ours(sym, pat, val, true),
            ours(sym, pat, val, false)
        ));
    }
    out.join("; ")
}

/// `harmseg::field::factor` on `sym`'s supernodal structure.
fn ours(sym: &SymbolicCholesky<usize>, pat: &SymbolicSparseColMat<usize>, val: &[f64], parallel: bool) -> f64 {
    let SymbolicCholeskyRaw::Supernodal(sn) = sym.raw() else { return f64::NAN };
    let (fwd, inv) = sym.perm().unwrap().arrays();
    let n = fwd.len();
    let mut super_of_row = vec![0u32; n];
    for s in 0..sn.n_supernodes() {
        super_of_row[sn.supernode_begin()[s]..sn.supernode_end()[s]].fill(s as u32);
    }
    let t = Instant::now();
    let lower = harmseg::field::factor::LowerColumns::permuted(pat.col_ptr(), pat.row_idx(), val, fwd, inv);
    // Fresh room, faulted in by the factorization's threads as in the solver.
    let mut l = Vec::with_capacity(sym.len_val());
    harmseg::field::factor::factorize_into(sn, &super_of_row, &lower, parallel, &mut l).unwrap();
    ms(t)
}

fn numeric_with(sym: &SymbolicCholesky<usize>, pat: &SymbolicSparseColMat<usize>, val: &[f64], par: Par) -> f64 {
    let t = Instant::now();
    let mut factor = vec![0.0; sym.len_val()];
    let mat = SparseColMatRef::new(pat.as_ref(), val);
    let mut buf = MemBuffer::new(sym.factorize_numeric_llt_scratch::<f64>(par, Default::default()));
    sym.factorize_numeric_llt(&mut factor, mat, Side::Lower, Default::default(), par, MemStack::new(&mut buf), Default::default()).unwrap();
    ms(t)
}

fn main() -> harmseg::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let mesh = Mesh::load(args.get(1).expect("MESH.off"))?;
    let n = mesh.n_vertices();
    let (cp, ri, val) = one_ring(&mesh);
    let (cp, ri, val) = if std::env::var("TWO_RING").is_ok() { square(n, &cp, &ri, &val) } else { (cp, ri, val) };
    let pat = SymbolicSparseColMat::new_checked(n, n, cp.clone(), None, ri.clone());
    let t = Instant::now();
    let relax: Option<Vec<(usize, f64)>> = std::env::var("RELAX").ok().map(|r| {
        r.split(',').map(|p| { let (a, b) = p.split_once(':').unwrap(); (if a == "max" { usize::MAX } else { a.parse().unwrap() }, b.parse().unwrap()) }).collect()
    });
    let mut params: faer::sparse::linalg::cholesky::CholeskySymbolicParams<'_> = Default::default();
    if let Some(r) = &relax {
        params.supernodal_params = faer::sparse::linalg::SymbolicSupernodalParams { relax: Some(r) };
    }
    let quick = std::env::var("FILL_ONLY").is_ok();
    let num = |sym: &SymbolicCholesky<usize>| if quick { String::from("-") } else { numeric(sym, &pat, &val) };
    if std::env::var("ND_ONLY").is_err() {
        let amd = factorize_symbolic_cholesky(pat.as_ref(), Side::Lower, SymmetricOrdering::Amd, params).unwrap();
        let ta = ms(t);
        if let SymbolicCholeskyRaw::Supernodal(sn) = amd.raw() { println!("supernodes {}", sn.n_supernodes()); }
        println!("{n} vertices: AMD: factor {} entries, {:.1} G multiply-adds, ordering+symbolic {ta:.0} ms, numeric {}", amd.len_val(), gflop(&amd), num(&amd));
        drop(amd);
    }
    // 0: nested dissection to the end; otherwise dissection to pieces of that size, then AMD.
    let leaves: Vec<usize> = args[2..].iter().filter_map(|s| s.parse().ok()).collect();
    for leaf in leaves {
        let t = Instant::now();
        let (fwd, inv) = if leaf == 0 {
            harmseg::field::ordering::nested_dissection(n, &cp, &ri)
        } else {
            harmseg::field::ordering::dissection_then_amd(n, &cp, &ri, leaf)
        };
        let to = ms(t);
        let perm = PermRef::new_checked(&fwd, &inv, n);
        let t = Instant::now();
        let nd = factorize_symbolic_cholesky(pat.as_ref(), Side::Lower, SymmetricOrdering::Custom(perm), Default::default()).unwrap();
        let ts = ms(t);
        println!(
            "{n} vertices: ND leaf {leaf}: factor {} entries, {:.1} G multiply-adds, ordering {to:.0} ms, symbolic {ts:.0} ms, numeric {}",
            nd.len_val(),
            gflop(&nd),
            num(&nd)
        );
    }
    Ok(())
}
