//! `glad-train`: pretrains the encoder Ψ on the simulator's implicit affordances, extracts the
//! 32,768-dim features of every IM, fits SE-ANN and SE-SVM, draws their F1 learning curves on the
//! same-road and cross-road splits, and exports estimator bundles for the planner.
//!
//! Modules by stage: [`data`] (IM batches) → [`pretrain`] → [`features`] → [`heads`] (SE-ANN, with
//! [`adadelta`]) and [`svm`] (SE-SVM's fit) → [`splits`] / [`curves`] (with the perception [`ceiling`], both scored as in
//! [`scoring`]) → [`export`] → [`ship`]; [`torch`] imports PyTorch weights.

#![deny(missing_docs)]

pub mod adadelta;
pub mod calibration;
pub mod ceiling;
pub mod curves;
pub mod data;
pub mod export;
pub mod features;
pub mod heads;
pub mod objective;
pub mod plot;
pub mod pretrain;
pub mod provenance;
pub mod scoring;
pub mod ship;
pub mod splits;
pub mod svm;
pub mod torch;
