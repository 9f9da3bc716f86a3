//! What a dataset file holds: the schema version, the file's attributes ([`DatasetMeta`]), one
//! instance's record ([`InstanceRecord`]) and the scalar column names.

use hdf5::types::TypeDescriptor;
use hdf5::H5Type;
use serde::{Deserialize, Serialize};

/// The schema version this module writes: 2, the HDF5 1.10 format with checksummed metadata and
/// fixed-length text attributes ([`super::attrs`]).
pub const SCHEMA: u32 = 2;

/// The schema versions the reader opens: 1 differs from 2 only in its container (the HDF5 1.8
/// format, variable-length text attributes), not in what a file holds.
pub const READABLE_SCHEMAS: [u32; 2] = [1, 2];

/// A column's name and how to get its element type.
pub(super) type Column = (&'static str, fn() -> TypeDescriptor);

/// The one-value-per-instance columns, each of shape `[N]`, with their element types, in the
/// order they are checked on opening.
pub(super) const SCALAR_COLUMNS: [Column; 7] = [
    ("label", u8::type_descriptor),
    ("behavior", u8::type_descriptor),
    ("road", u16::type_descriptor),
    ("seed", u64::type_descriptor),
    ("min_gap", f32::type_descriptor),
    ("collision", u8::type_descriptor),
    ("index", u64::type_descriptor),
];

/// Where a dataset's instances come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InstanceSource {
    /// The authors' forced-merge trials (the paper preset, [`crate::trial`]): files carry no
    /// `source` attribute and no `/weight`, as before there was a second source.
    #[default]
    Trials,
    /// Merges drawn from the full simulation's world (`crate::sim::drawn`): `source = "world"`,
    /// and `/weight f32 [N]`, each instance's sampling weight.
    World,
}

impl InstanceSource {
    /// The `source` attribute's value.
    pub fn name(self) -> &'static str {
        match self {
            InstanceSource::Trials => "trials",
            InstanceSource::World => "world",
        }
    }

    /// The source a `source` attribute names.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "trials" => Some(InstanceSource::Trials),
            "world" => Some(InstanceSource::World),
            _ => None,
        }
    }
}

/// Attributes of a dataset file: what it holds and how it was made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DatasetMeta {
    /// Width and height (px) of every image.
    pub image_size: u32,
    /// Tick offsets of the kept frames.
    pub frame_offsets: Vec<i32>,
    /// Camera names along the camera axis.
    pub cameras: Vec<String>,
    /// The labelling rule of `/label`.
    pub label_rule: String,
    /// Map name.
    pub map_name: String,
    /// SHA-256 of the map's OpenDRIVE text.
    pub map_sha256: String,
    /// The full configuration, TOML.
    pub config: String,
    /// `glad-collect <version>`.
    pub generator: String,
    /// The run seed instance seeds derive from.
    pub run_seed: u64,
    /// Instances of the whole run (a shard holds some of them).
    pub run_count: u64,
    /// Merge road names, indexed by `/road`.
    pub roads: Vec<String>,
    /// Whether `/segmentation` is present.
    pub segmentation: bool,
    /// Names of the affordance values along the last axis of `/affordance`.
    pub affordance_names: Vec<String>,
    /// Where its instances come from (`/weight` is present for [`InstanceSource::World`]).
    #[serde(default)]
    pub source: InstanceSource,
}

impl DatasetMeta {
    /// Kept frames per instance (the frame axis).
    pub fn frame_count(&self) -> usize {
        self.frame_offsets.len()
    }

    /// Cameras per frame (the camera axis).
    pub fn camera_count(&self) -> usize {
        self.cameras.len()
    }

    /// Images per instance: frames × cameras.
    pub fn views(&self) -> usize {
        self.frame_count() * self.camera_count()
    }

    /// The shape of `/im` for `len` instances: `[N, frames, cameras, H, W, 3]`.
    pub fn im_shape(&self, len: usize) -> Vec<usize> {
        let s = self.image_size as usize;
        vec![len, self.frame_count(), self.camera_count(), s, s, 3]
    }

    /// The shape of `/segmentation` for `len` instances: `[N, frames, cameras, H, W]`.
    pub fn segmentation_shape(&self, len: usize) -> Vec<usize> {
        let mut shape = self.im_shape(len);
        shape.pop();
        shape
    }
}

/// One instance ready to be written: scalars and compressed image chunks.
#[derive(Debug, Clone, PartialEq)]
pub struct InstanceRecord {
    /// Index within the run.
    pub index: u64,
    /// 1 = unsafe.
    pub label: u8,
    /// 0 = mergeleft, 1 = mergeright.
    pub behavior: u8,
    /// Index into the `roads` attribute.
    pub road: u16,
    /// Seed that regenerates it.
    pub seed: u64,
    /// Smallest body gap (m) in the 10 s.
    pub min_gap: f32,
    /// 1 = a collision.
    pub collision: u8,
    /// Affordances `[frames][K]`.
    pub affordance: Vec<f32>,
    /// The `/im` chunk, deflated ([`compress_chunk`](super::compress_chunk)).
    pub im_chunk: Vec<u8>,
    /// The `/segmentation` chunk, deflated, when the file has one.
    pub seg_chunk: Option<Vec<u8>>,
    /// Its sampling weight (`/weight`): 1 / P(kept | its label) for a world-drawn instance, 1 for
    /// a trial.
    pub weight: f32,
}
