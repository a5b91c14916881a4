//! `identification.md` and its plots: what was connected, the experiments, the driveline, the road load, the
//! full-load map, the brake, and the fit table on the validation experiments with a plot of each.

use std::fmt::Write as _;
use std::path::Path;

use plotters::prelude::*;

use crate::experiments::Role;
use crate::output::OutputFile;
use crate::{Calibration, CalibrationError};

const KMH_PER_MPS: f64 = 3.6;

/// Registers the plot font once per process; `false` when there is none (plots are drawn without text).
fn plot_font() -> bool {
    plot_font::register().is_ok()
}

type PlotResult = Result<(), Box<dyn std::error::Error>>;

/// A file name from an experiment name.
fn slug(index: usize, name: &str) -> String {
    let mut out = format!("{index:02}-");
    let mut last_dash = true;
    for c in name.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
            last_dash = false;
        } else if !last_dash {
            out.push('-');
            last_dash = true;
        }
    }
    out.trim_end_matches('-').to_string()
}

/// Measured and model speed over time, and both pedals.
fn plot_experiment(
    path: &Path,
    title: &str,
    sample_time_s: f64,
    measured: &[f64],
    simulated: &[f64],
    gas: &[f64],
    brake: &[f64],
) -> PlotResult {
    let text = plot_font();
    let n = measured.len().max(2);
    let t1 = n as f64 * sample_time_s;
    let top = measured
        .iter()
        .chain(simulated)
        .copied()
        .fold(1.0, f64::max)
        * KMH_PER_MPS
        * 1.1;
    let root = BitMapBackend::new(path, (1200, 700)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = if text {
        root.titled(title, ("sans-serif", 20))?
    } else {
        root
    };
    let height = root.dim_in_pixel().1 as i32;
    let (upper, lower) = root.split_vertically(height * 62 / 100);
    let label = |size: u32| if text { size } else { 0 };
    {
        let mut chart = ChartBuilder::on(&upper)
            .margin(10)
            .x_label_area_size(label(30))
            .y_label_area_size(label(60))
            .build_cartesian_2d(0.0..t1, 0.0..top)?;
        let mut mesh = chart.configure_mesh();
        if text {
            mesh.y_desc("speed [km/h]");
        } else {
            mesh.disable_x_mesh()
                .disable_y_mesh()
                .x_labels(0)
                .y_labels(0);
        }
        mesh.draw()?;
        for (values, colour, name) in [
            (measured, BLUE, "vehicle FMU"),
            (simulated, RED, "identified model"),
        ] {
            let series = chart.draw_series(LineSeries::new(
                values
                    .iter()
                    .enumerate()
                    .map(|(k, v)| (k as f64 * sample_time_s, v * KMH_PER_MPS)),
                colour.stroke_width(2),
            ))?;
            if text {
                series.label(name).legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            }
        }
        if text {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperRight)
                .draw()?;
        }
    }
    {
        let mut chart = ChartBuilder::on(&lower)
            .margin(10)
            .x_label_area_size(label(40))
            .y_label_area_size(label(60))
            .build_cartesian_2d(0.0..t1, 0.0..105.0)?;
        let mut mesh = chart.configure_mesh();
        if text {
            mesh.x_desc("time [s]").y_desc("pedal [%]");
        } else {
            mesh.disable_x_mesh()
                .disable_y_mesh()
                .x_labels(0)
                .y_labels(0);
        }
        mesh.draw()?;
        for (values, colour, name) in [
            (gas, RGBColor(0, 140, 0), "accelerator"),
            (brake, RGBColor(200, 0, 0), "brake"),
        ] {
            let series = chart.draw_series(LineSeries::new(
                values
                    .iter()
                    .enumerate()
                    .map(|(k, v)| (k as f64 * sample_time_s, *v)),
                colour.stroke_width(1),
            ))?;
            if text {
                series
                    .label(name)
                    .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour));
            }
        }
        if text {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperRight)
                .draw()?;
        }
    }
    root.present()?;
    Ok(())
}

/// Points per series over speed: (series label, points in km/h and the y unit).
fn plot_over_speed(
    path: &Path,
    title: &str,
    y_desc: &str,
    series: &[(String, Vec<(f64, f64)>)],
) -> PlotResult {
    plot_lines(path, title, "speed [km/h]", y_desc, series)
}

