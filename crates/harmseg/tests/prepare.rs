//! Working ahead, progress and cancellation, re-scoring and the cache's budget (issue 8 items 2-3).

use harmseg::field::{FieldSolver, SolveMethod};
use harmseg::mesh::shapes::tube;
use harmseg::{Formulation, HarmsegError, Mesh, Params, Progress, Segmenter, WeightKind};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// A tube with two necks (z = 1.3 and z = 2.7): two cuts in a row.
fn two_necks() -> Arc<Mesh> {
    let g = |z: f64, c: f64| (-((z - c) / 0.3).powi(2)).exp();
    Arc::new(tube(24, 60, 4.0, true, move |z| 1.0 - 0.5 * g(z, 1.3) - 0.5 * g(z, 2.7)))
}
const N: usize = 24;
fn ring(k: usize) -> usize {
    k * N
}
fn first_stroke() -> Vec<usize> {
    vec![ring(5), ring(30)]
}
fn second_stroke() -> Vec<usize> {
    vec![ring(55) + 3, ring(34) + 3]
}

fn stages_of(f: impl FnOnce(&Progress)) -> Vec<String> {
    let seen = Mutex::new(Vec::<String>::new());
    let report = |s: &str, _: f32| {
        let mut v = seen.lock().unwrap();
        if v.last().map(|l| l != s).unwrap_or(true) {
            v.push(s.to_string());
        }
    };
    let cancel = AtomicBool::new(false);
    f(&Progress { report: &report, cancel: &cancel });
    seen.into_inner().unwrap()
}

#[test]
fn segmenter_is_send() {
    fn send<T: Send>() {}
    send::<Segmenter>();
    send::<Arc<FieldSolver>>();
}

#[test]
fn prepare_makes_the_first_stroke_a_later_stroke() {
    let m = two_necks();
    let mut s = Segmenter::new(m.clone(), Params::default()).unwrap();
    let st = stages_of(|p| s.prepare(None, p).unwrap());
    for want in ["weights", "assembly", "ordering", "factorization"] {
        assert!(st.iter().any(|x| x == want), "prepare did not report {want}: {st:?}");
    }
    let (n, bytes) = (s.cache_len(), s.cache_bytes());
    assert!(n >= 3 && bytes > 0);
    // The first stroke after prepare neither assembles nor factors.
    let mut seg = None;
    let st = stages_of(|p| seg = Some(s.propose_with(&[first_stroke()], p).unwrap()));
    assert!(!st.iter().any(|x| x == "factorization" || x == "assembly"), "the prepared stroke refactored: {st:?}");
    assert!(st.iter().any(|x| x == "solve") && st.iter().any(|x| x == "isolines"), "{st:?}");
    assert_eq!((s.cache_len(), s.cache_bytes()), (n, bytes));
    // After accept, both new parts can be prepared; a stroke on either is then an update.
    s.accept(&seg.unwrap()).unwrap();
    assert_eq!(s.n_parts(), 2);
    s.prepare(Some(&[0, 1]), &Progress::none()).unwrap();
    let n2 = s.cache_len();
    assert!(n2 >= n + 6, "prepare after accept added {} entries", n2 - n);
    let st = stages_of(|p| {
        s.propose_with(&[second_stroke()], p).unwrap();
    });
    assert!(!st.iter().any(|x| x == "factorization"), "{st:?}");
    assert_eq!(s.cache_len(), n2);
    assert!(matches!(s.prepare(Some(&[2]), &Progress::none()), Err(HarmsegError::InvalidParameter(_))));
}

#[test]
fn cancelled_work_returns_cancelled_and_changes_nothing() {
    let m = two_necks();
    let mut s = Segmenter::new(m.clone(), Params::default()).unwrap();
    let cancel = AtomicBool::new(true);
    let quiet = |_: &str, _: f32| {};
    let p = Progress { report: &quiet, cancel: &cancel };
    assert!(matches!(s.prepare(None, &p), Err(HarmsegError::Cancelled)));
    assert!(matches!(s.propose_with(&[first_stroke()], &p), Err(HarmsegError::Cancelled)));
    assert_eq!(HarmsegError::Cancelled.to_string(), "cancelled");
    // Cancelled from another stage (as a worker's owner would, mid-way).
    for stage in ["assembly", "ordering", "factorization", "solve", "isolines"] {
        let cancel = AtomicBool::new(false);
        let report = |st: &str, _: f32| {
            if st == stage {
                cancel.store(true, Ordering::Relaxed);
            }
        };
        let mut s = Segmenter::new(m.clone(), Params::default()).unwrap();
        let r = s.propose_with(&[first_stroke()], &Progress { report: &report, cancel: &cancel });
        assert!(matches!(r, Err(HarmsegError::Cancelled)), "cancel at {stage}: {:?}", r.map(|x| x.chosen));
        assert!(s.labels().iter().all(|&l| l == 0) && s.n_parts() == 1 && !s.can_undo());
        // Nothing half-built stays usable wrongly: the next proposal is the plain one.
        let a = s.propose(&[first_stroke()]).unwrap();
        let b = Segmenter::new(m.clone(), Params::default()).unwrap().propose(&[first_stroke()]).unwrap();
        assert!(a.labels == b.labels, "after a cancel at {stage}, the next proposal differs");
    }
}

