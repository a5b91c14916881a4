//! Reading an SSP 1.0 package and running it (`fmu-tools run X.ssp`): what libcosim's loader reads, read the
//! same way: `SystemStructure.ssd` at the root, components with their FMU `source` (relative to the package
//! root), the first parameter binding of each (`.ssv` in the package, or an inline `ssv:ParameterSet`), the
//! connections, the OSP base step and step-size hints (a hint rounded down to a multiple of the base step).

use std::collections::BTreeMap;
use std::error::Error;
use std::io::Write;
use std::path::{Path, PathBuf};

use fmi_host::cosim::{
    Connection, CosimConfig, Cosimulation, MasterOptions, ParameterValue, ParticipantConfig,
    VariablePath,
};
use fmi_host::fmu::FmuArchive;
use quick_xml::events::{BytesStart, Event};

/// One component of a system.
#[derive(Debug, Clone, PartialEq)]
pub struct SspComponent {
    /// Instance name.
    pub name: String,
    /// The FMU, relative to the package root.
    pub source: String,
    /// Its step \[s\], if it has an OSP step-size hint.
    pub step_hint_s: Option<f64>,
    /// Its parameters, in order (of its first binding).
    pub parameters: Vec<(String, ParameterValue)>,
}

/// A system as read from a package.
#[derive(Debug, Clone, PartialEq)]
pub struct SspSystem {
    /// The system's name.
    pub name: String,
    /// The components, in the order the file lists them (this master's stepping order).
    pub components: Vec<SspComponent>,
    /// (start element, start connector, end element, end connector).
    pub connections: Vec<(String, String, String, String)>,
    /// The OSP base step \[s\].
    pub base_step_s: Option<f64>,
    /// The default experiment's stop time \[s\].
    pub stop_time_s: Option<f64>,
}

fn attributes(element: &BytesStart<'_>) -> Result<BTreeMap<String, String>, String> {
    let mut map = BTreeMap::new();
    for attribute in element.attributes() {
        let attribute = attribute.map_err(|e| format!("bad attribute: {e}"))?;
        let key = attribute.key.as_ref().to_string();
        let value = attribute
            .normalized_value(quick_xml::XmlVersion::default())
            .map_err(|e| format!("bad attribute value: {e}"))?
            .into_owned();
        map.insert(key, value);
    }
    Ok(map)
}

fn number(text: Option<&String>, what: &str) -> Result<f64, String> {
    text.ok_or_else(|| format!("{what} has no value"))?
        .trim()
        .parse()
        .map_err(|_| format!("{what}: not a number"))
}

/// The parameters of an `ssv:ParameterSet` document (or of the inline set inside `text`).
pub fn parameter_set(text: &str) -> Result<Vec<(String, ParameterValue)>, String> {
    let mut reader = quick_xml::Reader::from_str(text);
    let mut parameters = Vec::new();
    let mut current: Option<String> = None;
    loop {
        match reader
            .read_event()
            .map_err(|e| format!("parameter set: {e}"))?
        {
            Event::Eof => break,
            Event::Start(e) | Event::Empty(e) => {
                let name = e.name().as_ref().to_string();
                let attrs = attributes(&e)?;
                match name.as_str() {
                    "ssv:Parameter" => current = attrs.get("name").cloned(),
                    "ssv:Real" | "ssv:Integer" | "ssv:Boolean" | "ssv:String"
                    | "ssv:Enumeration" => {
                        let Some(parameter) = current.clone() else {
                            continue;
                        };
                        let value = attrs.get("value");
                        let what = format!("parameter {parameter}");
                        let parsed = match name.as_str() {
                            "ssv:Real" => ParameterValue::Real(number(value, &what)?),
                            "ssv:Integer" => ParameterValue::Integer(
                                value
                                    .and_then(|v| v.trim().parse().ok())
                                    .ok_or_else(|| format!("{what}: not a whole number"))?,
                            ),
                            "ssv:Boolean" => ParameterValue::Boolean(matches!(
                                value.map(|v| v.trim()),
                                Some("true" | "1")
                            )),
                            _ => ParameterValue::Text(value.cloned().unwrap_or_default()),
                        };
                        parameters.push((parameter, parsed));
                    }
                    _ => {}
                }
            }
            _ => {}
        }
    }
    Ok(parameters)
}

