//! What `ModelDescription::parse` accepts and what it refuses, and with which error: each check of the reader
//! on a small description (the Modelica Reference FMU BouncingBall's shape, or a minimal one).

use fmi_schema::{Causality, ModelDescription, ModelDescriptionError, Variability, VariableType};

/// A third-party style description (shaped like the Modelica Reference FMU BouncingBall: both interfaces,
/// log categories, units with display units, derivatives with dependencies).
const BOUNCING_BALL: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="BouncingBall" description="This model calculates the trajectory, over time, of a ball dropped from a height of 1 m." generationTool="Reference FMUs (v0.0.14)" guid="{1AE5E10D-9521-4DE3-80B9-D0EAAA7D5AF1}" numberOfEventIndicators="1">
  <ModelExchange modelIdentifier="BouncingBall" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true">
<SourceFiles><File name="all.c"/></SourceFiles>
  </ModelExchange>
  <CoSimulation modelIdentifier="BouncingBall" canHandleVariableCommunicationStepSize="true" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
  <UnitDefinitions>
<Unit name="m"><BaseUnit m="1"/></Unit>
<Unit name="m/s"><BaseUnit m="1" s="-1"/><DisplayUnit name="km/h" factor="3.6"/></Unit>
<Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
<SimpleType name="Position"><Real quantity="Position" unit="m"/></SimpleType>
<SimpleType name="Velocity"><Real quantity="Velocity" unit="m/s"/></SimpleType>
  </TypeDefinitions>
  <LogCategories>
<Category name="logEvents" description="Log events"/>
<Category name="logStatusError" description="Log error messages"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="3" stepSize="1e-2"/>
  <ModelVariables>
<ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous" description="Simulation time"><Real/></ScalarVariable>
<ScalarVariable name="h" valueReference="1" causality="output" variability="continuous" initial="exact" description="Position of the ball"><Real declaredType="Position" start="1"/></ScalarVariable>
<ScalarVariable name="der(h)" valueReference="2" causality="local" variability="continuous" initial="calculated"><Real derivative="2" declaredType="Velocity"/></ScalarVariable>
<ScalarVariable name="v" valueReference="3" causality="output" variability="continuous" initial="exact"><Real declaredType="Velocity" start="0" reinit="true"/></ScalarVariable>
<ScalarVariable name="e" valueReference="6" causality="parameter" variability="tunable" description="Coefficient of restitution"><Real start="0.7" min="0.5" max="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
<Outputs><Unknown index="2"/><Unknown index="4"/></Outputs>
<Derivatives><Unknown index="3" dependencies="4" dependenciesKind="dependent"/></Derivatives>
<InitialUnknowns><Unknown index="2"/><Unknown index="4"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"#;

fn with_variables(variables: &str) -> String {
    format!(
        r#"<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{{g}}">
  <CoSimulation modelIdentifier="M"/>
  <TypeDefinitions><SimpleType name="Mode"><Enumeration><Item name="a" value="1"/><Item name="b" value="3"/></Enumeration></SimpleType></TypeDefinitions>
  <ModelVariables>{variables}</ModelVariables>
</fmiModelDescription>"#
    )
}

#[test]
fn reference_fmu_style_description_parses() {
    let md = ModelDescription::parse(BOUNCING_BALL).unwrap();
    assert_eq!(md.model_name, "BouncingBall");
    assert_eq!(md.guid, "{1AE5E10D-9521-4DE3-80B9-D0EAAA7D5AF1}");
    assert!(md.has_model_exchange());
    assert_eq!(md.co_simulation.model_identifier, "BouncingBall");
    assert!(md.co_simulation.can_handle_variable_communication_step_size);
    assert!(!md.co_simulation.can_interpolate_inputs);
    assert_eq!(md.unit_definitions.units[1].display_units[0].factor, 3.6);
    assert_eq!(md.log_categories.categories.len(), 2);
    let experiment = md.default_experiment.as_ref().unwrap();
    assert_eq!(experiment.stop_time_s, Some(3.0));
    assert_eq!(experiment.step_size_s, Some(0.01));
    assert_eq!(md.variables().len(), 5);
    assert_eq!(md.model_structure().outputs.unknowns.len(), 2);
    assert_eq!(
        md.model_structure().derivatives.unknowns[0].dependencies,
        Some(vec![4])
    );
}

#[test]
fn variable_lookup_by_name_gives_its_attributes() {
    let md = ModelDescription::parse(BOUNCING_BALL).unwrap();
    let e = md.variable("e").unwrap();
    assert_eq!(e.value_reference, 6);
    assert_eq!(e.causality, Causality::Parameter);
    assert_eq!(e.variability, Variability::Tunable);
    assert_eq!(e.start_text().as_deref(), Some("0.7"));
    assert_eq!(md.range_of(e), (Some("0.5".into()), Some("1".into())));
    assert!(md.variable("nonexistent").is_none());
    let time = md.variable("time").unwrap();
    assert_eq!(time.causality, Causality::Independent);
}