#[test]
fn rescore_equals_a_fresh_proposal_without_solving() {
    let m = two_necks();
    let mut s = Segmenter::new(m.clone(), Params::default()).unwrap();
    let seg = s.propose(&[first_stroke()]).unwrap();
    s.accept(&seg).unwrap();
    let seg = s.propose(&[second_stroke()]).unwrap();
    let mut changed = false;
    for p in [
        Params { n_isolines: 9, ..Params::default() },
        Params { score_sigma: 3.5, t: Some(4.0), ..Params::default() },
        Params { exclude_ends: true, n_isolines: 21, ..Params::default() },
    ] {
        let r = s.rescore(&seg, &p).unwrap();
        let mut t = Segmenter::new(m.clone(), Params::default()).unwrap();
        let first = t.propose(&[first_stroke()]).unwrap();
        t.accept(&first).unwrap();
        t.params = p.clone();
        let want = t.propose(&[second_stroke()]).unwrap();
        assert_eq!(r.values, want.values);
        assert_eq!(r.chosen, want.chosen);
        assert!(r.labels == want.labels, "{p:?}: the re-scored labels differ from a proposal's");
        assert_eq!(r.score, want.score);
        assert!(r.field == want.field, "{p:?}: the field changed");
        // The parameters do change the outcome somewhere (else the test shows nothing).
        changed |= r.values != seg.values || r.chosen != seg.chosen || r.labels != seg.labels;
    }
    assert!(changed);
    // A proposal from another mesh is refused, not indexed out of range.
    let other_mesh = Arc::new(tube(12, 20, 4.0, true, |_| 1.0));
    let mut o = Segmenter::new(other_mesh, Params::default()).unwrap();
    let foreign = o.propose(&[vec![12, 12 * 18]]).unwrap();
    assert!(matches!(s.rescore(&foreign, &Params::default()), Err(HarmsegError::InvalidParameter(_))));
    // So is a whole-mesh cut of another mesh (`segment`), for a row or a re-score.
    let whole = harmseg::segment(o.mesh(), &[vec![12, 12 * 18]], &Params::default()).unwrap();
    for r in [s.choose_row(&whole, Some(0)), s.rescore(&whole, &Params::default())] {
        match r {
            Err(HarmsegError::InvalidParameter(msg)) => assert!(msg.contains("another mesh"), "{msg}"),
            other => panic!("a cut of another mesh was re-cut: {other:?}"),
        }
    }
    // A whole-mesh cut of the Segmenter's own mesh is re-cut; the other Segmenter refuses it.
    let own = harmseg::segment(s.mesh(), &[first_stroke()], &Params::default()).unwrap();
    assert_eq!(s.choose_row(&own, Some(0)).unwrap().chosen, 0);
    assert!(o.choose_row(&own, Some(0)).is_err());
    let other = Params { kind: WeightKind::Uniform, ..Params::default() };
    assert!(matches!(s.rescore(&seg, &other), Err(HarmsegError::InvalidParameter(_))));
    let other = Params { formulation: Formulation::Dirichlet, ..Params::default() };
    assert!(matches!(s.rescore(&seg, &other), Err(HarmsegError::InvalidParameter(_))));
}

/// W is in no cache key: changing it reuses the factor, and the field is that of the new W.
#[test]
fn changing_w_reuses_the_factor() {
    let m = two_necks();
    let mut s = Segmenter::new(m.clone(), Params::default()).unwrap();
    s.propose(&[first_stroke()]).unwrap();
    let (n, bytes) = (s.cache_len(), s.cache_bytes());
    s.params.formulation = Formulation::LeastSquares { weight: 30.0 };
    let mut a = None;
    let st = stages_of(|p| a = Some(s.propose_with(&[first_stroke()], p).unwrap()));
    let a = a.unwrap();
    assert!(!st.iter().any(|x| x == "assembly" || x == "factorization"), "a new W refactored: {st:?}");
    assert_eq!((s.cache_len(), s.cache_bytes()), (n, bytes));
    let mut fresh = Segmenter::new(m.clone(), s.params.clone()).unwrap();
    fresh.set_solve_method(SolveMethod::Fresh);
    let b = fresh.propose(&[first_stroke()]).unwrap();
    let d = a.field.iter().zip(&b.field).fold(0.0f64, |x, (p, q)| x.max((p - q).abs()));
    assert!(d < 1e-8, "{d}");
    // A weight kind is in the key: a new solver (the symbolic analysis is shared).
    s.params.kind = WeightKind::Uniform;
    s.propose(&[first_stroke()]).unwrap();
    assert_eq!(s.cache_len(), n + 1);
}

