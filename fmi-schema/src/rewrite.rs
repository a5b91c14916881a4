//! A copy of a model description with another GUID and other start values, every other byte as it was: what
//! a calibrated copy of an FMU ships (its `resources/` give the binary new defaults, and the description must
//! say the same). The text is rewritten event by event rather than parsed into the types and written back, so
//! that comments, attribute order and anything the types do not model stay as they are.

use std::collections::BTreeMap;

use quick_xml::events::{BytesStart, Event};

use crate::ModelDescriptionError;

/// The elements that carry a scalar variable's type and its `start`.
const TYPE_ELEMENTS: [&str; 5] = ["Real", "Integer", "Boolean", "String", "Enumeration"];

/// A GUID-shaped 128-bit FNV-1a hash of `bytes`: stable across Rust versions and platforms.
pub fn guid_of_bytes(bytes: &[u8]) -> String {
    const OFFSET: u128 = 0x6c62272e07bb014262b821756295c58d;
    const PRIME: u128 = 0x0000000001000000000000000000013B;
    let mut hash = OFFSET;
    for &byte in bytes {
        hash ^= u128::from(byte);
        hash = hash.wrapping_mul(PRIME);
    }
    let hex = format!("{hash:032x}");
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

/// The GUID of a copy of the FMU whose GUID is `base_guid`, with `resource` (the contents of the file that
/// changes its defaults) added: the binary derives the same from the file it finds, so a description belongs
/// to exactly one such file.
pub fn derived_guid(base_guid: &str, resource: &[u8]) -> String {
    let mut text = Vec::with_capacity(base_guid.len() + 1 + resource.len());
    text.extend_from_slice(base_guid.as_bytes());
    text.push(b'\n');
    text.extend_from_slice(resource);
    guid_of_bytes(&text)
}

/// `xml` with the root's `guid` set to `guid` and the `start` of each variable named in `starts` set to its
/// text (as the XML writes it: `true`, `12.5`, an enumeration's item value). A name that is not a variable
/// of the description, or a variable without a type element, is refused and nothing is returned.
pub fn rewrite_guid_and_starts(
    xml: &str,
    guid: &str,
    starts: &BTreeMap<String, String>,
) -> Result<String, ModelDescriptionError> {
    let xml_error = |e: &dyn std::fmt::Display| ModelDescriptionError::Xml(e.to_string());
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut writer = quick_xml::Writer::new(Vec::with_capacity(xml.len() + 256));
    let mut current: Option<String> = None;
    let mut rewritten: Vec<String> = Vec::new();
    let mut guid_written = false;
    loop {
        let event = reader.read_event().map_err(|e| xml_error(&e))?;
        let (element, empty) = match event {
            Event::Eof => break,
            Event::Start(element) => (element, false),
            Event::Empty(element) => (element, true),
            Event::End(end) => {
                if end.name().as_ref() == "ScalarVariable" {
                    current = None;
                }
                writer
                    .write_event(Event::End(end))
                    .map_err(|e| xml_error(&e))?;
                continue;
            }
            other => {
                writer.write_event(other).map_err(|e| xml_error(&e))?;
                continue;
            }
        };
        let tag = element.name().as_ref().to_string();
        let element = if tag == "fmiModelDescription" {
            guid_written = true;
            with_attribute(&element, "guid", guid)?
        } else if tag == "ScalarVariable" {
            current = attribute_text(&element, "name")?;
            element.into_owned()
        } else if TYPE_ELEMENTS.contains(&tag.as_str()) {
            match current
                .as_ref()
                .and_then(|name| starts.get(name).map(|v| (name, v)))
            {
                Some((name, value)) => {
                    rewritten.push(name.clone());
                    with_attribute(&element, "start", value)?
                }
                None => element.into_owned(),
            }
        } else {
            element.into_owned()
        };
        let out = if empty {
            Event::Empty(element)
        } else {
            Event::Start(element)
        };
        writer.write_event(out).map_err(|e| xml_error(&e))?;
    }
    if !guid_written {
        return Err(ModelDescriptionError::Xml(
            "no <fmiModelDescription> element to give the GUID".into(),
        ));
    }
    let missing: Vec<&str> = starts
        .keys()
        .filter(|name| !rewritten.contains(name))
        .map(String::as_str)
        .collect();
    if !missing.is_empty() {
        return Err(ModelDescriptionError::Xml(format!(
            "no variable with a type element to take a start value for: {}",
            missing.join(", ")
        )));
    }
    String::from_utf8(writer.into_inner()).map_err(|e| xml_error(&e))
}

/// `element` with attribute `name` set to `value` (replaced where it was, else added last).
fn with_attribute(
    element: &BytesStart<'_>,
    name: &str,
    value: &str,
) -> Result<BytesStart<'static>, ModelDescriptionError> {
    let xml_error = |e: &dyn std::fmt::Display| ModelDescriptionError::Xml(e.to_string());
    let tag = element.name().as_ref().to_string();
    let mut changed = BytesStart::new(tag);
    let mut found = false;
    for attribute in element.attributes() {
        let attribute = attribute.map_err(|e| xml_error(&e))?;
        if attribute.key.as_ref() == name {
            found = true;
            changed.push_attribute((name, value));
        } else {
            changed.push_attribute(attribute);
        }
    }
    if !found {
        changed.push_attribute((name, value));
    }
    Ok(changed.into_owned())
}

