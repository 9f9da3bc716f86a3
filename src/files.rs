//! Writing outputs safely, the same way in every binary: a file written whole (a temporary
//! renamed into place, so a reader or a killed writer never leaves half a file at the name), and
//! the lock a run holds on its output so that two processes cannot write it at once, and a closed
//! pipe on standard output ending a binary quietly.

use std::path::{Path, PathBuf};

/// Writes `bytes` to `PATH.tmp` and renames it to `path`: the file at `path` is the old one or
/// the whole new one, never a part. A failed write removes the temporary.
pub fn write_whole(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut name = path.as_os_str().to_owned();
    name.push(".tmp");
    let tmp = PathBuf::from(name);
    if let Err(e) = std::fs::write(&tmp, bytes) {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    std::fs::rename(&tmp, path)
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
