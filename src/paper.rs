//! The authors' reference numbers, in one place: the paper "GLAD: Grounded Layered Autonomous
//! Driving for Complex Service Tasks" (Ding et al.) and its public code (github.com/yding25/Test).
//!
//! Plain constants and small tables, keyed by [`Method`] (the one list of methods, without the
//! planner) and by this module's own [`Head`] and [`Split`], so that nothing here depends on the
//! rest of the crate but the methods and the confusion counts of [`crate::metrics`]; the planner,
//! the simulations, the trainer and `glad paper` read them through thin wrappers of their own.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::method::Method;
use crate::metrics::Confusion;

/// A safety-estimator head of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Head {
    /// SE-ANN.
    SeAnn,
    /// SE-SVM.
    SeSvm,
}

impl Head {
    /// `se-ann` / `se-svm`.
    pub const fn label(self) -> &'static str {
        match self {
            Head::SeAnn => "se-ann",
            Head::SeSvm => "se-svm",
        }
    }
}

/// How D_train and D_test are split in the paper's learning curves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Split {
    /// Same roads in train and test (the paper's default).
    SameRoad,
    /// Different roads in train and test (the paper's "#").
    CrossRoad,
}

impl Split {
    /// `same-road` / `cross-road`.
    pub const fn label(self) -> &'static str {
        match self {
            Split::SameRoad => "same-road",
            Split::CrossRoad => "cross-road",
        }
    }
}

/// One bar pair of the paper's Fig. 5 (`fig:utility`, the abstract simulation) at one λ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AbstractResult {
    /// Mean utility, without the plotting offset of the figure.
    pub utility: f64,
    /// Share of trips with a collision; `None` where the paper gives none.
    pub collision_rate: Option<f64>,
}

/// The jam probabilities of the paper's Fig. 5; a λ above their midpoint reads the second's bars.
pub const FIG5_LAMBDAS: [f64; 2] = [0.05, 0.08];

/// Whether `lambda` reads the figure's heavier λ (0.08): above 0.065.
fn heavy(lambda: f64) -> bool {
    lambda > 0.065
}

/// The paper's Fig. 5 (`fig:utility`, the abstract simulation) for `method` at jam probability
/// `lambda`: the figure has λ = 0.05 and λ = 0.08 ([`FIG5_LAMBDAS`]), and λ above 0.065 reads the
/// 0.08 bars. `None` for a method the figure has not (every method is in it).
pub fn fig5_abstract(method: Method, lambda: f64) -> Option<AbstractResult> {
    let heavy = heavy(lambda);
    let (utility, collision_rate) = match (method, heavy) {
        (Method::Glad, false) => (-3125.0, Some(0.058)),
        (Method::Glad, true) => (-3618.0, Some(0.090)),
        (Method::GladSvm, false) => (-3362.0, None),
        (Method::GladSvm, true) => (-4180.0, None),
        (Method::Tmpud, false) => (-3780.0, None),
        (Method::Tmpud, true) => (-4858.0, None),
        (Method::Tpad, false) => (-3847.0, None),
        (Method::Tpad, true) => (-5519.0, None),
        (Method::Mini, false) => (-4367.0, None),
        (Method::Mini, true) => (-5197.0, None),
    };
    Some(AbstractResult {
        utility,
        collision_rate,
    })
}

/// One row of the paper's Table I (full simulation): the mean utility and its terms.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TableIRow {
    /// Mean utility.
    pub utility: f64,
    /// Cost term (−metres driven).
    pub cost: f64,
    /// Preference term (−300 · violated preferences).
    pub pref: f64,
    /// Safety term (−15000 · collision).
    pub safe: f64,
}

/// The paper's Table I row of `method` (GLAD, TMPUD, TPAD, MINI); `None` for GLAD-SVM, which is
/// not in the table.
pub fn table_i(method: Method) -> Option<TableIRow> {
    let row = |utility, cost, pref, safe| TableIRow {
        utility,
        cost,
        pref,
        safe,
    };
    match method {
        Method::Glad => Some(row(-2415.7, -2265.7, 0.0, -150.0)),
        Method::Tmpud => Some(row(-2569.2, -1936.2, -333.0, -300.0)),
        Method::Tpad => Some(row(-2834.0, -1334.0, 0.0, -1500.0)),
        Method::Mini => Some(row(-2993.0, -2543.0, -300.0, -150.0)),
        Method::GladSvm => None,
    }
}

