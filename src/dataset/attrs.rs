//! How glad stores an HDF5 file's container and its text attributes — the IM datasets here, the
//! features files of the trainer — so that damage anywhere in a file is an error, not a crash.
//!
//! Files are written in the HDF5 1.10 format ([`create_file`]): every piece of metadata (the
//! superblock, the object headers that hold the attributes, the chunk indices) carries a
//! checksum that libhdf5 verifies as it reads, so a changed byte there is refused on opening.
//! Text attributes are fixed-length UTF-8 strings ([`write_str`]), stored inside the object
//! header: variable-length strings would live in the global heap, which has no checksum and
//! which libhdf5 follows without bounds checks (a damaged reference crashed it in `H5HG_read`).
//! [`read_str`] reads both, so files of schema 1 (variable-length) still open.

use std::path::Path;

use hdf5::file::LibraryVersion;
use hdf5::types::{TypeDescriptor, VarLenAscii, VarLenUnicode};
use hdf5_sys::h5a::{H5Aread, H5Awrite};

/// Creates (truncates) the HDF5 file at `path` in the 1.10 format, whatever the newest format the
/// installed libhdf5 knows (the same bytes on every system), without object time stamps (the
/// same bytes at every time).
pub fn create_file(path: &Path) -> hdf5::Result<hdf5::File> {
    hdf5::File::with_options()
        .with_fapl(|p| p.libver_bounds(LibraryVersion::V110, LibraryVersion::V110))
        .with_fcpl(|p| p.obj_track_times(false))
        .create(path)
}

/// Writes the scalar text attribute `name` as a fixed-length UTF-8 string of `value`'s bytes
/// (one NUL byte for the empty string: HDF5 has no zero-length string type).
pub fn write_str(loc: &hdf5::Location, name: &str, value: &str) -> hdf5::Result<()> {
    let mut bytes = value.as_bytes().to_vec();
    if bytes.is_empty() {
        bytes.push(0);
    }
    let attr = loc
        .new_attr_builder()
        .empty_as(TypeDescriptor::FixedUnicode(bytes.len()))
        .create(name)?;
    let dtype = attr.dtype()?;
    // Memory and file type are the same string type: no conversion, the bytes as they are.
    let status =
        hdf5::sync::sync(|| unsafe { H5Awrite(attr.id(), dtype.id(), bytes.as_ptr().cast()) });
    if status < 0 {
        return Err(format!("cannot write the attribute `{name}`").into());
    }
    Ok(())
}

/// Reads the scalar text attribute `name`: a fixed-length string (schema 2, [`write_str`]; its
/// NUL padding removed) or a variable-length one (schema 1). Anything else, or bytes that are
/// not UTF-8, is an error.
pub fn read_str(loc: &hdf5::Location, name: &str) -> hdf5::Result<String> {
    let attr = loc.attr(name)?;
    if !attr.is_scalar() {
        return Err(format!("`{name}` is not a single value").into());
    }
    let dtype = attr.dtype()?;
    match dtype.to_descriptor()? {
        TypeDescriptor::FixedUnicode(size) | TypeDescriptor::FixedAscii(size) => {
            let mut buf = vec![0u8; size];
            let status = hdf5::sync::sync(|| unsafe {
                H5Aread(attr.id(), dtype.id(), buf.as_mut_ptr().cast())
            });
            if status < 0 {
                return Err(format!("cannot read the attribute `{name}`").into());
            }
            let end = buf.iter().rposition(|&b| b != 0).map_or(0, |i| i + 1);
            buf.truncate(end);
            String::from_utf8(buf).map_err(|_| format!("`{name}` is not UTF-8 text").into())
        }
        TypeDescriptor::VarLenUnicode => Ok(attr.read_scalar::<VarLenUnicode>()?.as_str().into()),
        TypeDescriptor::VarLenAscii => Ok(attr.read_scalar::<VarLenAscii>()?.as_str().into()),
        other => Err(format!("`{name}` is not text but {other:?}").into()),
    }
}
