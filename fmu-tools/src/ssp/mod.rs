//! SSP 1.0: `fmu-tools ssp export SCENARIO.toml OUT.ssp` writes a scenario run as a self-contained system
//! structure package that libcosim (and this master, `fmu-tools run X.ssp`) runs; [`read`] reads one back.
//!
//! The package, as libcosim 0.11's SSP loader needs it: `SystemStructure.ssd` at the zip's root with the
//! prefixes `ssd:`, `ssc:`, `ssv:` and `osp:`; the FMUs under `resources/`; each component's parameters in
//! `resources/<component>.ssv` (bare FMU variable names, the FMU's own types; an enumeration set by its item is
//! written to its Integer twin `<name>_item` where the FMU has one, since libcosim drops Enumeration variables);
//! every connected connector declared with its kind and type; the base step as an OSP `FixedStepAlgorithm`
//! annotation of the default experiment and each component's step as an OSP `StepSizeHint`.
//!
//! The scenario's signal sources become a component: `CycleSource.fmu` with the desired-speed cycle (lead-in
//! included) as its `resources/cycle.csv`, connected to every input the sources fed (`desired_speed`,
//! `desired_speed_ahead_k`, `road_grade`). It is the last component, so that in this master's stepping order
//! (components in order at each tick) an FMU due at t gets the cycle at t, as the scenario's sources give it.

mod read;

use std::collections::BTreeMap;
use std::error::Error;
use std::io::{Read as _, Write};
use std::path::{Path, PathBuf};

use fmi_host::cosim::{ParameterValue, ParticipantConfig};
use fmi_host::model_description::{ModelDescription, VariableType};

use crate::scenario::{FmuCache, Scenario, ScenarioContext, SystemParts};

pub use read::{read, run_command, SspSystem};

/// The name of the cycle-source component in an exported system.
pub const CYCLE_COMPONENT: &str = "cycle";

/// The name of every component's parameter set: Ecos applies the sets of the name `init` is given
/// (`EcosSimulation.init(parameter_set="initial_values")`), libcosim each component's first binding whatever
/// its name.
pub const PARAMETER_SET_NAME: &str = "initial_values";

/// The cycle-source FMU's file name (in the FMU folder, as `fmu-tools package` writes it).
pub const CYCLE_SOURCE_FMU: &str = "CycleSource.fmu";

/// `fmu-tools ssp` subcommands.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum SspCommand {
    /// Write a scenario run as an SSP 1.0 package (SystemStructure.ssd, the FMUs and .ssv parameter sets in
    /// resources/, the desired-speed cycle as CycleSource.fmu) that libcosim and `fmu-tools run X.ssp` run.
    Export(ExportArgs),
}

/// `fmu-tools ssp export` arguments.
#[derive(Debug, Clone, clap::Args)]
pub struct ExportArgs {
    /// The scenario file (TOML).
    pub scenario: PathBuf,
    /// The package to write (`.ssp`).
    pub out: PathBuf,
    /// The controller run to export (an item of the driver's `controller` parameter or a variant); default: the
    /// scenario's first.
    #[arg(long)]
    pub controller: Option<String>,
    /// Folder of the FMUs named in the scenario and of CycleSource.fmu (default: `$FMU_DIR`, else
    /// `<repo>/target/fmu`).
    #[arg(long)]
    pub fmu_dir: Option<PathBuf>,
}

/// Runs an `ssp` subcommand.
pub fn ssp_command(command: &SspCommand) -> Result<(), Box<dyn Error>> {
    match command {
        SspCommand::Export(args) => {
            let context = ScenarioContext::discover(args.fmu_dir.clone());
            let scenario = Scenario::from_file(&args.scenario)?;
            let fmus = FmuCache::default();
            let controller = match &args.controller {
                Some(controller) => Some(controller.clone()),
                None => scenario
                    .controller_runs(&context, &fmus)?
                    .into_iter()
                    .next()
                    .flatten(),
            };
            let parts = scenario.system_parts(&context, &fmus, controller.as_deref())?;
            let cycle_source = context.fmu_dir.join(CYCLE_SOURCE_FMU);
            export(&scenario.name, &parts, &cycle_source, &args.out)?;
            eprintln!(
                "{}: {} ({} components{})",
                args.out.display(),
                scenario.name,
                parts.participants.len() + usize::from(parts.cycle.is_some()),
                controller
                    .map(|c| format!(", controller {c}"))
                    .unwrap_or_default()
            );
            Ok(())
        }
    }
}