#[test]
fn unit_comes_from_declared_type_when_the_variable_has_none() {
    let md = ModelDescription::parse(BOUNCING_BALL).unwrap();
    let v = md.variable("v").unwrap();
    assert_eq!(md.unit_of(v), Some("m/s"));
    assert_eq!(md.unit_of(md.variable("time").unwrap()), None);
}

#[test]
fn defaults_are_local_and_continuous() {
    let md = ModelDescription::parse(&with_variables(
        r#"<ScalarVariable name="x" valueReference="1"><Real/></ScalarVariable>"#,
    ))
    .unwrap();
    let x = md.variable("x").unwrap();
    assert_eq!(x.causality, Causality::Local);
    assert_eq!(x.variability, Variability::Continuous);
    assert_eq!(x.initial, None);
}

#[test]
fn enumeration_variable_lists_its_items() {
    let md = ModelDescription::parse(&with_variables(
        r#"<ScalarVariable name="mode" valueReference="1" causality="parameter" variability="fixed"><Enumeration declaredType="Mode" start="3"/></ScalarVariable>"#,
    ))
    .unwrap();
    let mode = md.variable("mode").unwrap();
    assert_eq!(mode.variable_type(), VariableType::Enumeration);
    let items = md.enumeration_items(mode).unwrap();
    assert_eq!(items[1].name, "b");
    assert_eq!(md.range_of(mode), (Some("1".into()), Some("3".into())));
}

