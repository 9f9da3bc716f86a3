//! Montages of rendered instances: the frames × cameras of an IM in a grid (rows = frames,
//! columns = cameras), with a caption.

use std::path::Path;

use image::RgbImage;
use plotters::prelude::*;

use super::{drawing_failed, invalid, writing_failed, PictureError};

/// Height (px) of the caption band above the grid.
const CAPTION_PX: u32 = 56;

/// Writes a montage PNG of one instance.
///
/// `rgb`: `[frames][cameras][size][size][3]` bytes; `rows` and `cols` label the frames and
/// cameras (one label each); `caption` goes on top.
pub fn write_montage(
    rgb: &[u8],
    size: u32,
    rows: &[String],
    cols: &[&str],
    caption: &str,
    out: &Path,
) -> Result<(), PictureError> {
    let s = size as usize;
    let (frames, cams) = (rows.len(), cols.len());
    if rgb.len() != frames * cams * s * s * 3 {
        return Err(invalid(
            out,
            format!(
                "expected {} images of {size}×{size} ({frames} frames × {cams} cameras), got {} bytes",
                frames * cams,
                rgb.len()
            ),
        ));
    }
    // Small images are enlarged (nearest neighbour) so that a montage stays readable.
    let scale = 192u32.div_ceil(size).max(1);
    let tile = size * scale;
    let gap = 4u32;
    let label_w = 70u32;
    let across = |n: usize| n as u32 * tile + (n as u32).saturating_sub(1) * gap;
    let width = (label_w + across(cams)).max(900);
    let height = CAPTION_PX + 18 + across(frames);
    let mut img = RgbImage::from_pixel(width, height, image::Rgb([250, 250, 250]));
    for frame in 0..frames {
        for cam in 0..cams {
            let view = frame * cams + cam;
            let x0 = label_w + cam as u32 * (tile + gap);
            let y0 = CAPTION_PX + 18 + frame as u32 * (tile + gap);
            for y in 0..tile {
                for x in 0..tile {
                    let i = ((view * s + (y / scale) as usize) * s + (x / scale) as usize) * 3;
                    img.put_pixel(x0 + x, y0 + y, image::Rgb([rgb[i], rgb[i + 1], rgb[i + 2]]));
                }
            }
        }
    }
    let mut buf = img.into_raw();
    {
        super::canvas::register_font();
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        let font = ("sans-serif", 15.0).into_font().color(&BLACK);
        for (k, line) in caption.lines().take(2).enumerate() {
            root.draw(&Text::new(
                line.to_owned(),
                (8, 6 + 22 * k as i32),
                font.clone(),
            ))
            .map_err(|e| drawing_failed(out, e))?;
        }
        for (cam, name) in cols.iter().enumerate() {
            let x = (label_w + cam as u32 * (tile + gap)) as i32 + 4;
            root.draw(&Text::new(
                name.to_string(),
                (x, CAPTION_PX as i32),
                font.clone(),
            ))
            .map_err(|e| drawing_failed(out, e))?;
        }
        for (frame, name) in rows.iter().enumerate() {
            let y = (CAPTION_PX + 18 + frame as u32 * (tile + gap) + tile / 2) as i32 - 8;
            root.draw(&Text::new(name.clone(), (6, y), font.clone()))
                .map_err(|e| drawing_failed(out, e))?;
        }
        root.present().map_err(|e| drawing_failed(out, e))?;
    }
    let img = RgbImage::from_raw(width, height, buf).expect("buffer size");
    img.save(out).map_err(|e| writing_failed(out, e))
}
