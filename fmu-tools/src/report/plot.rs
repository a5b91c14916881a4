//! The PNG plots: one run as the thesis draws its tests (speed with the tolerance band, pedals, gear), and
//! several runs of one scenario over the same stretch.

use std::path::Path;

use plotters::prelude::*;

use drive_metrics::metrics::{speed_band, Trace};

use super::KMH_PER_MPS;

pub use plot_font::{register as plot_font, FONT_PATH};

/// What to draw in [`plot_run`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlotOptions {
    /// Picture size \[px\].
    pub size_px: (u32, u32),
    /// Draw titles, axis labels and legends (needs [`plot_font`]).
    pub text: bool,
    /// Half-width of the speed band \[km/h\] (2, WLTP).
    pub band_tolerance_kmh: f64,
    /// Half-width of the band's time window \[s\] (1, WLTP).
    pub band_half_window_s: f64,
}

impl Default for PlotOptions {
    fn default() -> Self {
        Self {
            size_px: (1400, 1000),
            text: true,
            band_tolerance_kmh: 2.0,
            band_half_window_s: 1.0,
        }
    }
}

type PlotResult = Result<(), Box<dyn std::error::Error>>;

/// Draws the run as the thesis draws its tests: speed \[km/h\] (desired, driven and the tolerance band), both
/// pedals \[%\], and gear, over time, in three panels; writes a PNG.
pub fn plot_run(trace: &Trace, title: &str, options: &PlotOptions, path: &Path) -> PlotResult {
    let n = trace.len();
    if n < 2 {
        return Err("fewer than 2 samples to plot".into());
    }
    let t0 = trace.time_s[0];
    let t1 = trace.time_s[n - 1].max(t0 + 1e-3);
    let band = speed_band(
        &trace.time_s,
        &trace.desired_speed_mps,
        options.band_half_window_s,
        options.band_tolerance_kmh / KMH_PER_MPS,
    );
    let kmh = |v: f64| v * KMH_PER_MPS;
    let top_kmh = trace
        .desired_speed_mps
        .iter()
        .chain(&trace.speed_mps)
        .copied()
        .fold(0.0, f64::max)
        * KMH_PER_MPS
        + options.band_tolerance_kmh
        + 5.0;
    let top_gear = trace.gear.iter().copied().fold(1.0, f64::max) + 1.0;

    let root = BitMapBackend::new(path, options.size_px).into_drawing_area();
    root.fill(&WHITE)?;
    let root = if options.text {
        root.titled(title, ("sans-serif", 22))?
    } else {
        root
    };
    let height = root.dim_in_pixel().1 as i32;
    let panels = root.split_by_breakpoints([] as [i32; 0], [height * 50 / 100, height * 80 / 100]);
    let label_area = |text: bool, size: u32| if text { size } else { 0 };

    // Speed with the band: the band as a filled polygon over at most ~2000 buckets (upper maximum and lower
    // minimum of each bucket, so it never looks narrower than it is).
    {
        let mut chart = ChartBuilder::on(&panels[0])
            .margin(10)
            .x_label_area_size(label_area(options.text, 30))
            .y_label_area_size(label_area(options.text, 60))
            .build_cartesian_2d(t0..t1, 0.0..top_kmh)?;
        mesh(&mut chart, options.text, "", "speed [km/h]")?;
        let bucket = n.div_ceil(2000).max(1);
        let mut upper = Vec::with_capacity(n / bucket + 2);
        let mut lower = Vec::with_capacity(n / bucket + 2);
        for start in (0..n).step_by(bucket) {
            let end = (start + bucket).min(n);
            let high = band.upper_mps[start..end]
                .iter()
                .copied()
                .fold(f64::MIN, f64::max);
            let low = band.lower_mps[start..end]
                .iter()
                .copied()
                .fold(f64::MAX, f64::min);
            upper.push((trace.time_s[start], kmh(high)));
            lower.push((trace.time_s[end - 1], kmh(low).max(0.0)));
        }
        let mut outline = upper;
        outline.extend(lower.into_iter().rev());
        let band_colour = RGBColor(255, 200, 200);
        let series =
            chart.draw_series(std::iter::once(Polygon::new(outline, band_colour.filled())))?;
        if options.text {
            series
                .label(format!("±{} km/h band", options.band_tolerance_kmh))
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 20, y + 5)], band_colour.filled())
                });
        }
        let series = chart.draw_series(LineSeries::new(
            (0..n).map(|i| (trace.time_s[i], kmh(trace.desired_speed_mps[i]))),
            BLACK.stroke_width(1),
        ))?;
        if options.text {
            series
                .label("desired speed")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK));
        }
        let series = chart.draw_series(LineSeries::new(
            (0..n).map(|i| (trace.time_s[i], kmh(trace.speed_mps[i]))),
            BLUE.stroke_width(2),
        ))?;
        if options.text {
            series
                .label("speed")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLUE.stroke_width(2)));
            // Speeds are lowest at the end of most cycles (a stop).
            legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        }
    }

    let pedals = PedalPanel {
        x_label_px: 30,
        x_desc: "",
        y_desc: "pedal [%]",
        labels: ["accelerator pedal", "brake pedal"],
    };
    pedals.draw(&panels[1], trace, 0..n, t0..t1, options.text)?;

    // Gear, as steps.
    {
        let mut chart = ChartBuilder::on(&panels[2])
            .margin(10)
            .x_label_area_size(label_area(options.text, 40))
            .y_label_area_size(label_area(options.text, 60))
            .build_cartesian_2d(t0..t1, 0.0..top_gear)?;
        mesh(&mut chart, options.text, "time [s]", "gear")?;
        let mut points = Vec::with_capacity(2 * n);
        for i in 0..n {
            if i > 0 && trace.gear[i] != trace.gear[i - 1] {
                points.push((trace.time_s[i], trace.gear[i - 1]));
            }
            points.push((trace.time_s[i], trace.gear[i]));
        }
        chart.draw_series(LineSeries::new(
            points,
            RGBColor(120, 60, 0).stroke_width(1),
        ))?;
    }
    root.present()?;
    Ok(())
}

