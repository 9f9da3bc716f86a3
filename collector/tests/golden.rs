//! Golden outputs of a collection: a tiny run (8 instances of 32 px, seed 11, segmentation on) is
//! collected by the binary and every decoded column — labels, behaviours, roads, seeds, minimum
//! gaps, collisions, indices, affordances — and the decoded images and class maps are hashed and
//! compared with the digests committed in `tests/golden/collection.txt`. Any change of the world,
//! the trial protocol or the renderer's pixels fails here, so that it is made on purpose: after
//! such a change, regenerate the digests with
//!
//!     GLAD_BLESS=1 cargo test --workspace --test golden
//!
//! and say in CHANGELOG.md why they changed.

mod common;

use std::path::Path;

use glad::dataset::DatasetFile;
use sha2::{Digest, Sha256};

/// The committed digests, one `name sha256` a line.
const GOLDEN: &str = "tests/golden/collection.txt";

fn hex(bytes: &[u8]) -> String {
    format!("{:x}", Sha256::digest(bytes))
}

/// Little-endian bytes of a column.
fn le<T: Copy, const N: usize>(v: &[T], to: impl Fn(T) -> [u8; N]) -> Vec<u8> {
    v.iter().flat_map(|&x| to(x)).collect()
}

/// The digest of every decoded column and of the images, in a fixed order.
fn digests(path: &Path) -> String {
    let f = DatasetFile::open(path).unwrap();
    let mut ims = Vec::new();
    let mut segs = Vec::new();
    for i in 0..f.len() {
        ims.extend(f.read_im(i).unwrap());
        segs.extend(f.read_segmentation(i).unwrap());
    }
    let columns: Vec<(&str, Vec<u8>)> = vec![
        ("count", (f.len() as u64).to_le_bytes().to_vec()),
        ("label", f.labels().unwrap()),
        ("behavior", f.behaviors().unwrap()),
        ("road", le(&f.roads().unwrap(), u16::to_le_bytes)),
        ("seed", le(&f.seeds().unwrap(), u64::to_le_bytes)),
        ("min_gap", le(&f.min_gaps().unwrap(), f32::to_le_bytes)),
        ("collision", f.collisions().unwrap()),
        ("index", le(&f.indices().unwrap(), u64::to_le_bytes)),
        (
            "affordance",
            le(&f.affordances().unwrap(), f32::to_le_bytes),
        ),
        ("im", ims),
        ("segmentation", segs),
    ];
    columns
        .iter()
        .map(|(name, bytes)| format!("{name} {}\n", hex(bytes)))
        .collect()
}

#[test]
fn a_tiny_collection_decodes_to_its_committed_digests() {
    let dir = tempfile::tempdir().unwrap();
    let out = common::collect(
        dir.path(),
        "golden",
        "[collect]\ncount = 8\npart_size = 4\nbatch = 4\nseed = 11\nsegmentation = true\n\
         [camera]\nimage_size = 32\n",
    );
    let got = digests(&out);
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join(GOLDEN);
    if std::env::var_os("GLAD_BLESS").is_some() {
        std::fs::create_dir_all(golden.parent().unwrap()).unwrap();
        std::fs::write(&golden, &got).unwrap();
        eprintln!("wrote {}", golden.display());
        return;
    }
    let want = std::fs::read_to_string(&golden).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; write it with GLAD_BLESS=1 cargo test --workspace --test golden",
            golden.display()
        )
    });
    let differ: Vec<&str> = got
        .lines()
        .zip(want.lines())
        .filter(|(g, w)| g != w)
        .map(|(g, _)| g.split(' ').next().unwrap_or(""))
        .collect();
    assert!(
        differ.is_empty() && got.lines().count() == want.lines().count(),
        "the collection changed: columns {differ:?} differ from {} (a deliberate change? \
         regenerate with GLAD_BLESS=1 cargo test --workspace --test golden and say why in \
         CHANGELOG.md)\ngot:\n{got}",
        golden.display()
    );
}
