//! Writing `modelDescription.xml` from the same types that read it.

use serde::Serialize;

use crate::description::ModelDescription;
use crate::error::ModelDescriptionError;

impl ModelDescription {
    /// The XML text: the declaration, `comment` (if any) as an XML comment, then the elements indented by two
    /// spaces, each `<ScalarVariable>` after a comment with its 1-based index (the number `<ModelStructure>`
    /// refers to it by). Reals are written as the shortest text that reads back to the same `f64`.
    pub fn to_xml(&self, comment: Option<&str>) -> Result<String, ModelDescriptionError> {
        let mut body = String::with_capacity(16 * 1024);
        let mut serializer = quick_xml::se::Serializer::new(&mut body);
        serializer.indent(' ', 2);
        self.serialize(serializer)
            .map_err(|e| ModelDescriptionError::Write(e.to_string()))?;

        let mut xml = String::with_capacity(body.len() + 4096);
        xml.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        if let Some(comment) = comment {
            // XML forbids "--" inside a comment (and a trailing "-").
            if comment.contains("--") || comment.ends_with('-') {
                return Err(ModelDescriptionError::Write(format!(
                    "the comment {comment:?} holds \"--\" or ends with \"-\""
                )));
            }
            xml.push_str(&format!("<!-- {comment} -->\n"));
        }
        // The serializer writes one element per line, each `<ScalarVariable` at the indentation of a child of
        // `<ModelVariables>`; attribute values cannot hold a raw `<` or line break, so this finds exactly them.
        let mut index = 0;
        for line in body.lines() {
            if line.starts_with("    <ScalarVariable ") {
                index += 1;
                xml.push_str(&format!("    <!-- {index} -->\n"));
            }
            xml.push_str(line);
            xml.push('\n');
        }
        Ok(xml)
    }
}

#[cfg(test)]
mod tests {
    use crate::description::*;
    use crate::variable::*;

    /// A small description with one variable per type and the given Real start value and description text.
    fn sample(start: f64, text: &str) -> ModelDescription {
        let variable = |name: &str, vr: u32, kind: VariableKind| ScalarVariable {
            name: name.into(),
            value_reference: vr,
            description: Some(text.into()),
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: None,
            kind,
            annotations: None,
        };
        ModelDescription {
            fmi_version: "2.0".into(),
            model_name: "M".into(),
            guid: "{g}".into(),
            description: Some(text.into()),
            author: None,
            version: None,
            copyright: None,
            license: None,
            generation_tool: None,
            generation_date_and_time: None,
            variable_naming_convention: None,
            number_of_event_indicators: None,
            model_exchange: None,
            co_simulation: CoSimulation {
                model_identifier: "M".into(),
                ..CoSimulation::default()
            },
            unit_definitions: UnitDefinitions::default(),
            type_definitions: TypeDefinitions::default(),
            log_categories: LogCategories::default(),
            default_experiment: None,
            model_variables: ModelVariables {
                variables: vec![
                    variable(
                        "r",
                        1,
                        VariableKind::Real(RealVariable {
                            start: Some(start),
                            ..RealVariable::default()
                        }),
                    ),
                    variable(
                        "s",
                        2,
                        VariableKind::String(StringVariable {
                            declared_type: None,
                            start: Some(text.into()),
                        }),
                    ),
                ],
            },
            model_structure: ModelStructure::default(),
        }
    }

    #[test]
    fn reals_read_back_exactly() {
        for value in [
            0.001,
            40000.0,
            0.1 + 0.2,
            1e-12,
            -1e300,
            std::f64::consts::PI / 30.0,
        ] {
            let description = sample(value, "x");
            let xml = description.to_xml(None).unwrap();
            let again = ModelDescription::parse(&xml).unwrap();
            assert_eq!(again, description, "{xml}");
        }
    }

    #[test]
    fn markup_quotes_and_line_breaks_in_text_read_back_unchanged() {
        let text = "a<b & \"c\" 'd' >\nnext line\ttab";
        let description = sample(0.0, text);
        let xml = description.to_xml(None).unwrap();
        assert!(!xml.contains("a<b"), "{xml}");
        let again = ModelDescription::parse(&xml).unwrap();
        assert_eq!(
            again.variable("s").unwrap().description.as_deref(),
            Some(text)
        );
        assert_eq!(again, description);
    }

    #[test]
    fn each_variable_follows_a_comment_with_its_index() {
        let xml = sample(0.0, "x").to_xml(Some("made by a test")).unwrap();
        let lines: Vec<&str> = xml.lines().collect();
        assert_eq!(lines[0], r#"<?xml version="1.0" encoding="UTF-8"?>"#);
        assert_eq!(lines[1], "<!-- made by a test -->");
        let first = lines
            .iter()
            .position(|l| l.contains(r#"name="r""#))
            .unwrap();
        let second = lines
            .iter()
            .position(|l| l.contains(r#"name="s""#))
            .unwrap();
        assert_eq!(lines[first - 1], "    <!-- 1 -->");
        assert_eq!(lines[second - 1], "    <!-- 2 -->");
    }

    #[test]
    fn a_comment_that_would_end_early_is_refused() {
        let err = sample(0.0, "x").to_xml(Some("a -- b")).unwrap_err();
        assert!(err.to_string().contains("\"--\""), "{err}");
    }
}
