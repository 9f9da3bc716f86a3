//! IM datasets in HDF5, schema 2 (ARCHITECTURE.md, *Data contracts*; `datasets/README.md` documents it for Python users).
//!
//! ```text
//! /im           u8  [N, F frames, C cameras, H, W, 3]  one chunk per instance, deflate
//! /segmentation u8  [N, F, C, H, W]                    optional, one chunk per instance, deflate
//! /label u8 [N] · /behavior u8 [N] · /road u16 [N] · /seed u64 [N] · /min_gap f32 [N]
//! /collision u8 [N] · /index u64 [N] · /affordance f32 [N, F, K]
//! ```
//!
//! F and C are the lengths of the `frame_offsets` and `cameras` attributes: the instance layout
//! the file was collected with (4 and 4 in the paper's, defined by the trial layer).
//!
//! Image chunks are compressed by the caller (in parallel, [`compress_chunk`]) and written straight
//! into the file with HDF5's direct chunk I/O, so a file is a pure function of its instances: a run
//! interrupted and resumed, a run on more threads, and shards merged all give the same bytes.
//! Object modification times are not tracked for the same reason.
//!
//! `schema` holds what a file contains, `attrs` how a file's container and text attributes are
//! stored (checksummed, so damage is an error), `chunks` how image chunks are compressed,
//! `writer` and `reader` write and read files, and `error` says what went wrong.

pub mod attrs;
mod chunks;
mod error;
mod raw;
mod reader;
mod schema;
mod writer;

pub use chunks::{compress_chunk, inflate_chunk, DEFLATE_LEVEL};
pub use error::{one_line, DatasetError};
pub use reader::DatasetFile;
pub use schema::{DatasetMeta, InstanceRecord, InstanceSource, READABLE_SCHEMAS, SCHEMA};
pub use writer::{write_dataset, DatasetWriter};