/// Points and lines per series: (series label, points).
fn plot_lines(
    path: &Path,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[(String, Vec<(f64, f64)>)],
) -> PlotResult {
    let text = plot_font();
    let x_top = series
        .iter()
        .flat_map(|(_, p)| p.iter().map(|p| p.0))
        .fold(1.0, f64::max)
        * 1.05;
    let y_top = series
        .iter()
        .flat_map(|(_, p)| p.iter().map(|p| p.1))
        .fold(0.01, f64::max)
        * 1.1;
    let y_bottom = series
        .iter()
        .flat_map(|(_, p)| p.iter().map(|p| p.1))
        .fold(0.0, f64::min)
        * 1.1;
    let root = BitMapBackend::new(path, (1000, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = if text {
        root.titled(title, ("sans-serif", 20))?
    } else {
        root
    };
    let label = |size: u32| if text { size } else { 0 };
    let mut chart = ChartBuilder::on(&root)
        .margin(10)
        .x_label_area_size(label(40))
        .y_label_area_size(label(60))
        .build_cartesian_2d(0.0..x_top, y_bottom..y_top)?;
    let mut mesh = chart.configure_mesh();
    if text {
        mesh.x_desc(x_desc).y_desc(y_desc);
    } else {
        mesh.disable_x_mesh()
            .disable_y_mesh()
            .x_labels(0)
            .y_labels(0);
    }
    mesh.draw()?;
    for (i, (name, points)) in series.iter().enumerate() {
        let colour = Palette99::pick(i).to_rgba();
        chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, colour.filled())))?;
        let drawn = chart.draw_series(LineSeries::new(
            points.iter().copied(),
            colour.stroke_width(2),
        ))?;
        if text {
            drawn.label(name.clone()).legend(move |(x, y)| {
                PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        }
    }
    if text && !series.is_empty() {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
    }
    root.present()?;
    Ok(())
}

/// Draws into a temporary file and returns it as an output file (the plots are written with the rest at the
/// end, all at once).
fn plot_file(
    folder: &Path,
    name: &str,
    draw: impl FnOnce(&Path) -> PlotResult,
) -> Result<OutputFile, CalibrationError> {
    let path = folder.join(name);
    draw(&path).map_err(|e| CalibrationError::Output(format!("cannot draw {name}: {e}")))?;
    let bytes = std::fs::read(&path)
        .map_err(|e| CalibrationError::Output(format!("cannot read back {name}: {e}")))?;
    Ok(OutputFile {
        path: Path::new("plots").join(name),
        bytes,
    })
}

fn percent(value: Option<f64>) -> String {
    match value {
        None => "-".into(),
        Some(v) if v < -1000.0 => "< -1000".into(),
        Some(v) => format!("{v:.1}"),
    }
}

/// `identification.md` and its plots.
pub fn identification(calibration: &Calibration) -> Result<Vec<OutputFile>, CalibrationError> {
    let scratch = tempfile::tempdir().map_err(|e| {
        CalibrationError::Output(format!("cannot create a folder for the plots: {e}"))
    })?;
    let mut files = Vec::new();
    let c = calibration;
    let mut md = String::new();
    let _ = writeln!(md, "# Identification of {}\n", c.interface.model_name);
    let _ = writeln!(
        md,
        "Written by `{}` from the FMU's public interface only ({}; GUID `{}`). Phase 1 of the calibration: the \
         identified model (`model.json`, the format the MPC and the simplified vehicle read) and the \
         feed-forward's vehicle figures (`pi_ff.json`).\n",
        c.command, c.fmu_file, c.interface.guid
    );
    interface_section(&mut md, c);
    experiments_section(&mut md, c);
    driveline_section(&mut md, c);
    figures_section(&mut md, c, scratch.path(), &mut files)?;
    model_section(&mut md, c, scratch.path(), &mut files)?;
    let _ = writeln!(md, "## Times\n");
    for (stage, seconds) in &c.timings {
        let _ = writeln!(md, "- {stage}: {seconds:.1} s");
    }
    files.push(OutputFile::text("identification.md", md));
    Ok(files)
}

/// The interface section: which FMU variable each signal is, and from where.
fn interface_section(md: &mut String, c: &Calibration) {
    let interface = &c.interface;
    let _ = writeln!(
        md,
        "## Interface\n\n| signal | FMU variable | unit | from |\n|---|---|---|---|"
    );
    let origin = |o: crate::interface::Origin| match o {
        crate::interface::Origin::Map => "interface map",
        crate::interface::Origin::ModelDescription => "model description",
        crate::interface::Origin::Default => "default",
    };
    for (key, signal) in [
        ("speed", Some(&interface.speed)),
        ("accelerator", Some(&interface.accelerator)),
        ("brake", Some(&interface.brake)),
        ("gear", interface.gear.as_ref()),
        ("engine_speed", interface.engine_speed.as_ref()),
        ("road_grade", interface.road_grade.as_ref()),
    ] {
        match signal {
            Some(s) => {
                let _ = writeln!(
                    md,
                    "| {key} | `{}` | {} | name: {}, unit: {} |",
                    s.variable,
                    s.unit,
                    origin(s.name_origin),
                    origin(s.unit_origin)
                );
            }
            None => {
                let reason = interface
                    .not_connected
                    .get(key)
                    .cloned()
                    .unwrap_or_default();
                let _ = writeln!(md, "| {key} | not connected | | {reason} |");
            }
        }
    }
    let parameters: Vec<String> = interface
        .parameters
        .iter()
        .map(|(n, v)| format!("`{n}` = {v}"))
        .collect();
    let _ = writeln!(
        md,
        "\nParameters set: {}. Mass: {} ({}).\n",
        if parameters.is_empty() {
            "none".to_string()
        } else {
            parameters.join(", ")
        },
        interface
            .mass
            .kg
            .map_or("unknown".to_string(), |m| format!("{m} kg")),
        interface.mass.source
    );
}

/// The experiments section: one row per experiment.
fn experiments_section(md: &mut String, c: &Calibration) {
    let _ = writeln!(
        md,
        "## Experiments\n\nSample time {} s, vehicle communication step {} s; top speed at full accelerator {:.1} km/h. \
         Each experiment starts from rest in a fresh instance on the flat; its phases end when the vehicle meets \
         their condition.\n\n| # | experiment | set | duration s | top km/h | gears |\n|---|---|---|---:|---:|---|",
        c.sample_time_s,
        c.step_s,
        c.findings.top_speed_mps * KMH_PER_MPS
    );
    for (i, e) in c.experiments.iter().enumerate() {
        let top = e.record.speed_mps.iter().copied().fold(0.0, f64::max);
        let gears = match &e.record.gear {
            Some(g) => {
                let lo = g.iter().copied().filter(|g| *g > 0).min().unwrap_or(0);
                let hi = g.iter().copied().max().unwrap_or(0);
                format!("{lo}-{hi}")
            }
            None => "-".into(),
        };
        let _ = writeln!(
            md,
            "| {i} | {} | {} | {:.0} | {:.1} | {gears} |",
            e.record.name,
            match e.role {
                Role::Estimation => "estimation",
                Role::Validation => "validation",
            },
            e.record.duration_s(),
            top * KMH_PER_MPS
        );
    }
}

/// The driveline section: notes, the gear ratios and the shift speeds.
fn driveline_section(md: &mut String, c: &Calibration) {
    let d = &c.driveline;
    let _ = writeln!(md, "\n## Driveline\n");
    for note in &d.notes {
        let _ = writeln!(md, "- {note}");
    }
    let line = &d.driveline;
    let _ = writeln!(
        md,
        "\n| gear | total ratio (tyre {} m) | rpm per km/h | seen |\n|---:|---:|---:|---|",
        line.tyre_radius_m
    );
    for (g, ratio) in line.gear_ratios.iter().enumerate() {
        let _ = writeln!(
            md,
            "| {} | {:.3} | {:.2} | {} |",
            g + 1,
            ratio,
            d.rpm_per_mps[g] / KMH_PER_MPS,
            if d.observed[g] { "yes" } else { "interpolated" }
        );
    }
    let _ = writeln!(
        md,
        "\nShift speeds (Algorithm 1): up above {:.0} rpm, down below {:.0} rpm; idle {:.0} rpm; traction \
         interrupted {:.2} s per shift; no shift within {:.2} s of the last.\n",
        line.upshift_engine_speed_rpm,
        line.downshift_engine_speed_rpm,
        line.idle_speed_rpm,
        line.clutch_time_s,
        line.shift_lockout_s
    );
}

/// The road load, full load and brake section and its two plots (added to `files`).
fn figures_section(
    md: &mut String,
    c: &Calibration,
    scratch: &Path,
    files: &mut Vec<OutputFile>,
) -> Result<(), CalibrationError> {
    let f = &c.figures;
    let r = &f.road_load;
    let _ = writeln!(
        md,
        "## Road load, full load and brake (`pi_ff.json`)\n\nCoast-down deceleration = {:.4} + {:.3e} v² + {:.4} × \
         ratio m/s² ({} samples, RMS error {:.4} m/s²). Brake: {:.2} m/s² at 100 % above coasting (free travel {:.1} \
         %, {} samples). Mass: {} kg ({}).\n",
        r.constant_mps2,
        r.air_per_speed_squared,
        r.engine_drag_per_ratio_mps2,
        r.samples,
        r.rms_error_mps2,
        f.brake.full_brake_deceleration_mps2,
        f.brake.free_travel_pct,
        f.brake.samples,
        f.mass_kg,
        f.mass_source
    );
    let p = &f.parameters;
    let _ = writeln!(md, "| driver parameter | value |\n|---|---:|");
    for (name, value) in [
        ("ff_mass", p.ff_mass),
        ("ff_drag_area", p.ff_drag_area),
        ("ff_rolling_resistance", p.ff_rolling_resistance),
        ("ff_air_density", p.ff_air_density),
        ("ff_driveline_efficiency", p.ff_driveline_efficiency),
        ("ff_engine_max_torque", p.ff_engine_max_torque),
        ("ff_engine_max_power", p.ff_engine_max_power),
        ("ff_engine_motoring_torque", p.ff_engine_motoring_torque),
        ("ff_full_brake_deceleration", p.ff_full_brake_deceleration),
        ("tyre_radius", p.tyre_radius),
        ("start_total_ratio", p.start_total_ratio),
        ("gas_reference_total_ratio", p.gas_reference_total_ratio),
    ] {
        let _ = writeln!(md, "| `{name}` | {value:.4} |");
    }
    for note in &f.notes {
        let _ = writeln!(md, "\n- {note}");
    }
    let mut by_gear: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for point in &f.full_load {
        let name = format!("gear {}", point.gear);
        let entry = (point.speed_mps * KMH_PER_MPS, point.traction_per_mass_mps2);
        match by_gear.iter_mut().find(|(n, _)| *n == name) {
            Some((_, points)) => points.push(entry),
            None => by_gear.push((name, vec![entry])),
        }
    }
    files.push(plot_file(scratch, "full_load.png", |path| {
        plot_over_speed(
            path,
            "Traction per mass at full accelerator (acceleration + road load)",
            "traction / mass [m/s²]",
            &by_gear,
        )
    })?);
    let coast: Vec<(f64, f64)> = c
        .findings
        .coast_deceleration
        .iter()
        .map(|(v, a)| (v * KMH_PER_MPS, *a))
        .collect();
    let fitted: Vec<(f64, f64)> = c
        .findings
        .coast_deceleration
        .iter()
        .map(|(v, _)| (v * KMH_PER_MPS, r.resistance_mps2(*v)))
        .collect();
    files.push(plot_file(scratch, "coast_down.png", |path| {
        plot_over_speed(
            path,
            "Coast-down of the probe, and the road load without the engine's drag",
            "deceleration [m/s²]",
            &[
                ("probe coasting".into(), coast),
                ("road load fit (rolling + air)".into(), fitted),
            ],
        )
    })?);
    let _ = writeln!(
        md,
        "\n![full load](plots/full_load.png)\n\n![coast-down](plots/coast_down.png)\n"
    );
    Ok(())
}

/// The model section: the fit table, the structures compared, and one plot per experiment (added to
/// `files`).
fn model_section(
    md: &mut String,
    c: &Calibration,
    scratch: &Path,
    files: &mut Vec<OutputFile>,
) -> Result<(), CalibrationError> {
    let m = &c.model;
    let _ = writeln!(
        md,
        "## Model and fits\n\n{}\n\nFits are MATLAB `compare`'s, `100 (1 - |y - ŷ| / |y - mean(y)|)` %, of the model file \
         run as the simplified vehicle runs it (its own gear selector, from rest, the recorded pedals, flat road) \
         against the FMU's speed; validation experiments were not used for any estimate.\n\n| data set | set | duration \
         s | fit % | RMS error km/h |\n|---|---|---:|---:|---:|",
        m.provenance.method
    );
    for row in &c.fits {
        let _ = writeln!(
            md,
            "| {} | {} | {:.0} | {} | {:.2} |",
            row.data_set,
            match row.role {
                Role::Estimation => "estimation",
                Role::Validation => "validation",
            },
            row.duration_s,
            percent(row.fit_percent),
            row.rms_error_kmh
        );
    }
    let _ = writeln!(
        md,
        "\nModel structures compared (the fits of the model file each gives, as above):\n\n| structure | validation fit % \
         | estimation fit % |\n|---|---:|---:|"
    );
    for (name, validation, estimation) in &c.comparison {
        let _ = writeln!(
            md,
            "| {name} | {} | {} |",
            percent(*validation),
            percent(*estimation)
        );
    }
    let _ = writeln!(md);
    for (i, e) in c.experiments.iter().enumerate() {
        let name = format!("{}.png", slug(i, &e.record.name));
        let fit = vehicle_ident::fit::fit_percent(&e.record.speed_mps, &c.simulated[i]);
        let title = format!(
            "{} ({}): fit {} %",
            e.record.name,
            match e.role {
                Role::Estimation => "estimation",
                Role::Validation => "validation",
            },
            percent(fit)
        );
        files.push(plot_file(scratch, &name, |path| {
            plot_experiment(
                path,
                &title,
                e.record.sample_time_s,
                &e.record.speed_mps,
                &c.simulated[i],
                &e.record.gas_pct,
                &e.record.brake_pct,
            )
        })?);
        let _ = writeln!(md, "![{}](plots/{name})\n", e.record.name);
    }
    Ok(())
}

/// `report.md` and its tuning plot: what the calibrated `Driver.fmu` holds, how the controllers were tuned and
/// how the copy drives the vehicle against the shipped one on the held-out cycles; the identification's own
/// report is `identification.md`.
pub fn calibration(calibration: &Calibration) -> Result<Vec<OutputFile>, CalibrationError> {
    let mut files = Vec::new();
    let mut text = calibration_text(calibration);
    if !calibration.tuned.is_empty() {
        let scratch = tempfile::tempdir().map_err(|e| {
            CalibrationError::Output(format!("cannot create a folder for the plots: {e}"))
        })?;
        tuning_section(&mut text, calibration);
        let series: Vec<(String, Vec<(f64, f64)>)> = calibration
            .tuned
            .iter()
            .map(|t| {
                let points = t
                    .history
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| **v < f64::MAX)
                    .map(|(i, v)| ((i + 1) as f64, *v))
                    .collect();
                (t.controller.clone(), points)
            })
            .collect();
        files.push(plot_file(scratch.path(), "tuning.png", |path| {
            plot_lines(
                path,
                "Tuning: best objective so far (mean over the calibration cycles)",
                "evaluation",
                "objective [km/h equivalent]",
                &series,
            )
        })?);
        text.push_str("\n![tuning convergence](plots/tuning.png)\n");
    }
    held_out_section(&mut text, calibration);
    files.push(OutputFile::text("report.md", text));
    Ok(files)
}

