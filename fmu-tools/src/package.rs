//! The packager: builds the FMU crates and writes deterministic `<Name>.fmu` archives (the test vehicles of
//! [`TEST_VEHICLE_FMUS`] into a `test-vehicles/` sub-folder).
//!
//! An archive holds `modelDescription.xml` (the committed file under `modelDescription/`),
//! `binaries/<platform>/<modelIdentifier>.so` (the release cdylib), `resources/` (copied from the crate's
//! `resources/` folder when it has one, plus the files [`SHARED_RESOURCES`] lends it from another crate) and
//! `documentation/index.html` (generated from the parsed model description). Entries are sorted and carry a fixed timestamp and mode, so packaging the same inputs twice
//! gives the same bytes.

use std::fmt::Write as _;
use std::fs;
use std::io::{self, Write as _};
use std::path::{Path, PathBuf};
use std::process::Command;

use fmi_host::fmu::{binary_entry, FmuArchive, FmuError, PLATFORM_FOLDER};
use fmi_host::model_description::{ModelDescription, ModelDescriptionError};

use crate::platforms::{self, Platform};

/// The FMUs of this workspace: (FMU name, crate). The FMU name names `modelDescription/<Name>.xml` and
/// the output `<Name>.fmu`. CycleSource feeds a drive cycle to masters without signal sources (an exported SSP).
pub const WORKSPACE_FMUS: [(&str, &str); 3] = [
    ("Vehicle", "fmu-vehicle"),
    ("Driver", "fmu-driver"),
    ("CycleSource", "fmu-cyclesource"),
];

/// The test vehicles for calibration (issue 13): (FMU name, crate). Their crates live in
/// `test-vehicles/<crate>` and their `.fmu` files go to `<out>/test-vehicles/`, apart from the project's own.
pub const TEST_VEHICLE_FMUS: [(&str, &str); 3] = [
    ("CityBus", "fmu-citybus"),
    ("ElectricTruck", "fmu-electrictruck"),
    ("DeliveryVan", "fmu-deliveryvan"),
];

/// The folder of the test vehicles: of their crates in the workspace, of their `.fmu` files in the output.
pub const TEST_VEHICLES_FOLDER: &str = "test-vehicles";

/// Every FMU to package: (FMU name, crate, the crate's folder relative to the workspace root, the sub-folder
/// of the output it goes to, if any).
fn planned_fmus(
) -> impl Iterator<Item = (&'static str, &'static str, PathBuf, Option<&'static str>)> {
    let own = WORKSPACE_FMUS
        .into_iter()
        .map(|(name, crate_name)| (name, crate_name, PathBuf::from(crate_name), None));
    let test_vehicles = TEST_VEHICLE_FMUS.into_iter().map(|(name, crate_name)| {
        (
            name,
            crate_name,
            Path::new(TEST_VEHICLES_FOLDER).join(crate_name),
            Some(TEST_VEHICLES_FOLDER),
        )
    });
    own.chain(test_vehicles)
}

/// Files an FMU ships in its `resources/` from another crate's folder, so that there is one committed copy:
/// (FMU name, source relative to the workspace root, name under `resources/`). The driver's MPC predicts with
/// the simplified vehicle's model file; the cycle source runs the ARB transient unless its `cycle.csv` is replaced
/// (as `fmu-tools ssp export` does with the scenario's cycle).
pub const SHARED_RESOURCES: [(&str, &str, &str); 2] = [
    (
        "Driver",
        "fmu-vehicle/resources/simplified_model.json",
        "simplified_model.json",
    ),
    ("CycleSource", "tools/cycles/arb_transient.csv", "cycle.csv"),
];

