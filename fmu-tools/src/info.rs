//! `fmu-tools info X.fmu`: the model, its capabilities and its variables, as `fmpy info` prints them.

use std::fmt::Write as _;

use fmi_host::fmu::FmuSummary;

/// The text `info` prints for an FMU.
pub fn render_info(summary: &FmuSummary) -> String {
    let description = &summary.model_description;
    let mut text = String::new();
    let field = |text: &mut String, key: &str, value: &str| {
        let _ = writeln!(text, "  {key:<40} {value}");
    };

    text.push_str("Model Info\n\n");
    field(&mut text, "FMI Version", &description.fmi_version);
    let interfaces = if description.has_model_exchange() {
        "Co-Simulation, Model Exchange"
    } else {
        "Co-Simulation"
    };
    field(&mut text, "FMI Type", interfaces);
    field(&mut text, "Model Name", &description.model_name);
    field(
        &mut text,
        "Model Identifier",
        &description.co_simulation.model_identifier,
    );
    field(&mut text, "GUID", &description.guid);
    field(
        &mut text,
        "Description",
        description.description.as_deref().unwrap_or("-"),
    );
    let platforms = if summary.platforms.is_empty() {
        "-".to_string()
    } else {
        summary.platforms.join(", ")
    };
    field(&mut text, "Platforms", &platforms);
    field(
        &mut text,
        "Variables",
        &description.variables().len().to_string(),
    );
    for (key, value) in [
        ("Version", &description.version),
        ("Author", &description.author),
        ("Generation Tool", &description.generation_tool),
        ("Generation Date", &description.generation_date_and_time),
    ] {
        if let Some(value) = value {
            field(&mut text, key, value);
        }
    }

    text.push_str("\nCo-Simulation Capabilities\n\n");
    for (flag, value) in description.co_simulation.capability_flags() {
        field(&mut text, flag, if value { "true" } else { "false" });
    }
    field(
        &mut text,
        "maxOutputDerivativeOrder",
        &description
            .co_simulation
            .max_output_derivative_order
            .to_string(),
    );

    text.push_str("\nDefault Experiment\n\n");
    match &description.default_experiment {
        None => text.push_str("  -\n"),
        Some(experiment) => {
            let number = |v: Option<f64>| v.map_or("-".to_string(), |v| v.to_string());
            field(
                &mut text,
                "Start Time [s]",
                &number(experiment.start_time_s),
            );
            field(&mut text, "Stop Time [s]", &number(experiment.stop_time_s));
            field(&mut text, "Step Size [s]", &number(experiment.step_size_s));
            field(&mut text, "Tolerance", &number(experiment.tolerance));
        }
    }

    text.push_str("\nVariables\n\n");
    let header = [
        "Name",
        "Causality",
        "Variability",
        "Type",
        "Start",
        "Unit",
        "Min",
        "Max",
        "Description",
    ];
    let rows: Vec<[String; 9]> = description
        .variables()
        .iter()
        .map(|v| {
            let (min, max) = description.range_of(v);
            let dash = |s: Option<String>| s.unwrap_or_else(|| "-".into());
            [
                v.name.clone(),
                v.causality.to_string(),
                v.variability.to_string(),
                v.variable_type().to_string(),
                dash(v.start_text()),
                dash(description.unit_of(v).map(str::to_string)),
                dash(min),
                dash(max),
                v.description.clone().unwrap_or_default(),
            ]
        })
        .collect();
    table(&mut text, &header, &rows);

    if description.enumerations().next().is_some() {
        text.push_str("\nEnumerations\n\n");
        for (definition, enumeration) in description.enumerations() {
            let items: Vec<String> = enumeration
                .items
                .iter()
                .map(|i| format!("{} = {}", i.value, i.name))
                .collect();
            let _ = writeln!(text, "  {}: {}", definition.name, items.join(", "));
        }
    }
    text
}

/// Left-aligned columns two spaces apart; the last column is not padded.
fn table<const N: usize>(text: &mut String, header: &[&str; N], rows: &[[String; N]]) {
    let mut widths = header.map(|h| h.chars().count());
    for row in rows {
        for (width, cell) in widths.iter_mut().zip(row) {
            *width = (*width).max(cell.chars().count());
        }
    }
    let mut line = |cells: &mut dyn Iterator<Item = &str>| {
        let mut out = String::from(" ");
        for (i, cell) in cells.enumerate() {
            out.push(' ');
            if i + 1 == N {
                out.push_str(cell);
            } else {
                let _ = write!(out, "{cell:<width$} ", width = widths[i]);
            }
        }
        text.push_str(out.trim_end());
        text.push('\n');
    };
    line(&mut header.iter().copied());
    for row in rows {
        line(&mut row.iter().map(String::as_str));
    }
}
