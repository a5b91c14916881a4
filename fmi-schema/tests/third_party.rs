//! Model descriptions nobody on this project wrote, read through fmi-schema: the Modelica Reference FMUs
//! (in `../shared`, next to the checkout; a fresh clone has none, and the tests that need them say so and
//! pass) and the C fixture of the fmu-tools tests. Each is also written back and read again.

use std::io::Read as _;
use std::path::{Path, PathBuf};

use fmi_schema::{Causality, ModelDescription, SimpleTypeKind, VariableType};

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The folder of the Reference FMUs (FMI 2.0 builds), if this machine has it.
fn reference_fmus() -> Option<PathBuf> {
    let folder = repo_root().join("../shared/fixtures/reference-fmus-2.0");
    if folder.is_dir() {
        Some(folder)
    } else {
        eprintln!(
            "skipped: {} does not exist (a fresh clone has no ../shared; the Reference FMUs live there)",
            folder.display()
        );
        None
    }
}

/// `modelDescription.xml` of a `.fmu` archive.
fn description_text(fmu: &Path) -> String {
    let file = std::fs::File::open(fmu).expect("a Reference FMU");
    let mut archive = zip::ZipArchive::new(file).expect("a zip archive");
    let mut entry = archive
        .by_name("modelDescription.xml")
        .expect("a modelDescription.xml");
    let mut xml = String::new();
    entry.read_to_string(&mut xml).expect("UTF-8 text");
    xml
}

fn reference(name: &str) -> Option<ModelDescription> {
    let folder = reference_fmus()?;
    let xml = description_text(&folder.join(format!("{name}.fmu")));
    Some(ModelDescription::parse(&xml).unwrap_or_else(|e| panic!("{name}: {e}")))
}

/// Written with `to_xml` and read again, a description is the same value.
fn assert_round_trip(name: &str, description: &ModelDescription) {
    let xml = description.to_xml(None).expect("written");
    let again = ModelDescription::parse(&xml).unwrap_or_else(|e| panic!("{name}: {e}\n{xml}"));
    assert_eq!(&again, description, "{name}:\n{xml}");
}

#[test]
fn every_reference_fmu_description_reads_and_round_trips() {
    let Some(folder) = reference_fmus() else {
        return;
    };
    let mut names: Vec<String> = std::fs::read_dir(&folder)
        .unwrap()
        .filter_map(|entry| {
            let path = entry.unwrap().path();
            (path.extension()? == "fmu").then(|| path.file_stem().unwrap().to_string_lossy().into())
        })
        .collect();
    names.sort();
    assert!(names.len() >= 6, "{names:?}");
    for name in &names {
        let xml = description_text(&folder.join(format!("{name}.fmu")));
        let description =
            ModelDescription::parse(&xml).unwrap_or_else(|e| panic!("{name}.fmu: {e}"));
        assert_eq!(&description.co_simulation.model_identifier, name);
        assert!(description.has_model_exchange(), "{name}");
        assert!(!description.variables().is_empty(), "{name}");
        description
            .check_units()
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_round_trip(name, &description);
    }
}

#[test]
fn bouncing_ball_units_types_and_structure_are_read() {
    let Some(ball) = reference("BouncingBall") else {
        return;
    };
    assert_eq!(ball.guid, "{1AE5E10D-9521-4DE3-80B9-D0EAAA7D5AF1}");
    let speed = ball.unit("m/s").unwrap();
    let base = speed.base_unit.as_ref().unwrap();
    assert_eq!((base.m, base.s, base.factor), (1, -1, 1.0));
    let v = ball.variable("v").unwrap();
    assert_eq!(ball.unit_of(v), Some("m/s"));
    assert_eq!(v.causality, Causality::Output);
    let e = ball.variable("e").unwrap();
    assert_eq!(ball.range_of(e), (Some("0.5".into()), Some("1".into())));
    let structure = ball.model_structure();
    // `dependencies=""` is "depends on nothing", not "on everything".
    assert_eq!(structure.outputs.unknowns[0].dependencies, Some(vec![]));
    assert_eq!(
        structure.derivatives.unknowns[0].dependencies,
        Some(vec![4])
    );
    assert_eq!(
        structure.derivatives.unknowns[0].dependencies_kind,
        Some(vec!["constant".to_string()])
    );
    assert_eq!(ball.default_experiment.unwrap().step_size_s, Some(0.01));
}

#[test]
fn feedthrough_has_every_variable_type() {
    let Some(feedthrough) = reference("Feedthrough") else {
        return;
    };
    let types: Vec<VariableType> = feedthrough
        .variables()
        .iter()
        .map(|v| v.variable_type())
        .collect();
    for expected in [
        VariableType::Real,
        VariableType::Integer,
        VariableType::Boolean,
        VariableType::String,
        VariableType::Enumeration,
    ] {
        assert!(types.contains(&expected), "{expected} missing: {types:?}");
    }
    let (definition, enumeration) = feedthrough.enumerations().next().unwrap();
    assert!(matches!(definition.kind, SimpleTypeKind::Enumeration(_)));
    assert!(!enumeration.items.is_empty());
}

#[test]
fn c_fixture_description_reads_and_round_trips() {
    let path = repo_root().join("fmu-tools/tests/fixtures/test_dahlquist/modelDescription.xml");
    let description = ModelDescription::from_file(&path).unwrap();
    assert_eq!(description.model_name, "TestDahlquist");
    assert_eq!(description.enumerations().count(), 1);
    assert_round_trip("TestDahlquist", &description);
}