/// Why packaging failed.
#[derive(Debug, thiserror::Error)]
pub enum PackageError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// A committed model description is invalid.
    #[error("{path}: {source}")]
    ModelDescription {
        /// The XML file.
        path: PathBuf,
        /// What is wrong with it.
        source: ModelDescriptionError,
    },
    /// cargo could not be run or failed.
    #[error("{command} failed: {detail}")]
    Cargo {
        /// The command line.
        command: String,
        /// Its exit status or error output.
        detail: String,
    },
    /// None of the FMUs has a committed model description.
    #[error("nothing to package: none of {} exists", .0.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "))]
    NothingToPackage(Vec<PathBuf>),
    /// The cdylib is not where cargo should have put it.
    #[error("{crate_name} was built but {binary} does not exist (is its crate-type cdylib?)")]
    MissingBinary {
        /// The crate.
        crate_name: String,
        /// The expected library.
        binary: PathBuf,
    },
    /// A file name under `resources/` is not valid UTF-8 (zip entry names are text).
    #[error("{0}: the file name is not valid UTF-8")]
    NonUtf8Name(PathBuf),
    /// The zip writer failed.
    #[error("{path}: writing the archive failed: {source}")]
    Zip {
        /// The archive.
        path: PathBuf,
        /// What the zip writer said.
        source: zip::result::ZipError,
    },
    /// `--platforms` names a platform this packager does not build.
    #[error(
        "unknown platform `{0}`: the platforms are linux64, win64 and aarch64 (comma-separated)"
    )]
    UnknownPlatform(String),
    /// Two platforms of `--platforms` would put their library into the same `binaries/` folder.
    #[error(
        "{first} and {second} both go to binaries/{folder}/: an .fmu can carry only one of them"
    )]
    SharedPlatformFolder {
        /// The platform listed first.
        first: &'static str,
        /// The one listed after it.
        second: &'static str,
        /// Their folder.
        folder: &'static str,
    },
    /// `--platforms` lacks a platform whose library goes where this machine's masters load from.
    #[error("--platforms {0}: the list needs the platform of binaries/{1}/ (this machine's), e.g. linux64")]
    NoHostFolder(String, &'static str),
    /// The written `.fmu` could not be opened and loaded back.
    #[error("the packaged FMU does not load: {0}")]
    Verify(#[from] FmuError),
}

/// The inputs of one `.fmu`.
#[derive(Debug, Clone)]
pub struct FmuInputs {
    /// The `modelDescription.xml` to ship.
    pub model_description: PathBuf,
    /// The shared library, shipped as `binaries/<platform>/<modelIdentifier>.<ext>` for this machine's platform.
    pub binary: PathBuf,
    /// Other platforms' libraries (`fmu-tools package --platforms`).
    pub other_binaries: Vec<(Platform, PathBuf)>,
    /// A folder copied to `resources/`, if any.
    pub resources: Option<PathBuf>,
    /// Single files shipped in `resources/` as well: (name under `resources/`, source file).
    pub extra_resources: Vec<(String, PathBuf)>,
}

/// Writes one `.fmu` to `output` (atomically: a partly written archive never has the final name) and
/// returns the parsed model description.
pub fn write_fmu(inputs: &FmuInputs, output: &Path) -> Result<ModelDescription, PackageError> {
    let description = ModelDescription::from_file(&inputs.model_description).map_err(|source| {
        PackageError::ModelDescription {
            path: inputs.model_description.clone(),
            source,
        }
    })?;
    let mut entries: Vec<(String, Vec<u8>)> = vec![
        (
            "modelDescription.xml".into(),
            read(&inputs.model_description)?,
        ),
        (
            binary_entry(&description.co_simulation.model_identifier),
            read(&inputs.binary)?,
        ),
    ];
    for (platform, binary) in &inputs.other_binaries {
        entries.push((
            platform.entry(&description.co_simulation.model_identifier),
            read(binary)?,
        ));
    }
    entries.extend([(
        "documentation/index.html".into(),
        documentation_html(&description).into_bytes(),
    )]);
    if let Some(resources) = &inputs.resources {
        collect_files(resources, "resources", &mut entries)?;
    }
    for (name, source) in &inputs.extra_resources {
        let entry = format!("resources/{name}");
        // A crate's own file wins over a lent one of the same name (and the archive keeps one entry).
        if !entries.iter().any(|(existing, _)| *existing == entry) {
            entries.push((entry, read(source)?));
        }
    }
    entries.sort_by(|a, b| a.0.cmp(&b.0));

    let folder = match output.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    fs::create_dir_all(&folder).map_err(|e| io_error(&folder, e))?;
    let temporary = tempfile::NamedTempFile::new_in(&folder).map_err(|e| io_error(&folder, e))?;
    let zip_error = |source| PackageError::Zip {
        path: output.to_path_buf(),
        source,
    };
    let mut zip = zip::ZipWriter::new(io::BufWriter::new(temporary));
    // Fixed timestamp and mode: the archive depends only on the entries' names and contents.
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::DEFAULT)
        .unix_permissions(0o644);
    for (name, data) in &entries {
        zip.start_file(name.as_str(), options).map_err(zip_error)?;
        zip.write_all(data).map_err(|e| io_error(output, e))?;
    }
    let writer = zip.finish().map_err(zip_error)?;
    let temporary = writer
        .into_inner()
        .map_err(|e| io_error(output, e.into_error()))?;
    // The temporary file is private (0600); a packaged FMU is meant to be shared like any build output.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        fs::set_permissions(temporary.path(), fs::Permissions::from_mode(0o644))
            .map_err(|e| io_error(output, e))?;
    }
    temporary
        .persist(output)
        .map_err(|e| io_error(output, e.error))?;
    Ok(description)
}