/// The samples of `trace` within `from_s ..= to_s`.
fn window(trace: &Trace, from_s: f64, to_s: f64) -> std::ops::Range<usize> {
    let first = trace.time_s.partition_point(|&t| t < from_s);
    let last = trace.time_s.partition_point(|&t| t <= to_s);
    first..last.max(first)
}

/// Draws several runs of one scenario over the same stretch `from_s ..= to_s`: the desired speed with the
/// tolerance band and each run's speed in one panel, then each run's pedals in a panel of its own; writes a
/// PNG. `runs` are (label, trace) pairs on the same desired speed.
pub fn plot_comparison(
    runs: &[(&str, &Trace)],
    from_s: f64,
    to_s: f64,
    title: &str,
    options: &PlotOptions,
    path: &Path,
) -> PlotResult {
    let (_, first) = runs.first().ok_or("no run to plot")?;
    let range = window(first, from_s, to_s);
    if range.len() < 2 {
        return Err(format!("fewer than 2 samples between {from_s} s and {to_s} s").into());
    }
    let t0 = first.time_s[range.start];
    let t1 = first.time_s[range.end - 1].max(t0 + 1e-3);
    let band = speed_band(
        &first.time_s,
        &first.desired_speed_mps,
        options.band_half_window_s,
        options.band_tolerance_kmh / KMH_PER_MPS,
    );
    let kmh = |v: f64| v * KMH_PER_MPS;
    let mut top_kmh: f64 = 0.0;
    for (_, trace) in runs {
        let r = window(trace, from_s, to_s);
        for i in r {
            top_kmh = top_kmh
                .max(trace.speed_mps[i])
                .max(trace.desired_speed_mps[i]);
        }
    }
    let top_kmh = kmh(top_kmh) + options.band_tolerance_kmh + 3.0;

    let root = BitMapBackend::new(path, options.size_px).into_drawing_area();
    root.fill(&WHITE)?;
    let root = if options.text {
        root.titled(title, ("sans-serif", 22))?
    } else {
        root
    };
    let height = root.dim_in_pixel().1 as i32;
    let speed_share = 46;
    let pedal_share = (100 - speed_share) / runs.len().max(1) as i32;
    let breaks: Vec<i32> = (0..runs.len())
        .map(|i| height * (speed_share + pedal_share * i as i32) / 100)
        .collect();
    let panels = root.split_by_breakpoints([] as [i32; 0], breaks);
    let label_area = |text: bool, size: u32| if text { size } else { 0 };
    let colours = [
        BLUE,
        RGBColor(230, 120, 0),
        RGBColor(120, 0, 160),
        RGBColor(0, 140, 140),
    ];

    {
        let mut chart = ChartBuilder::on(&panels[0])
            .margin(10)
            .x_label_area_size(label_area(options.text, 30))
            .y_label_area_size(label_area(options.text, 60))
            .build_cartesian_2d(t0..t1, 0.0..top_kmh)?;
        mesh(&mut chart, options.text, "", "speed [km/h]")?;
        let mut outline: Vec<(f64, f64)> = range
            .clone()
            .map(|i| (first.time_s[i], kmh(band.upper_mps[i])))
            .collect();
        outline.extend(
            range
                .clone()
                .rev()
                .map(|i| (first.time_s[i], kmh(band.lower_mps[i]).max(0.0))),
        );
        let band_colour = RGBColor(255, 210, 210);
        let series =
            chart.draw_series(std::iter::once(Polygon::new(outline, band_colour.filled())))?;
        if options.text {
            series
                .label(format!(
                    "±{} km/h / ±{} s band",
                    options.band_tolerance_kmh, options.band_half_window_s
                ))
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 20, y + 5)], band_colour.filled())
                });
        }
        let series = chart.draw_series(LineSeries::new(
            range
                .clone()
                .map(|i| (first.time_s[i], kmh(first.desired_speed_mps[i]))),
            BLACK.stroke_width(1),
        ))?;
        if options.text {
            series
                .label("desired speed")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK));
        }
        for (k, (label, trace)) in runs.iter().enumerate() {
            let colour = colours[k % colours.len()];
            let series = chart.draw_series(LineSeries::new(
                window(trace, from_s, to_s).map(|i| (trace.time_s[i], kmh(trace.speed_mps[i]))),
                colour.stroke_width(2),
            ))?;
            if options.text {
                series
                    .label(format!("{label}: speed"))
                    .legend(move |(x, y)| {
                        PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
            }
        }
        if options.text {
            legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        }
    }

    for (k, (label, trace)) in runs.iter().enumerate() {
        let last = k + 1 == runs.len();
        let (y_desc, accelerator, brake) = (
            format!("{label} [%]"),
            format!("{label}: accelerator"),
            format!("{label}: brake"),
        );
        let pedals = PedalPanel {
            x_label_px: if last { 40 } else { 30 },
            x_desc: if last { "time [s]" } else { "" },
            y_desc: &y_desc,
            labels: [&accelerator, &brake],
        };
        pedals.draw(
            &panels[k + 1],
            trace,
            window(trace, from_s, to_s),
            t0..t1,
            options.text,
        )?;
    }
    root.present()?;
    Ok(())
}