/// Escapes text for an XML attribute.
fn attribute(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The SSP type element of an FMU variable type; `Err` for an Enumeration (libcosim crashes on an
/// Enumeration connector) and for what has no SSP connector type.
fn connector_type(kind: VariableType, what: &str) -> Result<&'static str, String> {
    match kind {
        VariableType::Real => Ok("ssc:Real"),
        VariableType::Integer => Ok("ssc:Integer"),
        VariableType::Boolean => Ok("ssc:Boolean"),
        VariableType::String => Ok("ssc:String"),
        VariableType::Enumeration => Err(format!(
            "{what} is an Enumeration: libcosim reads no Enumeration variables, so it cannot be connected in an \
             exported system"
        )),
    }
}

/// One `<ssv:Parameter>`: the value as the variable's type, an enumeration item as its twin `<name>_item`
/// where the FMU has one (else as `ssv:Enumeration`, which libcosim skips with a warning).
fn parameter_element(
    description: &ModelDescription,
    component: &str,
    name: &str,
    value: &ParameterValue,
) -> Result<String, String> {
    let variable = description
        .variable(name)
        .ok_or_else(|| format!("{component}: the FMU has no variable `{name}`"))?;
    let bad = || {
        format!(
            "{component}.{name}: {value} is not a {}",
            variable.variable_type()
        )
    };
    let (name, element) = match (variable.variable_type(), value) {
        (VariableType::Real, ParameterValue::Real(v)) => {
            (name.to_string(), format!("ssv:Real value=\"{v:?}\""))
        }
        (VariableType::Real, ParameterValue::Integer(v)) => (
            name.to_string(),
            format!("ssv:Real value=\"{:?}\"", *v as f64),
        ),
        (VariableType::Integer, ParameterValue::Integer(v)) => {
            (name.to_string(), format!("ssv:Integer value=\"{v}\""))
        }
        (VariableType::Boolean, ParameterValue::Boolean(v)) => {
            (name.to_string(), format!("ssv:Boolean value=\"{v}\""))
        }
        (VariableType::String, ParameterValue::Text(v)) => (
            name.to_string(),
            format!("ssv:String value=\"{}\"", attribute(v)),
        ),
        (VariableType::Enumeration, value) => {
            let items = description.enumeration_items(variable).unwrap_or_default();
            let item = match value {
                ParameterValue::Text(text) => items.iter().find(|i| i.name == *text),
                ParameterValue::Integer(v) => items.iter().find(|i| i64::from(i.value) == *v),
                _ => None,
            }
            .ok_or_else(bad)?;
            let twin = format!("{name}_item");
            if description
                .variable(&twin)
                .is_some_and(|v| v.variable_type() == VariableType::Integer)
            {
                (twin, format!("ssv:Integer value=\"{}\"", item.value))
            } else {
                (
                    name.to_string(),
                    format!("ssv:Enumeration value=\"{}\"", attribute(&item.name)),
                )
            }
        }
        _ => return Err(bad()),
    };
    Ok(format!(
        "    <ssv:Parameter name=\"{}\"><{element}/></ssv:Parameter>\n",
        attribute(&name)
    ))
}

/// A component's parameter set: the last value of each name wins, as it does when the master sets them in order.
fn parameter_set(participant: &ParticipantConfig) -> Result<String, String> {
    let description = participant.fmu.model_description();
    let mut last: BTreeMap<&str, &ParameterValue> = BTreeMap::new();
    let mut order = Vec::new();
    for (name, value) in &participant.parameters {
        if last.insert(name.as_str(), value).is_none() {
            order.push(name.as_str());
        }
    }
    let mut text = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<ssv:ParameterSet \
         xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" version=\"1.0\" \
         name=\"{PARAMETER_SET_NAME}\">\n  <ssv:Parameters>\n"
    );
    for name in order {
        text += &parameter_element(description, &participant.name, name, last[name])?;
    }
    text += "  </ssv:Parameters>\n</ssv:ParameterSet>\n";
    Ok(text)
}

/// The cycle CSV the cycle source reads, in the format of tools/cycles (shortest round-trip numbers).
fn cycle_csv(cycle: &drive_metrics::cycle::DriveCycle) -> String {
    let mut text = String::from("time_s,speed_mps,grade\n");
    for ((t, v), g) in cycle.time_s.iter().zip(&cycle.speed_mps).zip(&cycle.grade) {
        text += &format!("{t:?},{v:?},{g:?}\n");
    }
    text
}