fn io_error(path: &Path, source: io::Error) -> PackageError {
    PackageError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn read(path: &Path) -> Result<Vec<u8>, PackageError> {
    fs::read(path).map_err(|e| io_error(path, e))
}

/// Adds every file under `folder` as `<prefix>/<relative path>` with '/' separators.
fn collect_files(
    folder: &Path,
    prefix: &str,
    entries: &mut Vec<(String, Vec<u8>)>,
) -> Result<(), PackageError> {
    let listing = fs::read_dir(folder).map_err(|e| io_error(folder, e))?;
    for item in listing {
        let item = item.map_err(|e| io_error(folder, e))?;
        let path = item.path();
        let name = item
            .file_name()
            .into_string()
            .map_err(|_| PackageError::NonUtf8Name(path.clone()))?;
        let entry = format!("{prefix}/{name}");
        if path.is_dir() {
            collect_files(&path, &entry, entries)?;
        } else {
            entries.push((entry, read(&path)?));
        }
    }
    Ok(())
}

/// How to package the workspace's FMUs.
#[derive(Debug, Clone)]
pub struct PackageOptions {
    /// A folder inside the workspace (default: the current directory).
    pub workspace: Option<PathBuf>,
    /// Where to write the `.fmu` files (default: `<target dir>/fmu`).
    pub out_dir: Option<PathBuf>,
    /// The cargo profile to build (default "release").
    pub profile: String,
    /// Open and load each written `.fmu` to check it (default true; only where this machine can load it).
    pub verify: bool,
    /// The platforms to build with `tools/cross.sh` (`--platforms`); empty: this machine's, with plain cargo.
    pub platforms: Vec<Platform>,
}

impl Default for PackageOptions {
    fn default() -> Self {
        Self {
            workspace: None,
            out_dir: None,
            profile: "release".into(),
            verify: true,
            platforms: Vec::new(),
        }
    }
}

/// What [`package_workspace`] did.
#[derive(Debug, Clone, Default)]
pub struct PackageReport {
    /// The `.fmu` files written.
    pub packaged: Vec<PathBuf>,
    /// FMUs left out because their model description does not exist yet: (name, missing file).
    pub skipped: Vec<(String, PathBuf)>,
}

/// The cargo to run: `$CARGO` (set when run through cargo) or `cargo` from the PATH.
fn cargo() -> PathBuf {
    std::env::var_os("CARGO")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("cargo"))
}

