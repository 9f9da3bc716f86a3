//! `glad-train ship`: ships an export as a repository carries it — one shared encoder (half
//! precision by default), the heads, and a SHA256SUMS that loading checks — replacing OUT.

use std::path::PathBuf;

use anyhow::Result;

// The arguments of `glad-train ship`.
#[derive(clap::Args)]
pub struct ShipArgs {
    /// The export: `glad-train export --out DIR` (DIR/se-ann, DIR/se-svm).
    #[arg(long)]
    bundles: PathBuf,
    /// The shipped directory (replaced).
    #[arg(long)]
    out: PathBuf,
    /// The shared encoder's precision.
    #[arg(long, value_enum, default_value = "f16")]
    precision: ShipPrecision,
    /// The heads' precision (f16 halves an SE-SVM's support vectors, its bulk).
    #[arg(long, value_enum, default_value = "f32")]
    head_precision: ShipPrecision,
    /// An SE-SVM's support vectors: as the head (`--head-precision`), or in 8 bits (q8: blocks
    /// of values sharing one scale, a quarter of f32's bytes).
    #[arg(long, value_enum, default_value = "head")]
    svm_support: ShipSupport,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// `--precision` of `glad-train ship`.
#[derive(Clone, Copy, clap::ValueEnum)]
enum ShipPrecision {
    /// Half precision: half the bytes.
    F16,
    /// As trained.
    F32,
}

/// `--svm-support` of `glad-train ship`.
#[derive(Clone, Copy, clap::ValueEnum)]
enum ShipSupport {
    /// In the heads' precision.
    Head,
    /// 8-bit integers, a scale a block.
    Q8,
}

/// Runs `glad-train ship`.
pub fn run(a: ShipArgs) -> Result<()> {
    use glad::estimator::bundle::Precision;
    let precision = |p: ShipPrecision| match p {
        ShipPrecision::F16 => Precision::F16,
        ShipPrecision::F32 => Precision::F32,
    };
    let r = trainer::ship::ship(
        &a.bundles,
        &a.out,
        precision(a.precision),
        precision(a.head_precision),
        match a.svm_support {
            ShipSupport::Head => glad::estimator::bundle::SupportPrecision::AsHead,
            ShipSupport::Q8 => glad::estimator::bundle::SupportPrecision::Q8,
        },
    )?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        println!(
            "{}: {} sharing encoder {:.12}… (from {:.12}…), {:.1} MB",
            r.out.display(),
            r.heads.join(", "),
            r.encoder_sha256,
            r.exported_encoder_sha256,
            r.bytes as f64 / 1e6
        );
    }
    Ok(())
}
