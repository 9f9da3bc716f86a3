//! Reading a dataset file: [`DatasetFile`] opens and validates one, then reads its columns, its
//! images (inflated by HDF5, or as stored chunks) and whole records for merging.

use std::path::{Path, PathBuf};

use super::attrs::read_str;
use super::error::{h5err, DatasetError};
use super::raw;
use super::schema::{
    DatasetMeta, InstanceRecord, InstanceSource, READABLE_SCHEMAS, SCALAR_COLUMNS,
};

/// An open dataset file.
pub struct DatasetFile {
    path: PathBuf,
    file: hdf5::File,
    meta: DatasetMeta,
    len: usize,
}

impl DatasetFile {
    /// Opens and validates a dataset file.
    pub fn open(path: &Path) -> Result<Self, DatasetError> {
        if !path.exists() {
            return Err(DatasetError::Missing {
                path: path.to_owned(),
            });
        }
        let file = hdf5::File::open(path).map_err(|source| DatasetError::NotHdf5 {
            path: path.to_owned(),
            source,
        })?;
        let wrong = |reason: String| DatasetError::WrongSchema {
            path: path.to_owned(),
            reason,
        };
        let schema: u32 = file
            .attr("schema")
            .and_then(|a| a.read_scalar())
            .map_err(|_| wrong("no `schema` attribute (not written by glad-collect)".into()))?;
        if !READABLE_SCHEMAS.contains(&schema) {
            return Err(wrong(format!(
                "schema {schema}; this version reads schemas {READABLE_SCHEMAS:?}"
            )));
        }
        let meta = read_meta(&file, path)?;
        let im = file
            .dataset("im")
            .map_err(|_| wrong("no /im dataset".into()))?;
        let shape = im.shape();
        if meta.views() == 0 {
            return Err(wrong(format!(
                "its attributes name {} frames and {} cameras",
                meta.frame_count(),
                meta.camera_count()
            )));
        }
        let expected = meta.im_shape(shape.first().copied().unwrap_or(0));
        if shape != expected {
            let s = meta.image_size;
            return Err(wrong(format!(
                "/im has shape {shape:?}, expected [N, {}, {}, {s}, {s}, 3] (frames, cameras and image size of its attributes)",
                meta.frame_count(),
                meta.camera_count()
            )));
        }
        let len = shape[0];
        if len == 0 {
            return Err(DatasetError::Empty {
                path: path.to_owned(),
            });
        }
        check_layout(&file, len, &meta).map_err(wrong)?;
        let dataset = Self {
            path: path.to_owned(),
            file,
            meta,
            len,
        };
        dataset.check_values()?;
        Ok(dataset)
    }

    /// Reads the columns whose values are codes and checks each code: every read also verifies
    /// the columns' checksums, so a damaged byte is found here, before any work starts.
    fn check_values(&self) -> Result<(), DatasetError> {
        let bad = |column: &str, index: usize, value: u64, expected: &str| DatasetError::BadValue {
            path: self.path.clone(),
            column: column.to_owned(),
            index,
            value,
            expected: expected.to_owned(),
        };
        for (column, values) in [
            ("label", self.labels()?),
            ("behavior", self.behaviors()?),
            ("collision", self.collisions()?),
        ] {
            if let Some((i, &v)) = values.iter().enumerate().find(|(_, &v)| v > 1) {
                return Err(bad(column, i, v.into(), "0 or 1"));
            }
        }
        let roads = self.meta.roads.len();
        if let Some((i, &r)) = self
            .roads()?
            .iter()
            .enumerate()
            .find(|(_, &r)| usize::from(r) >= roads)
        {
            return Err(bad(
                "road",
                i,
                r.into(),
                &format!("an index into the file's {roads} roads"),
            ));
        }
        if let Some((index, &value)) = self
            .weights()?
            .iter()
            .enumerate()
            .find(|(_, w)| !(w.is_finite() && **w > 0.0))
        {
            return Err(DatasetError::BadWeight {
                path: self.path.clone(),
                index,
                value,
            });
        }
        Ok(())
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
            .map_err(|source| DatasetError::Column {
                path: self.path.clone(),
                column: name.to_owned(),
                source,
            })
    }