/// The unescaped text of attribute `name`.
fn attribute_text(
    element: &BytesStart<'_>,
    name: &str,
) -> Result<Option<String>, ModelDescriptionError> {
    let xml_error = |e: &dyn std::fmt::Display| ModelDescriptionError::Xml(e.to_string());
    match element.try_get_attribute(name).map_err(|e| xml_error(&e))? {
        None => Ok(None),
        Some(attribute) => attribute
            .normalized_value(quick_xml::XmlVersion::Implicit1_0)
            .map(|v| Some(v.into_owned()))
            .map_err(|e| xml_error(&e)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<!-- a comment that stays -->
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{old}">
  <ModelVariables>
    <ScalarVariable name="gain" valueReference="1" causality="parameter" variability="fixed">
      <Real start="1.5" min="0" max="10"/>
    </ScalarVariable>
    <ScalarVariable name="on" valueReference="2" causality="parameter" variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="untouched" valueReference="3" causality="parameter" variability="fixed">
      <Real start="7"/>
    </ScalarVariable>
  </ModelVariables>
</fmiModelDescription>
"#;

    fn starts(pairs: &[(&str, &str)]) -> BTreeMap<String, String> {
        pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect()
    }

    #[test]
    fn only_the_guid_and_the_named_start_values_change() {
        let out =
            rewrite_guid_and_starts(XML, "{new}", &starts(&[("gain", "2.25"), ("on", "true")]))
                .expect("rewritten");
        let expected = XML
            .replace("guid=\"{old}\"", "guid=\"{new}\"")
            .replace("<Real start=\"1.5\"", "<Real start=\"2.25\"")
            .replace("<Boolean start=\"false\"", "<Boolean start=\"true\"");
        assert_eq!(out, expected);
    }

    #[test]
    fn an_unknown_variable_is_refused_by_name() {
        let error =
            rewrite_guid_and_starts(XML, "{new}", &starts(&[("gian", "2")])).expect_err("refused");
        assert!(error.to_string().contains("gian"), "{error}");
    }

    #[test]
    fn a_derived_guid_depends_on_the_base_and_on_every_byte_of_the_resource() {
        let a = derived_guid("{base}", b"{\"x\": 1}");
        assert_ne!(a, derived_guid("{base}", b"{\"x\": 2}"));
        assert_ne!(a, derived_guid("{other}", b"{\"x\": 1}"));
        assert_eq!(a, derived_guid("{base}", b"{\"x\": 1}"));
        assert_eq!(a.len(), 38);
    }
}
