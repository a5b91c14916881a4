//! The platforms a packaged `.fmu` can carry binaries for, and their cross builds (`fmu-tools package
//! --platforms linux64,win64`). The builds themselves, and the installation of what they need, are in
//! `tools/cross.sh` (docs/platforms.md says how each is made and tested); this module names the platforms and
//! where each one's library goes inside the `.fmu`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use crate::package::PackageError;

/// A platform of the packaged FMUs' binaries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Platform {
    /// x86_64 Linux, built against glibc 2.17 (cargo-zigbuild): `binaries/linux64/<id>.so`.
    Linux64,
    /// x86_64 Windows 10 and later (Debian's Rust and MinGW-w64, no MinGW runtime DLL):
    /// `binaries/win64/<id>.dll`.
    Win64,
    /// aarch64 Linux (glibc 2.36, Debian 12's cross libc), a tested build that is not shipped: FMI 2.0 has no
    /// folder for it, and fmpy 0.3.32 as well as this crate's loader read `binaries/linux64` on an aarch64
    /// host, the x86_64 library's folder. So an FMU with it carries nothing else.
    Aarch64,
}

impl Platform {
    /// Every platform, in the order of the command line's list.
    pub const ALL: [Platform; 3] = [Platform::Linux64, Platform::Win64, Platform::Aarch64];

    /// The name on the command line (and of `tools/cross.sh build`).
    pub fn name(self) -> &'static str {
        match self {
            Platform::Linux64 => "linux64",
            Platform::Win64 => "win64",
            Platform::Aarch64 => "aarch64",
        }
    }

    /// The platform of a command-line name.
    pub fn from_name(name: &str) -> Result<Platform, PackageError> {
        Platform::ALL
            .into_iter()
            .find(|p| p.name() == name)
            .ok_or_else(|| PackageError::UnknownPlatform(name.to_string()))
    }

    /// Parses a comma-separated list (`linux64,win64`), refusing duplicates and two platforms that would
    /// share one `binaries/` folder.
    pub fn parse_list(list: &str) -> Result<Vec<Platform>, PackageError> {
        let mut platforms: Vec<Platform> = Vec::new();
        for name in list.split(',').map(str::trim).filter(|n| !n.is_empty()) {
            let platform = Platform::from_name(name)?;
            if let Some(other) = platforms.iter().find(|p| p.folder() == platform.folder()) {
                return Err(PackageError::SharedPlatformFolder {
                    first: other.name(),
                    second: platform.name(),
                    folder: platform.folder(),
                });
            }
            platforms.push(platform);
        }
        if platforms.is_empty() {
            return Err(PackageError::UnknownPlatform(list.to_string()));
        }
        Ok(platforms)
    }

    /// The folder under `binaries/` a master on this platform loads from.
    pub fn folder(self) -> &'static str {
        match self {
            Platform::Linux64 | Platform::Aarch64 => "linux64",
            Platform::Win64 => "win64",
        }
    }

    /// The extension of the FMU's library, `so` or `dll`.
    pub fn extension(self) -> &'static str {
        match self {
            Platform::Linux64 | Platform::Aarch64 => "so",
            Platform::Win64 => "dll",
        }
    }

    /// The library's path inside the `.fmu`, e.g. `binaries/win64/Driver.dll`.
    pub fn entry(self, model_identifier: &str) -> String {
        format!(
            "binaries/{}/{model_identifier}.{}",
            self.folder(),
            self.extension()
        )
    }

    /// The file cargo writes for a cdylib crate on this platform, e.g. `fmu_driver.dll`.
    pub fn library_file_name(self, crate_name: &str) -> String {
        let stem = crate_name.replace('-', "_");
        match self {
            Platform::Linux64 | Platform::Aarch64 => format!("lib{stem}.so"),
            Platform::Win64 => format!("{stem}.dll"),
        }
    }

    /// Whether this machine (the packager's) can load this platform's libraries, to check each written `.fmu`.
    pub fn is_host(self) -> bool {
        match self {
            Platform::Linux64 => cfg!(all(target_os = "linux", target_arch = "x86_64")),
            Platform::Win64 => cfg!(all(windows, target_arch = "x86_64")),
            Platform::Aarch64 => cfg!(all(target_os = "linux", target_arch = "aarch64")),
        }
    }
}

/// Builds the cdylib `crates` for `platform` in release with `tools/cross.sh build` (which installs what the
/// build needs first) and returns the folder that holds the libraries.
pub fn build(
    platform: Platform,
    workspace_root: &Path,
    crates: &[&str],
) -> Result<PathBuf, PackageError> {
    let script = workspace_root.join("tools").join("cross.sh");
    let mut command = Command::new("bash");
    command
        .current_dir(workspace_root)
        .arg(&script)
        .args(["build", platform.name()]);
    for crate_name in crates {
        command.args(["-p", crate_name]);
    }
    // The build's progress goes to stderr as it happens; stdout's last line is the folder.
    command.stdout(Stdio::piped()).stderr(Stdio::inherit());
    let line = format!("{command:?}");
    let failed = |detail: String| PackageError::Cargo {
        command: line.clone(),
        detail,
    };
    let output = command.output().map_err(|e| failed(e.to_string()))?;
    if !output.status.success() {
        return Err(failed(output.status.to_string()));
    }
    let stdout = String::from_utf8_lossy(&output.stdout);
    let folder = stdout
        .lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .map(|l| PathBuf::from(l.trim()))
        .ok_or_else(|| failed("it printed no artifact folder".to_string()))?;
    Ok(folder)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn platform_lists_parse_in_order() {
        assert_eq!(
            Platform::parse_list("linux64, win64").unwrap(),
            vec![Platform::Linux64, Platform::Win64]
        );
        assert_eq!(
            Platform::parse_list("win64").unwrap(),
            vec![Platform::Win64]
        );
    }

    #[test]
    fn unknown_platforms_and_a_shared_folder_are_refused() {
        assert!(matches!(
            Platform::parse_list("linux64,macos"),
            Err(PackageError::UnknownPlatform(name)) if name == "macos"
        ));
        assert!(matches!(
            Platform::parse_list("linux64,aarch64"),
            Err(PackageError::SharedPlatformFolder {
                folder: "linux64",
                ..
            })
        ));
        assert!(matches!(
            Platform::parse_list("win64,win64"),
            Err(PackageError::SharedPlatformFolder { .. })
        ));
    }

    #[test]
    fn entries_and_library_names_follow_each_platform() {
        assert_eq!(Platform::Win64.entry("Driver"), "binaries/win64/Driver.dll");
        assert_eq!(
            Platform::Linux64.entry("Vehicle"),
            "binaries/linux64/Vehicle.so"
        );
        assert_eq!(
            Platform::Aarch64.entry("Vehicle"),
            "binaries/linux64/Vehicle.so"
        );
        assert_eq!(
            Platform::Win64.library_file_name("fmu-driver"),
            "fmu_driver.dll"
        );
        assert_eq!(
            Platform::Aarch64.library_file_name("fmu-vehicle"),
            "libfmu_vehicle.so"
        );
    }
}
