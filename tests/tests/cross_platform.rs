//! The multi-platform FMUs (`bash tools/cross.sh`): what their libraries export and import, the Windows build
//! of the Rust master under Wine against the Linux one on the ARB transient, and FMU state carried from the
//! linux64 libraries to the win64 ones and back. Run by `bash tools/cross.sh test` (so by tools/test.sh), which
//! builds the Windows programs and sets the variables read here; needs `--features cross-platform`.

use std::collections::BTreeSet;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;

use fmu_tools::suite::{run_command, RunArgs};
use integration_tests::state_probe::{self, Probe};

/// The 34 functions of FMI 2.0 for co-simulation (the common ones and the co-simulation ones), as the
/// standard's `fmi2Functions.h` names them.
const FMI2_FUNCTIONS: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

/// DLLs every Windows 10 and later has (the API sets are Windows' own names for parts of them): no MinGW
/// runtime (libgcc_s_seh-1.dll, libwinpthread-1.dll, libstdc++-6.dll), no Visual C++ redistributable.
fn is_system_dll(name: &str) -> bool {
    let name = name.to_ascii_lowercase();
    [
        "kernel32.dll",
        "ntdll.dll",
        "msvcrt.dll",
        "userenv.dll",
        "ws2_32.dll",
        "advapi32.dll",
        "bcryptprimitives.dll",
    ]
    .contains(&name.as_str())
        || (name.starts_with("api-ms-win-core-") && name.ends_with(".dll"))
}

/// The newest glibc symbol version the linux64 libraries may need: the oldest distributions HIL rigs run
/// (RHEL/CentOS 7) have glibc 2.17.
const GLIBC_BASELINE: (u32, u32) = (2, 17);

