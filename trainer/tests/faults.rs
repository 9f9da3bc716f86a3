//! Faults injected through the binaries: damaged and malformed datasets, a features file holding
//! NaN, bundles that do not fit their dataset or each other. Every one must end in a non-zero exit
//! and one line on stderr that names the file and the problem — no panic — and must leave every
//! file it was given as it was and no output at the name it would have written.
//!
//! Datasets are collected for real by `glad-collect` (beside `glad-train`, built by
//! `cargo test --workspace`) and damaged with h5py from the project's `.venv` (`scripts/setup.sh`).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{collect, ok, run, s, text};

/// Runs a command that must be refused: exit status 1, exactly one line on stderr naming `file`
/// and containing `problem`, no panic. Returns the line.
fn refused(name: &str, args: &[&str], file: &Path, problem: &str) -> String {
    let o = run(name, args);
    let err = String::from_utf8_lossy(&o.stderr).trim().to_string();
    assert_eq!(
        o.status.code(),
        Some(1),
        "{name} {args:?} should be refused:\n{}",
        text(&o)
    );
    assert!(
        !err.contains("panicked"),
        "{name} {args:?} panicked:\n{err}"
    );
    assert_eq!(
        err.lines().count(),
        1,
        "{name} {args:?}: not one line:\n{err}"
    );
    let shown = file.display().to_string();
    assert!(
        err.contains(&shown),
        "{name} {args:?}: {shown} not named:\n{err}"
    );
    assert!(
        err.contains(problem),
        "{name} {args:?}: {problem:?} not said:\n{err}"
    );
    // With --nocapture: the table of faults and answers.
    eprintln!("FAULT {name} {}: {err}", args.first().unwrap_or(&""));
    err
}