/// The authors' price of merge risk: 500 per percent (`params_optm['risk_alpha']` in their
/// `main_abstract.py`, charged as `risk_alpha × int(100 p)`; the paper's Eq. 1 reads α₂ = 500 per
/// unit of μ, i.e. 5 a percent).
pub const RISK_PER_PERCENT: u32 = 500;

/// The authors' SE-ANN test counts (`params_safety_estimator('ANN_100')` in their `utils.py`, of
/// 3460 test instances).
pub const SE_ANN_CONFUSION: Confusion = Confusion {
    tp: 1387,
    tn: 1564,
    fp: 252,
    fn_: 257,
};

/// The authors' SE-SVM test counts (`params_safety_estimator('SVM_100')` in their `utils.py`).
pub const SE_SVM_CONFUSION: Confusion = Confusion {
    tp: 1321,
    tn: 1469,
    fp: 318,
    fn_: 352,
};

/// A binned histogram of the risk 1 − μ in one confusion cell: five bins.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RiskBins {
    /// Upper bin edges (risk).
    pub edges: [f64; 5],
    /// Shares of the bins.
    pub shares: [f64; 5],
}

/// An estimator's binned risk histograms, one per confusion cell. The authors' simulator
/// (`utils.risk_TP` … in their `utils.py`) draws a bin by its share and takes its upper edge as
/// the risk.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellRiskBins {
    /// Unsafe merges called unsafe.
    pub tp: RiskBins,
    /// Safe merges called safe.
    pub tn: RiskBins,
    /// Safe merges called unsafe.
    pub fp: RiskBins,
    /// Unsafe merges called safe.
    pub fn_: RiskBins,
}

/// The authors' SE-ANN histograms (`interaction/setting/{TP,TN,FP,FN}_{probs,bins}_ANN.npy`, as
/// their `main_abstract.py` loads them: upper edges and shares to 4 places).
pub const SE_ANN_RISK_BINS: CellRiskBins = CellRiskBins {
    tp: RiskBins {
        edges: [0.6, 0.7, 0.8, 0.9, 1.0],
        shares: [0.0288, 0.0476, 0.0652, 0.0833, 0.7751],
    },
    tn: RiskBins {
        edges: [0.1, 0.199, 0.299, 0.398, 0.498],
        shares: [0.8729, 0.05, 0.0242, 0.0272, 0.0257],
    },
    fp: RiskBins {
        edges: [0.604, 0.703, 0.802, 0.901, 1.0],
        shares: [0.1403, 0.1835, 0.1655, 0.1655, 0.3453],
    },
    fn_: RiskBins {
        edges: [0.099, 0.199, 0.298, 0.398, 0.497],
        shares: [0.4844, 0.1556, 0.12, 0.1067, 0.1333],
    },
};

/// The authors' SE-SVM histograms (`interaction/setting/…_SVM.npy`).
pub const SE_SVM_RISK_BINS: CellRiskBins = CellRiskBins {
    tp: RiskBins {
        edges: [0.602, 0.699, 0.796, 0.893, 0.99],
        shares: [0.0828, 0.1089, 0.151, 0.3229, 0.3344],
    },
    tn: RiskBins {
        edges: [0.106, 0.203, 0.3, 0.397, 0.494],
        shares: [0.3984, 0.357, 0.1291, 0.0677, 0.0478],
    },
    fp: RiskBins {
        edges: [0.6, 0.695, 0.789, 0.884, 0.978],
        shares: [0.1878, 0.1667, 0.2196, 0.2725, 0.1534],
    },
    fn_: RiskBins {
        edges: [0.116, 0.21, 0.304, 0.399, 0.493],
        shares: [0.1605, 0.2247, 0.2272, 0.1827, 0.2049],
    },
};

/// One of the paper's learning curves: F1 of the unsafe class on D_test after training on
/// 1/6 … 6/6 of D_train.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct F1Curve {
    /// The head.
    pub head: Head,
    /// The split.
    pub split: Split,
    /// F1 at k/6 of D_train, k = 1 … 6.
    pub f1: [f64; 6],
}