/// A panel with a run's accelerator and brake pedal over time (the run plot's and the comparison's).
struct PedalPanel<'a> {
    /// Height of the time axis labels [px] (when there is text).
    x_label_px: u32,
    x_desc: &'a str,
    y_desc: &'a str,
    /// Legend labels of the accelerator and the brake.
    labels: [&'a str; 2],
}

impl PedalPanel<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        panel: &DrawingArea<DB, plotters::coord::Shift>,
        trace: &Trace,
        samples: std::ops::Range<usize>,
        time_s: std::ops::Range<f64>,
        text: bool,
    ) -> PlotResult
    where
        DB::ErrorType: 'static,
    {
        let label_area = |size: u32| if text { size } else { 0 };
        let mut chart = ChartBuilder::on(panel)
            .margin(10)
            .x_label_area_size(label_area(self.x_label_px))
            .y_label_area_size(label_area(60))
            .build_cartesian_2d(time_s, 0.0..105.0)?;
        mesh(&mut chart, text, self.x_desc, self.y_desc)?;
        let gas_colour = RGBColor(0, 150, 0);
        let series = chart.draw_series(LineSeries::new(
            samples
                .clone()
                .map(|i| (trace.time_s[i], trace.accelerator_pct[i])),
            gas_colour.stroke_width(1),
        ))?;
        if text {
            series
                .label(self.labels[0])
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], gas_colour));
        }
        let series = chart.draw_series(LineSeries::new(
            samples.map(|i| (trace.time_s[i], trace.brake_pct[i])),
            RED.stroke_width(1),
        ))?;
        if text {
            series
                .label(self.labels[1])
                .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], RED));
            legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
        Ok(())
    }
}

type Coordinates =
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>;

/// Draws a panel's grid and axes, labelled with `x_desc` and `y_desc` when there is `text`.
fn mesh<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Coordinates>,
    text: bool,
    x_desc: &str,
    y_desc: &str,
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    if text {
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .label_style(("sans-serif", 14))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
    } else {
        // No font: grid lines and axes only, no labels (plotters cannot lay out text without a font).
        chart
            .configure_mesh()
            .x_labels(10)
            .y_labels(6)
            .x_label_formatter(&|_| String::new())
            .y_label_formatter(&|_| String::new())
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
    }
    Ok(())
}

/// Draws a panel's legend at `position`.
fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Coordinates>,
    position: SeriesLabelPosition,
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()?;
    Ok(())
}