fn python() -> PathBuf {
    if let Ok(p) = std::env::var("GLAD_PYTHON") {
        return p.into();
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python")
}

/// Runs a Python program (with h5py and numpy) given its arguments; returns its stdout.
fn py(program: &str, args: &[&Path]) -> String {
    let o = Command::new(python())
        .arg("-c")
        .arg(program)
        .args(args)
        .output()
        .expect("python (run scripts/setup.sh)");
    assert!(o.status.success(), "python failed:\n{}", text(&o));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The file's bytes, to show afterwards that a refused command left it alone.
fn bytes(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Flips the byte `at` of `file` (xor 0x01: the smallest change, a label 1 read as 0).
fn flip(file: &Path, at: u64) {
    let mut b = bytes(file);
    b[at as usize] ^= 0x01;
    std::fs::write(file, b).unwrap();
}

/// The byte offset of a chunk's stored bytes: chunk `index` of `dataset`, plus `into` bytes.
fn chunk_offset(file: &Path, dataset: &str, index: usize, into: &str) -> u64 {
    let program = format!(
        "import sys, h5py\nd = h5py.File(sys.argv[1], 'r')['{dataset}']\n\
         info = d.id.get_chunk_info({index})\nprint(info.byte_offset + {into}, info.size)"
    );
    let out = py(&program, &[file]);
    out.split_whitespace().next().unwrap().parse().unwrap()
}

/// Copies `src` to `dst` and applies `edit` (Python on the h5py file `f`) to the copy.
fn edited(src: &Path, dst: &Path, edit: &str) -> PathBuf {
    std::fs::copy(src, dst).unwrap();
    py(
        &format!(
            "import sys, h5py, numpy as np\nf = h5py.File(sys.argv[1], 'r+')\n{edit}\nf.close()"
        ),
        &[dst],
    );
    dst.to_owned()
}

#[test]
fn damaged_and_malformed_datasets_are_refused_by_every_reader() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = collect(d, "good.h5", 6, 40, 5);
    let png = d.join("inspect.png");
    let run_dir = d.join("pretrain");
    // Readers of the whole file: stats, inspect, pretraining.
    let readers = |file: &Path, problem: &str| {
        let before = bytes(file);
        refused("glad-collect", &["stats", s(file)], file, problem);
        refused(
            "glad-collect",
            &["inspect", s(file), "--index", "0", "--png", s(&png)],
            file,
            problem,
        );
        refused(
            "glad-train",
            &[
                "pretrain",
                "--data",
                s(file),
                "--out",
                s(&run_dir),
                "--epochs",
                "1",
                "--batch",
                "2",
            ],
            file,
            problem,
        );
        assert_eq!(before, bytes(file), "{} was changed", file.display());
        assert!(!png.exists(), "inspect wrote {}", png.display());
        assert!(
            !run_dir.join("encoder.bpk").exists(),
            "pretraining finished on {}",
            file.display()
        );
    };

    // One bit of /label flipped: the column's checksum fails, whatever the bit.
    let label = d.join("label-flipped.h5");
    std::fs::copy(&good, &label).unwrap();
    flip(&label, chunk_offset(&label, "label", 0, "2"));
    readers(&label, "cannot read /label (damaged");

    // A label of the right checksum but no meaning (a foreign writer).
    let seven = edited(&good, &d.join("label-seven.h5"), "f['label'][0] = 7");
    readers(&seven, "/label holds 7 at instance 0; expected 0 or 1");
    let road = edited(&good, &d.join("road-past.h5"), "f['road'][1] = 999");
    readers(&road, "/road holds 999 at instance 1");

    // Right schema, wrong /im shape; columns of different lengths; no instances at all.
    let shape = edited(
        &good,
        &d.join("im-shape.h5"),
        "del f['im']\nf.create_dataset('im', shape=(6, 4, 4, 40, 40), dtype='u1')",
    );
    readers(
        &shape,
        "/im has shape [6, 4, 4, 40, 40], expected [N, 4, 4, 40, 40, 3]",
    );
    let short = edited(
        &good,
        &d.join("short-column.h5"),
        "v = f['min_gap'][:-1]\ndel f['min_gap']\nf['min_gap'] = v",
    );
    readers(&short, "/min_gap has shape [5], expected [6]");
    let empty = edited(
        &good,
        &d.join("empty.h5"),
        "for name in list(f):\n    shape = (0,) + f[name].shape[1:]\n    dtype = f[name].dtype\n    del f[name]\n    f.create_dataset(name, shape=shape, dtype=dtype)",
    );
    readers(&empty, "the dataset holds no instances");

    // One bit inside instance 2's compressed images: its zlib stream no longer checks. The
    // columns are intact, so stats still reports; what reads the images is refused.
    let im = d.join("im-flipped.h5");
    std::fs::copy(&good, &im).unwrap();
    flip(&im, chunk_offset(&im, "im", 2, "info.size // 2"));
    let before = bytes(&im);
    ok("glad-collect", &["stats", s(&im)]);
    refused(
        "glad-collect",
        &["inspect", s(&im), "--index", "2", "--png", s(&png)],
        &im,
        "cannot read /im of instance 2",
    );
    assert!(!png.exists());
    refused(
        "glad-train",
        &[
            "pretrain",
            "--data",
            s(&im),
            "--out",
            s(&run_dir),
            "--epochs",
            "1",
            "--batch",
            "2",
        ],
        &im,
        "/im of instance 2",
    );
    assert!(!run_dir.join("encoder.bpk").exists());
    assert_eq!(before, bytes(&im));

    // The undamaged file still reads: the faults above are the files', not the readers'.
    ok("glad-collect", &["stats", s(&good)]);
}

#[test]
fn features_and_bundles_that_do_not_fit_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let data = collect(d, "data.h5", 12, 40, 5);
    let other_size = collect(d, "other.h5", 4, 48, 5);
    let run_dir = d.join("run");
    let encoder = common::quick_encoder(&run_dir, &data);
    let features = run_dir.join("features.h5");
    common::features(&data, &encoder, &features);
    let bundles = run_dir.join("bundles");
    ok(
        "glad-train",
        &[
            "export",
            "--features",
            s(&features),
            "--encoder",
            s(&encoder),
            "--out",
            s(&bundles),
            "--allow-leak",
        ],
    );

    // A NaN in the features: refused before any head is trained on it.
    let nan = edited(&features, &d.join("nan.h5"), "f['features'][3, 5] = np.nan");
    let curves = d.join("curves");
    refused(
        "glad-train",
        &[
            "curves",
            "--features",
            s(&nan),
            "--out",
            s(&curves),
            "--no-ceiling",
            "--allow-leak",
        ],
        &nan,
        "/features holds NaN at row 3, column 5",
    );
    assert!(!curves.join("curves.json").exists());
    let inf = edited(&features, &d.join("inf.h5"), "f['features'][0, 0] = np.inf");
    let out = d.join("bundles-inf");
    refused(
        "glad-train",
        &[
            "export",
            "--features",
            s(&inf),
            "--encoder",
            s(&encoder),
            "--out",
            s(&out),
            "--allow-leak",
        ],
        &inf,
        "/features holds inf at row 0, column 0",
    );
    assert!(!out.exists());

    // A bundle scored on a dataset of another image size.
    let ann = bundles.join("se-ann");
    refused(
        "glad-train",
        &["eval", "--estimator", s(&ann), "--data", s(&other_size)],
        &other_size,
        "images are 48 px, but the estimator",
    );

    // A manifest whose feature length does not fit its image size.
    let odd = d.join("odd-manifest");
    copy_dir(&ann, &odd);
    let manifest = odd.join("estimator.toml");
    let toml = std::fs::read_to_string(&manifest).unwrap();
    let changed = toml.replacen("feature_len = 2048", "feature_len = 8192", 1);
    assert_ne!(
        toml,
        changed,
        "feature_len = 2048 not in {}",
        manifest.display()
    );
    std::fs::write(&manifest, changed).unwrap();
    refused(
        "glad-train",
        &["eval", "--estimator", s(&odd), "--data", s(&data)],
        &manifest,
        "feature_len 8192 does not match 40 px images (2048)",
    );

    // SE-ANN and SE-SVM of different image sizes given together.
    let mixed = d.join("mixed");
    copy_dir(&ann, &mixed.join("se-ann"));
    copy_dir(&bundles.join("se-svm"), &mixed.join("se-svm"));
    let svm_manifest = mixed.join("se-svm/estimator.toml");
    let toml = std::fs::read_to_string(&svm_manifest).unwrap();
    std::fs::write(
        &svm_manifest,
        toml.replacen("image_size = 40", "image_size = 48", 1),
    )
    .unwrap();
    let request = ["plan", "--estimator", s(&mixed)];
    refused("glad", &request, &mixed, "takes 40 px images but");
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), to.join(entry.file_name())).unwrap();
    }
}