/// Builds the FMU crates whose model description exists with `cargo build --profile <profile>` and writes
/// one `<Name>.fmu` each.
pub fn package_workspace(options: &PackageOptions) -> Result<PackageReport, PackageError> {
    let here = match &options.workspace {
        Some(dir) => dir.clone(),
        None => std::env::current_dir().map_err(|e| io_error(Path::new("."), e))?,
    };
    let (workspace_root, target_dir) = cargo_metadata(&here)?;

    let mut report = PackageReport::default();
    let mut present = Vec::new();
    for (name, crate_name, crate_dir, out_subfolder) in planned_fmus() {
        let xml = workspace_root
            .join("modelDescription")
            .join(format!("{name}.xml"));
        if xml.is_file() {
            present.push((name, crate_name, xml, crate_dir, out_subfolder));
        } else {
            report.skipped.push((name.to_string(), xml));
        }
    }
    if present.is_empty() {
        return Err(PackageError::NothingToPackage(
            report.skipped.into_iter().map(|(_, xml)| xml).collect(),
        ));
    }

    let crates: Vec<&str> = present
        .iter()
        .map(|(_, crate_name, _, _, _)| *crate_name)
        .collect();
    // (platform, folder of its libraries) for the other platforms; the host folder's platform, if cross-built.
    let mut other_folders = Vec::new();
    let mut host_platform = None;
    let profile_dir = if options.platforms.is_empty() {
        let mut build = Command::new(cargo());
        build
            .current_dir(&workspace_root)
            .args(["build", "--profile", &options.profile]);
        for crate_name in &crates {
            build.args(["-p", crate_name]);
        }
        run(&mut build)?;
        target_dir.join(profile_folder(&options.profile))
    } else {
        let mut host_folder = None;
        for &platform in &options.platforms {
            let folder = platforms::build(platform, &workspace_root, &crates)?;
            if platform.folder() == PLATFORM_FOLDER {
                host_platform = Some(platform);
                host_folder = Some(folder);
            } else {
                other_folders.push((platform, folder));
            }
        }
        host_folder.ok_or_else(|| {
            let names: Vec<_> = options.platforms.iter().map(|p| p.name()).collect();
            PackageError::NoHostFolder(names.join(","), PLATFORM_FOLDER)
        })?
    };
    let out_dir = options
        .out_dir
        .clone()
        .unwrap_or_else(|| target_dir.join("fmu"));
    for (name, crate_name, xml, crate_dir, out_subfolder) in present {
        let binary = match host_platform {
            Some(platform) => profile_dir.join(platform.library_file_name(crate_name)),
            None => profile_dir.join(library_file_name(crate_name)),
        };
        if !binary.is_file() {
            return Err(PackageError::MissingBinary {
                crate_name: crate_name.to_string(),
                binary,
            });
        }
        let resources = workspace_root.join(crate_dir).join("resources");
        let extra_resources = SHARED_RESOURCES
            .iter()
            .filter(|(fmu, _, _)| *fmu == name)
            .map(|(_, source, entry)| (entry.to_string(), workspace_root.join(source)))
            .collect();
        let mut other_binaries = Vec::new();
        for (platform, folder) in &other_folders {
            let library = folder.join(platform.library_file_name(crate_name));
            if !library.is_file() {
                return Err(PackageError::MissingBinary {
                    crate_name: crate_name.to_string(),
                    binary: library,
                });
            }
            other_binaries.push((*platform, library));
        }
        let inputs = FmuInputs {
            model_description: xml,
            binary,
            other_binaries,
            resources: resources.is_dir().then_some(resources),
            extra_resources,
        };
        let output = match out_subfolder {
            Some(folder) => out_dir.join(folder),
            None => out_dir.clone(),
        }
        .join(format!("{name}.fmu"));
        write_fmu(&inputs, &output)?;
        if options.verify && host_platform.is_none_or(Platform::is_host) {
            // Loading runs the library's initialisers in this process; a packager that ships an FMU which
            // does not load (a missing fmi2 symbol, an unresolved dependency) would be worse.
            drop(FmuArchive::open(&output)?.load()?);
        }
        report.packaged.push(output);
    }
    Ok(report)
}

