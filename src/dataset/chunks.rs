//! How image chunks are stored: one deflated chunk per instance, compressed and inflated outside
//! HDF5 (in parallel) and moved to and from the file as stored bytes.

use std::io::Write;

/// Deflate level of the image chunks.
pub const DEFLATE_LEVEL: u32 = 1;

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