/// The paper's learning curves (Fig. 4, `fig:safety`).
pub const F1_CURVES: [F1Curve; 4] = [
    F1Curve {
        head: Head::SeAnn,
        split: Split::SameRoad,
        f1: [0.800, 0.827, 0.831, 0.838, 0.844, 0.845],
    },
    F1Curve {
        head: Head::SeAnn,
        split: Split::CrossRoad,
        f1: [0.775, 0.796, 0.803, 0.808, 0.813, 0.815],
    },
    F1Curve {
        head: Head::SeSvm,
        split: Split::SameRoad,
        f1: [0.773, 0.793, 0.810, 0.817, 0.825, 0.827],
    },
    F1Curve {
        head: Head::SeSvm,
        split: Split::CrossRoad,
        f1: [0.754, 0.767, 0.780, 0.791, 0.796, 0.798],
    },
];

/// The authors' SE-ANN histograms at full precision: the float64 upper edges and shares of their
/// `interaction/setting/{TP,TN,FP,FN}_{bins,probs}_ANN.npy` (edges after `[1:]`), written as the
/// shortest decimals that read back to the same doubles. Their simulator takes
/// `int(100 · clamp(edge))` as the risk percent, so the exact edges matter: ANN TN's first edge is
/// 9 %, not 10 % ([`SE_ANN_RISK_BINS`] rounds it to 0.1).
pub const SE_ANN_RISK_BINS_EXACT: CellRiskBins = CellRiskBins {
    tp: RiskBins {
        edges: [
            0.6004149913787842,
            0.7003108263015747,
            0.8002066612243652,
            0.9001024961471558,
            0.9999983310699463,
        ],
        shares: [
            0.02882205513784461,
            0.047619047619047616,
            0.06516290726817042,
            0.08333333333333333,
            0.775062656641604,
        ],
    },
    tn: RiskBins {
        edges: [
            0.09952324628829956,
            0.19904649257659912,
            0.2985697388648987,
            0.39809298515319824,
            0.4976162314414978,
        ],
        shares: [
            0.8728875826598089,
            0.04996326230712711,
            0.024246877296105803,
            0.02718589272593681,
            0.025716385011021307,
        ],
    },
    fp: RiskBins {
        edges: [
            0.6037874460220337,
            0.702811348438263,
            0.8018352508544921,
            0.9008591532707214,
            0.9998830556869507,
        ],
        shares: [
            0.14028776978417265,
            0.18345323741007194,
            0.16546762589928057,
            0.16546762589928057,
            0.34532374100719426,
        ],
    },
    fn_: RiskBins {
        edges: [
            0.09945075511932373,
            0.19890151023864747,
            0.2983522653579712,
            0.39780302047729493,
            0.49725377559661865,
        ],
        shares: [
            0.48444444444444446,
            0.15555555555555556,
            0.12,
            0.10666666666666667,
            0.13333333333333333,
        ],
    },
};

/// The authors' SE-SVM histograms at full precision (`…_SVM.npy`), as [`SE_ANN_RISK_BINS_EXACT`].
pub const SE_SVM_RISK_BINS_EXACT: CellRiskBins = CellRiskBins {
    tp: RiskBins {
        edges: [
            0.6023425265094169,
            0.6991376642911722,
            0.7959328020729274,
            0.8927279398546826,
            0.9895230776364378,
        ],
        shares: [
            0.08280254777070063,
            0.1089171974522293,
            0.15095541401273885,
            0.32292993630573247,
            0.3343949044585987,
        ],
    },
    tn: RiskBins {
        edges: [
            0.10649022787256915,
            0.20342430857891763,
            0.30035838928526615,
            0.3972924699916146,
            0.49422655069796306,
        ],
        shares: [
            0.3984251968503937,
            0.3569553805774278,
            0.12913385826771653,
            0.06771653543307087,
            0.047769028871391075,
        ],
    },
    fp: RiskBins {
        edges: [
            0.5999372819726437,
            0.6945051806425576,
            0.7890730793124716,
            0.8836409779823855,
            0.9782088766522995,
        ],
        shares: [
            0.18783068783068782,
            0.16666666666666666,
            0.21957671957671956,
            0.2724867724867725,
            0.15343915343915343,
        ],
    },
    fn_: RiskBins {
        edges: [
            0.11578991141719557,
            0.21006532741652315,
            0.3043407434158507,
            0.3986161594151783,
            0.4928915754145059,
        ],
        shares: [
            0.16049382716049382,
            0.22469135802469137,
            0.2271604938271605,
            0.18271604938271604,
            0.20493827160493827,
        ],
    },
};