/// Draws every number column of a recording (Real, Integer, Boolean; String columns are left out) over time,
/// one panel per variable as fmpy's `plot_result` does, Integer and Boolean columns as steps; writes a PNG.
/// `names` are the panels' labels, one per column of the recording.
pub fn plot_recording(
    recording: &fmi_host::cosim::Recording,
    names: &[String],
    title: &str,
    text: bool,
    path: &Path,
) -> PlotResult {
    use fmi_host::cosim::ColumnKind;
    let time_s = recording.time_s();
    let n = time_s.len();
    if n < 2 {
        return Err("fewer than 2 samples to plot".into());
    }
    let columns: Vec<usize> = (0..recording.names().len())
        .filter(|&c| recording.kinds()[c] != ColumnKind::String)
        .collect();
    if columns.is_empty() {
        return Err("no number column to plot".into());
    }
    let t0 = time_s[0];
    let t1 = time_s[n - 1].max(t0 + 1e-9);
    let panel_px = 160;
    let size = (1200, (columns.len() as u32 * panel_px + 60).min(8000));
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE)?;
    let root = if text {
        root.titled(title, ("sans-serif", 20))?
    } else {
        root
    };
    let panels = root.split_evenly((columns.len(), 1));
    for (position, (panel, &column)) in panels.iter().zip(&columns).enumerate() {
        let values = recording.column_at(column);
        let finite = values.iter().copied().filter(|v| v.is_finite());
        let (low, high) = finite.fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
        let (low, high) = if low > high {
            (-1.0, 1.0)
        } else if high - low < 1e-12 * (1.0 + high.abs()) {
            (low - 1.0, high + 1.0)
        } else {
            let margin = 0.05 * (high - low);
            (low - margin, high + margin)
        };
        let last = position + 1 == columns.len();
        let mut chart = ChartBuilder::on(panel)
            .margin(8)
            .x_label_area_size(if text && last { 30 } else { 0 })
            .y_label_area_size(if text { 70 } else { 0 })
            .build_cartesian_2d(t0..t1, low..high)?;
        mesh(
            &mut chart,
            text,
            if last { "time [s]" } else { "" },
            &names[column],
        )?;
        let stepped = recording.kinds()[column] != ColumnKind::Real;
        let mut points = Vec::with_capacity(if stepped { 2 * n } else { n });
        for i in 0..n {
            if stepped && i > 0 && values[i] != values[i - 1] {
                points.push((time_s[i], values[i - 1]));
            }
            points.push((time_s[i], values[i]));
        }
        chart.draw_series(LineSeries::new(
            points.into_iter().filter(|(_, v)| v.is_finite()),
            BLUE.stroke_width(2),
        ))?;
    }
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trace(n: usize) -> Trace {
        let time_s: Vec<f64> = (0..n).map(|i| i as f64 * 0.1).collect();
        Trace {
            desired_speed_mps: time_s.iter().map(|t| (t / 2.0).min(10.0)).collect(),
            speed_mps: time_s.iter().map(|t| (t / 2.1).min(10.0)).collect(),
            accelerator_pct: time_s
                .iter()
                .map(|t| if *t < 30.0 { 50.0 } else { 0.0 })
                .collect(),
            brake_pct: time_s
                .iter()
                .map(|t| if *t > 31.0 { 20.0 } else { 0.0 })
                .collect(),
            gear: time_s.iter().map(|t| 2.0 + (t / 10.0).floor()).collect(),
            distance_m: None,
            grade: None,
            time_s,
        }
    }

    #[test]
    fn plot_without_text_needs_no_font() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("plot.png");
        let options = PlotOptions {
            size_px: (400, 300),
            text: false,
            ..PlotOptions::default()
        };
        plot_run(&trace(400), "t", &options, &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
    }

    #[test]
    fn a_comparison_plot_draws_the_stretch_of_each_run() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("compare.png");
        let options = PlotOptions {
            size_px: (400, 300),
            text: false,
            ..PlotOptions::default()
        };
        let (a, b) = (trace(400), trace(400));
        plot_comparison(&[("a", &a), ("b", &b)], 5.0, 25.0, "t", &options, &path).unwrap();
        assert_eq!(&std::fs::read(&path).unwrap()[1..4], b"PNG");
        let error = plot_comparison(&[("a", &a)], 500.0, 600.0, "t", &options, &path).unwrap_err();
        assert!(
            error.to_string().contains("fewer than 2 samples"),
            "{error}"
        );
    }

    #[test]
    fn plot_with_text_when_the_font_is_there() {
        if plot_font().is_err() {
            // Covered by plot_without_text_needs_no_font; the suite reports the missing font in its notes.
            return;
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("plot.png");
        plot_run(&trace(400), "title", &PlotOptions::default(), &path).unwrap();
        assert!(std::fs::metadata(&path).unwrap().len() > 1000);
    }
}
