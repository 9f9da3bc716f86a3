//! `SHA256SUMS`: the checksums of a shipped estimator directory — the bundles, the encoder they
//! share, their world calibrations — in the format `sha256sum` writes, so that
//! `sha256sum -c SHA256SUMS` checks it as well. Loading a bundle verifies the file of its own
//! directory or of the directory above it before any weight is read, so a damaged or swapped file
//! in a checkout is refused by name.

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use super::manifest::BundleError;

/// The checksum file's name.
pub const CHECKSUM_FILE: &str = "SHA256SUMS";

/// One line of a checksum file: the hex digest and the path relative to the file's directory.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Checksum {
    /// SHA-256, lower-case hex.
    pub sha256: String,
    /// The file, relative to the checksum file's directory.
    pub file: PathBuf,
}

/// SHA-256 (hex) of a file's bytes.
pub fn sha256_hex(path: &Path) -> std::io::Result<String> {
    let mut f = std::fs::File::open(path)?;
    let mut h = Sha256::new();
    std::io::copy(&mut f, &mut h)?;
    Ok(format!("{:x}", h.finalize()))
}

/// Reads `sums` (`<hex>  <path>` or `<hex> *<path>` per line, as `sha256sum` writes).
pub fn read_checksums(sums: &Path) -> Result<Vec<Checksum>, BundleError> {
    let text = std::fs::read_to_string(sums).map_err(|source| BundleError::Io {
        path: sums.to_owned(),
        source,
    })?;
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let bad = || BundleError::Invalid {
            path: sums.to_owned(),
            reason: format!("line {}: not `<sha256>  <file>`: {line:?}", n + 1),
        };
        let (hex, rest) = line.split_once(' ').ok_or_else(bad)?;
        let file = rest
            .strip_prefix(' ')
            .or(rest.strip_prefix('*'))
            .ok_or_else(bad)?;
        if hex.len() != 64 || !hex.bytes().all(|b| b.is_ascii_hexdigit()) || file.is_empty() {
            return Err(bad());
        }
        out.push(Checksum {
            sha256: hex.to_ascii_lowercase(),
            file: PathBuf::from(file),
        });
    }
    Ok(out)
}

/// Writes `dir/SHA256SUMS` for `files` (relative to `dir`), sorted by path.
pub fn write_checksums(dir: &Path, files: &[PathBuf]) -> Result<PathBuf, BundleError> {
    let mut files = files.to_vec();
    files.sort();
    let mut text = String::new();
    for f in &files {
        let path = dir.join(f);
        let sha = sha256_hex(&path).map_err(|source| BundleError::Io {
            path: path.clone(),
            source,
        })?;
        text += &format!("{sha}  {}\n", f.display());
    }
    let out = dir.join(CHECKSUM_FILE);
    std::fs::write(&out, text).map_err(|source| BundleError::Io {
        path: out.clone(),
        source,
    })?;
    Ok(out)
}

/// Verifies every file that `sums` lists; the first that is missing or differs is the error.
pub fn verify(sums: &Path) -> Result<(), BundleError> {
    let base = sums.parent().unwrap_or(Path::new("."));
    for c in read_checksums(sums)? {
        let path = base.join(&c.file);
        let found = sha256_hex(&path).map_err(|_| BundleError::Missing { path: path.clone() })?;
        if found != c.sha256 {
            return Err(BundleError::Checksum {
                path,
                sums: sums.to_owned(),
                expected: c.sha256,
                found,
            });
        }
    }
    Ok(())
}

/// The checksum file that governs a bundle directory: its own, or that of the directory above it
/// (a shipped directory holding `se-ann/` and `se-svm/`); `None` when there is none.
fn checksum_file_for_bundle(bundle_dir: &Path) -> Option<PathBuf> {
    [Some(bundle_dir), bundle_dir.parent()]
        .into_iter()
        .flatten()
        .map(|dir| dir.join(CHECKSUM_FILE))
        .find(|sums| sums.is_file())
}

/// Verifies the checksum file of a bundle directory, or of the directory above it, when there is
/// one; `Ok(None)` when there is none.
pub fn verify_for_bundle(bundle_dir: &Path) -> Result<Option<PathBuf>, BundleError> {
    let Some(sums) = checksum_file_for_bundle(bundle_dir) else {
        return Ok(None);
    };
    verify(&sums)?;
    Ok(Some(sums))
}