/// The number of test instances the authors' confusion counts are shares of (`x / 3460.` in their
/// `utils.params_safety_estimator`).
pub const AUTHORS_TEST_INSTANCES: f64 = 3460.0;

/// Batches of one point of their Fig. 5 (`params_eva['batch']` in every results folder's
/// `parameters.txt`).
pub const AUTHORS_BATCHES: usize = 20;

/// Trials a batch (`params_eva['epoch']`).
pub const AUTHORS_EPOCHS: usize = 100;

/// Trials per point of their Fig. 5: 20 batches × 100 (MINI's folders hold two such runs). The
/// paper's text says 6,400.
pub const AUTHORS_TRIALS_PER_POINT: usize = AUTHORS_BATCHES * AUTHORS_EPOCHS;

/// The authors' per-point results of the abstract simulation, recomputed from their result folders
/// (`results/5/`, `results/8/`): what each bar of [`fig5_abstract`] is the mean of.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AuthorsAbstractPoint {
    /// Mean utility −cost − pref − 15000 · \[collision\], without the plot's +7000.
    pub utility: f64,
    /// Their error bar: the standard deviation of the per-index batch means, halved.
    pub error_bar: f64,
    /// Mean cost (waypoints ≈ m).
    pub cost: f64,
    /// Mean preference penalty.
    pub pref: f64,
    /// Share of trials with a collision.
    pub collision_rate: f64,
    /// Trials.
    pub trials: usize,
}

/// [`AuthorsAbstractPoint`] of `method` at `lambda` (0.05, or 0.08 for λ above 0.065). Folders:
/// GLAD `test_ANN_100_*_nonew`, GLAD-SVM `test_SVM_100_*_nonew`, TPAD `nosafe_ANN_*`, TMPUD
/// `nopref_ANN_*`, MINI `nocost_ANN_*` (their `plots/utility_bar_plot.py`). `None` for a method
/// their folders have not (every method has one).
pub fn authors_abstract_point(method: Method, lambda: f64) -> Option<AuthorsAbstractPoint> {
    let heavy = heavy(lambda);
    let p = |utility, error_bar, cost, pref, collision_rate, trials| {
        Some(AuthorsAbstractPoint {
            utility,
            error_bar,
            cost,
            pref,
            collision_rate,
            trials,
        })
    };
    match (method, heavy) {
        (Method::Glad, false) => p(-3124.8, 401.5, 2262.3, 0.0, 0.0575, 2000),
        (Method::Glad, true) => p(-3618.2, 449.3, 2260.7, 0.0, 0.0905, 2000),
        (Method::GladSvm, false) => p(-3361.8, 495.5, 2109.3, 0.0, 0.0835, 2000),
        (Method::GladSvm, true) => p(-4179.9, 632.0, 2102.4, 0.0, 0.1385, 2000),
        (Method::Tpad, false) => p(-3846.5, 646.0, 1334.0, 0.0, 0.1675, 2000),
        (Method::Tpad, true) => p(-5519.0, 679.5, 1334.0, 0.0, 0.279, 2000),
        (Method::Tmpud, false) => p(-3779.6, 506.5, 1938.3, 326.2, 0.101, 2000),
        (Method::Tmpud, true) => p(-4857.8, 573.0, 1941.5, 328.8, 0.1725, 2000),
        (Method::Mini, false) => p(-4367.4, 332.7, 2546.9, 290.6, 0.102, 4000),
        (Method::Mini, true) => p(-5196.9, 388.0, 2549.2, 288.9, 0.1572, 4000),
    }
}

/// One learning curve of [`Reference`]: F1 at `train_sixths[k]` sixths of D_train.
#[derive(Debug, Clone, Serialize)]
pub struct CurveEntry {
    /// `se-ann` / `se-svm`.
    pub head: &'static str,
    /// `same-road` / `cross-road`.
    pub split: &'static str,
    /// The sixths of D_train trained on: 1 … 6.
    pub train_sixths: [u32; 6],
    /// F1 of the unsafe class at each.
    pub f1: [f64; 6],
}

