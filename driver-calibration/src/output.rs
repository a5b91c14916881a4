//! Writing the output folder all at once: every file goes to a temporary folder next to the destination, which
//! is renamed into place only when all are written, so a calibration that fails leaves nothing half-written
//! (and an earlier calibration's folder untouched).

use std::path::{Path, PathBuf};

use crate::CalibrationError;

/// The file that marks a folder as a calibration's output (a folder holding it may be replaced).
pub const MARKER_FILE: &str = "interface.json";

/// One file of the output, relative to the output folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputFile {
    /// Path inside the folder (`plots/probe.png`).
    pub path: PathBuf,
    /// Contents.
    pub bytes: Vec<u8>,
}

impl OutputFile {
    /// A file from text.
    pub fn text(path: impl Into<PathBuf>, text: String) -> Self {
        Self {
            path: path.into(),
            bytes: text.into_bytes(),
        }
    }
}

fn output_error(path: &Path, what: &str, e: std::io::Error) -> CalibrationError {
    CalibrationError::Output(format!("cannot {what} {}: {e}", path.display()))
}

/// Whether `dir` may be replaced: it does not exist, is empty, or is an earlier calibration's output.
fn replaceable(dir: &Path) -> Result<bool, CalibrationError> {
    if !dir.exists() {
        return Ok(true);
    }
    if !dir.is_dir() {
        return Ok(false);
    }
    let mut entries = std::fs::read_dir(dir).map_err(|e| output_error(dir, "read", e))?;
    Ok(entries.next().is_none() || dir.join(MARKER_FILE).is_file())
}

/// Writes `files` into `dir`, replacing an earlier calibration's output there; refuses a `dir` that holds
/// anything else. The files are written to `<dir>.partial-<pid>` first and renamed into place at the end.
pub fn write_folder(dir: &Path, files: &[OutputFile]) -> Result<(), CalibrationError> {
    if !replaceable(dir)? {
        return Err(CalibrationError::Output(format!(
            "{} exists and is not an earlier calibration's output (it has no {MARKER_FILE}): choose another --out",
            dir.display()
        )));
    }
    let name = dir
        .file_name()
        .ok_or_else(|| CalibrationError::Output(format!("{} is not a folder name", dir.display())))?
        .to_string_lossy()
        .into_owned();
    let parent = dir
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(|e| output_error(parent, "create", e))?;
    let partial = parent.join(format!(".{name}.partial-{}", std::process::id()));
    let result = write_all(&partial, files).and_then(|()| swap_in(&partial, dir, parent, &name));
    if result.is_err() {
        // Nothing half-written stays behind.
        let _ = std::fs::remove_dir_all(&partial);
    }
    result
}

fn write_all(partial: &Path, files: &[OutputFile]) -> Result<(), CalibrationError> {
    if partial.exists() {
        std::fs::remove_dir_all(partial).map_err(|e| output_error(partial, "remove", e))?;
    }
    std::fs::create_dir_all(partial).map_err(|e| output_error(partial, "create", e))?;
    for file in files {
        let path = partial.join(&file.path);
        if let Some(folder) = path.parent() {
            std::fs::create_dir_all(folder).map_err(|e| output_error(folder, "create", e))?;
        }
        std::fs::write(&path, &file.bytes).map_err(|e| output_error(&path, "write", e))?;
    }
    Ok(())
}

/// Renames the finished folder into place; an earlier output is moved aside first and removed after.
fn swap_in(partial: &Path, dir: &Path, parent: &Path, name: &str) -> Result<(), CalibrationError> {
    let old = parent.join(format!(".{name}.old-{}", std::process::id()));
    let had_old = dir.exists();
    if had_old {
        std::fs::rename(dir, &old).map_err(|e| output_error(dir, "move aside", e))?;
    }
    if let Err(e) = std::fs::rename(partial, dir) {
        if had_old {
            let _ = std::fs::rename(&old, dir);
        }
        return Err(output_error(dir, "rename the finished output to", e));
    }
    if had_old {
        std::fs::remove_dir_all(&old)
            .map_err(|e| output_error(&old, "remove the earlier output", e))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn files() -> Vec<OutputFile> {
        vec![
            OutputFile::text(MARKER_FILE, "{}".into()),
            OutputFile::text("plots/a.txt", "a".into()),
        ]
    }

    #[test]
    fn a_new_folder_gets_every_file_and_no_partial_folder_stays() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("out");
        write_folder(&dir, &files()).unwrap();
        assert!(dir.join("plots/a.txt").is_file());
        let left: Vec<_> = std::fs::read_dir(root.path()).unwrap().collect();
        assert_eq!(left.len(), 1, "only the output folder: {left:?}");
    }

    #[test]
    fn an_earlier_calibration_is_replaced_and_a_foreign_folder_refused() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("out");
        write_folder(&dir, &files()).unwrap();
        std::fs::write(dir.join("stale.txt"), "old").unwrap();
        write_folder(&dir, &files()).unwrap();
        assert!(!dir.join("stale.txt").exists(), "replaced as a whole");

        let foreign = root.path().join("home");
        std::fs::create_dir_all(&foreign).unwrap();
        std::fs::write(foreign.join("thesis.tex"), "keep").unwrap();
        let e = write_folder(&foreign, &files()).unwrap_err();
        assert!(e.to_string().contains("not an earlier calibration"), "{e}");
        assert!(foreign.join("thesis.tex").is_file());
    }
}
