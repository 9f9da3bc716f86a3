//! The trainer's pictures: the pretraining loss curve.

use std::path::Path;

use anyhow::Result;
use glad::picture::lines::{draw_lines, LineSeries};

/// Loss per batch (thin) and its mean per epoch, against epochs.
pub fn loss_curve(path: &Path, batch_loss: &[f64], batches_per_epoch: usize) -> Result<()> {
    let per = batches_per_epoch.max(1) as f64;
    let batches: Vec<(f64, f64)> = batch_loss
        .iter()
        .enumerate()
        .map(|(i, &l)| ((i + 1) as f64 / per, l))
        .collect();
    let epochs: Vec<(f64, f64)> = batch_loss
        .chunks(batches_per_epoch.max(1))
        .enumerate()
        .map(|(e, c)| ((e + 1) as f64, c.iter().sum::<f64>() / c.len() as f64))
        .collect();
    let series = [
        LineSeries {
            name: "batch".into(),
            points: batches,
            colour: 4,
            dashed: false,
        },
        LineSeries {
            name: "epoch mean".into(),
            points: epochs,
            colour: 0,
            dashed: false,
        },
    ];
    draw_lines(
        "encoder pretraining loss (segmentation CE + affordance MSE)",
        "epoch",
        "loss",
        &series,
        None,
        (800, 480),
        path,
    )?;
    Ok(())
}
