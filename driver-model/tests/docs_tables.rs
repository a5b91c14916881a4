//! The tables of `docs/driver.md` are rendered from `ControllerKind::ALL` and the parameter tables: the
//! controllers, the common parameters and each controller's. This test fails when the committed file differs;
//! `UPDATE_DOCS=1 cargo test -p driver-model --test docs_tables` rewrites the tables, and adds a section at the
//! end for a controller that has none yet.

use std::path::Path;

use driver_model::parameters::ParameterTable;
use driver_model::{CommonSettings, ControllerKind, DriverSettings, Parameter, ParameterKind};

const END: &str = "<!-- end generated -->";

fn marker(block: &str) -> String {
    format!("<!-- generated: {block} -->")
}

/// The table of controllers.
fn controllers_table() -> String {
    let mut lines = vec![
        "| value | `controller` | tracks the desired speed | suite runs | description |"
            .to_string(),
        "|---|---|---|---|---|".to_string(),
    ];
    for kind in ControllerKind::ALL {
        let runs = if kind.tracks_speed() {
            std::iter::once(kind.name())
                .chain(kind.variants().iter().map(|v| v.name))
                .map(|name| format!("`{name}`"))
                .collect::<Vec<_>>()
                .join(", ")
        } else {
            "-".to_string()
        };
        lines.push(format!(
            "| {} | `{}` | {} | {runs} | {} |",
            kind.value(),
            kind.name(),
            if kind.tracks_speed() { "yes" } else { "no" },
            kind.description()
        ));
    }
    lines.join("\n")
}

/// A table of parameters: FMU name, type, unit, default, range and description.
fn parameters_table(parameters: &[Parameter<DriverSettings>]) -> String {
    let mut lines = vec![
        "| parameter | type | unit | default | range | description |".to_string(),
        "|---|---|---|---|---|---|".to_string(),
    ];
    for parameter in parameters {
        let kind = match parameter.kind {
            ParameterKind::Real { .. } => "Real",
            ParameterKind::Integer { .. } => "Integer",
            ParameterKind::Boolean { .. } => "Boolean",
        };
        let unit = match parameter.kind {
            ParameterKind::Real { unit, .. } if unit != "1" => unit,
            _ => "",
        };
        let range = parameter
            .range()
            .map(|(min, max)| format!("{min} … {max}"))
            .unwrap_or_default();
        lines.push(format!(
            "| `{}` | {kind} | {unit} | {} | {range} | {} |",
            parameter.name,
            parameter.value_text(&DriverSettings::DEFAULT),
            // The range has its own column.
            parameter
                .description
                .replace(", {range}", "")
                .replace('|', "/")
        ));
    }
    lines.join("\n")
}

/// Every generated block: its name and its text.
fn blocks() -> Vec<(String, String)> {
    let mut blocks = vec![
        ("controllers".to_string(), controllers_table()),
        (
            "parameters common".to_string(),
            parameters_table(&CommonSettings::parameters()),
        ),
    ];
    for kind in ControllerKind::ALL {
        blocks.push((
            format!("parameters {}", kind.name()),
            parameters_table(&kind.parameters()),
        ));
    }
    blocks
}

/// `text` with every block rewritten; a controller without a section gets one at the end.
fn render(text: &str) -> String {
    let mut text = text.to_string();
    for (block, table) in blocks() {
        let start = marker(&block);
        let Some(at) = text.find(&start) else {
            let name = block.trim_start_matches("parameters ");
            let description = ControllerKind::from_name(name).map_or("", |kind| kind.description());
            text = format!(
                "{}\n\n## `{name}`\n\n{description}.\n\n{start}\n{table}\n{END}\n",
                text.trim_end()
            );
            continue;
        };
        let body = at + start.len();
        let end = body
            + text[body..]
                .find(END)
                .unwrap_or_else(|| panic!("{start} has no {END}"));
        text.replace_range(body..end, &format!("\n{table}\n"));
    }
    text
}

#[test]
fn the_docs_tables_are_those_the_code_renders() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/driver.md");
    let committed = std::fs::read_to_string(&path).expect("docs/driver.md");
    let rendered = render(&committed);
    if rendered == committed {
        return;
    }
    if std::env::var_os("UPDATE_DOCS").is_some() {
        std::fs::write(&path, rendered).expect("write docs/driver.md");
        return;
    }
    panic!(
        "docs/driver.md is stale: its tables differ from the controllers and parameter tables. Rewrite them with\n\
         UPDATE_DOCS=1 cargo test -p driver-model --test docs_tables\nand commit the file."
    );
}