/// Reads `SystemStructure.ssd` of the package unpacked in `root`.
pub fn read(root: &Path) -> Result<SspSystem, String> {
    let path = root.join("SystemStructure.ssd");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut reader = quick_xml::Reader::from_str(&text);
    let mut system = SspSystem {
        name: String::new(),
        components: Vec::new(),
        connections: Vec::new(),
        base_step_s: None,
        stop_time_s: None,
    };
    let mut in_component = false;
    let mut bound = false;
    let mut inline_start: Option<usize> = None;
    loop {
        let position = reader.buffer_position() as usize;
        let event = reader
            .read_event()
            .map_err(|e| format!("{}: {e}", path.display()))?;
        match event {
            Event::Eof => break,
            Event::Start(ref e) | Event::Empty(ref e) => {
                let name = e.name().as_ref().to_string();
                let attrs = attributes(e)?;
                let empty = matches!(event, Event::Empty(_));
                match name.as_str() {
                    "ssd:SystemStructureDescription" => {
                        system.name = attrs.get("name").cloned().unwrap_or_default();
                    }
                    "ssd:System" if !system.components.is_empty() || in_component => {
                        return Err("nested systems are not supported".into());
                    }
                    "ssd:Component" => {
                        system.components.push(SspComponent {
                            name: attrs.get("name").cloned().unwrap_or_default(),
                            source: attrs.get("source").cloned().unwrap_or_default(),
                            step_hint_s: None,
                            parameters: Vec::new(),
                        });
                        in_component = !empty;
                        bound = false;
                    }
                    "ssd:ParameterBinding" if in_component && !bound => {
                        bound = true;
                        if let Some(source) = attrs.get("source") {
                            let file = root.join(source);
                            let set = std::fs::read_to_string(&file)
                                .map_err(|e| format!("{}: {e}", file.display()))?;
                            if let Some(component) = system.components.last_mut() {
                                component.parameters = parameter_set(&set)?;
                            }
                        }
                    }
                    "ssv:ParameterSet" if in_component => inline_start = Some(position),
                    "osp:StepSizeHint" if in_component => {
                        let step = number(attrs.get("value"), "osp:StepSizeHint")?;
                        if let Some(component) = system.components.last_mut() {
                            component.step_hint_s = Some(step);
                        }
                    }
                    "osp:FixedStepAlgorithm" => {
                        system.base_step_s = Some(number(
                            attrs.get("baseStepSize"),
                            "osp:FixedStepAlgorithm baseStepSize",
                        )?);
                    }
                    "ssd:Connection" => system.connections.push((
                        attrs.get("startElement").cloned().unwrap_or_default(),
                        attrs.get("startConnector").cloned().unwrap_or_default(),
                        attrs.get("endElement").cloned().unwrap_or_default(),
                        attrs.get("endConnector").cloned().unwrap_or_default(),
                    )),
                    "ssd:DefaultExperiment" => {
                        if let Some(stop) = attrs.get("stopTime") {
                            system.stop_time_s =
                                Some(number(Some(stop), "DefaultExperiment stopTime")?);
                        }
                    }
                    _ => {}
                }
            }
            Event::End(ref e) => match e.name().as_ref() {
                "ssd:Component" => in_component = false,
                "ssv:ParameterSet" => {
                    if let (Some(start), Some(component)) =
                        (inline_start.take(), system.components.last_mut())
                    {
                        let end = reader.buffer_position() as usize;
                        component.parameters = parameter_set(&text[start..end.min(text.len())])?;
                    }
                }
                _ => {}
            },
            _ => {}
        }
    }
    Ok(system)
}

