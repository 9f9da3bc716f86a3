//! HDF5 direct chunk I/O (`H5Dwrite_chunk`, `H5Dread_chunk`): chunks go to and from the file as they
//! are stored, already filtered, so compression can run in parallel outside HDF5's global lock and
//! files can be merged without recompressing.

use hdf5::Dataset;
use hdf5_sys::h5d::{H5Dget_chunk_info_by_coord, H5Dread_chunk, H5Dwrite_chunk};
use hdf5_sys::h5p::H5P_DEFAULT;

/// The chunk offset of instance `index` in a dataset chunked one instance per chunk.
fn offset(ds: &Dataset, index: u64) -> Vec<u64> {
    let mut o = vec![0u64; ds.ndim()];
    o[0] = index;
    o
}

/// Writes the stored bytes of instance `index`'s chunk (all filters applied).
pub fn write_chunk(ds: &Dataset, index: u64, bytes: &[u8]) -> hdf5::Result<()> {
    let off = offset(ds, index);
    let status = hdf5::sync::sync(|| unsafe {
        H5Dwrite_chunk(
            ds.id(),
            H5P_DEFAULT,
            0,
            off.as_ptr(),
            bytes.len(),
            bytes.as_ptr().cast(),
        )
    });
    if status < 0 {
        return Err(format!("H5Dwrite_chunk failed for chunk {index}").into());
    }
    Ok(())
}

/// Reads the stored bytes of instance `index`'s chunk.
pub fn read_chunk(ds: &Dataset, index: u64) -> hdf5::Result<Vec<u8>> {
    let off = offset(ds, index);
    let (mut mask, mut addr, mut size) = (0u32, 0u64, 0u64);
    let status = hdf5::sync::sync(|| unsafe {
        H5Dget_chunk_info_by_coord(ds.id(), off.as_ptr(), &mut mask, &mut addr, &mut size)
    });
    if status < 0 || size == 0 {
        return Err(format!("chunk {index} is missing").into());
    }
    let mut buf = vec![0u8; size as usize];
    let mut filters = 0u32;
    let status = hdf5::sync::sync(|| unsafe {
        H5Dread_chunk(
            ds.id(),
            H5P_DEFAULT,
            off.as_ptr(),
            &mut filters,
            buf.as_mut_ptr().cast(),
        )
    });
    if status < 0 {
        return Err(format!("H5Dread_chunk failed for chunk {index}").into());
    }
    if filters != 0 {
        return Err(format!("chunk {index} was stored with filters skipped ({filters:#x})").into());
    }
    Ok(buf)
}
