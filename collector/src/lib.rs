//! `glad-collect`: collects labelled merge instances — four frames from four onboard cameras before a
//! forced merge, and its outcome — into HDF5 IM datasets (schema 2), sharded and resumable.

#![deny(missing_docs)]

pub mod config;
pub mod inspect;
pub mod run;