/// One bar pair of Fig. 5 in [`Reference`], with the authors' recomputed point behind it.
#[derive(Debug, Clone, Serialize)]
pub struct Fig5Entry {
    /// The method.
    pub method: Method,
    /// The jam probability.
    pub lambda: f64,
    /// The published bar.
    #[serde(flatten)]
    pub published: AbstractResult,
    /// The authors' point recomputed from their result folders.
    pub authors: Option<AuthorsAbstractPoint>,
}

/// One row of Table I in [`Reference`].
#[derive(Debug, Clone, Serialize)]
pub struct TableIEntry {
    /// The method.
    pub method: Method,
    /// Its row.
    #[serde(flatten)]
    pub row: TableIRow,
}

/// The authors' reference numbers of this module as one value, for other tools (`glad paper
/// --json`; its keys are stable): heads as `se-ann` / `se-svm`, splits as `same-road` /
/// `cross-road`, methods by their labels.
#[derive(Debug, Clone, Serialize)]
pub struct Reference {
    /// F1 on all of D_train (the curves' last point): head → split → F1.
    pub f1: BTreeMap<&'static str, BTreeMap<&'static str, f64>>,
    /// The learning curves (Fig. 4).
    pub f1_curves: Vec<CurveEntry>,
    /// Fig. 5 per method and λ ([`FIG5_LAMBDAS`]).
    pub fig5: Vec<Fig5Entry>,
    /// Table I per method it has.
    pub table_i: Vec<TableIEntry>,
    /// The authors' test counts per head.
    pub confusion: BTreeMap<&'static str, Confusion>,
    /// Their price of one percent of merge risk.
    pub risk_per_percent: u32,
    /// The test instances their counts are of.
    pub test_instances: f64,
    /// Trials per point of their Fig. 5.
    pub trials_per_point: usize,
}

/// Every reference number of this module ([`Reference`]), methods in [`Method::ALL`]'s order.
pub fn reference() -> Reference {
    let mut f1: BTreeMap<&'static str, BTreeMap<&'static str, f64>> = BTreeMap::new();
    for c in &F1_CURVES {
        f1.entry(c.head.label())
            .or_default()
            .insert(c.split.label(), c.f1[5]);
    }
    let fig5 = Method::ALL
        .into_iter()
        .flat_map(|method| {
            FIG5_LAMBDAS.into_iter().filter_map(move |lambda| {
                Some(Fig5Entry {
                    method,
                    lambda,
                    published: fig5_abstract(method, lambda)?,
                    authors: authors_abstract_point(method, lambda),
                })
            })
        })
        .collect();
    Reference {
        f1,
        f1_curves: F1_CURVES
            .iter()
            .map(|c| CurveEntry {
                head: c.head.label(),
                split: c.split.label(),
                train_sixths: [1, 2, 3, 4, 5, 6],
                f1: c.f1,
            })
            .collect(),
        fig5,
        table_i: Method::ALL
            .into_iter()
            .filter_map(|method| {
                Some(TableIEntry {
                    method,
                    row: table_i(method)?,
                })
            })
            .collect(),
        confusion: BTreeMap::from([
            (Head::SeAnn.label(), SE_ANN_CONFUSION),
            (Head::SeSvm.label(), SE_SVM_CONFUSION),
        ]),
        risk_per_percent: RISK_PER_PERCENT,
        test_instances: AUTHORS_TEST_INSTANCES,
        trials_per_point: AUTHORS_TRIALS_PER_POINT,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reference_holds_every_table() {
        let r = reference();
        assert_eq!(r.f1["se-ann"]["same-road"], 0.845);
        assert_eq!(r.f1["se-svm"]["cross-road"], 0.798);
        assert_eq!(r.f1_curves.len(), 4);
        assert_eq!(r.fig5.len(), Method::ALL.len() * FIG5_LAMBDAS.len());
        assert_eq!(r.table_i.len(), 4, "GLAD-SVM is not in Table I");
        let json = serde_json::to_value(&r).unwrap();
        assert_eq!(json["fig5"][0]["method"], "GLAD");
        assert_eq!(json["fig5"][0]["utility"], -3125.0);
        assert_eq!(json["fig5"][0]["authors"]["trials"], 2000);
        assert_eq!(json["table_i"][0]["cost"], -2265.7);
    }
}
