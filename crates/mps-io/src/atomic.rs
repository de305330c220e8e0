//! Whole-file writes that never leave a partial file under the final name.

use crate::IoError;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The temporary name used while `path` is being written: `path` with `.tmp` appended.
pub(crate) fn temp_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".tmp");
    PathBuf::from(name)
}

/// Writes `contents` to `path.tmp`, flushes it to disk and renames it over `path`. A crash before the
/// rename leaves at most a stale `.tmp` file and the previous `path` untouched; on an error the `.tmp` file
/// is removed.
pub(crate) fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), IoError> {
    let tmp = temp_path(path);
    let write = || -> std::io::Result<()> {
        let mut file = File::create(&tmp)?;
        file.write_all(contents)?;
        file.sync_all()
    };
    if let Err(source) = write() {
        let _ = std::fs::remove_file(&tmp);
        return Err(IoError::Io { action: "write", path: tmp, source });
    }
    std::fs::rename(&tmp, path).map_err(|source| {
        let _ = std::fs::remove_file(&tmp);
        IoError::Io { action: "rename into place", path: path.to_path_buf(), source }
    })
}
