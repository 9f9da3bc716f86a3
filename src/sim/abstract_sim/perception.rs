//! The perception of each method in the abstract simulation: confusion matrices, and TMPUD's
//! non-visual one measured on merge trials of the map.

use crate::planner::safety::{ConfusionModel, MergePerception, RiskPricing};
use crate::planner::{Method, Perception};

/// The perception each method uses, and how the planner prices what it perceives.
pub struct Perceptions {
    /// How a perceived merge's risk reaches the planner (the posterior at λ, or the authors' μ).
    pub pricing: RiskPricing,
    /// GLAD's (SE-ANN).
    pub ann: ConfusionModel,
    /// GLAD-SVM's.
    pub svm: ConfusionModel,
    /// TMPUD's non-visual model; MINI uses SE-ANN.
    pub tmpud: ConfusionModel,
}

impl Perceptions {
    /// The perception `m` uses; `None` for a method that never estimates (TPAD).
    pub(super) fn of(&self, m: Method) -> Option<&dyn MergePerception> {
        match m.perception()? {
            Perception::SeAnn => Some(&self.ann),
            Perception::SeSvm => Some(&self.svm),
            Perception::TargetLaneGap => Some(&self.tmpud),
        }
    }
}

/// TMPUD's non-visual perception as a confusion matrix, measured on merge trials of the map: a merge
/// is called unsafe when, at the last kept frame, a vehicle in the target lane is within
/// `gap_m` metres (body to body) ahead or behind.
pub fn tmpud_confusion(
    map: &crate::map::Map,
    trials: usize,
    seed: u64,
    gap_m: f32,
) -> Result<crate::planner::safety::ConfusionModel, crate::trial::TrialError> {
    let cfg = crate::trial::TrialConfig::default();
    let threads = crate::parallel::default_threads();
    let out = crate::trial::batch::run_trials(map, &cfg, seed, trials, threads, &|_| {})?;
    let (mut tp, mut tn, mut fp, mut fn_) = (0, 0, 0, 0);
    for o in &out {
        let a = o.affordance.last().expect("four frames");
        let called_unsafe = a.target_lane_vehicle_within(gap_m);
        match (o.label, called_unsafe) {
            (true, true) => tp += 1,
            (true, false) => fn_ += 1,
            (false, true) => fp += 1,
            (false, false) => tn += 1,
        }
    }
    Ok(crate::planner::safety::ConfusionModel {
        name: format!("TMPUD target-lane gap < {gap_m} m ({trials} trials)"),
        risk_draw: Default::default(),
        histograms: None,
        binned: None,
        confusion: crate::metrics::Confusion { tp, tn, fp, fn_ },
    })
}

/// SE-ANN's and SE-SVM's perceptions from exported bundles' test confusion matrices and μ
/// histograms: `dir` is one bundle or holds `se-ann/` and `se-svm/`; a missing head keeps the
/// authors' counts for its slot. Each is named by its kind and directory.
pub fn bundle_confusions(
    dir: &std::path::Path,
) -> Result<(ConfusionModel, ConfusionModel), crate::estimator::manifest::BundleError> {
    use crate::estimator::manifest::EstimatorManifest;
    let found = crate::estimator::manifest::find_bundles(dir)?;
    let model = |slot: Option<(std::path::PathBuf, EstimatorManifest)>, authors| match slot {
        Some((d, m)) => {
            let name = format!("{} ({})", m.kind.as_str().to_uppercase(), d.display());
            ConfusionModel::from_manifest(&name, &m)
        }
        None => authors,
    };
    Ok((
        model(found.se_ann, ConfusionModel::authors_ann()),
        model(found.se_svm, ConfusionModel::authors_svm()),
    ))
}