/// cargo's folder for a profile under the target directory.
fn profile_folder(profile: &str) -> &str {
    match profile {
        "dev" | "test" => "debug",
        "bench" => "release",
        other => other,
    }
}

/// The cdylib file cargo writes for a crate on this platform, e.g. `libfmu_vehicle.so`.
fn library_file_name(crate_name: &str) -> String {
    let stem = crate_name.replace('-', "_");
    format!(
        "{}{stem}{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    )
}

fn run(command: &mut Command) -> Result<(), PackageError> {
    let line = format!("{command:?}");
    let status = command.status().map_err(|e| PackageError::Cargo {
        command: line.clone(),
        detail: e.to_string(),
    })?;
    if status.success() {
        Ok(())
    } else {
        Err(PackageError::Cargo {
            command: line,
            detail: status.to_string(),
        })
    }
}

/// (workspace root, target directory) from `cargo metadata`, which honours CARGO_TARGET_DIR and config.
fn cargo_metadata(dir: &Path) -> Result<(PathBuf, PathBuf), PackageError> {
    let mut command = Command::new(cargo());
    command
        .current_dir(dir)
        .args(["metadata", "--format-version", "1", "--no-deps"]);
    let line = format!("{command:?}");
    let failed = |detail: String| PackageError::Cargo {
        command: line.clone(),
        detail,
    };
    let output = command.output().map_err(|e| failed(e.to_string()))?;
    if !output.status.success() {
        return Err(failed(String::from_utf8_lossy(&output.stderr).into_owned()));
    }
    let metadata: serde_json::Value =
        serde_json::from_slice(&output.stdout).map_err(|e| failed(e.to_string()))?;
    let path = |key: &str| {
        metadata[key]
            .as_str()
            .map(PathBuf::from)
            .ok_or_else(|| failed(format!("no {key} in its output")))
    };
    Ok((path("workspace_root")?, path("target_directory")?))
}

/// `documentation/index.html`: the model's description, its variables and its enumerations, in plain
/// HTML generated from the model description (nothing time-dependent, so packaging stays deterministic).
pub fn documentation_html(description: &ModelDescription) -> String {
    let mut html = String::new();
    let name = escape(&description.model_name);
    let _ = write!(
        html,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{name}</title>\n\
         <style>body{{font-family:sans-serif}}table{{border-collapse:collapse}}\
         th,td{{border:1px solid #aaa;padding:2px 6px;text-align:left;vertical-align:top}}</style>\n\
         </head>\n<body>\n<h1>{name}</h1>\n"
    );
    if let Some(text) = &description.description {
        let _ = writeln!(html, "<p>{}</p>", escape(text));
    }

    html.push_str("<h2>Model</h2>\n<table>\n");
    let mut row = |key: &str, value: &str| {
        let _ = writeln!(
            html,
            "<tr><th>{}</th><td>{}</td></tr>",
            escape(key),
            escape(value)
        );
    };
    row("FMI version", &description.fmi_version);
    row("Interface", "Co-Simulation");
    row(
        "Model identifier",
        &description.co_simulation.model_identifier,
    );
    row("GUID", &description.guid);
    for (key, value) in [
        ("Version", &description.version),
        ("Author", &description.author),
        ("Generation tool", &description.generation_tool),
    ] {
        if let Some(value) = value {
            row(key, value);
        }
    }
    if let Some(experiment) = &description.default_experiment {
        for (key, value) in [
            ("Default start time [s]", experiment.start_time_s),
            ("Default stop time [s]", experiment.stop_time_s),
            ("Default step size [s]", experiment.step_size_s),
            ("Default tolerance", experiment.tolerance),
        ] {
            if let Some(value) = value {
                row(key, &value.to_string());
            }
        }
    }
    for (flag, value) in description.co_simulation.capability_flags() {
        row(flag, if value { "true" } else { "false" });
    }
    html.push_str("</table>\n");

    html.push_str(
        "<h2>Variables</h2>\n<table>\n<tr><th>Name</th><th>Causality</th><th>Variability</th>\
         <th>Type</th><th>Start</th><th>Unit</th><th>Min</th><th>Max</th><th>Description</th></tr>\n",
    );
    for variable in description.variables() {
        let type_text = match variable.declared_type() {
            Some(declared) => format!("{} ({declared})", variable.variable_type()),
            None => variable.variable_type().to_string(),
        };
        let (min, max) = description.range_of(variable);
        let cells = [
            variable.name.clone(),
            variable.causality.to_string(),
            variable.variability.to_string(),
            type_text,
            variable.start_text().unwrap_or_default(),
            description
                .unit_of(variable)
                .unwrap_or_default()
                .to_string(),
            min.unwrap_or_default(),
            max.unwrap_or_default(),
            variable.description.clone().unwrap_or_default(),
        ];
        html.push_str("<tr>");
        for cell in cells {
            let _ = write!(html, "<td>{}</td>", escape(&cell));
        }
        html.push_str("</tr>\n");
    }
    html.push_str("</table>\n");

    if description.enumerations().next().is_some() {
        html.push_str("<h2>Enumerations</h2>\n");
        for (definition, enumeration) in description.enumerations() {
            let _ = writeln!(html, "<h3>{}</h3>", escape(&definition.name));
            if let Some(text) = &definition.description {
                let _ = writeln!(html, "<p>{}</p>", escape(text));
            }
            html.push_str("<table>\n<tr><th>Value</th><th>Name</th><th>Description</th></tr>\n");
            for item in &enumeration.items {
                let _ = writeln!(
                    html,
                    "<tr><td>{}</td><td>{}</td><td>{}</td></tr>",
                    item.value,
                    escape(&item.name),
                    escape(item.description.as_deref().unwrap_or_default())
                );
            }
            html.push_str("</table>\n");
        }
    }
    html.push_str("</body>\n</html>\n");
    html
}

fn escape(text: &str) -> String {
    let mut escaped = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => escaped.push_str("&amp;"),
            '<' => escaped.push_str("&lt;"),
            '>' => escaped.push_str("&gt;"),
            '"' => escaped.push_str("&quot;"),
            '\'' => escaped.push_str("&#39;"),
            c => escaped.push(c),
        }
    }
    escaped
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn html_escapes_markup_in_descriptions() {
        assert_eq!(
            escape("x < 1 & \"y\" > 'z'"),
            "x &lt; 1 &amp; &quot;y&quot; &gt; &#39;z&#39;"
        );
    }

    #[test]
    fn profile_folders_follow_cargo() {
        assert_eq!(profile_folder("release"), "release");
        assert_eq!(profile_folder("dev"), "debug");
        assert_eq!(profile_folder("bench"), "release");
        assert_eq!(profile_folder("fmu"), "fmu");
    }

    #[test]
    fn test_vehicles_are_packaged_from_their_folder_into_their_own() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let planned: Vec<_> = planned_fmus().collect();
        assert_eq!(
            planned.len(),
            WORKSPACE_FMUS.len() + TEST_VEHICLE_FMUS.len()
        );
        for (name, crate_name, crate_dir, out_subfolder) in planned {
            let manifest = std::fs::read_to_string(root.join(&crate_dir).join("Cargo.toml"))
                .unwrap_or_else(|e| panic!("{name}: {}: {e}", crate_dir.display()));
            assert!(
                manifest.contains(&format!("name = \"{crate_name}\"")),
                "{name}"
            );
            let is_test_vehicle = TEST_VEHICLE_FMUS.iter().any(|(n, _)| *n == name);
            assert_eq!(out_subfolder.is_some(), is_test_vehicle, "{name}");
        }
    }

    #[test]
    fn library_name_uses_underscores() {
        if cfg!(target_os = "linux") {
            assert_eq!(library_file_name("fmu-vehicle"), "libfmu_vehicle.so");
        }
    }
}
