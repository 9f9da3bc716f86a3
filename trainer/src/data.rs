//! Reading IM datasets for training: batches of images, segmentations and affordances, inflated in
//! parallel (HDF5 hands over the compressed chunks; flate2 inflates them on all cores).

use std::path::Path;

use anyhow::{bail, Context, Result};
use glad::dataset::{inflate_chunk, DatasetFile};
use glad::trial::layout::InstanceLayout;
use rayon::prelude::*;

/// An open IM dataset with its scalar columns in memory.
pub struct ImData {
    /// The file.
    pub file: DatasetFile,
    /// `/label` (1 = unsafe).
    pub labels: Vec<u8>,
    /// `/road`.
    pub roads: Vec<u16>,
    /// `/affordance`, `[N][frames][K]`.
    pub affordances: Vec<f32>,
    /// Affordance values per frame (K).
    pub affordance_len: usize,
}

impl ImData {
    /// Opens and validates a dataset; refuses one whose instances are not of the paper's layout
    /// (the encoder's weights are shaped for its cameras and frames).
    pub fn open(path: &Path) -> Result<Self> {
        // Refuses an empty file, damaged columns and codes out of range (DatasetFile::open).
        let file = DatasetFile::open(path)?;
        let paper = InstanceLayout::paper();
        let meta = file.meta();
        if meta.cameras != paper.camera_names() || meta.frame_offsets != paper.frame_offsets() {
            bail!(
                "{}: collected with cameras {:?} at frames {:?}; the encoder takes the paper's layout, cameras {:?} at frames {:?}",
                path.display(),
                meta.cameras,
                meta.frame_offsets,
                paper.camera_names(),
                paper.frame_offsets()
            );
        }
        let labels = file.labels()?;
        let roads = file.roads()?;
        let affordances = file.affordances()?;
        let affordance_len = file.meta().affordance_names.len();
        Ok(Self {
            file,
            labels,
            roads,
            affordances,
            affordance_len,
        })
    }

    /// Instances.
    pub fn len(&self) -> usize {
        self.labels.len()
    }

    /// Whether the dataset holds no instance.
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }

    /// Image side (px).
    pub fn image_size(&self) -> usize {
        self.file.meta().image_size as usize
    }

    /// Bytes of one IM: frames × cameras × S × S × 3.
    pub fn im_len(&self) -> usize {
        self.seg_len() * 3
    }

    /// Bytes of one segmentation: frames × cameras × S × S.
    fn seg_len(&self) -> usize {
        let s = self.image_size();
        self.file.meta().views() * s * s
    }

    /// The IMs of `indices`, each `[frames][cameras][S][S][3]` bytes.
    pub fn ims(&self, indices: &[usize]) -> Result<Vec<Vec<u8>>> {
        self.inflate(indices, "im", self.im_len(), |i| self.file.read_im_chunk(i))
    }

    /// The segmentations of `indices`, each `[frames][cameras][S][S]` class ids.
    pub fn segmentations(&self, indices: &[usize]) -> Result<Vec<Vec<u8>>> {
        if !self.file.meta().segmentation {
            bail!(
                "{}: no /segmentation (collect with `segmentation = true` to pretrain the encoder)",
                self.file.path().display()
            );
        }
        self.inflate(indices, "segmentation", self.seg_len(), |i| {
            self.file.read_segmentation_chunk(i)
        })
    }

    /// Reads the compressed chunks of `indices` (HDF5 serialises this) and inflates them in
    /// parallel to `len` bytes each.
    fn inflate(
        &self,
        indices: &[usize],
        dataset: &str,
        len: usize,
        read: impl Fn(usize) -> Result<Vec<u8>, glad::dataset::DatasetError>,
    ) -> Result<Vec<Vec<u8>>> {
        let chunks = indices
            .iter()
            .map(|&i| read(i))
            .collect::<Result<Vec<_>, _>>()?;
        chunks
            .par_iter()
            .zip(indices.par_iter())
            .map(|(c, &i)| {
                inflate_chunk(c, len).with_context(|| {
                    format!("{}: /{dataset} of instance {i}", self.file.path().display())
                })
            })
            .collect()
    }
}
