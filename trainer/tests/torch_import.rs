//! The encoder imported from PyTorch: the same architecture built in PyTorch (torchvision's
//! resnet18 trunk, random weights and BatchNorm statistics) and its state_dict imported through
//! `glad-train import-torch` give the same features, within 1e-4, on the same input.
//!
//! Needs a Python with torch and torchvision: `$GLAD_PYTHON`, else the project's `.venv`. PyPI's
//! torch wheels bring ~6 GB of CUDA libraries, more than CI's disk holds beside the build, so these
//! //! tests are `#[ignore]`d in the default run; `scripts/test.sh --torch` installs torch and runs them.

use std::path::{Path, PathBuf};
use std::process::Command;

use burn::prelude::*;
use glad::estimator::bundle::load_encoder;
use glad::estimator::encoder::feature_len;

fn python() -> PathBuf {
    if let Ok(p) = std::env::var("GLAD_PYTHON") {
        return p.into();
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python")
}

fn read_f32(path: &Path) -> Vec<f32> {
    std::fs::read(path)
        .unwrap()
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect()
}

fn check(size: usize, batch: usize) {
    let dir = tempfile::tempdir().unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/torch_encoder.py");
    let o = Command::new(python())
        .arg(&script)
        .arg(dir.path())
        .args([size.to_string(), batch.to_string(), "7".into()])
        .output()
        .expect("a Python with torch (set GLAD_PYTHON or run scripts/setup.sh)");
    assert!(
        o.status.success(),
        "PyTorch side failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let enc = dir.path().join("imported.bpk");
    let o = Command::new(env!("CARGO_BIN_EXE_glad-train"))
        .args(["import-torch", "--state-dict"])
        .arg(dir.path().join("encoder.pt"))
        .arg("--out")
        .arg(&enc)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "import-torch failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let device = glad::estimator::default_device();
    let encoder = load_encoder(&enc, &device).unwrap();
    let input = read_f32(&dir.path().join("input.f32"));
    let expected = read_f32(&dir.path().join("features.f32"));
    let f = feature_len(size);
    assert_eq!(expected.len(), batch * f);
    let x = Tensor::<5>::from_data(TensorData::new(input, [batch, 4, 12, size, size]), &device);
    let ours = encoder.features(x).into_data().try_to_vec::<f32>().unwrap();
    let worst = ours
        .iter()
        .zip(&expected)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(
        worst < 1e-4,
        "{size} px: largest difference {worst} between burn and PyTorch features"
    );
}

#[test]
#[ignore = "needs PyTorch: scripts/test.sh --torch"]
fn imported_encoder_matches_pytorch_at_64_px() {
    check(64, 2);
}

/// The paper's size: 32,768 features.
#[test]
#[ignore = "needs PyTorch: scripts/test.sh --torch"]
fn imported_encoder_matches_pytorch_at_288_px() {
    check(288, 1);
}

#[test]
#[ignore = "needs PyTorch: scripts/test.sh --torch"]
fn import_rejects_a_state_dict_of_another_network() {
    let dir = tempfile::tempdir().unwrap();
    let pt = dir.path().join("other.pt");
    let code = format!(
        "import torch, torchvision; torch.save(torchvision.models.resnet18(weights=None).state_dict(), '{}')",
        pt.display()
    );
    let o = Command::new(python()).args(["-c", &code]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = Command::new(env!("CARGO_BIN_EXE_glad-train"))
        .args(["import-torch", "--state-dict"])
        .arg(&pt)
        .arg("--out")
        .arg(dir.path().join("x.bpk"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("other.pt"), "{err}");
    assert!(!dir.path().join("x.bpk").exists());
}