/// The controllers' tuning: the knobs, shipped and tuned, and the objective.
fn tuning_section(text: &mut String, calibration: &Calibration) {
    let _ = writeln!(
        text,
        "\n## Tuning on the calibration cycles\n\nEach controller's knobs were searched by Nelder-Mead \
         (argmin) from the shipped values, and again from the best point so far with a fresh simplex for \
         each of `--tune-restarts`, on the calibration cycles (none of them held out below): the PID \
         and the PI + FF in parallel, then the MPC. The objective is the mean over the cycles of RMSSE \
         [km/h] + 0.05 per % of |IWR| beyond 2 % + 0.003 per pedal reversal per km beyond 60 + 0.02 per \
         accelerator reversal in the worst 10 s beyond 4 + 0.05 per band violation, and for the MPC 0.03 \
         per reversal per km beyond 1.2 times the tuned PID's on the same cycle (`tuning::ObjectiveWeights`, \
         `tuning::REVERSALS_CAP_OF_PID`){}.\n\n\
         | controller | parameter | shipped | tuned | objective shipped -> tuned | evaluations |\n\
         |---|---|---:|---:|---|---:|",
        calibration
            .mpc_reversal_caps_per_km
            .as_ref()
            .map_or(String::new(), |caps| {
                let caps: Vec<String> = caps.iter().map(|c| format!("{c:.0}")).collect();
                format!(": caps {} per km", caps.join(", "))
            })
    );
    for tuned in &calibration.tuned {
        for (i, ((name, value), (_, start))) in
            tuned.values.iter().zip(&tuned.start_values).enumerate()
        {
            let objective = if i == 0 {
                format!("{:.3} -> {:.3}", tuned.start_objective, tuned.objective)
            } else {
                String::new()
            };
            let evaluations = if i == 0 {
                tuned.history.len().to_string()
            } else {
                String::new()
            };
            let _ = writeln!(
                text,
                "| {} | `{name}` | {start:.4} | {value:.4} | {objective} | {evaluations} |",
                if i == 0 {
                    tuned.controller.as_str()
                } else {
                    ""
                }
            );
        }
    }
    let mpc = calibration.tuned.iter().find(|t| t.controller == "mpc");
    if let (Some(shipped), Some(other)) = (mpc, &calibration.mpc_alternative) {
        let _ = writeln!(
            text,
            "\nThe MPC was tuned twice, predicting with each identified model; the copy ships the one whose \
             tuned MPC drives the calibration cycles better: {} (objective {:.3}, against {:.3} with the \
             other).",
            calibration.mpc_model.describe(),
            shipped.objective,
            other.objective
        );
    }
}