#[test]
fn eviction_respects_a_small_budget() {
    let m = two_necks();
    let mut s = Segmenter::new(m.clone(), Params::default()).unwrap();
    s.propose(&[first_stroke()]).unwrap();
    let one = s.cache_bytes();
    assert!(one > 0);
    // Room for about one part's data: every kind and both parts go through the cache.
    let budget = one + one / 2;
    s.set_cache_budget(budget);
    let kinds = [WeightKind::default(), WeightKind::Uniform, WeightKind::Concavity { sigma: 0.3 }, WeightKind::Cotangent];
    for (i, &kind) in kinds.iter().cycle().take(8).enumerate() {
        s.params.kind = kind;
        s.params.formulation = if i % 3 == 2 { Formulation::Dirichlet } else { Formulation::default() };
        s.reset();
        let seg = s.propose(&[first_stroke()]).unwrap();
        assert!(s.cache_bytes() <= budget, "{} bytes held over a budget of {budget}", s.cache_bytes());
        s.accept(&seg).unwrap();
        s.propose(&[second_stroke()]).unwrap();
        assert!(s.cache_bytes() <= budget, "{} bytes held over a budget of {budget}", s.cache_bytes());
    }
    // A budget of nothing holds nothing, and still works.
    s.set_cache_budget(0);
    assert_eq!((s.cache_bytes(), s.cache_len()), (0, 0));
    s.propose(&[second_stroke()]).unwrap();
    assert_eq!(s.cache_bytes(), 0);
    // Without a budget it would have held more.
    let mut big = Segmenter::new(m.clone(), Params::default()).unwrap();
    for &kind in &kinds {
        big.params.kind = kind;
        big.propose(&[first_stroke()]).unwrap();
    }
    assert!(big.cache_bytes() > budget);
}


/// A Segmenter on `m` whose parts all take the one-ring route and get a proxy (the thresholds
/// of large parts, lowered to this small tube).
fn large_part_segmenter(m: &Arc<Mesh>) -> Segmenter {
    let mut s = Segmenter::new(m.clone(), Params::default()).unwrap();
    s.set_one_ring_from(0);
    s.set_preview(0, 200);
    s
}

#[test]
fn prepare_builds_the_proxy_and_the_one_ring_factor_together_as_proposals_would() {
    // `prepare` builds a large part's proxy and one-ring factor on two threads; the proposals
    // after it must be those of a Segmenter that built them one at a time, when first needed.
    let m = two_necks();
    let mut s = large_part_segmenter(&m);
    let st = stages_of(|p| s.prepare(None, p).unwrap());
    for want in ["weights", "assembly", "ordering", "factorization"] {
        assert!(st.iter().any(|x| x == want), "prepare did not report {want}: {st:?}");
    }
    // Both are kept: neither a preview nor a proposal builds anything now.
    let n = s.cache_len();
    let mut preview = None;
    let st = stages_of(|p| preview = Some(s.preview_with(&[first_stroke()], p).unwrap()));
    assert!(!st.iter().any(|x| x == "factorization" || x == "assembly"), "the preview built something: {st:?}");
    let mut exact = None;
    let st = stages_of(|p| exact = Some(s.propose_with(&[first_stroke()], p).unwrap()));
    assert!(!st.iter().any(|x| x == "factorization" || x == "assembly"), "the proposal built something: {st:?}");
    assert_eq!(s.cache_len(), n);
    assert_eq!(s.last_route(), Some(SolveMethod::OneRing));
    let (preview, exact) = (preview.unwrap(), exact.unwrap());
    assert!(preview.preview && !exact.preview);
    // As built on demand, one at a time.
    let mut t = large_part_segmenter(&m);
    let want_preview = t.preview(&[first_stroke()]).unwrap();
    let want_exact = t.propose(&[first_stroke()]).unwrap();
    assert!(want_preview.preview);
    assert!(preview.field == want_preview.field && preview.labels == want_preview.labels, "the preview differs");
    assert!(exact.field == want_exact.field && exact.labels == want_exact.labels, "the proposal differs");
}

#[test]
fn a_cancelled_parallel_prepare_keeps_nothing_half_built() {
    let m = two_necks();
    let want = large_part_segmenter(&m).propose(&[first_stroke()]).unwrap();
    for stage in ["assembly", "ordering", "factorization"] {
        let cancel = AtomicBool::new(false);
        let report = |st: &str, _: f32| {
            if st == stage {
                cancel.store(true, Ordering::Relaxed);
            }
        };
        let mut s = large_part_segmenter(&m);
        let r = s.prepare(None, &Progress { report: &report, cancel: &cancel });
        assert!(matches!(r, Err(HarmsegError::Cancelled)), "cancel at {stage}: {r:?}");
        let got = s.propose(&[first_stroke()]).unwrap();
        assert!(got.field == want.field && got.labels == want.labels, "after a cancel at {stage}, the proposal differs");
        s.prepare(None, &Progress::none()).unwrap();
        let again = s.propose(&[first_stroke()]).unwrap();
        assert!(again.labels == want.labels, "after a cancel at {stage} and a prepare, the proposal differs");
    }
}