    /// The error of instance `index`'s chunk of `dataset`.
    fn chunk_error(
        &self,
        dataset: &str,
        index: usize,
    ) -> impl Fn(hdf5::Error) -> DatasetError + '_ {
        let dataset = dataset.to_owned();
        move |source| DatasetError::Chunk {
            path: self.path.clone(),
            dataset: dataset.clone(),
            index,
            source: Box::new(source),
        }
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
    /// `/affordance`, flattened `[N][frames][K]`.
    pub fn affordances(&self) -> Result<Vec<f32>, DatasetError> {
        self.column("affordance")
    }

    /// The images of instance `i`: `[frames][cameras][H][W][3]` bytes.
    pub fn read_im(&self, i: usize) -> Result<Vec<u8>, DatasetError> {
        let ds = self.file.dataset("im").map_err(h5err(&self.path))?;
        let a: ndarray::Array6<u8> = ds
            .read_slice(ndarray::s![i..i + 1, .., .., .., .., ..])
            .map_err(self.chunk_error("im", i))?;
        Ok(a.into_raw_vec_and_offset().0)
    }

    /// The segmentation of instance `i`: `[frames][cameras][H][W]` class ids.
    pub fn read_segmentation(&self, i: usize) -> Result<Vec<u8>, DatasetError> {
        let ds = self
            .file
            .dataset("segmentation")
            .map_err(h5err(&self.path))?;
        let a: ndarray::Array5<u8> = ds
            .read_slice(ndarray::s![i..i + 1, .., .., .., ..])
            .map_err(self.chunk_error("segmentation", i))?;
        Ok(a.into_raw_vec_and_offset().0)
    }

    /// The compressed `/im` chunk of instance `i`, as stored (inflate with [`inflate_chunk`]; many
    /// chunks can then be inflated in parallel, outside HDF5's lock).
    pub fn read_im_chunk(&self, i: usize) -> Result<Vec<u8>, DatasetError> {
        let ds = self.file.dataset("im").map_err(h5err(&self.path))?;
        raw::read_chunk(&ds, i as u64).map_err(self.chunk_error("im", i))
    }

    /// The compressed `/segmentation` chunk of instance `i`.
    pub fn read_segmentation_chunk(&self, i: usize) -> Result<Vec<u8>, DatasetError> {
        let ds = self
            .file
            .dataset("segmentation")
            .map_err(h5err(&self.path))?;
        raw::read_chunk(&ds, i as u64).map_err(self.chunk_error("segmentation", i))
    }

    /// Each instance's sampling weight: `/weight` of a world-drawn file (checked on opening to be
    /// finite and positive), 1 for every trial.
    pub fn weights(&self) -> Result<Vec<f32>, DatasetError> {
        match self.meta.source {
            InstanceSource::World => self.column("weight"),
            InstanceSource::Trials => Ok(vec![1.0; self.len]),
        }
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
        debug_assert_eq!(affordance.len(), self.meta.frame_count() * k);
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
            weight: match self.meta.source {
                InstanceSource::World => at!("weight", f32),
                InstanceSource::Trials => 1.0,
            },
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
        let weights = self.weights()?;
        let per = self.meta.frame_count() * self.meta.affordance_names.len();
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
                    affordance: aff[i * per..(i + 1) * per].to_vec(),
                    im_chunk: raw::read_chunk(&im, i as u64).map_err(&e)?,
                    seg_chunk: seg
                        .as_ref()
                        .map(|d| raw::read_chunk(d, i as u64))
                        .transpose()
                        .map_err(&e)?,
                    weight: weights[i],
                })
            })
            .collect()
    }
}

/// How glad-collect writes one dataset: its element type, shape and chunk shape.
struct Layout {
    name: &'static str,
    dtype: hdf5::types::TypeDescriptor,
    shape: Vec<usize>,
    chunk: Vec<usize>,
}

