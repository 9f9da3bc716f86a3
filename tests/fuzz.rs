//! Fuzzing on the stable toolchain: byte-mutating property tests (proptest) of every parser that
//! reads a user's file — the OpenDRIVE import, the POI, request and trial-config TOML, the
//! estimator manifest and world calibration, and opening a dataset (anywhere in the file, and its
//! stored data in particular). Each case takes a valid
//! file, flips, inserts, deletes or truncates bytes, and hands the result to the parser: it must
//! return (Ok or a typed error), never panic. A failure shrinks to a small mutation, and proptest
//! keeps it in `tests/fuzz.proptest-regressions` (committed), so every crash found stays a
//! regression case.
//!
//! CI runs a bounded number of cases (`PROPTEST_CASES`, 32 by default here); `scripts/fuzz.sh`
//! runs many more.

use std::path::Path;

use proptest::prelude::*;

/// One edit of a byte string.
#[derive(Debug, Clone)]
enum Edit {
    /// Xor the byte at this position (modulo the length) with a non-zero mask.
    Flip(usize, u8),
    /// Insert bytes at this position.
    Insert(usize, Vec<u8>),
    /// Delete up to this many bytes from this position.
    Delete(usize, usize),
    /// Keep only this share (per mille) of the bytes.
    Truncate(u16),
    /// Overwrite with a byte that is special to the format's text (quotes, brackets, digits).
    Special(usize, u8),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        4 => (any::<usize>(), 1u8..=255).prop_map(|(at, m)| Edit::Flip(at, m)),
        2 => (any::<usize>(), proptest::collection::vec(any::<u8>(), 1..16))
            .prop_map(|(at, b)| Edit::Insert(at, b)),
        2 => (any::<usize>(), 1usize..64).prop_map(|(at, n)| Edit::Delete(at, n)),
        1 => (0u16..1000).prop_map(Edit::Truncate),
        3 => (any::<usize>(), proptest::sample::select(b"\"'[]{}<>=,.-+0123456789eE\n#/ \0".to_vec()))
            .prop_map(|(at, b)| Edit::Special(at, b)),
    ]
}

/// `bytes` with `edits` applied in order.
fn mutate(bytes: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    for e in edits {
        let len = b.len().max(1);
        match e {
            Edit::Flip(at, m) => {
                if !b.is_empty() {
                    b[at % len] ^= m;
                }
            }
            Edit::Insert(at, x) => {
                let at = at % (b.len() + 1);
                b.splice(at..at, x.iter().copied());
            }
            Edit::Delete(at, n) => {
                if !b.is_empty() {
                    let at = at % len;
                    let end = (at + n).min(b.len());
                    b.drain(at..end);
                }
            }
            Edit::Truncate(per_mille) => b.truncate(b.len() * *per_mille as usize / 1000),
            Edit::Special(at, c) => {
                if !b.is_empty() {
                    b[at % len] = *c;
                }
            }
        }
    }
    b
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    proptest::collection::vec(edit(), 1..6)
}

/// Text the parsers read: invalid UTF-8 is what `read_to_string` refuses before any parser runs.
fn text(bytes: Vec<u8>) -> String {
    String::from_utf8_lossy(&bytes).into_owned()
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|c| c.parse().ok())
            .unwrap_or(32),
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn the_opendrive_import_never_panics(e in edits()) {
        let xodr = text(mutate(glad::map::BUILTIN_TOWN_XODR.as_bytes(), &e));
        let _ = glad::map::Map::from_xodr_text(&xodr, Path::new("fuzz.xodr"), "fuzz");
    }

    #[test]
    fn the_poi_file_never_panics(e in edits()) {
        let map = builtin();
        let pois = text(mutate(glad::map::BUILTIN_TOWN_POIS.as_bytes(), &e));
        let _ = glad::map::pois::parse_pois(&pois, Path::new("fuzz.pois.toml"), &map.graph);
    }

    #[test]
    fn the_service_request_never_panics(e in edits()) {
        let request = text(mutate(glad::planner::service::PAPER_REQUEST.as_bytes(), &e));
        if let Ok(r) = glad::planner::service::ServiceRequest::from_toml(&request, "fuzz.toml") {
            // A request that parses must also resolve, or be refused, on the map.
            let _ = r.resolve(builtin());
        }
    }

    #[test]
    fn the_trial_config_never_panics(e in edits()) {
        let cfg = glad::trial::TrialConfig::default().to_toml();
        let _ = glad::trial::TrialConfig::from_toml(&text(mutate(cfg.as_bytes(), &e)), Path::new("fuzz.toml"));
    }
}