/// Unpacks a `.ssp` into `dir`.
fn unpack(ssp: &Path, dir: &Path) -> Result<(), Box<dyn Error>> {
    let file = std::fs::File::open(ssp).map_err(|e| format!("{}: {e}", ssp.display()))?;
    let mut archive = zip::ZipArchive::new(std::io::BufReader::new(file))
        .map_err(|e| format!("{}: not an SSP (zip) package: {e}", ssp.display()))?;
    archive.extract(dir)?;
    Ok(())
}

/// The master's configuration of a system unpacked in `root`: each component's step its hint rounded down
/// to a multiple of the base step (at least one base step), the base step where it has none.
pub fn config(root: &Path, system: &SspSystem) -> Result<CosimConfig, Box<dyn Error>> {
    let base_s = system
        .base_step_s
        .or_else(|| system.components.iter().filter_map(|c| c.step_hint_s).reduce(f64::min))
        .ok_or("the system has no base step (osp:FixedStepAlgorithm baseStepSize) and no step-size hint")?;
    let mut participants = Vec::new();
    for component in &system.components {
        let fmu = FmuArchive::open(root.join(&component.source))
            .and_then(FmuArchive::load)
            .map_err(|e| format!("component {}: {e}", component.name))?;
        let step_s = match component.step_hint_s {
            Some(hint) => ((hint / base_s + 1e-9).floor().max(1.0)) * base_s,
            None => base_s,
        };
        participants.push(ParticipantConfig {
            name: component.name.clone(),
            fmu,
            step_s,
            parameters: component.parameters.clone(),
        });
    }
    let connections = system
        .connections
        .iter()
        .map(|(a, x, b, y)| Connection {
            from: VariablePath::new(a, x),
            to: VariablePath::new(b, y),
        })
        .collect();
    Ok(CosimConfig {
        participants,
        connections,
        sources: Vec::new(),
        options: MasterOptions {
            stop_time_s: system.stop_time_s.unwrap_or(1.0),
            ..MasterOptions::default()
        },
    })
}

