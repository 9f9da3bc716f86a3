//! Importing the encoder from a PyTorch `state_dict` of the same architecture — torchvision's
//! `resnet18` trunk (with a 12-channel `conv1`, without `avgpool`/`fc`) under `trunk.`, then
//! `reduce` (Conv2d 512→512, 2×2, stride 2) and `reduce_bn` — through burn's PyTorch reader.

use std::path::Path;

use anyhow::{bail, Result};
use burn::module::Module;
use burn::store::{BurnpackStore, ModuleSnapshot, PytorchStore};
use glad::estimator::encoder::Encoder;

/// Loads `state_dict` (a `.pt`/`.pth` file; `top_level_key` for a nested dict) into an encoder.
pub fn load_torch_encoder(path: &Path, top_level_key: Option<&str>) -> Result<Encoder> {
    if !path.exists() {
        bail!("{}: no such file", path.display());
    }
    let device = glad::estimator::default_device();
    let mut encoder = Encoder::new(&device);
    let mut store = PytorchStore::from_file(path)
        .with_key_remapping(r"downsample\.0\.", "downsample.conv.")
        .with_key_remapping(r"downsample\.1\.", "downsample.bn.")
        .allow_partial(false);
    if let Some(k) = top_level_key {
        store = store.with_top_level_key(k);
    }
    let result = encoder.load_from(&mut store).map_err(|e| {
        anyhow::anyhow!(
            "{}: not a PyTorch state_dict of this encoder: {e}",
            path.display()
        )
    })?;
    if !result.missing.is_empty() || !result.errors.is_empty() {
        bail!(
            "{}: not a state_dict of this encoder: missing {:?}, mis-shaped {:?}",
            path.display(),
            result
                .missing
                .iter()
                .take(5)
                .map(|m| &m.0)
                .collect::<Vec<_>>(),
            result.errors.iter().take(5).collect::<Vec<_>>()
        );
    }
    let unused: Vec<&String> = result
        .unused
        .iter()
        .filter(|k| !k.ends_with("num_batches_tracked"))
        .collect();
    if !unused.is_empty() {
        bail!(
            "{}: tensors this encoder does not have: {:?}",
            path.display(),
            unused.iter().take(8).collect::<Vec<_>>()
        );
    }
    Ok(encoder.valid())
}

/// Imports and writes the encoder as a burnpack record.
pub fn import_torch(path: &Path, top_level_key: Option<&str>, out: &Path) -> Result<()> {
    let encoder = load_torch_encoder(path, top_level_key)?;
    let mut store = BurnpackStore::from_file(out).overwrite(true);
    encoder
        .save_into(&mut store)
        .map_err(|e| anyhow::anyhow!("{}: {e}", out.display()))?;
    Ok(())
}