fn builtin() -> &'static glad::map::Map {
    static MAP: std::sync::OnceLock<glad::map::Map> = std::sync::OnceLock::new();
    MAP.get_or_init(glad::map::Map::builtin)
}

/// The bundle files (feature `estimator`): a real manifest and world calibration, mutated.
#[cfg(feature = "estimator")]
mod bundle {
    use super::*;

    const FIXTURE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/bundle");

    proptest! {
        #![proptest_config(config())]

        #[test]
        fn the_estimator_manifest_never_panics(e in edits()) {
            let dir = tempfile::tempdir().unwrap();
            let good = std::fs::read(Path::new(FIXTURE).join("estimator.toml")).unwrap();
            std::fs::write(dir.path().join("estimator.toml"), mutate(&good, &e)).unwrap();
            let _ = glad::estimator::manifest::EstimatorManifest::load(dir.path());
        }

        #[test]
        fn the_world_calibration_never_panics(e in edits()) {
            let dir = tempfile::tempdir().unwrap();
            let good = std::fs::read(Path::new(FIXTURE).join("world-calibration.json")).unwrap();
            std::fs::write(dir.path().join("world-calibration.json"), mutate(&good, &e)).unwrap();
            let _ = glad::estimator::world_calibration::WorldCalibration::load(dir.path());
        }
    }

    #[test]
    fn the_fixtures_are_valid() {
        glad::estimator::manifest::EstimatorManifest::load(Path::new(FIXTURE)).unwrap();
        assert!(
            glad::estimator::world_calibration::WorldCalibration::load(Path::new(FIXTURE))
                .unwrap()
                .is_some()
        );
    }
}

/// Opening a dataset (feature `hdf5`): a small real file, mutated, opened and read through.
#[cfg(feature = "hdf5")]
mod dataset {
    use super::*;
    use glad::dataset::{compress_chunk, write_dataset, DatasetFile, DatasetMeta, InstanceRecord};

    const SIZE: u32 = 8;
    const COUNT: usize = 3;

