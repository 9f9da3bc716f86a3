//! Writing a dataset file: [`DatasetWriter`] streams the image chunks to a temporary file, writes the
//! columns and attributes at the end and renames the file into place; [`write_dataset`] does it all.

use std::path::{Path, PathBuf};

use super::attrs::{create_file, write_str};
use super::chunks::DEFLATE_LEVEL;
use super::error::{h5err, DatasetError};
use super::raw;
use super::schema::{DatasetMeta, InstanceRecord, InstanceSource, SCHEMA};

/// Writes `records` (in this order) as a complete dataset file at `path`.
pub fn write_dataset(
    path: &Path,
    meta: &DatasetMeta,
    records: &[InstanceRecord],
) -> Result<(), DatasetError> {
    let mut w = DatasetWriter::create(path, meta, records.len())?;
    for r in records {
        w.push(r)?;
    }
    w.finish()
}

/// Writes a dataset file instance by instance: image chunks go to disk as they come, the small
/// columns and the attributes at [`DatasetWriter::finish`]. The file is written under a temporary
/// name and renamed into place when finished, so `path` is never a partial file.
pub struct DatasetWriter {
    path: PathBuf,
    tmp: PathBuf,
    meta: DatasetMeta,
    file: hdf5::File,
    im: hdf5::Dataset,
    seg: Option<hdf5::Dataset>,
    expected: usize,
    scalars: Vec<InstanceRecord>,
}

impl DatasetWriter {
    /// Starts a file for exactly `count` instances.
    pub fn create(path: &Path, meta: &DatasetMeta, count: usize) -> Result<Self, DatasetError> {
        let tmp = crate::files::temp_path(path);
        let _ = std::fs::remove_file(&tmp);
        let e = h5err(path);
        let file = create_file(&tmp).map_err(&e)?;
        let im = file
            .new_dataset::<u8>()
            .shape(meta.im_shape(count))
            .chunk(meta.im_shape(1))
            .deflate(DEFLATE_LEVEL as u8)
            .obj_track_times(false)
            .create("im")
            .map_err(&e)?;
        let seg = if meta.segmentation {
            Some(
                file.new_dataset::<u8>()
                    .shape(meta.segmentation_shape(count))
                    .chunk(meta.segmentation_shape(1))
                    .deflate(DEFLATE_LEVEL as u8)
                    .obj_track_times(false)
                    .create("segmentation")
                    .map_err(&e)?,
            )
        } else {
            None
        };
        Ok(Self {
            path: path.to_owned(),
            tmp,
            meta: meta.clone(),
            file,
            im,
            seg,
            expected: count,
            scalars: Vec::with_capacity(count),
        })
    }

    /// Appends the next instance.
    pub fn push(&mut self, r: &InstanceRecord) -> Result<(), DatasetError> {
        let i = self.scalars.len();
        if i >= self.expected {
            return Err(DatasetError::Records {
                path: self.path.clone(),
                reason: format!("more than the {} instances announced", self.expected),
            });
        }
        let e = h5err(&self.path);
        raw::write_chunk(&self.im, i as u64, &r.im_chunk).map_err(&e)?;
        if let Some(seg) = &self.seg {
            let chunk = r.seg_chunk.as_ref().ok_or_else(|| DatasetError::Records {
                path: self.path.clone(),
                reason: format!("instance {} has no segmentation", r.index),
            })?;
            raw::write_chunk(seg, i as u64, chunk).map_err(&e)?;
        }
        self.scalars.push(InstanceRecord {
            im_chunk: Vec::new(),
            seg_chunk: None,
            ..r.clone()
        });
        Ok(())
    }