fn env_path(name: &str) -> PathBuf {
    std::env::var_os(name).map(PathBuf::from).unwrap_or_else(|| {
        panic!("{name} is not set: these tests run from `bash tools/cross.sh test` (tools/test.sh)")
    })
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Every library inside the `.fmu` files of `dir`: (FMU file, entry name, bytes written to `scratch`).
fn libraries(dir: &Path, scratch: &Path) -> Vec<(String, String, PathBuf)> {
    let mut found = Vec::new();
    for name in ["Vehicle", "Driver"] {
        let fmu = dir.join(format!("{name}.fmu"));
        let mut archive =
            zip::ZipArchive::new(std::fs::File::open(&fmu).expect("open .fmu")).expect("zip");
        for index in 0..archive.len() {
            let mut entry = archive.by_index(index).expect("entry");
            let entry_name = entry.name().expect("name").to_string();
            if entry_name.starts_with("binaries/") && !entry.is_dir() {
                let mut bytes = Vec::new();
                entry.read_to_end(&mut bytes).expect("read");
                let file = scratch.join(format!("{name}-{}", entry_name.replace('/', "-")));
                std::fs::write(&file, bytes).expect("write");
                found.push((name.to_string(), entry_name, file));
            }
        }
    }
    found
}

fn run(program: &str, args: &[&str]) -> String {
    let output = Command::new(program)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("{program}: {e}"));
    assert!(
        output.status.success(),
        "{program} {args:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8_lossy(&output.stdout).into_owned()
}

/// An ELF library's defined dynamic symbols and its undefined ones with their versions, from `objdump -T`.
fn elf_symbols(objdump: &str, file: &Path) -> (BTreeSet<String>, Vec<(String, String)>) {
    let text = run(objdump, &["-T", file.to_str().expect("UTF-8 path")]);
    let mut defined = BTreeSet::new();
    let mut undefined = Vec::new();
    for line in text.lines() {
        // "0000000000000000      DF *UND*  0000000000000000 (GLIBC_2.2.5) free"
        // "00000000000a6b10 g    DF .text  0000000000000040  Base        fmi2DoStep"
        let fields: Vec<&str> = line.split_whitespace().collect();
        if fields.len() < 4 || !fields[0].chars().all(|c| c.is_ascii_hexdigit()) {
            continue;
        }
        let name = fields[fields.len() - 1].to_string();
        let version = fields[fields.len() - 2]
            .trim_matches(|c| c == '(' || c == ')')
            .to_string();
        if line.contains("*UND*") {
            undefined.push((name, version));
        } else if fields[1] == "g" || fields[1] == "w" {
            defined.insert(name);
        }
    }
    (defined, undefined)
}

/// A PE library's exported names and the DLLs it imports from, from `x86_64-w64-mingw32-objdump -p`.
fn pe_exports_and_imports(file: &Path) -> (BTreeSet<String>, BTreeSet<String>) {
    let text = run(
        "x86_64-w64-mingw32-objdump",
        &["-p", file.to_str().expect("UTF-8 path")],
    );
    let imports = text
        .lines()
        .filter_map(|l| l.trim().strip_prefix("DLL Name: "))
        .map(str::to_string)
        .collect();
    let mut exports = BTreeSet::new();
    let mut in_names = false;
    for line in text.lines() {
        if line.starts_with("[Ordinal/Name Pointer] Table") {
            in_names = true;
        } else if in_names {
            // "\t[   0] fmi2CancelStep"
            match line.trim().split_once(']') {
                Some((_, name)) if line.trim().starts_with('[') => {
                    exports.insert(name.trim().to_string());
                }
                _ => in_names = false,
            }
        }
    }
    (exports, imports)
}

fn glibc_version(version: &str) -> Option<(u32, u32)> {
    let numbers = version.strip_prefix("GLIBC_")?;
    let mut parts = numbers.split('.').map(|p| p.parse::<u32>().ok());
    Some((parts.next()??, parts.next().flatten().unwrap_or(0)))
}

#[test]
fn every_library_exports_exactly_the_34_fmi2_functions_and_windows_ones_import_only_system_dlls() {
    let scratch = tempfile::tempdir().expect("tempdir");
    let expected: BTreeSet<String> = FMI2_FUNCTIONS.iter().map(|s| s.to_string()).collect();
    let shipped = libraries(&env_path("FMU_DIR"), scratch.path());
    let aarch64 = libraries(&env_path("AARCH64_FMU_DIR"), scratch.path());
    let every = shipped
        .iter()
        .map(|l| (l, "objdump"))
        .chain(aarch64.iter().map(|l| (l, "aarch64-linux-gnu-objdump")));
    for ((fmu, entry, file), objdump) in every {
        let exports = if entry.ends_with(".dll") {
            let (exports, imports) = pe_exports_and_imports(file);
            let foreign: Vec<_> = imports.iter().filter(|d| !is_system_dll(d)).collect();
            assert!(
                foreign.is_empty(),
                "{fmu}.fmu {entry} imports {foreign:?}, which a Windows machine may not have (all: {imports:?})"
            );
            exports
        } else {
            elf_symbols(objdump, file).0
        };
        assert_eq!(
            exports, expected,
            "{fmu}.fmu {entry}: the exports are not exactly the 34 fmi2 functions"
        );
    }
    assert!(
        shipped
            .iter()
            .any(|(_, e, _)| e.starts_with("binaries/win64/"))
            && shipped
                .iter()
                .any(|(_, e, _)| e.starts_with("binaries/linux64/")),
        "the FMUs in FMU_DIR carry linux64 and win64: {shipped:?}"
    );
    assert_eq!(aarch64.len(), 2, "one aarch64 library per FMU: {aarch64:?}");
}

#[test]
fn linux64_libraries_need_no_glibc_symbol_newer_than_2_17() {
    let scratch = tempfile::tempdir().expect("tempdir");
    let mut checked = 0;
    for (fmu, entry, file) in libraries(&env_path("FMU_DIR"), scratch.path()) {
        if !entry.starts_with("binaries/linux64/") {
            continue;
        }
        let (_, undefined) = elf_symbols("objdump", &file);
        let too_new: Vec<_> = undefined
            .iter()
            .filter(|(_, version)| glibc_version(version).is_some_and(|v| v > GLIBC_BASELINE))
            .collect();
        assert!(
            too_new.is_empty(),
            "{fmu}.fmu {entry} needs glibc symbols newer than 2.17: {too_new:?}"
        );
        assert!(
            undefined.iter().any(|(_, v)| v.starts_with("GLIBC_")),
            "{fmu}.fmu {entry}: no versioned glibc import found, is objdump's output read right?"
        );
        checked += 1;
    }
    assert_eq!(checked, 2, "one linux64 library per FMU");
}

/// The columns of a trace.csv: (header, rows of cells).
fn read_trace(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines
        .next()
        .expect("header")
        .split(',')
        .map(|h| h.trim_matches('"').to_string())
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    (header, rows)
}

fn wine(program: &Path, args: &[&str]) -> String {
    let output = Command::new("bash")
        .current_dir(workspace_root())
        .arg(env_path("CROSS_WINE"))
        .arg("wine")
        .arg(program)
        .args(args)
        .output()
        .expect("run Wine");
    assert!(
        output.status.success(),
        "{} {args:?} under Wine: {}\n{}",
        program.display(),
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8_lossy(&output.stdout).into_owned()
}

#[test]
fn the_windows_master_under_wine_follows_the_linux_master_on_the_arb_transient() {
    let fmu_dir = env_path("FMU_DIR");
    let master = env_path("WIN64_PROGRAMS").join("fmu-tools.exe");
    let out = tempfile::tempdir().expect("tempdir");
    let scenario = workspace_root().join("tools/scenarios/arb_transient_dc16.toml");
    std::env::set_current_dir(workspace_root()).expect("cd");
    for controller in ["pid", "mpc"] {
        let linux_out = out.path().join("linux64");
        run_command(&RunArgs {
            scenario: scenario.clone(),
            cycle: None,
            controller: Some(controller.to_string()),
            out: linux_out.clone(),
            log_calls: None,
            fmu_dir: Some(fmu_dir.clone()),
            fmu_log: false,
            set: Vec::new(),
        })
        .expect("the Linux run");
        let windows_out = out.path().join("win64");
        wine(
            &master,
            &[
                "run",
                "tools/scenarios/arb_transient_dc16.toml",
                "--controller",
                controller,
                "--out",
                windows_out.to_str().expect("UTF-8"),
                "--fmu-dir",
                fmu_dir.to_str().expect("UTF-8"),
            ],
        );
        let trace = |root: &Path| {
            read_trace(&root.join(format!("arb_transient_dc16/{controller}/trace.csv")))
        };
        let (linux_header, linux) = trace(&linux_out);
        let (windows_header, windows) = trace(&windows_out);
        assert_eq!(linux_header, windows_header);
        assert_eq!(linux.len(), windows.len(), "{controller}: rows");
        assert!(linux.len() > 30_000, "{controller}: the whole cycle ran");
        let column = |name: &str| {
            linux_header
                .iter()
                .position(|h| h == name)
                .unwrap_or_else(|| panic!("no column {name}"))
        };
        let (gear, speed) = (column("vehicle.gear"), column("vehicle.speed"));
        let gears = |rows: &[Vec<String>]| rows.iter().map(|r| r[gear].clone()).collect::<Vec<_>>();
        assert!(
            gears(&linux) == gears(&windows),
            "{controller}: the gear sequences differ"
        );
        let mut worst_mps = 0.0_f64;
        let mut differing_cells = 0;
        for (l, w) in linux.iter().zip(&windows) {
            let parse = |s: &str| s.parse::<f64>().expect("number");
            worst_mps = worst_mps.max((parse(&l[speed]) - parse(&w[speed])).abs());
            differing_cells += l.iter().zip(w).filter(|(a, b)| a != b).count();
        }
        eprintln!(
            "{controller}: {} rows, largest speed difference {worst_mps:e} m/s, {differing_cells} cells differ",
            linux.len()
        );
        assert!(
            worst_mps <= 1e-9,
            "{controller}: the Windows run's speed differs by {worst_mps} m/s"
        );
    }
}

#[test]
fn fmu_state_serialized_on_linux_restores_on_windows_and_back_with_the_same_bytes_and_continuation()
{
    let fmu_dir = env_path("FMU_DIR");
    let probe_exe = env_path("WIN64_PROGRAMS").join("examples/fmu_state_probe.exe");
    let files = tempfile::tempdir().expect("tempdir");
    // 50 s to the save point (pulled away, shifted), 80 s after it (up to 22 m/s, braking down to 10 m/s).
    let (save_at, after) = (5000, 8000);
    for controller in [1, 3] {
        let on_windows = |restore: Option<&Probe>| {
            let mut args = vec![
                fmu_dir.to_str().expect("UTF-8").to_string(),
                controller.to_string(),
                save_at.to_string(),
                after.to_string(),
            ];
            if let Some(probe) = restore {
                for (name, bytes) in [
                    ("driver", &probe.driver_state),
                    ("vehicle", &probe.vehicle_state),
                ] {
                    let path = files.path().join(format!("{name}-{controller}.hex"));
                    std::fs::write(&path, state_probe::to_hex(bytes)).expect("write state");
                    args.push(path.to_str().expect("UTF-8").to_string());
                }
            }
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            state_probe::parse(&wine(&probe_exe, &args))
        };

        // Linux to Windows.
        let linux = state_probe::probe(&fmu_dir, controller, save_at, None, after);
        assert!(
            linux.trace.chunks(3).any(|s| f64::from_bits(s[1]) > 0.0),
            "controller {controller}: the stretch after the save point brakes"
        );
        let restored_on_windows = on_windows(Some(&linux));
        assert!(
            restored_on_windows.driver_state == linux.driver_state
                && restored_on_windows.vehicle_state == linux.vehicle_state,
            "controller {controller}: the states restored on Windows serialize to other bytes"
        );
        assert!(
            restored_on_windows.trace == linux.trace,
            "controller {controller}: the continuation on Windows differs from Linux's"
        );

        // Windows to Linux: the same run from the start on Windows saves the same bytes, which Linux continues.
        let windows = on_windows(None);
        assert!(
            windows.driver_state == linux.driver_state
                && windows.vehicle_state == linux.vehicle_state,
            "controller {controller}: Windows saves other bytes than Linux at the same point"
        );
        let restored_on_linux = state_probe::probe(
            &fmu_dir,
            controller,
            save_at,
            Some((&windows.driver_state, &windows.vehicle_state)),
            after,
        );
        assert!(
            restored_on_linux == windows,
            "controller {controller}: Linux continues Windows' state differently"
        );
    }
}
