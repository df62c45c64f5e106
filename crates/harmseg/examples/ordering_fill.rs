//! Fill of the least-squares Cholesky factor with AMD against nested dissection.
//!
//!     cargo run --release -p harmseg --example ordering_fill -- MESH.off

use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, SymmetricOrdering};
use faer::sparse::SymbolicSparseColMat;
use faer::perm::PermRef;
use faer::Side;
use harmseg::{laplacian, Mesh, WeightKind};
use std::time::Instant;

fn main() -> harmseg::Result<()> {
    let path = std::env::args().nth(1).expect("MESH.off");
    let mesh = Mesh::load(&path)?;
    let n = mesh.n_vertices();
    let l = laplacian(&mesh, WeightKind::default())?;
    let ltl = &l.transpose() * &l;
    let (cp, ri, _) = ltl.disassemble();
    let pat = SymbolicSparseColMat::new_checked(n, n, cp.clone(), None, ri.clone());
    let t = Instant::now();
    let amd = factorize_symbolic_cholesky(pat.as_ref(), Side::Lower, SymmetricOrdering::Amd, Default::default()).unwrap();
    println!("{n} vertices: AMD factor {} entries, symbolic {:.0} ms", amd.len_val(), t.elapsed().as_secs_f64() * 1e3);
    let t = Instant::now();
    let (fwd, inv) = harmseg::field::ordering::nested_dissection(n, &cp, &ri);
    let tnd = t.elapsed().as_secs_f64() * 1e3;
    let perm = PermRef::new_checked(&fwd, &inv, n);
    let t = Instant::now();
    let nd = factorize_symbolic_cholesky(pat.as_ref(), Side::Lower, SymmetricOrdering::Custom(perm), Default::default()).unwrap();
    println!(
        "{n} vertices: ND factor {} entries (ordering {tnd:.0} ms, symbolic {:.0} ms)",
        nd.len_val(),
        t.elapsed().as_secs_f64() * 1e3
    );
    Ok(())
}
