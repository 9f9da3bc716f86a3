//! Interop with Python: h5py reads a collected file (shapes, dtypes, attributes), a file with
//! schema 1's variable-length text attributes is still read, a foreign and a wrong-schema HDF5
//! file written by h5py are refused with clear errors, and the dataset notebook runs
//! under `jupyter nbconvert --execute`. Python comes from the project's `.venv` (made by
//! scripts/setup.sh), or `python3` on the PATH.

use std::path::{Path, PathBuf};
mod common;

use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_owned()
}

fn venv_tool(name: &str) -> PathBuf {
    let p = root().join(".venv/bin").join(name);
    if p.exists() {
        p
    } else {
        PathBuf::from(if name == "python" { "python3" } else { name })
    }
}

fn tiny_dataset(dir: &Path) -> PathBuf {
    common::collect(
        dir,
        "tiny",
        "[collect]\ncount = 8\npart_size = 4\nseed = 3\n[camera]\nimage_size = 32\n",
    )
}

fn python(script: &str, args: &[&Path]) -> std::process::Output {
    let o = Command::new(venv_tool("python"))
        .arg("-c")
        .arg(script)
        .args(args)
        .output()
        .expect("python3 (run scripts/setup.sh)");
    assert!(
        o.status.success(),
        "python failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// h5py reads a world-drawn file: its `source` attribute and a finite, positive `/weight` per
/// instance, which reweights its unsafe share below the kept one.
#[test]
fn h5py_reads_a_world_drawn_file_and_its_weights() {
    let dir = tempfile::tempdir().unwrap();
    let file = common::collect(
        dir.path(),
        "world",
        "[collect]\nsource = \"world\"\ncount = 6\npart_size = 3\nseed = 3\nsegmentation = false\n\
         [camera]\nimage_size = 32\n[draw]\negos = 4\nwarmup_s = 5.0\nper_episode = 3\nkeep_safe = 0.5\n",
    );
    let script = r#"
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], "r")
assert f.attrs["source"].decode() == "world", f.attrs["source"]
w, y = f["weight"][:], f["label"][:]
assert w.dtype == np.float32 and w.shape == (6,), (w.dtype, w.shape)
assert np.all(np.isfinite(w)) and np.all(w > 0), w
assert set(w[y == 1]) <= {1.0} and set(w[y == 0]) <= {2.0}, (w, y)
print((w * y).sum() / w.sum() <= y.mean())
"#;
    let o = python(script, &[&file]);
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), "True");
}

#[test]
fn h5py_reads_a_collected_file() {
    let dir = tempfile::tempdir().unwrap();
    let file = tiny_dataset(dir.path());
    let script = r#"
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], "r")
# Text attributes are fixed-length UTF-8 strings: h5py gives bytes.
text = lambda name: f.attrs[name].decode("utf-8")
assert f.attrs["schema"] == 2
assert f.attrs["image_size"] == 32
assert list(f.attrs["frame_offsets"]) == [-10, -2, -1, 0]
assert text("cameras") == "front,back,left,right"
assert text("map_name") == "glad-town" and len(text("map_sha256")) == 64
assert "collect" in text("config") and text("generator").startswith("glad-collect")
# The HDF5 1.10 format: superblock version 3, whose metadata is checksummed.
assert f.id.get_create_plist().get_version()[0] == 3, f.id.get_create_plist().get_version()
im = f["im"]
assert im.shape == (8, 4, 4, 32, 32, 3) and im.dtype == np.uint8
assert im.chunks == (1, 4, 4, 32, 32, 3) and im.compression == "gzip"
x = im[3]
assert x.std() > 5, "images are blank"
seg = f["segmentation"]
assert seg.shape == (8, 4, 4, 32, 32) and seg.dtype == np.uint8 and seg[:].max() <= 5
for name, dt in [("label", np.uint8), ("behavior", np.uint8), ("road", np.uint16), ("seed", np.uint64),
                 ("min_gap", np.float32), ("collision", np.uint8), ("index", np.uint64)]:
    d = f[name]
    assert d.shape == (8,) and d.dtype == dt, (name, d.shape, d.dtype)
assert list(f["index"][:]) == list(range(8))
assert f["affordance"].shape == (8, 4, 10) and f["affordance"].dtype == np.float32
roads = text("roads").split("\n")
assert len(roads) == 34 and int(f["road"][:].max()) < len(roads)
assert set(np.unique(f["label"][:])) <= {0, 1}
print("ok")
"#;
    python(script, &[&file]);
}

/// A file whose text attributes are variable-length strings, as schema 1 wrote them (h5py writes
/// a Python `str` so), reads as the schema 2 file it was made from.
#[test]
fn schema_1_text_attributes_are_still_read() {
    let dir = tempfile::tempdir().unwrap();
    let file = tiny_dataset(dir.path());
    let old = dir.path().join("schema1.h5");
    std::fs::copy(&file, &old).unwrap();
    let script = r#"
import sys, h5py, numpy as np
with h5py.File(sys.argv[1], "r+") as f:
    for name in ["cameras", "label_rule", "map_name", "map_sha256", "config", "generator",
                 "roads", "affordance_names"]:
        text = f.attrs[name].decode("utf-8")
        del f.attrs[name]
        f.attrs[name] = text
    f.attrs["schema"] = np.uint32(1)
    assert h5py.check_string_dtype(f.attrs.get_id("roads").dtype).length is None
"#;
    python(script, &[&old]);
    let stats = |path: &Path| {
        let o = Command::new(env!("CARGO_BIN_EXE_glad-collect"))
            .arg("stats")
            .arg(path)
            .arg("--json")
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout).unwrap()
    };
    let (new, old) = (stats(&file), stats(&old));
    assert!(new.contains("glad-town"), "{new}");
    assert_eq!(
        new.replace(&*file.to_string_lossy(), "F"),
        old.replace(&*dir.path().join("schema1.h5").to_string_lossy(), "F")
    );
}

#[test]
fn foreign_and_wrong_schema_files_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let foreign = dir.path().join("foreign.h5");
    let wrong = dir.path().join("wrong.h5");
    let script = r#"
import sys, h5py, numpy as np
with h5py.File(sys.argv[1], "w") as f:
    f["data"] = np.zeros(3)
with h5py.File(sys.argv[2], "w") as f:
    f.attrs["schema"] = np.uint32(7)
    f["im"] = np.zeros((1, 4, 4, 8, 8, 3), dtype=np.uint8)
"#;
    python(script, &[&foreign, &wrong]);
    for (file, needle) in [(&foreign, "no `schema` attribute"), (&wrong, "schema 7")] {
        let o = Command::new(env!("CARGO_BIN_EXE_glad-collect"))
            .arg("stats")
            .arg(file)
            .output()
            .unwrap();
        assert!(!o.status.success());
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(
            e.contains(needle) && e.contains("not a glad IM dataset"),
            "{e}"
        );
    }
}

#[test]
fn the_dataset_notebook_runs() {
    let dir = tempfile::tempdir().unwrap();
    let file = tiny_dataset(dir.path());
    let nb = root().join("notebooks/01_dataset.ipynb");
    let out = dir.path().join("executed.ipynb");
    let o = Command::new(venv_tool("jupyter"))
        .args([
            "nbconvert",
            "--to",
            "notebook",
            "--execute",
            "--ExecutePreprocessor.timeout=300",
            "--output",
        ])
        .arg(&out)
        .arg(&nb)
        .env("GLAD_DATASET", &file)
        .output()
        .expect("jupyter (run scripts/setup.sh)");
    assert!(
        o.status.success(),
        "notebook failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("image/png"), "the notebook drew no figure");
}
