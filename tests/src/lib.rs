//! Helpers for the tests that run the packaged `.fmu` files (built by `fmu-tools package`, see
//! `tools/test.sh`) through their C API.

pub mod state_probe;

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// The packaged `<name>.fmu`: in `$FMU_DIR`, or `target/fmu` of the workspace.
///
/// # Panics
/// When the file is missing, with the command that makes it: a test must not pass by skipping.
pub fn packaged_fmu(name: &str) -> PathBuf {
    let directory = std::env::var_os("FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/fmu"));
    let path = directory.join(format!("{name}.fmu"));
    assert!(
        path.exists(),
        "{} is missing: run `cargo run --release -p fmu-tools -- package` first",
        path.display()
    );
    path
}

/// A copy of the `.fmu` at `source` written to `target` with its `modelDescription.xml` passed through
/// `edit`: for archives a master must refuse or handle (a foreign GUID, say).
///
/// # Panics
/// On any I/O or zip error: these are test fixtures.
pub fn with_edited_model_description(source: &Path, target: &Path, edit: impl Fn(&str) -> String) {
    let mut archive =
        zip::ZipArchive::new(std::fs::File::open(source).expect("open .fmu")).expect("zip");
    let mut writer = zip::ZipWriter::new(std::fs::File::create(target).expect("create copy"));
    for index in 0..archive.len() {
        let mut entry = archive.by_index(index).expect("entry");
        let name = entry.name().expect("entry name").to_string();
        let mut bytes = Vec::new();
        entry.read_to_end(&mut bytes).expect("read entry");
        if name == "modelDescription.xml" {
            let text = String::from_utf8(bytes).expect("UTF-8 model description");
            bytes = edit(&text).into_bytes();
        }
        writer
            .start_file(name, zip::write::SimpleFileOptions::default())
            .expect("start entry");
        writer.write_all(&bytes).expect("write entry");
    }
    writer.finish().expect("finish zip");
}