#[test]
fn fmi_version_other_than_2_is_refused() {
    let xml = BOUNCING_BALL.replace(r#"fmiVersion="2.0""#, r#"fmiVersion="1.0""#);
    let err = ModelDescription::parse(&xml).unwrap_err();
    assert!(
        matches!(&err, ModelDescriptionError::UnsupportedFmiVersion { found } if found == "1.0"),
        "{err}"
    );
    assert!(err.to_string().contains("\"1.0\""));
}

#[test]
fn model_exchange_only_fmu_is_refused_for_lack_of_co_simulation() {
    let start = BOUNCING_BALL.find("<CoSimulation").unwrap();
    let end = start + BOUNCING_BALL[start..].find("/>").unwrap() + 2;
    let xml = format!("{}{}", &BOUNCING_BALL[..start], &BOUNCING_BALL[end..]);
    let err = ModelDescription::parse(&xml).unwrap_err();
    assert!(matches!(
        err,
        ModelDescriptionError::NoCoSimulation {
            model_exchange_only: true
        }
    ));
    assert!(err.to_string().contains("no <CoSimulation> element"));
}

#[test]
fn duplicate_variable_names_are_refused() {
    let err = ModelDescription::parse(&with_variables(
        r#"<ScalarVariable name="x" valueReference="1"><Real/></ScalarVariable>
           <ScalarVariable name="x" valueReference="2"><Real/></ScalarVariable>"#,
    ))
    .unwrap_err();
    assert!(
        matches!(&err, ModelDescriptionError::DuplicateVariableName { name, first: 1, second: 2 } if name == "x"),
        "{err}"
    );
}

#[test]
fn variable_without_type_element_is_refused() {
    let err = ModelDescription::parse(&with_variables(
        r#"<ScalarVariable name="x" valueReference="1"></ScalarVariable>"#,
    ))
    .unwrap_err();
    assert!(
        matches!(&err, ModelDescriptionError::NoTypeElement { variable } if variable == "x"),
        "{err}"
    );
}

#[test]
fn variable_with_two_type_elements_is_refused() {
    let err = ModelDescription::parse(&with_variables(
        r#"<ScalarVariable name="x" valueReference="1"><Real/><Integer/></ScalarVariable>"#,
    ))
    .unwrap_err();
    assert!(matches!(
        err,
        ModelDescriptionError::SeveralTypeElements { .. }
    ));
}

#[test]
fn unknown_declared_type_is_refused() {
    let err = ModelDescription::parse(&with_variables(
        r#"<ScalarVariable name="x" valueReference="1"><Real declaredType="Speed"/></ScalarVariable>"#,
    ))
    .unwrap_err();
    assert!(
        matches!(&err, ModelDescriptionError::UnknownDeclaredType { variable, declared_type } if variable == "x" && declared_type == "Speed"),
        "{err}"
    );
}

#[test]
fn declared_type_of_another_base_type_is_refused() {
    let err = ModelDescription::parse(&with_variables(
        r#"<ScalarVariable name="x" valueReference="1"><Integer declaredType="Mode"/></ScalarVariable>"#,
    ))
    .unwrap_err();
    assert!(matches!(
        err,
        ModelDescriptionError::DeclaredTypeMismatch {
            expected: VariableType::Enumeration,
            found: VariableType::Integer,
            ..
        }
    ));
}

#[test]
fn missing_guid_is_named() {
    let xml = BOUNCING_BALL.replace(r#"guid="{1AE5E10D-9521-4DE3-80B9-D0EAAA7D5AF1}""#, "");
    let err = ModelDescription::parse(&xml).unwrap_err();
    assert!(err.to_string().contains("`guid`"), "{err}");
}

#[test]
fn model_identifier_that_is_a_path_is_refused() {
    let xml = BOUNCING_BALL.replace(
        r#"<CoSimulation modelIdentifier="BouncingBall""#,
        r#"<CoSimulation modelIdentifier="../../evil""#,
    );
    let err = ModelDescription::parse(&xml).unwrap_err();
    assert!(matches!(
        err,
        ModelDescriptionError::InvalidModelIdentifier(_)
    ));
}

#[test]
fn structure_index_past_the_variables_is_refused() {
    let xml = BOUNCING_BALL.replace(
        r#"<Unknown index="4"/></Outputs>"#,
        r#"<Unknown index="9"/></Outputs>"#,
    );
    let err = ModelDescription::parse(&xml).unwrap_err();
    assert!(
        matches!(
            err,
            ModelDescriptionError::StructureIndexOutOfRange {
                section: "Outputs",
                index: 9,
                count: 5
            }
        ),
        "{err}"
    );
}

#[test]
fn structure_output_that_is_not_an_output_is_refused() {
    let xml = BOUNCING_BALL.replace(
        r#"<Unknown index="4"/></Outputs>"#,
        r#"<Unknown index="5"/></Outputs>"#,
    );
    let err = ModelDescription::parse(&xml).unwrap_err();
    assert!(
        matches!(err, ModelDescriptionError::StructureNotOutput { .. }),
        "{err}"
    );
}

#[test]
fn wrong_root_element_is_named() {
    let err = ModelDescription::parse("<fmiModelDescriptio fmiVersion=\"2.0\"/>").unwrap_err();
    assert!(err.to_string().contains("<fmiModelDescriptio>"), "{err}");
}

#[test]
fn malformed_xml_is_an_xml_error() {
    let err =
        ModelDescription::parse("<fmiModelDescription fmiVersion=\"2.0\"><CoSim").unwrap_err();
    assert!(matches!(err, ModelDescriptionError::Xml(_)), "{err}");
}

#[test]
fn bad_causality_value_is_an_xml_error_naming_it() {
    let err = ModelDescription::parse(&with_variables(
        r#"<ScalarVariable name="x" valueReference="1" causality="outptu"><Real/></ScalarVariable>"#,
    ))
    .unwrap_err();
    assert!(err.to_string().contains("outptu"), "{err}");
}

#[test]
fn declared_units_and_display_units_pass_the_unit_check() {
    let md = ModelDescription::parse(BOUNCING_BALL).unwrap();
    assert!(md.check_units().is_ok());
    let shown = BOUNCING_BALL.replace(
        r#"<Real declaredType="Velocity" start="0""#,
        r#"<Real declaredType="Velocity" displayUnit="km/h" start="0""#,
    );
    let md = ModelDescription::parse(&shown).unwrap();
    assert_eq!(md.display_unit_of(md.variable("v").unwrap()), Some("km/h"));
    assert!(md.check_units().is_ok());
}

#[test]
fn a_unit_not_in_unit_definitions_fails_the_unit_check_only() {
    let xml = BOUNCING_BALL.replace(r#"<Real start="0.7""#, r#"<Real unit="1" start="0.7""#);
    let md = ModelDescription::parse(&xml).unwrap();
    let err = md.check_units().unwrap_err();
    assert_eq!(
        err.to_string(),
        r#"variable "e" has unit "1", which is not in <UnitDefinitions>"#
    );
}

#[test]
fn a_display_unit_its_unit_does_not_declare_fails_the_unit_check() {
    let xml = BOUNCING_BALL.replace(
        r#"<Real declaredType="Position" start="1"/>"#,
        r#"<Real declaredType="Position" displayUnit="km/h" start="1"/>"#,
    );
    let md = ModelDescription::parse(&xml).unwrap();
    let err = md.check_units().unwrap_err();
    assert!(
        matches!(&err, ModelDescriptionError::UndeclaredDisplayUnit { variable, unit, .. } if variable == "h" && unit == "m"),
        "{err}"
    );
}

#[test]
fn missing_value_reference_names_the_variable() {
    let err = ModelDescription::parse(&with_variables(
        r#"<ScalarVariable name="x"><Real/></ScalarVariable>"#,
    ))
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        r#"<ScalarVariable name="x"> has no `valueReference` attribute"#
    );
}

#[test]
fn enumeration_variable_without_declared_type_is_named() {
    let err = ModelDescription::parse(&with_variables(
        r#"<ScalarVariable name="mode" valueReference="1"><Enumeration start="1"/></ScalarVariable>"#,
    ))
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        r#"<Enumeration of variable "mode"> has no `declaredType` attribute"#
    );
}

#[test]
fn type_definition_with_two_types_is_refused() {
    let xml = with_variables("").replace("<Enumeration><Item", r#"<Real/><Enumeration><Item"#);
    let err = ModelDescription::parse(&xml).unwrap_err();
    assert!(
        matches!(&err, ModelDescriptionError::BadTypeDefinition { name } if name == "Mode"),
        "{err}"
    );
}

#[test]
fn dependencies_that_are_not_indices_are_named_with_their_section() {
    let xml = BOUNCING_BALL.replace(r#"dependencies="4""#, r#"dependencies="4 x""#);
    let err = ModelDescription::parse(&xml).unwrap_err();
    assert!(
        matches!(&err, ModelDescriptionError::BadDependencies { section: "Derivatives", index: 3, value } if value == "4 x"),
        "{err}"
    );
}

#[test]
fn dependency_past_the_variables_is_refused() {
    let xml = BOUNCING_BALL.replace(r#"dependencies="4""#, r#"dependencies="4 6""#);
    let err = ModelDescription::parse(&xml).unwrap_err();
    assert!(
        matches!(
            err,
            ModelDescriptionError::StructureIndexOutOfRange {
                section: "Derivatives",
                index: 6,
                count: 5
            }
        ),
        "{err}"
    );
}

#[test]
fn annotations_and_vendor_elements_are_ignored() {
    let md = ModelDescription::parse(&with_variables(
        r#"<ScalarVariable name="x" valueReference="1"><Real unit="m" vendorAttribute="1"/><Annotations><Tool name="t"><x/></Tool></Annotations></ScalarVariable>"#,
    ).replace("<ModelVariables>", "<VendorAnnotations><Tool name=\"t\"/></VendorAnnotations><ModelVariables>"))
    .unwrap();
    let x = md.variable("x").unwrap();
    assert_eq!(md.unit_of(x), Some("m"));
    assert!(x.annotations.is_some());
}

#[test]
fn a_version_3_file_is_refused_for_its_version_before_its_missing_guid() {
    let err = ModelDescription::parse(
        r#"<fmiModelDescription fmiVersion="3.0" modelName="M" instantiationToken="{t}"><CoSimulation modelIdentifier="M"/></fmiModelDescription>"#,
    )
    .unwrap_err();
    assert!(
        matches!(&err, ModelDescriptionError::UnsupportedFmiVersion { found } if found == "3.0"),
        "{err}"
    );
}

#[test]
fn type_definitions_of_every_base_type_are_read_and_written_back() {
    let xml = with_variables(
        r#"<ScalarVariable name="flag" valueReference="1"><Boolean declaredType="Flag" start="true"/></ScalarVariable>
           <ScalarVariable name="label" valueReference="2"><String declaredType="Label" start="x"/></ScalarVariable>
           <ScalarVariable name="count" valueReference="3"><Integer declaredType="Count"/></ScalarVariable>"#,
    )
    .replace(
        "</TypeDefinitions>",
        r#"<SimpleType name="Flag"><Boolean/></SimpleType><SimpleType name="Label"><String/></SimpleType><SimpleType name="Count"><Integer min="0" max="9"/></SimpleType><SimpleType name="Speed"><Real unit="m/s" displayUnit="km/h"/></SimpleType></TypeDefinitions>"#,
    );
    let md = ModelDescription::parse(&xml).unwrap();
    let kinds: Vec<VariableType> = md
        .type_definitions()
        .iter()
        .map(|t| t.kind.variable_type())
        .collect();
    assert_eq!(
        kinds,
        [
            VariableType::Enumeration,
            VariableType::Boolean,
            VariableType::String,
            VariableType::Integer,
            VariableType::Real
        ]
    );
    let count = md.variable("count").unwrap();
    assert_eq!(md.range_of(count), (Some("0".into()), Some("9".into())));
    let again = ModelDescription::parse(&md.to_xml(None).unwrap()).unwrap();
    assert_eq!(again, md);
}
