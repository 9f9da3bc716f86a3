//! The estimators of a full-simulation run as loaded: the SE-ANN and SE-SVM bundles found (none
//! for the oracle), one renderer at their image size, and each bundle's world calibration for the
//! run's map, traffic and seed; and what the methods perceive with from them ([`Estimators`]).

use std::path::{Path, PathBuf};

use super::config::{Estimators, VisionHead};
use crate::estimator::bundle::{CalibratedBundleError, EstimatorBundle};
use crate::estimator::manifest::BundleError;
use crate::estimator::world_calibration::{CalibrationSummary, WorldCalibration};
use crate::map::Map;
use crate::render::{CameraConfig, RenderError, Renderer};

/// Estimators that cannot be loaded for a run.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// A bundle could not be found or loaded.
    #[error(transparent)]
    Bundle(#[from] BundleError),
    /// The two heads take IMs of different sizes (one renderer draws for both).
    #[error(
        "{}: SE-ANN takes {ann} px IMs but SE-SVM {svm} px; export both from one features file",
        dir.display()
    )]
    ImageSizes {
        /// Where the bundles are.
        dir: PathBuf,
        /// SE-ANN's IM size.
        ann: u32,
        /// SE-SVM's.
        svm: u32,
    },
    /// The renderer could not start.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// A bundle's world calibration is of another bundle or world, or of the run's own seed.
    #[error(transparent)]
    Calibration(#[from] CalibratedBundleError),
}

/// The bundle `method` perceives with among those `found`: its own head's, or the other head's
/// when only that one is there (a method that perceives without a head takes SE-ANN's first).
pub fn head_for(
    method: crate::planner::Method,
    found: crate::estimator::manifest::PerHead<EstimatorBundle>,
) -> Option<EstimatorBundle> {
    use crate::planner::Perception;
    let (ann, svm) = (found.se_ann, found.se_svm);
    match method.perception() {
        Some(Perception::SeSvm) => svm.or(ann),
        Some(Perception::SeAnn | Perception::TargetLaneGap) | None => ann.or(svm),
    }
}

/// How `method` perceives in a trip with one `bundle` (its IMs from `renderer`, its estimates
/// priced through its world `calibration`): by the bundle's head, by TMPUD's rule on the world's
/// merges the bundle was calibrated on, or not at all.
pub fn perception_with<'a>(
    method: crate::planner::Method,
    bundle: &'a EstimatorBundle,
    renderer: &'a Renderer,
    calibration: Option<&'a WorldCalibration>,
) -> super::FullPerception<'a> {
    use super::FullPerception;
    use crate::planner::Perception;
    match method.perception() {
        Some(Perception::SeAnn | Perception::SeSvm) => FullPerception::Vision {
            estimator: bundle,
            renderer,
            calibration,
        },
        Some(Perception::TargetLaneGap) => FullPerception::TargetLaneGap {
            calibration: calibration.map(|c| &c.target_lane_gap),
        },
        None => FullPerception::None,
    }
}

/// A renderer of the four cameras at `image_size` px on `map`.
pub fn renderer_at(map: &Map, image_size: u32) -> Result<Renderer, RenderError> {
    Renderer::new(
        map,
        CameraConfig {
            image_size,
            ..Default::default()
        },
    )
}

/// The estimators of a run (see the module doc).
pub struct LoadedEstimators {
    /// Whether the oracle perceives (nothing loaded).
    oracle: bool,
    ann: Option<EstimatorBundle>,
    svm: Option<EstimatorBundle>,
    /// The IM size; none for the oracle, which renders nothing.
    size: Option<u32>,
    renderer: Option<Renderer>,
    ann_cal: Option<WorldCalibration>,
    svm_cal: Option<WorldCalibration>,
}

impl LoadedEstimators {
    /// The oracle: nothing to load or render.
    pub fn oracle() -> Self {
        Self {
            oracle: true,
            ann: None,
            svm: None,
            size: None,
            renderer: None,
            ann_cal: None,
            svm_cal: None,
        }
    }

    /// Loads the bundles under `dir` (one bundle, or `se-ann/` and `se-svm/`; refusing two of
    /// different image sizes), checked against the full simulation's label rule, the renderer and
    /// their world calibrations for the world `(map, vehicles)` and evaluation seed `seed`;
    /// `loaded(bundle, calibration)` is told of each calibration as it is read.
    pub fn load(
        dir: &Path,
        map: &Map,
        (vehicles, seed): (usize, u64),
        mut loaded: impl FnMut(&EstimatorBundle, Option<&WorldCalibration>),
    ) -> Result<Self, LoadError> {
        let device = crate::estimator::default_device();
        let found =
            EstimatorBundle::load_all_for(dir, &device, &super::FullConfig::default().label)?;
        let (ann, svm) = (found.se_ann, found.se_svm);
        let size = ann.as_ref().or(svm.as_ref()).map(|b| b.manifest.image_size);
        if let (Some(x), Some(y)) = (&ann, &svm) {
            if x.manifest.image_size != y.manifest.image_size {
                return Err(LoadError::ImageSizes {
                    dir: dir.to_owned(),
                    ann: x.manifest.image_size,
                    svm: y.manifest.image_size,
                });
            }
        }
        let renderer = size.map(|s| renderer_at(map, s)).transpose()?;
        let mut calibration = |b: &Option<EstimatorBundle>| -> Result<_, LoadError> {
            let Some(b) = b else { return Ok(None) };
            let c = b.world_calibration((&map.name, vehicles), seed)?;
            loaded(b, c.as_ref());
            Ok(c)
        };
        let ann_cal = calibration(&ann)?;
        let svm_cal = calibration(&svm)?;
        Ok(Self {
            oracle: false,
            ann,
            svm,
            size,
            renderer,
            ann_cal,
            svm_cal,
        })
    }

    /// The IM size (px); none for the oracle.
    pub fn image_size(&self) -> Option<u32> {
        self.size
    }

    /// The graphics adapter that renders, when anything is rendered.
    pub fn adapter(&self) -> Option<&str> {
        self.renderer.as_ref().map(|r| r.adapter())
    }

    /// What the run records of the SE-ANN and SE-SVM bundles' world calibrations.
    pub fn calibrations(&self) -> [Option<CalibrationSummary>; 2] {
        [&self.ann_cal, &self.svm_cal].map(|c| c.as_ref().map(|c| c.summary()))
    }

    /// What the methods perceive with.
    pub fn estimators(&self) -> Estimators<'_> {
        if self.oracle {
            return Estimators::Oracle;
        }
        Estimators::Heads {
            se_ann: self.head(&self.ann, &self.ann_cal),
            se_svm: self.head(&self.svm, &self.svm_cal),
        }
    }

    /// One head's means of seeing, when its bundle was found.
    fn head<'a>(
        &'a self,
        b: &'a Option<EstimatorBundle>,
        c: &'a Option<WorldCalibration>,
    ) -> Option<VisionHead<'a>> {
        Some(VisionHead {
            estimator: b.as_ref()?,
            renderer: self.renderer.as_ref()?,
            calibration: c.as_ref(),
        })
    }
}
