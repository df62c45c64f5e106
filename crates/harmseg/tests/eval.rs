//! The corrective simulated user and the evaluation module (docs/EVALUATION.md): deterministic,
//! stops at the cap, one stroke for a perfect proposal, results that survive the trip to a
//! cluster (JSON) bit for bit.

use harmseg::eval::{eval_model, report, EvalOptions, ModelResult, Protocol};
use harmseg::mesh::shapes::tube;
use harmseg::eval::simulate::{reproduce_corrective, CorrectiveOptions, Cutter, SegmenterCutter};
use harmseg::{Mesh, Params, Result, Segmenter};
use std::path::PathBuf;
use std::sync::Arc;

/// A capped tube with two necks; the human labels: three bands along z (cut at the necks), the
/// middle one the largest.
fn two_necks() -> (Arc<Mesh>, Vec<usize>) {
    let m = tube(24, 90, 6.0, true, |z| {
        1.0 - 0.5 * (-((z - 1.5) / 0.3).powi(2)).exp() - 0.5 * (-((z - 4.5) / 0.3).powi(2)).exp()
    });
    let v = m.vertices();
    let labels = m
        .faces()
        .iter()
        .map(|t| {
            let z = (v[t[0]][2] + v[t[1]][2] + v[t[2]][2]) / 3.0;
            if z < 1.5 {
                0
            } else if z < 4.5 {
                1
            } else {
                2
            }
        })
        .collect();
    (Arc::new(m), labels)
}

/// Proposes exactly the target: the human segment holding the first stroke's start, within the
/// piece of the part holding it.
struct Perfect {
    mesh: Mesh,
    human: Vec<usize>,
    labels: Vec<usize>,
    n_parts: usize,
    last: Option<Vec<usize>>,
}

impl Cutter for Perfect {
    fn mesh(&self) -> &Mesh {
        &self.mesh
    }
    fn labels(&self) -> &[usize] {
        &self.labels
    }
    fn n_parts(&self) -> usize {
        self.n_parts
    }
    fn propose(&mut self, strokes: &[Vec<usize>]) -> Result<Vec<usize>> {
        let p = strokes[0][0];
        let f0 = self
            .mesh
            .faces()
            .iter()
            .position(|t| t.contains(&p))
            .unwrap();
        let (seg, part) = (self.human[f0], self.labels[f0]);
        let mut l = self.labels.clone();
        for f in 0..l.len() {
            if self.human[f] == seg && self.labels[f] == part {
                l[f] = self.n_parts;
            }
        }
        self.last = Some(l.clone());
        Ok(l)
    }
    fn accept(&mut self) -> Result<()> {
        self.labels = self.last.take().unwrap();
        self.n_parts += 1;
        Ok(())
    }
}

/// Never good enough: each proposal is the target plus a wrongly included band of the middle
/// segment, a little narrower each time (the IoU grows but stays below 0.9) and elsewhere each
/// time, so the user always has a new correction to draw.
struct Poor {
    inner: Perfect,
    calls: usize,
}

impl Cutter for Poor {
    fn mesh(&self) -> &Mesh {
        &self.inner.mesh
    }
    fn labels(&self) -> &[usize] {
        &self.inner.labels
    }
    fn n_parts(&self) -> usize {
        self.inner.n_parts
    }
    fn propose(&mut self, strokes: &[Vec<usize>]) -> Result<Vec<usize>> {
        let mut l = self.inner.propose(strokes)?;
        let j = strokes.len() as f64;
        let (lo, hi) = (2.0 + 0.3 * j, 2.0 + 0.3 * j + 0.6 - 0.05 * j);
        let v = self.inner.mesh.vertices();
        for (f, t) in self.inner.mesh.faces().iter().enumerate() {
            let z = (v[t[0]][2] + v[t[1]][2] + v[t[2]][2]) / 3.0;
            if self.inner.human[f] == 1 && self.inner.labels[f] == 0 && z >= lo && z < hi {
                l[f] = self.inner.n_parts;
            }
        }
        self.calls += 1;
        // What is accepted is the target alone (inner.last), so the band stays for the next.
        Ok(l)
    }
    fn accept(&mut self) -> Result<()> {
        self.inner.accept()
    }
}

fn perfect(mesh: &Arc<Mesh>, human: &[usize]) -> Perfect {
    Perfect {
        mesh: (**mesh).clone(),
        human: human.to_vec(),
        labels: vec![0; human.len()],
        n_parts: 1,
        last: None,
    }
}

#[test]
fn a_perfect_proposal_needs_exactly_one_stroke() {
    let (mesh, human) = two_necks();
    let mut c = perfect(&mesh, &human);
    let run = reproduce_corrective(&mut c, &human, &CorrectiveOptions::default()).unwrap();
    assert_eq!(
        run.targets.len(),
        2,
        "two targets: the largest segment is what remains: {:?} {} {}",
        run.targets,
        run.failed,
        run.skipped
    );
    for t in &run.targets {
        assert_eq!(t.strokes.len(), 1, "{t:?}");
        assert_eq!(t.ious, vec![1.0]);
        assert_eq!(t.strokes_to(0.9, 5), 1);
        assert!(t.accepted);
    }
    assert_eq!((run.failed, run.skipped), (0, 0));
    assert_eq!(
        harmseg::eval::metrics::rand_index_error(&run.labels, &human).unwrap(),
        0.0
    );
}