    /// Writes the columns and attributes, closes the file and renames it into place.
    pub fn finish(self) -> Result<(), DatasetError> {
        let Self {
            path,
            tmp,
            meta,
            file,
            im,
            seg,
            expected,
            scalars: records,
        } = self;
        let e = h5err(&path);
        if records.len() != expected {
            return Err(DatasetError::Records {
                path: path.clone(),
                reason: format!("{} of {expected} instances written", records.len()),
            });
        }
        drop((im, seg));
        write_columns(&file, &records, &meta, &path)?;
        write_attributes(&file, &meta).map_err(&e)?;
        file.flush().map_err(&e)?;
        drop(file);
        std::fs::rename(&tmp, &path).map_err(|source| DatasetError::Rename {
            path: path.clone(),
            tmp: tmp.clone(),
            source,
        })
    }
}

/// The per-instance columns, each one chunk with Fletcher-32 checksums and no timestamps (the
/// same bytes for the same instances): the scalars in the order of `schema::SCALAR_COLUMNS`, then
/// `/affordance [N, frames, K]`.
fn write_columns(
    file: &hdf5::File,
    records: &[InstanceRecord],
    meta: &DatasetMeta,
    path: &Path,
) -> Result<(), DatasetError> {
    let e = h5err(path);
    let n = records.len();
    let k = meta.affordance_names.len();
    macro_rules! column {
        ($name:literal, $t:ty, $f:expr) => {{
            let data: Vec<$t> = records.iter().map($f).collect();
            file.new_dataset_builder()
                .with_data(&data)
                .chunk(n.max(1))
                .fletcher32()
                .obj_track_times(false)
                .create($name)
                .map_err(&e)?;
        }};
    }
    column!("label", u8, |r| r.label);
    column!("behavior", u8, |r| r.behavior);
    column!("road", u16, |r| r.road);
    column!("seed", u64, |r| r.seed);
    column!("min_gap", f32, |r| r.min_gap);
    column!("collision", u8, |r| r.collision);
    column!("index", u64, |r| r.index);
    if meta.source == InstanceSource::World {
        column!("weight", f32, |r| r.weight);
    }
    let aff: Vec<f32> = records
        .iter()
        .flat_map(|r| r.affordance.iter().copied())
        .collect();
    let frames = meta.frame_count();
    let aff = ndarray::Array3::from_shape_vec((n, frames, k), aff).map_err(|source| {
        DatasetError::AffordanceShape {
            path: path.to_owned(),
            source,
        }
    })?;
    file.new_dataset_builder()
        .with_data(&aff)
        .chunk((n.max(1), frames, k.max(1)))
        .fletcher32()
        .obj_track_times(false)
        .create("affordance")
        .map_err(&e)?;
    Ok(())
}

/// The file's attributes: schema, image size, frames, cameras, label rule, map, config,
/// generator, roads, affordance names and run.
fn write_attributes(file: &hdf5::File, meta: &DatasetMeta) -> hdf5::Result<()> {
    let root: &hdf5::Location = file;
    root.new_attr::<u32>()
        .create("schema")
        .and_then(|a| a.write_scalar(&SCHEMA))?;
    root.new_attr::<u32>()
        .create("image_size")
        .and_then(|a| a.write_scalar(&meta.image_size))?;
    root.new_attr_builder()
        .with_data(&meta.frame_offsets)
        .create("frame_offsets")?;
    write_str(root, "cameras", &meta.cameras.join(","))?;
    write_str(root, "label_rule", &meta.label_rule)?;
    write_str(root, "map_name", &meta.map_name)?;
    write_str(root, "map_sha256", &meta.map_sha256)?;
    write_str(root, "config", &meta.config)?;
    write_str(root, "generator", &meta.generator)?;
    write_str(root, "roads", &meta.roads.join("\n"))?;
    write_str(root, "affordance_names", &meta.affordance_names.join(","))?;
    root.new_attr::<u64>()
        .create("run_seed")
        .and_then(|a| a.write_scalar(&meta.run_seed))?;
    root.new_attr::<u64>()
        .create("run_count")
        .and_then(|a| a.write_scalar(&meta.run_count))?;
    // Trial files keep the attributes they had before there was a second source.
    if meta.source != InstanceSource::Trials {
        write_str(root, "source", meta.source.name())?;
    }
    Ok(())
}
