//! Writing outputs safely, the same way in every binary: a file written whole (a temporary
//! renamed into place, so a reader or a killed writer never leaves half a file at the name), and
//! the lock a run holds on its output so that two processes cannot write it at once, and a closed
//! pipe on standard output ending a binary quietly.

use std::path::{Path, PathBuf};

/// `PATH.tmp`, the temporary an output written whole goes through before it takes its name
/// ([`write_whole`], [`write_via_temp`]).
pub fn temp_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".tmp");
    PathBuf::from(name)
}

/// Writes `bytes` to `PATH.tmp` and renames it to `path`: the file at `path` is the old one or
/// the whole new one, never a part. A failed write removes the temporary.
pub fn write_whole(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = temp_path(path);
    if let Err(e) = std::fs::write(&tmp, bytes) {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    std::fs::rename(&tmp, path)
}

/// [`write_whole`] for a file that something else writes, such as a library that creates and
/// streams its own file (an HDF5 file, a burn record): removes the temporary `PATH.tmp` a killed
/// run left, calls `write` with that temporary's path, and renames the temporary to `path`, so
/// that the file at `path` is the old one or the whole new one, never a part. `write` must have
/// written and closed the whole file when it returns. A failed `write` removes the temporary and
/// returns its error; a failed rename returns `rename_failed(temporary, error)`, so that each
/// caller keeps its own message.
pub fn write_via_temp<T, E>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<T, E>,
    rename_failed: impl FnOnce(&Path, std::io::Error) -> E,
) -> Result<T, E> {
    let tmp = temp_path(path);
    let _ = std::fs::remove_file(&tmp);
    let written = match write(&tmp) {
        Ok(v) => v,
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            return Err(e);
        }
    };
    std::fs::rename(&tmp, path).map_err(|e| rename_failed(&tmp, e))?;
    Ok(written)
}

/// Moves the finished directory `tmp` to `dest`, replacing a directory already there: the
/// temporary-then-rename of [`write_whole`] for an output that is a whole directory (a training
/// checkpoint, a shipped bundle set), so that `dest` holds the old files or all of the new ones,
/// never a mix. Between the removal and the rename there is no `dest`, which a reader takes for
/// an output not yet written.
pub fn replace_dir(tmp: &Path, dest: &Path) -> std::io::Result<()> {
    if dest.exists() {
        std::fs::remove_dir_all(dest)?;
    }
    std::fs::rename(tmp, dest)
}

/// Why an output could not be locked.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// Another process holds the lock: it is writing the same output now.
    #[error("{}: another process is writing it (it holds {}); wait for it to finish or choose another --out", out.display(), lock.display())]
    Busy {
        /// The output asked for.
        out: PathBuf,
        /// Its lock file.
        lock: PathBuf,
    },
    /// The lock file or its directory could not be made, or the lock could not be taken.
    #[error("{}: {what}: {error}", path.display())]
    Io {
        /// The file or directory concerned.
        path: PathBuf,
        /// What was being done.
        what: &'static str,
        /// The system's reason.
        error: std::io::Error,
    },
}

/// Locks `OUT.lock` for the life of the returned file: refused while another process holds it.
/// The file stays (removing it would let two later runs lock two different files); only the lock
/// on it matters, and the kernel drops that with the process that held it.
pub fn lock_output(out: &Path) -> Result<std::fs::File, LockError> {
    let mut name = out.as_os_str().to_owned();
    name.push(".lock");
    let path = PathBuf::from(name);
    let io = |path: &Path, what, error| LockError::Io {
        path: path.to_path_buf(),
        what,
        error,
    };
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .map_err(|e| io(parent, "cannot create the directory", e))?;
    }
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| io(&path, "cannot create the lock file", e))?;
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => Err(LockError::Busy {
            out: out.to_path_buf(),
            lock: path,
        }),
        Err(std::fs::TryLockError::Error(e)) => Err(io(&path, "cannot lock", e)),
    }
}

/// Restores the default disposition of SIGPIPE, so that a binary whose output goes to a closed pipe
/// (`glad-collect stats FILE | head -1`) dies quietly, as command-line tools do, instead of
/// panicking on its next print. Call it first thing in `main`, before any thread starts.
pub fn die_quietly_on_closed_pipe() {
    #[cfg(unix)]
    // SAFETY: called before any thread starts; SIG_DFL is a valid disposition for SIGPIPE.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_written_via_its_temporary_takes_the_name_whole() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out.h5");
        let tmp = temp_path(&out);
        assert_eq!(tmp, dir.path().join("out.h5.tmp"));
        // A temporary a killed run left is replaced.
        std::fs::write(&tmp, b"stale").unwrap();
        let no_rename = |_: &Path, e: std::io::Error| e.to_string();
        let n = write_via_temp(
            &out,
            |t| {
                assert!(!t.exists());
                std::fs::write(t, b"new").map_err(|e| e.to_string())?;
                Ok(3)
            },
            no_rename,
        )
        .unwrap();
        assert_eq!((n, std::fs::read(&out).unwrap()), (3, b"new".to_vec()));
        assert!(!tmp.exists());
        // A failed write leaves the old file and no temporary.
        let e = write_via_temp(
            &out,
            |t| {
                std::fs::write(t, b"part").unwrap();
                Err::<(), _>("disk full".to_owned())
            },
            no_rename,
        );
        assert_eq!(e, Err("disk full".to_owned()));
        assert_eq!(std::fs::read(&out).unwrap(), b"new");
        assert!(!tmp.exists());
        // A failed rename is the caller's error, naming the temporary.
        let missing = dir.path().join("no/such/dir/out.h5");
        let e = write_via_temp(
            &missing,
            |_| Ok::<_, String>(()),
            |t, _| t.display().to_string(),
        );
        assert_eq!(e, Err(temp_path(&missing).display().to_string()));
    }

    #[test]
    fn a_file_written_whole_replaces_the_old_one() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("a.json");
        write_whole(&out, b"1").unwrap();
        write_whole(&out, b"22").unwrap();
        assert_eq!(std::fs::read(&out).unwrap(), b"22");
        assert!(!temp_path(&out).exists());
    }

    #[test]
    fn a_directory_replaces_the_old_one_whole() {
        let dir = tempfile::tempdir().unwrap();
        let (tmp, dest) = (dir.path().join(".new.tmp"), dir.path().join("out"));
        std::fs::create_dir_all(&dest).unwrap();
        std::fs::write(dest.join("old-only"), b"old").unwrap();
        std::fs::create_dir_all(&tmp).unwrap();
        std::fs::write(tmp.join("new"), b"new").unwrap();
        replace_dir(&tmp, &dest).unwrap();
        assert!(!tmp.exists() && !dest.join("old-only").exists());
        assert_eq!(std::fs::read(dest.join("new")).unwrap(), b"new");
        // Into a place where there was none.
        let (tmp2, fresh) = (dir.path().join(".b.tmp"), dir.path().join("b"));
        std::fs::create_dir_all(&tmp2).unwrap();
        replace_dir(&tmp2, &fresh).unwrap();
        assert!(fresh.is_dir());
    }
}
