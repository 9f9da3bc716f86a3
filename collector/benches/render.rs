//! The renderer with and without per-view frustum culling, side by side in one run: the same
//! batches of real merge instances (the paper preset's trials on glad-town and Town05, 4 frames ×
//! 4 cameras) at the two image sizes the presets use (96 and 288 px), drawn whole and culled, as
//! views per second (the two modes alternate batch by batch), with the static triangles a view
//! draws. Checks that both give the same pixels. Prints a Markdown table for BENCHMARKS.md.
//!
//! Run: `cargo bench -p collector --bench render` (Mesa's lavapipe on a machine without a GPU).
//! With `GLAD_BENCH_TOY` set it draws 2 batches of 2 instances (what CI runs: the bench and its
//! pixel check keep working; the figures then mean nothing).

use std::time::Instant;

use glad::map::Map;
use glad::render::{CameraConfig, Renderer};
use glad::trial::{batch, TrialConfig};

/// Instances per batch (the collector's default batch) and batches timed per mode; toy sizes.
const BATCH: usize = 16;
const BATCHES: usize = 4;
const TOY_BATCH: usize = 2;
const TOY_BATCHES: usize = 2;

/// Image sides (px): the quick and world presets' 96, the paper's 288.
const SIZES: [u32; 2] = [96, 288];

fn main() {
    let (batch_size, batch_count) = if std::env::var_os("GLAD_BENCH_TOY").is_some() {
        (TOY_BATCH, TOY_BATCHES)
    } else {
        (BATCH, BATCHES)
    };
    println!("| map | image (px) | static triangles | drawn a view, culled (share) | clusters | views/s, whole scene | views/s, culled | speed-up |");
    println!("|---|---|---|---|---|---|---|---|");
    for (name, map) in [
        ("glad-town", Map::builtin()),
        (
            "Town05",
            Map::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../maps/Town05.xodr")).unwrap(),
        ),
    ] {
        let trials = batch::run_trials(
            &map,
            &TrialConfig::default(),
            7,
            batch_size * batch_count,
            2,
            &|_| {},
        )
        .expect("trials");
        let batches: Vec<Vec<&[glad::trial::Frame]>> = trials
            .chunks(batch_size)
            .map(|c| c.iter().map(|t| t.frames.as_slice()).collect())
            .collect();
        for size in SIZES {
            let camera = CameraConfig {
                image_size: size,
                ..CameraConfig::default()
            };
            let mut r = Renderer::new(&map, camera).expect("an adapter");
            let (mut drawn, mut views) = (0u64, 0u64);
            let mut total = 0;
            for t in &trials {
                let ego = &t.frames[0].vehicles[0];
                for cam in 0..4 {
                    let (d, all) = r.static_triangles_in_view(ego.x, ego.y, ego.yaw, cam);
                    drawn += d as u64;
                    total = all;
                    views += 1;
                }
            }
            let _ = r.render(&batches[0]).unwrap(); // warm up: shaders, buffers
                                                    // Batch by batch, both modes, the first mode alternating: this host's speed drifts
                                                    // within a run, and timing one mode after the other would charge the drift to one.
            let (mut whole_s, mut culled_s) = (0.0, 0.0);
            let (mut whole, mut culled) = (Vec::new(), Vec::new());
            for (k, b) in batches.iter().enumerate() {
                let order = if k % 2 == 0 {
                    [false, true]
                } else {
                    [true, false]
                };
                for cull in order {
                    r.set_frustum_culling(cull);
                    let start = Instant::now();
                    let out = r.render(b).unwrap();
                    let seconds = start.elapsed().as_secs_f64();
                    if cull {
                        culled_s += seconds;
                        culled.push(out);
                    } else {
                        whole_s += seconds;
                        whole.push(out);
                    }
                }
            }
            assert!(
                whole == culled,
                "{name} at {size} px: culling changed pixels"
            );
            let n_views = (batch_size * batch_count * 16) as f64;
            println!(
                "| {name} | {size} | {total} | {:.0} ({:.0} %) | {} | {:.0} | {:.0} | {:.2}× |",
                drawn as f64 / views as f64,
                100.0 * drawn as f64 / views as f64 / total as f64,
                r.static_clusters(),
                n_views / whole_s,
                n_views / culled_s,
                whole_s / culled_s
            );
        }
    }
}