/// CycleSource.fmu with `csv` as its `resources/cycle.csv`.
fn cycle_source_with(fmu: &Path, csv: &str) -> Result<Vec<u8>, Box<dyn Error>> {
    let file = std::fs::File::open(fmu).map_err(|e| {
        format!(
            "{}: {e} (the cycle-source FMU: `fmu-tools package` writes it)",
            fmu.display()
        )
    })?;
    let mut archive = zip::ZipArchive::new(std::io::BufReader::new(file))?;
    let mut out = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::DEFAULT);
    for index in 0..archive.len() {
        let mut entry = archive.by_index(index)?;
        let name = entry.name()?.into_owned();
        if name == "resources/cycle.csv" || entry.is_dir() {
            continue;
        }
        let mut bytes = Vec::new();
        entry.read_to_end(&mut bytes)?;
        out.start_file(name.as_str(), options)?;
        out.write_all(&bytes)?;
    }
    out.start_file("resources/cycle.csv", options)?;
    out.write_all(csv.as_bytes())?;
    Ok(out.finish()?.into_inner())
}

/// Microseconds of a step (the master's time unit).
fn micros(step_s: f64) -> u64 {
    (step_s * 1e6).round() as u64
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// Writes the package of `parts` (of the scenario `name`) to `out`; `cycle_source` is CycleSource.fmu.
pub fn export(
    name: &str,
    parts: &SystemParts,
    cycle_source: &Path,
    out: &Path,
) -> Result<(), Box<dyn Error>> {
    let base_us = parts
        .participants
        .iter()
        .map(|p| micros(p.step_s))
        .fold(0, gcd)
        .max(1);
    let base_s = base_us as f64 / 1e6;
    // Connectors: (component, variable) -> (kind, type).
    let mut connectors: BTreeMap<(String, String), (&str, &str)> = BTreeMap::new();
    let describe = |component: &str| -> Result<&ModelDescription, String> {
        parts
            .participants
            .iter()
            .find(|p| p.name == component)
            .map(|p| p.fmu.model_description())
            .ok_or_else(|| format!("no component `{component}`"))
    };
    let mut connections: Vec<(String, String, String, String)> = Vec::new();
    for connection in &parts.connections {
        let (from, to) = (&connection.from, &connection.to);
        for (path, kind) in [(from, "output"), (to, "input")] {
            let description = describe(&path.participant)?;
            let variable = description
                .variable(&path.variable)
                .ok_or_else(|| format!("{path}: no such variable"))?;
            let ssc = connector_type(variable.variable_type(), &path.to_string())?;
            connectors.insert(
                (path.participant.clone(), path.variable.clone()),
                (kind, ssc),
            );
        }
        connections.push((
            from.participant.clone(),
            from.variable.clone(),
            to.participant.clone(),
            to.variable.clone(),
        ));
    }
    // The cycle source's connections: each fed input from the output of the same name (the preview input
    // `desired_speed_ahead_k` from the output of that name; its look-ahead is the source's preview_step).
    let mut preview_step_s = None;
    if parts.cycle.is_some() {
        for feed in parts.desired_speed_feeds.iter().chain(&parts.grade_feeds) {
            let input = &feed.target;
            if let Some(k) = input
                .variable
                .strip_prefix("desired_speed_ahead_")
                .and_then(|k| k.parse::<u32>().ok())
            {
                let step = feed.lookahead_s / f64::from(k);
                if preview_step_s.is_some_and(|s: f64| (s - step).abs() > 1e-9) {
                    return Err(
                        "the preview inputs of the FMUs are spaced differently: one cycle source \
                                cannot feed them all"
                            .into(),
                    );
                }
                preview_step_s = Some(step);
            }
            connectors.insert(
                (CYCLE_COMPONENT.to_string(), input.variable.clone()),
                ("output", "ssc:Real"),
            );
            connectors.insert(
                (input.participant.clone(), input.variable.clone()),
                ("input", "ssc:Real"),
            );
            connections.push((
                CYCLE_COMPONENT.to_string(),
                input.variable.clone(),
                input.participant.clone(),
                input.variable.clone(),
            ));
        }
    }

    let mut files: Vec<(String, Vec<u8>)> = Vec::new();
    let mut elements = String::new();
    let mut sources: BTreeMap<PathBuf, String> = BTreeMap::new();
    let component_connectors = |component: &str| -> String {
        connectors
            .iter()
            .filter(|((c, _), _)| c == component)
            .map(|((_, variable), (kind, ssc))| {
                format!(
                    "          <ssd:Connector name=\"{}\" kind=\"{kind}\"><{ssc}/></ssd:Connector>\n",
                    attribute(variable)
                )
            })
            .collect()
    };
    let component = |name: &str, source: &str, ssv: &str, step_s: f64, connectors: String| {
        format!(
            "      <ssd:Component name=\"{}\" source=\"{}\">\n        <ssd:Connectors>\n{connectors}        \
             </ssd:Connectors>\n        <ssd:ParameterBindings>\n          <ssd:ParameterBinding \
             source=\"{ssv}\"/>\n        </ssd:ParameterBindings>\n        <ssd:Annotations>\n          \
             <ssc:Annotation type=\"com.opensimulationplatform\"><osp:StepSizeHint value=\"{step_s:?}\"/>\
             </ssc:Annotation>\n        </ssd:Annotations>\n      </ssd:Component>\n",
            attribute(name),
            attribute(source)
        )
    };
    for participant in &parts.participants {
        let archive = participant.fmu.archive().source().to_path_buf();
        let taken = sources.len();
        let source = sources.entry(archive.clone()).or_insert_with(|| {
            let file = archive
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| format!("fmu{taken}.fmu"));
            format!("resources/{file}")
        });
        let source = source.clone();
        if !files.iter().any(|(n, _)| *n == source) {
            let bytes =
                std::fs::read(&archive).map_err(|e| format!("{}: {e}", archive.display()))?;
            files.push((source.clone(), bytes));
        }
        let ssv = format!("resources/{}.ssv", participant.name);
        files.push((ssv.clone(), parameter_set(participant)?.into_bytes()));
        elements += &component(
            &participant.name,
            &source,
            &ssv,
            participant.step_s,
            component_connectors(&participant.name),
        );
    }
    if let Some(cycle) = &parts.cycle {
        let source = format!("resources/{CYCLE_SOURCE_FMU}");
        files.push((
            source.clone(),
            cycle_source_with(cycle_source, &cycle_csv(cycle))?,
        ));
        let ssv = format!("resources/{CYCLE_COMPONENT}.ssv");
        let mut set = format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<ssv:ParameterSet \
             xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" version=\"1.0\" \
             name=\"{PARAMETER_SET_NAME}\">\n  <ssv:Parameters>\n    <ssv:Parameter name=\"output_step\">\
             <ssv:Real value=\"{base_s:?}\"/></ssv:Parameter>\n"
        );
        if let Some(step) = preview_step_s {
            set += &format!(
                "    <ssv:Parameter name=\"preview_step\"><ssv:Real value=\"{step:?}\"/></ssv:Parameter>\n"
            );
        }
        set += "  </ssv:Parameters>\n</ssv:ParameterSet>\n";
        files.push((ssv.clone(), set.into_bytes()));
        elements += &component(
            CYCLE_COMPONENT,
            &source,
            &ssv,
            base_s,
            component_connectors(CYCLE_COMPONENT),
        );
    }
    let connection_lines: String = connections
        .iter()
        .map(|(a, x, b, y)| {
            format!(
                "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" \
                 endConnector=\"{}\"/>\n",
                attribute(a),
                attribute(x),
                attribute(b),
                attribute(y)
            )
        })
        .collect();
    let ssd = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<ssd:SystemStructureDescription \
         xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" \
         xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" \
         xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" \
         xmlns:osp=\"http://opensimulationplatform.com/SSP/OSPAnnotations\" version=\"1.0\" name=\"{n}\" \
         generationTool=\"fmu-tools {version}\">\n  <ssd:System name=\"{n}\">\n    <ssd:Elements>\n{elements}    \
         </ssd:Elements>\n    <ssd:Connections>\n{connection_lines}    </ssd:Connections>\n  </ssd:System>\n  \
         <ssd:DefaultExperiment startTime=\"0.0\" stopTime=\"{stop:?}\">\n    <ssd:Annotations>\n      \
         <ssc:Annotation type=\"com.opensimulationplatform\">\n        <osp:Algorithm><osp:FixedStepAlgorithm \
         baseStepSize=\"{base_s:?}\"/></osp:Algorithm>\n      </ssc:Annotation>\n    </ssd:Annotations>\n  \
         </ssd:DefaultExperiment>\n</ssd:SystemStructureDescription>\n",
        n = attribute(name),
        version = env!("CARGO_PKG_VERSION"),
        stop = parts.stop_time_s,
    );

    let file = std::fs::File::create(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut zip = zip::ZipWriter::new(std::io::BufWriter::new(file));
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::DEFAULT);
    zip.start_file("SystemStructure.ssd", options)?;
    zip.write_all(ssd.as_bytes())?;
    for (name, bytes) in &files {
        // An FMU is a zip already: stored, not compressed again.
        let options = if name.ends_with(".fmu") {
            options.compression_method(zip::CompressionMethod::Stored)
        } else {
            options
        };
        zip.start_file(name.as_str(), options)?;
        zip.write_all(bytes)?;
    }
    zip.finish()?.flush()?;
    Ok(())
}
