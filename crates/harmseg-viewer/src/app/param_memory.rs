//! What the parameter panel remembers of the variants not selected.

use crate::state::CutParams;
use harmseg::{Boundary, Formulation, SnapParams, WeightKind};

/// The values of the parameter variants that are not selected, so switching the weights to
/// concavity, the formulation to least squares or the boundary to optimize brings back the
/// last sigma, W and levels (UI only: the parameters are the library's types).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamMemory {
    pub sigma: f64,
    pub weight: f64,
    pub levels: usize,
    pub eta: f64,
    pub lambda: f64,
    pub snap: SnapParams,
}

impl Default for ParamMemory {
    fn default() -> Self {
        ParamMemory { sigma: 0.5, weight: 1000.0, levels: 1, eta: 0.5, lambda: 1.0, snap: SnapParams::default() }
    }
}

impl ParamMemory {
    pub(super) fn remember(&mut self, p: &CutParams) {
        if let WeightKind::Concavity { sigma } = p.params.kind {
            self.sigma = sigma;
        }
        if let Formulation::LeastSquares { weight } = p.params.formulation {
            self.weight = weight;
        }
        if let Boundary::Optimize { levels, eta, lambda } = p.boundary {
            (self.levels, self.eta, self.lambda) = (levels, eta, lambda);
        }
        if let Boundary::Snap(sp) = p.boundary {
            self.snap = sp;
        }
    }
}
