//! Table I as bars (`glad sim full --png`'s `OUT-table.png`): per method, the mean utility ± its
//! standard deviation beside the paper's.

use std::path::Path;

use super::bars::{draw_bars, BarGroup};
use super::PictureError;
use crate::sim::full::{authors_table_i, FullMethodResult};

/// Draws `table` (one row per method) into `out`, each method's bars ours then the paper's
/// (0 where the paper has none), under `title`.
pub fn draw_table_i(
    title: &str,
    table: &[FullMethodResult],
    out: &Path,
) -> Result<(), PictureError> {
    let groups: Vec<BarGroup> = table
        .iter()
        .map(|r| BarGroup {
            label: r.method.label().to_owned(),
            values: vec![
                (r.utility_mean, r.utility_std),
                (authors_table_i(r.method).map_or(0.0, |t| t.utility), 0.0),
            ],
        })
        .collect();
    draw_bars(title, "utility", &["ours", "paper (Table I)"], &groups, out)
}
