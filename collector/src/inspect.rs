//! Looking into a dataset: a 4 × 4 montage of one instance, and counts per road and behaviour.

use std::path::Path;

use anyhow::{bail, Result};
use glad::dataset::DatasetFile;
use serde::Serialize;

/// Counts of one group of instances.
#[derive(Debug, Clone, Serialize)]
pub struct GroupStats {
    /// Road name or behaviour name.
    pub name: String,
    /// Instances.
    pub count: usize,
    /// Share labelled unsafe.
    pub unsafe_share: f64,
}

/// What `glad-collect stats` prints.
#[derive(Debug, Clone, Serialize)]
pub struct Stats {
    /// Instances.
    pub count: usize,
    /// Share labelled unsafe.
    pub unsafe_share: f64,
    /// Share with a collision.
    pub collision_share: f64,
    /// Per merge road (those with instances), in road order.
    pub per_road: Vec<GroupStats>,
    /// Per behaviour.
    pub per_behavior: Vec<GroupStats>,
    /// Image width and height (px).
    pub image_size: u32,
    /// Map name.
    pub map: String,
    /// Whether segmentation is stored.
    pub segmentation: bool,
}

fn group(name: String, labels: impl Iterator<Item = u8>) -> Option<GroupStats> {
    let v: Vec<u8> = labels.collect();
    (!v.is_empty()).then(|| GroupStats {
        name,
        count: v.len(),
        unsafe_share: v.iter().filter(|&&l| l == 1).count() as f64 / v.len() as f64,
    })
}

/// Counts a dataset's instances.
pub fn stats(path: &Path) -> Result<Stats> {
    let f = DatasetFile::open(path)?;
    let (labels, roads, behaviors, collisions) =
        (f.labels()?, f.roads()?, f.behaviors()?, f.collisions()?);
    let n = labels.len().max(1) as f64;
    let meta = f.meta();
    let per_road = meta
        .roads
        .iter()
        .enumerate()
        .filter_map(|(r, name)| {
            group(
                name.clone(),
                labels
                    .iter()
                    .zip(&roads)
                    .filter(|(_, &x)| x as usize == r)
                    .map(|(&l, _)| l),
            )
        })
        .collect();
    let per_behavior = ["mergeleft", "mergeright"]
        .iter()
        .enumerate()
        .filter_map(|(b, name)| {
            group(
                name.to_string(),
                labels
                    .iter()
                    .zip(&behaviors)
                    .filter(|(_, &x)| x as usize == b)
                    .map(|(&l, _)| l),
            )
        })
        .collect();
    Ok(Stats {
        count: labels.len(),
        unsafe_share: labels.iter().filter(|&&l| l == 1).count() as f64 / n,
        collision_share: collisions.iter().filter(|&&c| c == 1).count() as f64 / n,
        per_road,
        per_behavior,
        image_size: meta.image_size,
        map: meta.map_name.clone(),
        segmentation: meta.segmentation,
    })
}

/// Writes the montage of instance `index`.
pub fn inspect(path: &Path, index: usize, png: &Path) -> Result<()> {
    let f = DatasetFile::open(path)?;
    if index >= f.len() {
        bail!(
            "{}: instance {index} does not exist (the file holds {})",
            path.display(),
            f.len()
        );
    }
    let meta = f.meta();
    let rgb = f.read_im(index)?;
    let (label, road, behavior, gap, coll, seed) = (
        f.labels()?[index],
        f.roads()?[index],
        f.behaviors()?[index],
        f.min_gaps()?[index],
        f.collisions()?[index],
        f.seeds()?[index],
    );
    let caption = format!(
        "{} #{index} · road {} · {} · {} · min gap {:.2} m{} · seed {seed}\n{} ({}), {}×{} px",
        path.file_name().and_then(|n| n.to_str()).unwrap_or(""),
        meta.roads.get(road as usize).map_or("?", |s| s.as_str()),
        if behavior == 0 {
            "mergeleft"
        } else {
            "mergeright"
        },
        if label == 1 { "UNSAFE" } else { "safe" },
        gap,
        if coll == 1 { " (collision)" } else { "" },
        meta.map_name,
        meta.label_rule,
        meta.image_size,
        meta.image_size
    );
    let rows: Vec<String> = meta
        .frame_offsets
        .iter()
        .map(|o| format!("t{o:+}"))
        .collect();
    let cols: Vec<&str> = meta.cameras.iter().map(|s| s.as_str()).collect();
    glad::picture::write_montage(&rgb, meta.image_size, &rows, &cols, &caption, png)?;
    Ok(())
}