    /// A valid dataset of three 8-px instances, written once.
    fn good() -> &'static [u8] {
        static BYTES: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
        BYTES.get_or_init(|| {
            let dir = tempfile::tempdir().unwrap();
            let path = dir.path().join("good.h5");
            let meta = DatasetMeta {
                image_size: SIZE,
                frame_offsets: vec![-10, -2, -1, 0],
                cameras: ["front", "back", "left", "right"]
                    .map(String::from)
                    .to_vec(),
                label_rule: "paper".into(),
                map_name: "glad-town".into(),
                map_sha256: "0".repeat(64),
                config: String::new(),
                generator: "fuzz".into(),
                run_seed: 1,
                run_count: COUNT as u64,
                roads: vec!["1:L".into(), "1:R".into()],
                segmentation: false,
                affordance_names: vec!["a".into(), "b".into()],
                source: Default::default(),
            };
            let s = SIZE as usize;
            let records: Vec<InstanceRecord> = (0..COUNT)
                .map(|i| InstanceRecord {
                    index: i as u64,
                    label: (i % 2) as u8,
                    behavior: 0,
                    road: (i % 2) as u16,
                    seed: 7 + i as u64,
                    min_gap: 1.5,
                    collision: 0,
                    affordance: vec![0.5; 4 * 2],
                    im_chunk: compress_chunk(&vec![i as u8; 16 * s * s * 3]),
                    seg_chunk: None,
                    weight: 1.0,
                })
                .collect();
            write_dataset(&path, &meta, &records).unwrap();
            std::fs::read(&path).unwrap()
        })
    }

    /// Everything a reader does with a file: open, the columns, every instance's images.
    fn read_through(path: &Path) {
        let Ok(f) = DatasetFile::open(path) else {
            return;
        };
        let _ = (
            f.labels(),
            f.seeds(),
            f.min_gaps(),
            f.indices(),
            f.affordances(),
        );
        for i in 0..f.len() {
            if let Ok(chunk) = f.read_im_chunk(i) {
                let _ = glad::dataset::inflate_chunk(&chunk, 16 * (SIZE * SIZE) as usize * 3);
            }
            let _ = f.read_im(i);
            let _ = f.record(i);
        }
    }

    /// The byte ranges of the file's stored data: every chunk of every column and of `/im` —
    /// where damage on a disk lands most. Mutated alone, they reach the checks of the columns and
    /// images, which damage of the whole file mostly leaves to libhdf5's metadata checksums.
    fn data_ranges(path: &Path) -> Vec<std::ops::Range<usize>> {
        let file = hdf5::File::open(path).unwrap();
        let mut ranges = Vec::new();
        for name in [
            "label",
            "behavior",
            "road",
            "seed",
            "min_gap",
            "collision",
            "index",
            "affordance",
            "im",
        ] {
            let ds = file.dataset(name).unwrap();
            let chunks = if name == "im" { COUNT } else { 1 };
            for i in 0..chunks {
                let mut offset = vec![0u64; ds.ndim()];
                offset[0] = i as u64;
                let (mut mask, mut addr, mut size) = (0u32, 0u64, 0u64);
                // Under hdf5-metno's lock: libhdf5 is not thread-safe, and tests run on threads.
                let status = hdf5::sync::sync(|| unsafe {
                    hdf5_sys::h5d::H5Dget_chunk_info_by_coord(
                        ds.id(),
                        offset.as_ptr(),
                        &mut mask,
                        &mut addr,
                        &mut size,
                    )
                });
                assert!(status >= 0 && size > 0, "/{name} chunk {i}");
                ranges.push(addr as usize..(addr + size) as usize);
            }
        }
        ranges
    }

    /// `bytes` with `edits` applied to the data ranges in place (flips and special bytes), or
    /// truncated anywhere: truncation, unlike damaged metadata, libhdf5 checks.
    fn mutate_data(bytes: &[u8], data: &[std::ops::Range<usize>], edits: &[Edit]) -> Vec<u8> {
        let total: usize = data.iter().map(|r| r.len()).sum();
        let place = |at: usize| {
            let mut i = at % total;
            for r in data {
                if i < r.len() {
                    return r.start + i;
                }
                i -= r.len();
            }
            unreachable!()
        };
        let mut b = bytes.to_vec();
        let mut cut = b.len();
        for e in edits {
            match e {
                Edit::Flip(at, m) => b[place(*at)] ^= m,
                Edit::Special(at, c) => b[place(*at)] = *c,
                Edit::Truncate(per_mille) => cut = cut.min(b.len() * *per_mille as usize / 1000),
                // Moving bytes would move the metadata's targets: a metadata change.
                Edit::Insert(..) | Edit::Delete(..) => {}
            }
        }
        b.truncate(cut);
        b
    }

    fn good_data_ranges() -> &'static [std::ops::Range<usize>] {
        static RANGES: std::sync::OnceLock<Vec<std::ops::Range<usize>>> =
            std::sync::OnceLock::new();
        RANGES.get_or_init(|| {
            let dir = tempfile::tempdir().unwrap();
            let path = dir.path().join("good.h5");
            std::fs::write(&path, good()).unwrap();
            data_ranges(&path)
        })
    }

    proptest! {
        // Each case in a child process: libhdf5 is C, and a crash in it must be a failing,
        // shrinkable case rather than the end of the test binary.
        #![proptest_config(ProptestConfig { fork: true, ..config() })]

        /// Damage anywhere: the superblock, the object headers and their attributes, the chunk
        /// indices, the data, bytes inserted or removed. Schema 2's checksummed metadata and
        /// fixed-length text attributes are what make this an error rather than a crash of
        /// libhdf5 (schema 1's global heap crashed it in `H5HG_read`).
        #[test]
        fn opening_a_dataset_never_panics(e in edits()) {
            let dir = tempfile::tempdir().unwrap();
            let path = dir.path().join("fuzz.h5");
            std::fs::write(&path, mutate(good(), &e)).unwrap();
            read_through(&path);
        }

        /// Damage in the stored data only: the columns' and images' own checks.
        #[test]
        fn damaged_stored_data_never_panics(e in edits()) {
            let dir = tempfile::tempdir().unwrap();
            let path = dir.path().join("fuzz.h5");
            std::fs::write(&path, mutate_data(good(), good_data_ranges(), &e)).unwrap();
            read_through(&path);
        }
    }

    #[test]
    fn the_unmutated_dataset_reads() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("good.h5");
        std::fs::write(&path, good()).unwrap();
        let f = DatasetFile::open(&path).unwrap();
        assert_eq!(f.len(), COUNT);
        read_through(&path);
    }
}