#[test]
fn the_corrective_user_stops_at_the_cap() {
    let (mesh, human) = two_necks();
    for cap in [1, 3, 5] {
        let mut c = Poor {
            inner: perfect(&mesh, &human),
            calls: 0,
        };
        let opts = CorrectiveOptions {
            max_strokes: cap,
            target_iou: 0.9,
        };
        let run = reproduce_corrective(&mut c, &human, &opts).unwrap();
        assert_eq!(run.targets.len(), 2);
        for t in &run.targets {
            // Every stroke improves the IoU without reaching 0.9: exactly `cap` strokes.
            assert_eq!(t.strokes.len(), cap, "cap {cap}: {t:?}");
            assert!(t.ious.iter().all(|&x| x < 0.9), "{t:?}");
            assert!(t.ious.windows(2).all(|w| w[1] > w[0]), "{t:?}");
            assert_eq!(t.strokes_to(0.9, cap), cap, "not reached counts as the cap");
        }
        assert_eq!(c.calls, 2 * cap, "one proposal per stroke");
    }
}

#[test]
fn the_corrective_user_is_deterministic() {
    let (mesh, human) = two_necks();
    let play = || {
        let mut s = Segmenter::new(mesh.clone(), Params::default()).unwrap();
        let run = reproduce_corrective(
            &mut SegmenterCutter::new(&mut s),
            &human,
            &CorrectiveOptions::default(),
        )
        .unwrap();
        assert_eq!(run.labels, s.labels());
        run
    };
    let (a, b) = (play(), play());
    assert_eq!(a, b);
    assert!(!a.targets.is_empty());
    // Close on this easy shape.
    assert!(harmseg::eval::metrics::rand_index_error(&a.labels, &human).unwrap() < 0.05);
}

/// A small benchmark folder with two models (the layout of the PSB).
pub fn tiny_psb(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("harmseg-eval-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    let (mesh, human) = two_necks();
    for id in [1usize, 21] {
        std::fs::create_dir_all(d.join("off")).unwrap();
        std::fs::create_dir_all(d.join("seg").join(id.to_string())).unwrap();
        mesh.save(d.join("off").join(format!("{id}.off"))).unwrap();
        harmseg::io::write_seg(
            &d.join("seg")
                .join(id.to_string())
                .join(format!("{id}_0.seg")),
            &human,
        )
        .unwrap();
        let two: Vec<usize> = human.iter().map(|&l| (l == 2) as usize).collect();
        harmseg::io::write_seg(
            &d.join("seg")
                .join(id.to_string())
                .join(format!("{id}_1.seg")),
            &two,
        )
        .unwrap();
    }
    d
}

#[test]
fn model_results_survive_json_bit_for_bit_and_make_the_same_report() {
    let psb = tiny_psb("json");
    let opts = EvalOptions {
        variants: vec!["default".into(), "paper".into()],
        protocol: Protocol::parse("corrective").unwrap(),
        max_segs: 0,
    };
    let results: Vec<ModelResult> = [1, 21]
        .iter()
        .map(|&m| eval_model(&psb, m, &opts).unwrap())
        .collect();
    let back: Vec<ModelResult> = results
        .iter()
        .map(|r| ModelResult::from_json(&r.to_json()).unwrap())
        .collect();
    assert_eq!(results, back);
    let (a, b) = (report(&results, "corrective"), report(&back, "corrective"));
    assert_eq!(a, b);
    // Order of arrival does not matter.
    let rev: Vec<ModelResult> = back.into_iter().rev().collect();
    assert_eq!(report(&rev, "corrective"), a);
    assert_eq!(a.results_csv.lines().count(), 1 + 2 * 2 * 2);
    assert!(a.summary_md.contains("| default |") && a.summary_md.contains("| paper |"));
    let _ = std::fs::remove_dir_all(&psb);
}

/// The models of a run report through the library's `Progress` ("models", the fraction done)
/// and a cancelled run stops before the next model, with `Cancelled`.
#[test]
fn eval_models_reports_progress_and_stops_when_cancelled() {
    use harmseg::{HarmsegError, Progress};
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Mutex;
    let opts = EvalOptions { variants: vec!["default".into()], protocol: Protocol::OneStroke, max_segs: 1 };
    let seen = Mutex::new(Vec::<(String, f32)>::new());
    let report = |s: &str, f: f32| seen.lock().unwrap().push((s.to_string(), f));
    // Two models that do not exist: each fails, and each counts as done.
    let never = AtomicBool::new(false);
    let missing = std::env::temp_dir().join("harmseg-no-psb-here");
    let r = harmseg::eval::eval_models(&missing, &[1, 2], &opts, 1, &Progress { report: &report, cancel: &never });
    assert!(r.is_err(), "the models cannot be read");
    let stages = seen.lock().unwrap().clone();
    assert_eq!(stages.first(), Some(&("models".to_string(), 0.0)));
    assert_eq!(stages.last(), Some(&("models".to_string(), 1.0)), "{stages:?}");
    let cancel = AtomicBool::new(true);
    cancel.store(true, Ordering::Relaxed);
    let r = harmseg::eval::eval_models(&missing, &[1, 2], &opts, 1, &Progress { report: &report, cancel: &cancel });
    assert!(matches!(r, Err(HarmsegError::Cancelled)), "{r:?}");
}