/// After `written` (a file in `bundle_dir`) was rewritten by a tool that owns it — a new world
/// calibration — records its new SHA-256 in the checksum file governing the bundle, when that file
/// lists it, so that the bundle still loads; the other lines are kept as they are. Returns the
/// checksum file updated, if any.
pub fn refresh_for_bundle(
    bundle_dir: &Path,
    written: &Path,
) -> Result<Option<PathBuf>, BundleError> {
    let Some(sums) = checksum_file_for_bundle(bundle_dir) else {
        return Ok(None);
    };
    let base = sums.parent().unwrap_or(Path::new("."));
    let io = |path: &Path| {
        let path = path.to_owned();
        move |source| BundleError::Io { path, source }
    };
    let mut lines = read_checksums(&sums)?;
    let Some(line) = lines.iter_mut().find(|c| base.join(&c.file) == written) else {
        return Ok(None);
    };
    line.sha256 = sha256_hex(written).map_err(io(written))?;
    let text: String = lines
        .iter()
        .map(|c| format!("{}  {}\n", c.sha256, c.file.display()))
        .collect();
    crate::files::write_whole(&sums, text.as_bytes()).map_err(io(&sums))?;
    Ok(Some(sums))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_changed_or_missing_file_is_refused_by_name() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::create_dir(d.join("se-ann")).unwrap();
        std::fs::write(d.join("se-ann/head.bpk"), b"weights").unwrap();
        std::fs::write(d.join("encoder.bpk"), b"encoder").unwrap();
        let files = [
            PathBuf::from("se-ann/head.bpk"),
            PathBuf::from("encoder.bpk"),
        ];
        let sums = write_checksums(d, &files).unwrap();
        let text = std::fs::read_to_string(&sums).unwrap();
        assert!(text.starts_with(&format!(
            "{}  encoder.bpk\n",
            sha256_hex(&d.join("encoder.bpk")).unwrap()
        )));
        assert_eq!(
            verify_for_bundle(&d.join("se-ann")).unwrap(),
            Some(sums.clone())
        );

        std::fs::write(d.join("se-ann/head.bpk"), b"weightz").unwrap();
        let e = verify_for_bundle(&d.join("se-ann"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("se-ann/head.bpk") && e.contains("does not match"),
            "{e}"
        );

        std::fs::remove_file(d.join("se-ann/head.bpk")).unwrap();
        let e = verify(&sums).unwrap_err().to_string();
        assert!(e.contains("head.bpk") && e.contains("no such file"), "{e}");

        std::fs::write(&sums, "not a checksum line\n").unwrap();
        let e = verify(&sums).unwrap_err().to_string();
        assert!(e.contains("SHA256SUMS") && e.contains("line 1"), "{e}");
    }

    #[test]
    fn sha256sums_own_binary_marker_reads() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("a"), b"x").unwrap();
        let sha = sha256_hex(&dir.path().join("a")).unwrap();
        let sums = dir.path().join(CHECKSUM_FILE);
        std::fs::write(&sums, format!("{sha} *a\n")).unwrap();
        verify(&sums).unwrap();
        assert_eq!(
            verify_for_bundle(&dir.path().join("missing-child")).unwrap(),
            Some(sums)
        );
    }

    /// A rewritten world calibration gets its new digest in the governing checksum file, which then
    /// verifies again; a file the checksum file does not list leaves it untouched.
    #[test]
    fn a_rewritten_calibration_is_recorded_in_the_checksum_file() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::create_dir(d.join("se-ann")).unwrap();
        std::fs::write(d.join("se-ann/world-calibration.json"), b"old").unwrap();
        std::fs::write(d.join("encoder.bpk"), b"encoder").unwrap();
        let files = [
            PathBuf::from("se-ann/world-calibration.json"),
            PathBuf::from("encoder.bpk"),
        ];
        let sums = write_checksums(d, &files).unwrap();
        let written = d.join("se-ann/world-calibration.json");
        std::fs::write(&written, b"new").unwrap();
        assert!(verify_for_bundle(&d.join("se-ann")).is_err());
        assert_eq!(
            refresh_for_bundle(&d.join("se-ann"), &written).unwrap(),
            Some(sums.clone())
        );
        assert_eq!(
            verify_for_bundle(&d.join("se-ann")).unwrap(),
            Some(sums.clone())
        );
        assert_eq!(read_checksums(&sums).unwrap().len(), 2);
        let before = std::fs::read(&sums).unwrap();
        std::fs::write(d.join("se-ann/other.json"), b"x").unwrap();
        assert_eq!(
            refresh_for_bundle(&d.join("se-ann"), &d.join("se-ann/other.json")).unwrap(),
            None
        );
        assert_eq!(std::fs::read(&sums).unwrap(), before);
    }
}
