//! Scoring the candidate isolines by centre-ness and concavity, and choosing the cut
//! (METHOD.md section 6, the paper's eq. 6-7 and Table 1).

use crate::error::{HarmsegError, Result};

/// Scores of a list of candidate radii.
#[derive(Debug, Clone, PartialEq)]
pub struct Scores {
    /// `Cen_i = exp(-(i - t)^2 / (2 t^2))`.
    pub centreness: Vec<f64>,
    /// `Lam_i`, the f(k)-weighted mean of `2 r_i - r_lo - r_hi` over k = 1..N.
    pub concavity: Vec<f64>,
    /// `M_i = Cen_i * Lam_i`; the cut is the smallest.
    pub score: Vec<f64>,
    /// 0-based index of the first smallest score.
    pub chosen: usize,
}

/// Scores radii `r_1..r_N` (METHOD.md 6). `t` defaults to `N / 2`; `sigma` (default 2) shapes
/// `f(k) = exp(-(k - 1)^2 / (2 sigma^2))`.
pub fn score_isolines(radii: &[f64], t: Option<f64>, sigma: f64) -> Result<Scores> {
    let n = radii.len();
    if n == 0 {
        return Err(HarmsegError::InvalidParameter("no radii to score: the list is empty".into()));
    }
    if let Some(i) = radii.iter().position(|r| !r.is_finite()) {
        return Err(HarmsegError::InvalidParameter(format!("radius {i} is not finite ({})", radii[i])));
    }
    if !(sigma.is_finite() && sigma > 0.0) {
        return Err(HarmsegError::InvalidParameter(format!("the score's sigma must be positive, got {sigma}")));
    }
    let t = t.unwrap_or(n as f64 / 2.0);
    if !(t.is_finite() && t > 0.0) {
        return Err(HarmsegError::InvalidParameter(format!("t must be positive, got {t}")));
    }
    let f: Vec<f64> = (1..=n).map(|k| (-((k - 1) as f64).powi(2) / (2.0 * sigma * sigma)).exp()).collect();
    let fsum: f64 = f.iter().sum();
    let mut centreness = Vec::with_capacity(n);
    let mut concavity = Vec::with_capacity(n);
    for i in 1..=n {
        centreness.push((-(i as f64 - t).powi(2) / (2.0 * t * t)).exp());
        let mut lam = 0.0;
        for k in 1..=n {
            let lo = i.saturating_sub(k).max(1);
            let hi = (i + k).min(n);
            lam += f[k - 1] * (2.0 * radii[i - 1] - radii[lo - 1] - radii[hi - 1]);
        }
        concavity.push(lam / fsum);
    }
    let score: Vec<f64> = centreness.iter().zip(&concavity).map(|(c, l)| c * l).collect();
    let mut chosen = 0;
    for (i, &s) in score.iter().enumerate() {
        if s < score[chosen] {
            chosen = i;
        }
    }
    Ok(Scores { centreness, concavity, score, chosen })
}