/// A dataset's attributes: its image size, frames, cameras, label rule, map, collection config,
/// generator, run, roads and affordance names.
fn read_meta(file: &hdf5::File, path: &Path) -> Result<DatasetMeta, DatasetError> {
    let bad_attribute = |name: &str, source: hdf5::Error| DatasetError::BadAttribute {
        path: path.to_owned(),
        name: name.to_owned(),
        source,
    };
    let read = |name: &str| read_str(file, name).map_err(|e| bad_attribute(name, e));
    let image_size: u32 = file
        .attr("image_size")
        .and_then(|a| a.read_scalar())
        .map_err(|e| bad_attribute("image_size", e))?;
    let frame_offsets: Vec<i32> = file
        .attr("frame_offsets")
        .and_then(|a| a.read_raw())
        .map_err(|e| bad_attribute("frame_offsets", e))?;
    let run_seed: u64 = file
        .attr("run_seed")
        .and_then(|a| a.read_scalar())
        .map_err(|e| bad_attribute("run_seed", e))?;
    let run_count: u64 = file
        .attr("run_count")
        .and_then(|a| a.read_scalar())
        .map_err(|e| bad_attribute("run_count", e))?;
    let roads = read("roads")?;
    let source = if file.attr("source").is_ok() {
        let name = read("source")?;
        InstanceSource::parse(&name).ok_or_else(|| DatasetError::WrongSchema {
            path: path.to_owned(),
            reason: format!("its `source` attribute is {name:?}, not \"trials\" or \"world\""),
        })?
    } else {
        InstanceSource::Trials
    };
    Ok(DatasetMeta {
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
        source,
    })
}

/// Checks every dataset's element type, shape and chunk shape against what glad-collect writes,
/// before any data is read: libhdf5 trusts a file's layout, and a damaged one (a chunk larger than
/// its dataset, a column of another type) can make it read out of bounds instead of failing.
/// Small columns are one chunk (or contiguous, in files written before they carried checksums);
/// images one chunk per instance.
fn check_layout(file: &hdf5::File, len: usize, meta: &DatasetMeta) -> Result<(), String> {
    use hdf5::H5Type;
    let k = meta.affordance_names.len();
    let column = |name, dtype, shape: Vec<usize>| Layout {
        name,
        dtype,
        chunk: shape.clone(),
        shape,
    };
    let images = |name, shape: Vec<usize>| Layout {
        name,
        dtype: u8::type_descriptor(),
        chunk: [&[1], &shape[1..]].concat(),
        shape,
    };
    let mut expected: Vec<Layout> = SCALAR_COLUMNS
        .iter()
        .map(|&(name, dtype)| column(name, dtype(), vec![len]))
        .collect();
    expected.push(column(
        "affordance",
        f32::type_descriptor(),
        vec![len, meta.frame_count(), k],
    ));
    if meta.source == InstanceSource::World {
        expected.push(column("weight", f32::type_descriptor(), vec![len]));
    }
    expected.push(images("im", meta.im_shape(len)));
    if meta.segmentation {
        expected.push(images("segmentation", meta.segmentation_shape(len)));
    }
    for Layout {
        name,
        dtype,
        shape,
        chunk,
    } in expected
    {
        let ds = file
            .dataset(name)
            .map_err(|_| format!("no /{name} dataset"))?;
        let found = ds
            .dtype()
            .and_then(|t| t.to_descriptor())
            .map_err(|e| format!("/{name} has an unreadable element type ({e})"))?;
        if found != dtype {
            return Err(format!("/{name} holds {found}, expected {dtype}"));
        }
        if ds.shape() != shape {
            return Err(format!(
                "/{name} has shape {:?}, expected {shape:?}",
                ds.shape()
            ));
        }
        // Files written before the small columns carried checksums store them contiguously.
        let stored = ds.chunk();
        let contiguous_column = stored.is_none() && !matches!(name, "im" | "segmentation");
        if stored.as_ref() != Some(&chunk) && !contiguous_column {
            return Err(format!(
                "/{name} is stored in chunks of {stored:?}, expected {chunk:?}"
            ));
        }
    }
    Ok(())
}