/// `fmu-tools run X.ssp`: runs the package's system and writes `<out>/<package stem>/trace.csv` (every output,
/// columns `component.variable`, a row per base step).
pub fn run_command(
    ssp: &Path,
    out: &Path,
    log_calls: Option<PathBuf>,
) -> Result<(), Box<dyn Error>> {
    let dir = tempfile::tempdir()?;
    unpack(ssp, dir.path())?;
    let system = read(dir.path())?;
    let mut config = config(dir.path(), &system)?;
    config.options.call_log = log_calls;
    let result = Cosimulation::new(config)?.run()?;
    let stem = ssp
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "system".into());
    let folder = out.join(stem);
    std::fs::create_dir_all(&folder).map_err(|e| format!("{}: {e}", folder.display()))?;
    let trace = folder.join("trace.csv");
    let mut file = std::io::BufWriter::new(
        std::fs::File::create(&trace).map_err(|e| format!("{}: {e}", trace.display()))?,
    );
    let names = result.recording.names().to_vec();
    crate::report::write_recording_csv_as(&result.recording, &names, &mut file)?;
    file.flush()?;
    eprintln!(
        "{}: {}; {} rows to t = {} s, {:.3} s wall time; {}",
        ssp.display(),
        result.outcome,
        result.recording.len(),
        result.stats.simulated_time_s,
        result.stats.wall_time_s,
        trace.display()
    );
    if result.outcome.is_failed() {
        return Err(format!("the simulation failed: {}", result.outcome).into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const SSD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations" version="1.0" name="loop">
  <ssd:System name="loop">
    <ssd:Elements>
      <ssd:Component name="driver" source="resources/Driver.fmu">
        <ssd:ParameterBindings>
          <ssd:ParameterBinding source="resources/driver.ssv"/>
          <ssd:ParameterBinding source="resources/ignored.ssv"/>
        </ssd:ParameterBindings>
        <ssd:Annotations><ssc:Annotation type="com.opensimulationplatform"><osp:StepSizeHint value="0.025"/></ssc:Annotation></ssd:Annotations>
      </ssd:Component>
      <ssd:Component name="vehicle" source="resources/Vehicle.fmu">
        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="inline"><ssv:Parameters>
                <ssv:Parameter name="engine_item"><ssv:Integer value="2"/></ssv:Parameter>
                <ssv:Parameter name="mass"><ssv:Real value="40000.0"/></ssv:Parameter>
              </ssv:Parameters></ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="vehicle" startConnector="speed" endElement="driver" endConnector="speed"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0.0" stopTime="12.5">
    <ssd:Annotations><ssc:Annotation type="com.opensimulationplatform">
      <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="0.01"/></osp:Algorithm>
    </ssc:Annotation></ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"#;

    const SSV: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="initial_values">
  <ssv:Parameters>
    <ssv:Parameter name="controller_item"><ssv:Integer value="3"/></ssv:Parameter>
    <ssv:Parameter name="human_limits"><ssv:Boolean value="true"/></ssv:Parameter>
    <ssv:Parameter name="model_file"><ssv:String value="a &amp; b.json"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
"#;

    fn package() -> tempfile::TempDir {
        let dir = tempfile::tempdir().expect("a temporary folder");
        std::fs::create_dir_all(dir.path().join("resources")).expect("resources/");
        std::fs::write(dir.path().join("SystemStructure.ssd"), SSD).expect("the ssd");
        std::fs::write(dir.path().join("resources/driver.ssv"), SSV).expect("the ssv");
        dir
    }

    #[test]
    fn a_system_is_read_as_libcosim_reads_it() {
        let dir = package();
        let system = read(dir.path()).expect("a system");
        assert_eq!(system.name, "loop");
        assert_eq!(system.base_step_s, Some(0.01));
        assert_eq!(system.stop_time_s, Some(12.5));
        let names: Vec<&str> = system.components.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["driver", "vehicle"]);
        let driver = &system.components[0];
        assert_eq!(driver.source, "resources/Driver.fmu");
        assert_eq!(driver.step_hint_s, Some(0.025));
        // Only the first binding (the second names a file that does not exist).
        assert_eq!(
            driver.parameters,
            [
                ("controller_item".to_string(), ParameterValue::Integer(3)),
                ("human_limits".to_string(), ParameterValue::Boolean(true)),
                (
                    "model_file".to_string(),
                    ParameterValue::Text("a & b.json".into())
                ),
            ]
        );
        assert_eq!(
            system.components[1].parameters,
            [
                ("engine_item".to_string(), ParameterValue::Integer(2)),
                ("mass".to_string(), ParameterValue::Real(40000.0)),
            ]
        );
        assert_eq!(
            system.connections,
            [(
                "vehicle".to_string(),
                "speed".to_string(),
                "driver".to_string(),
                "speed".to_string()
            )]
        );
    }

    #[test]
    fn a_nested_system_is_refused() {
        let dir = package();
        let nested = SSD.replace(
            "<ssd:Component name=\"vehicle\"",
            "<ssd:System name=\"inner\"/><ssd:Component name=\"vehicle\"",
        );
        std::fs::write(dir.path().join("SystemStructure.ssd"), nested).expect("the ssd");
        let error = read(dir.path()).expect_err("refused");
        assert!(error.contains("nested systems"), "{error}");
    }

    #[test]
    fn a_package_without_a_system_structure_names_the_file() {
        let dir = tempfile::tempdir().expect("a temporary folder");
        let error = read(dir.path()).expect_err("refused");
        assert!(error.contains("SystemStructure.ssd"), "{error}");
    }
}