fn calibration_text(calibration: &Calibration) -> String {
    let mut text = format!(
        "# Calibration of Driver.fmu to {}\n\n`{}`\n\n",
        calibration.interface.model_name, calibration.command
    );
    let _ = writeln!(
        text,
        "The vehicle's identification (experiments, driveline, fits on validation experiments): \
         [identification.md](identification.md).\n"
    );
    // The file as the copy ships it (clamped figures and their notes), else as the calibration gives it.
    let file = calibration.calibrated_driver.as_ref().map_or_else(
        || calibration.driver_calibration(),
        |copy| copy.file.clone(),
    );
    text.push_str(
        "## The calibrated Driver.fmu\n\n`Driver.fmu` here is a copy of the packaged driver whose \
         `resources/calibration.json` the binary applies as its defaults; its modelDescription.xml carries \
         the same start values and a GUID of its own. A master sets parameters on top as usual.\n\n\
         | parameter | calibrated default |\n|---|---:|\n",
    );
    for (name, value) in &file.start_values {
        let _ = writeln!(text, "| `{name}` | {value} |");
    }
    for note in &file.notes {
        let _ = writeln!(text, "\n- {note}");
    }
    let _ = writeln!(
        text,
        "\nThe MPC predicts with {} (inside calibration.json).",
        calibration.mpc_model.describe()
    );
    text
}

/// The held-out cycles' table, shipped against calibrated.
fn held_out_section(text: &mut String, calibration: &Calibration) {
    if let Some(table) = &calibration.before_after {
        text.push_str(
            "\n## Held-out cycles: shipped -> calibrated\n\nEach controller drives the vehicle through its \
             interface map with the shipped Driver.fmu, then with the calibrated copy; no step of the \
             calibration used these cycles. Bold: the calibrated copy has the lower RMSSE.\n\n",
        );
        text.push_str(&table.markdown());
        let missed = table.not_improved();
        if !missed.is_empty() {
            let _ = writeln!(
                text,
                "\nNot improved by the calibration: {}.",
                missed.join("; ")
            );
        }
    }
}
