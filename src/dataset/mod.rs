//! IM datasets in HDF5, schema 1 (DESIGN.md §4; `datasets/README.md` documents it for Python users).
//!
//! ```text
//! /im           u8  [N, 4 frames, 4 cameras, H, W, 3]  one chunk per instance, deflate
//! /segmentation u8  [N, 4, 4, H, W]                    optional, one chunk per instance, deflate
//! /label u8 [N] · /behavior u8 [N] · /road u16 [N] · /seed u64 [N] · /min_gap f32 [N]
//! /collision u8 [N] · /index u64 [N] · /affordance f32 [N, 4, K]
//! ```
//!
//! Image chunks are compressed by the caller (in parallel, [`compress_chunk`]) and written straight
//! into the file with HDF5's direct chunk I/O, so a file is a pure function of its instances: a run
//! interrupted and resumed, a run on more threads, and shards merged all give the same bytes.
//! Object modification times are not tracked for the same reason.

mod raw;

use std::io::Write;
use std::path::{Path, PathBuf};

use hdf5::types::VarLenUnicode;
use serde::{Deserialize, Serialize};

/// The schema version this module writes and reads.
pub const SCHEMA: u32 = 1;

/// Deflate level of the image chunks.
pub const DEFLATE_LEVEL: u32 = 1;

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
    /// Affordances `[4 frames][K]`.
    pub affordance: Vec<f32>,
    /// The `/im` chunk, deflated ([`compress_chunk`]).
    pub im_chunk: Vec<u8>,
    /// The `/segmentation` chunk, deflated, when the file has one.
    pub seg_chunk: Option<Vec<u8>>,
}

/// A dataset file that cannot be read or written.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// Missing file.
    #[error("{path}: no such file")]
    Missing {
        /// The file.
        path: PathBuf,
    },
    /// Not HDF5, or truncated.
    #[error("{path} is not a readable HDF5 file (truncated, or not HDF5): {reason}")]
    NotHdf5 {
        /// The file.
        path: PathBuf,
        /// What HDF5 said.
        reason: String,
    },
    /// HDF5, but not an IM dataset of a schema this version reads.
    #[error("{path} is not a glad IM dataset of schema {SCHEMA}: {reason}")]
    WrongSchema {
        /// The file.
        path: PathBuf,
        /// What is off.
        reason: String,
    },
    /// An HDF5 call failed.
    #[error("{path}: {reason}")]
    Hdf5 {
        /// The file.
        path: PathBuf,
        /// What failed.
        reason: String,
    },
}

/// Deflates one image chunk as HDF5's deflate filter stores it (a zlib stream).
pub fn compress_chunk(raw: &[u8]) -> Vec<u8> {
    let mut enc = flate2::write::ZlibEncoder::new(
        Vec::with_capacity(raw.len() / 8),
        flate2::Compression::new(DEFLATE_LEVEL),
    );
    enc.write_all(raw).expect("in-memory write");
    enc.finish().expect("in-memory write")
}

/// Inflates a chunk written by [`compress_chunk`] (or by HDF5's deflate filter) into `len` bytes.
pub fn inflate_chunk(compressed: &[u8], len: usize) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let mut out = Vec::with_capacity(len);
    flate2::read::ZlibDecoder::new(compressed).read_to_end(&mut out)?;
    if out.len() != len {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("chunk inflates to {} bytes, expected {len}", out.len()),
        ));
    }
    Ok(out)
}

fn h5err(path: &Path) -> impl Fn(hdf5::Error) -> DatasetError + '_ {
    move |e| DatasetError::Hdf5 {
        path: path.to_owned(),
        reason: e.to_string(),
    }
}

fn str_attr(loc: &hdf5::Location, name: &str, value: &str) -> hdf5::Result<()> {
    let v: VarLenUnicode = value
        .parse()
        .map_err(|e: hdf5::types::StringError| hdf5::Error::from(e.to_string()))?;
    loc.new_attr::<VarLenUnicode>()
        .create(name)?
        .write_scalar(&v)
}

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
        let tmp = path.with_extension("h5.tmp");
        let _ = std::fs::remove_file(&tmp);
        let e = h5err(path);
        let s = meta.image_size as usize;
        let file = hdf5::File::with_options()
            .with_fcpl(|p| p.obj_track_times(false))
            .create(&tmp)
            .map_err(&e)?;
        let im = file
            .new_dataset::<u8>()
            .shape([count, 4, 4, s, s, 3])
            .chunk([1, 4, 4, s, s, 3])
            .deflate(DEFLATE_LEVEL as u8)
            .obj_track_times(false)
            .create("im")
            .map_err(&e)?;
        let seg = if meta.segmentation {
            Some(
                file.new_dataset::<u8>()
                    .shape([count, 4, 4, s, s])
                    .chunk([1, 4, 4, s, s])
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
            return Err(DatasetError::Hdf5 {
                path: self.path.clone(),
                reason: format!("more than the {} instances announced", self.expected),
            });
        }
        let e = h5err(&self.path);
        raw::write_chunk(&self.im, i as u64, &r.im_chunk).map_err(&e)?;
        if let Some(seg) = &self.seg {
            let chunk = r.seg_chunk.as_ref().ok_or_else(|| DatasetError::Hdf5 {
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
            return Err(DatasetError::Hdf5 {
                path: path.clone(),
                reason: format!("{} of {expected} instances written", records.len()),
            });
        }
        drop((im, seg));
        let n = records.len();
        let k = meta.affordance_names.len();
        macro_rules! column {
            ($name:literal, $t:ty, $f:expr) => {{
                let data: Vec<$t> = records.iter().map($f).collect();
                file.new_dataset_builder()
                    .with_data(&data)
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
        let aff: Vec<f32> = records
            .iter()
            .flat_map(|r| r.affordance.iter().copied())
            .collect();
        let aff =
            ndarray::Array3::from_shape_vec((n, 4, k), aff).map_err(|x| DatasetError::Hdf5 {
                path: path.clone(),
                reason: format!("affordance shape: {x}"),
            })?;
        file.new_dataset_builder()
            .with_data(&aff)
            .obj_track_times(false)
            .create("affordance")
            .map_err(&e)?;

        let root: &hdf5::Location = &file;
        root.new_attr::<u32>()
            .create("schema")
            .and_then(|a| a.write_scalar(&SCHEMA))
            .map_err(&e)?;
        root.new_attr::<u32>()
            .create("image_size")
            .and_then(|a| a.write_scalar(&meta.image_size))
            .map_err(&e)?;
        root.new_attr_builder()
            .with_data(&meta.frame_offsets)
            .create("frame_offsets")
            .map_err(&e)?;
        str_attr(root, "cameras", &meta.cameras.join(",")).map_err(&e)?;
        str_attr(root, "label_rule", &meta.label_rule).map_err(&e)?;
        str_attr(root, "map_name", &meta.map_name).map_err(&e)?;
        str_attr(root, "map_sha256", &meta.map_sha256).map_err(&e)?;
        str_attr(root, "config", &meta.config).map_err(&e)?;
        str_attr(root, "generator", &meta.generator).map_err(&e)?;
        str_attr(root, "roads", &meta.roads.join("\n")).map_err(&e)?;
        str_attr(root, "affordance_names", &meta.affordance_names.join(",")).map_err(&e)?;
        root.new_attr::<u64>()
            .create("run_seed")
            .and_then(|a| a.write_scalar(&meta.run_seed))
            .map_err(&e)?;
        root.new_attr::<u64>()
            .create("run_count")
            .and_then(|a| a.write_scalar(&meta.run_count))
            .map_err(&e)?;
        file.flush().map_err(&e)?;
        drop(file);
        std::fs::rename(&tmp, &path).map_err(|x| DatasetError::Hdf5 {
            path: path.clone(),
            reason: format!("cannot rename {} into place: {x}", tmp.display()),
        })
    }
}

/// An open dataset file.
pub struct DatasetFile {
    path: PathBuf,
    file: hdf5::File,
    meta: DatasetMeta,
    len: usize,
}

fn read_str(loc: &hdf5::Location, name: &str) -> hdf5::Result<String> {
    Ok(loc
        .attr(name)?
        .read_scalar::<VarLenUnicode>()?
        .as_str()
        .to_owned())
}

impl DatasetFile {
    /// Opens and validates a dataset file.
    pub fn open(path: &Path) -> Result<Self, DatasetError> {
        if !path.exists() {
            return Err(DatasetError::Missing {
                path: path.to_owned(),
            });
        }
        let file = hdf5::File::open(path).map_err(|e| DatasetError::NotHdf5 {
            path: path.to_owned(),
            reason: e.to_string(),
        })?;
        let wrong = |reason: String| DatasetError::WrongSchema {
            path: path.to_owned(),
            reason,
        };
        let schema: u32 = file
            .attr("schema")
            .and_then(|a| a.read_scalar())
            .map_err(|_| wrong("no `schema` attribute (not written by glad-collect)".into()))?;
        if schema != SCHEMA {
            return Err(wrong(format!(
                "schema {schema}; this version reads schema {SCHEMA}"
            )));
        }
        let read = |name: &str| {
            read_str(&file, name).map_err(|e| wrong(format!("attribute `{name}`: {e}")))
        };
        let image_size: u32 = file
            .attr("image_size")
            .and_then(|a| a.read_scalar())
            .map_err(|e| wrong(format!("image_size: {e}")))?;
        let frame_offsets: Vec<i32> = file
            .attr("frame_offsets")
            .and_then(|a| a.read_raw())
            .map_err(|e| wrong(format!("frame_offsets: {e}")))?;
        let run_seed: u64 = file
            .attr("run_seed")
            .and_then(|a| a.read_scalar())
            .map_err(|e| wrong(format!("run_seed: {e}")))?;
        let run_count: u64 = file
            .attr("run_count")
            .and_then(|a| a.read_scalar())
            .map_err(|e| wrong(format!("run_count: {e}")))?;
        let roads = read("roads")?;
        let meta = DatasetMeta {
            image_size,
            frame_offsets,
            cameras: read("cameras")?.split(',').map(str::to_owned).collect(),
            label_rule: read("label_rule")?,
            map_name: read("map_name")?,
            map_sha256: read("map_sha256")?,
            config: read("config")?,
            generator: read("generator")?,
            run_seed,
            run_count,
            roads: if roads.is_empty() {
                Vec::new()
            } else {
                roads.split('\n').map(str::to_owned).collect()
            },
            segmentation: file.dataset("segmentation").is_ok(),
            affordance_names: read("affordance_names")?
                .split(',')
                .map(str::to_owned)
                .collect(),
        };
        let im = file
            .dataset("im")
            .map_err(|_| wrong("no /im dataset".into()))?;
        let shape = im.shape();
        let s = image_size as usize;
        if shape.len() != 6 || shape[1..] != [4, 4, s, s, 3] {
            return Err(wrong(format!(
                "/im has shape {shape:?}, expected [N, 4, 4, {s}, {s}, 3]"
            )));
        }
        let len = shape[0];
        for name in [
            "label",
            "behavior",
            "road",
            "seed",
            "min_gap",
            "collision",
            "index",
        ] {
            let ds = file
                .dataset(name)
                .map_err(|_| wrong(format!("no /{name} dataset")))?;
            if ds.shape() != [len] {
                return Err(wrong(format!(
                    "/{name} has shape {:?}, expected [{len}]",
                    ds.shape()
                )));
            }
        }
        Ok(Self {
            path: path.to_owned(),
            file,
            meta,
            len,
        })
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Its attributes.
    pub fn meta(&self) -> &DatasetMeta {
        &self.meta
    }

    /// Number of instances.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether it holds no instance.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    fn column<T: hdf5::H5Type>(&self, name: &str) -> Result<Vec<T>, DatasetError> {
        self.file
            .dataset(name)
            .and_then(|d| d.read_raw())
            .map_err(h5err(&self.path))
    }

    /// `/label` (1 = unsafe).
    pub fn labels(&self) -> Result<Vec<u8>, DatasetError> {
        self.column("label")
    }
    /// `/behavior` (0 = mergeleft).
    pub fn behaviors(&self) -> Result<Vec<u8>, DatasetError> {
        self.column("behavior")
    }
    /// `/road`.
    pub fn roads(&self) -> Result<Vec<u16>, DatasetError> {
        self.column("road")
    }
    /// `/seed`.
    pub fn seeds(&self) -> Result<Vec<u64>, DatasetError> {
        self.column("seed")
    }
    /// `/min_gap` (m).
    pub fn min_gaps(&self) -> Result<Vec<f32>, DatasetError> {
        self.column("min_gap")
    }
    /// `/collision`.
    pub fn collisions(&self) -> Result<Vec<u8>, DatasetError> {
        self.column("collision")
    }
    /// `/index`: each instance's index within its run.
    pub fn indices(&self) -> Result<Vec<u64>, DatasetError> {
        self.column("index")
    }
    /// `/affordance`, flattened `[N][4][K]`.
    pub fn affordances(&self) -> Result<Vec<f32>, DatasetError> {
        self.column("affordance")
    }

    /// The images of instance `i`: `[4 frames][4 cameras][H][W][3]` bytes.
    pub fn read_im(&self, i: usize) -> Result<Vec<u8>, DatasetError> {
        let ds = self.file.dataset("im").map_err(h5err(&self.path))?;
        let a: ndarray::Array6<u8> = ds
            .read_slice(ndarray::s![i..i + 1, .., .., .., .., ..])
            .map_err(h5err(&self.path))?;
        Ok(a.into_raw_vec_and_offset().0)
    }

    /// The segmentation of instance `i`: `[4][4][H][W]` class ids.
    pub fn read_segmentation(&self, i: usize) -> Result<Vec<u8>, DatasetError> {
        let ds = self
            .file
            .dataset("segmentation")
            .map_err(h5err(&self.path))?;
        let a: ndarray::Array5<u8> = ds
            .read_slice(ndarray::s![i..i + 1, .., .., .., ..])
            .map_err(h5err(&self.path))?;
        Ok(a.into_raw_vec_and_offset().0)
    }

    /// The compressed `/im` chunk of instance `i`, as stored (inflate with [`inflate_chunk`]; many
    /// chunks can then be inflated in parallel, outside HDF5's lock).
    pub fn read_im_chunk(&self, i: usize) -> Result<Vec<u8>, DatasetError> {
        let ds = self.file.dataset("im").map_err(h5err(&self.path))?;
        raw::read_chunk(&ds, i as u64).map_err(h5err(&self.path))
    }

    /// The compressed `/segmentation` chunk of instance `i`.
    pub fn read_segmentation_chunk(&self, i: usize) -> Result<Vec<u8>, DatasetError> {
        let ds = self
            .file
            .dataset("segmentation")
            .map_err(h5err(&self.path))?;
        raw::read_chunk(&ds, i as u64).map_err(h5err(&self.path))
    }

    /// Instance `i` as a record with its chunks still compressed, for merging files.
    pub fn record(&self, i: usize) -> Result<InstanceRecord, DatasetError> {
        let e = h5err(&self.path);
        let k = self.meta.affordance_names.len();
        let one = |name: &str| self.file.dataset(name).map_err(&e);
        macro_rules! at {
            ($name:literal, $t:ty) => {{
                let a: ndarray::Array1<$t> = one($name)?.read_slice_1d(i..i + 1).map_err(&e)?;
                a[0]
            }};
        }
        let aff: ndarray::Array3<f32> = one("affordance")?
            .read_slice(ndarray::s![i..i + 1, .., ..])
            .map_err(&e)?;
        let seg = if self.meta.segmentation {
            Some(raw::read_chunk(&one("segmentation")?, i as u64).map_err(&e)?)
        } else {
            None
        };
        let affordance = aff.into_raw_vec_and_offset().0;
        debug_assert_eq!(affordance.len(), 4 * k);
        Ok(InstanceRecord {
            index: at!("index", u64),
            label: at!("label", u8),
            behavior: at!("behavior", u8),
            road: at!("road", u16),
            seed: at!("seed", u64),
            min_gap: at!("min_gap", f32),
            collision: at!("collision", u8),
            affordance,
            im_chunk: raw::read_chunk(&one("im")?, i as u64).map_err(&e)?,
            seg_chunk: seg,
        })
    }

    /// Every instance as a record with its chunks still compressed, for merging files.
    pub fn records(&self) -> Result<Vec<InstanceRecord>, DatasetError> {
        let e = h5err(&self.path);
        let (labels, behaviors, roads, seeds) = (
            self.labels()?,
            self.behaviors()?,
            self.roads()?,
            self.seeds()?,
        );
        let (gaps, collisions, indices, aff) = (
            self.min_gaps()?,
            self.collisions()?,
            self.indices()?,
            self.affordances()?,
        );
        let k = self.meta.affordance_names.len();
        let im = self.file.dataset("im").map_err(&e)?;
        let seg = if self.meta.segmentation {
            Some(self.file.dataset("segmentation").map_err(&e)?)
        } else {
            None
        };
        (0..self.len)
            .map(|i| {
                Ok(InstanceRecord {
                    index: indices[i],
                    label: labels[i],
                    behavior: behaviors[i],
                    road: roads[i],
                    seed: seeds[i],
                    min_gap: gaps[i],
                    collision: collisions[i],
                    affordance: aff[i * 4 * k..(i + 1) * 4 * k].to_vec(),
                    im_chunk: raw::read_chunk(&im, i as u64).map_err(&e)?,
                    seg_chunk: seg
                        .as_ref()
                        .map(|d| raw::read_chunk(d, i as u64))
                        .transpose()
                        .map_err(&e)?,
                })
            })
            .collect()
    }
}
