//! Closed-loop runs of the packaged `Driver.fmu` on packaged vehicles through their interfaces: on the reference
//! truck the runner steps exactly as `fmu-tools run` steps the same scenario, and relaying every signal costs
//! little; the delivery van, whose every unit differs from the driver's, pulls away and tracks; a vehicle that
//! fails is reported with the run; the table runs every setup on every cycle. Needs the packaged FMUs
//! (`FMU_DIR`, else `target/fmu`).

use std::sync::Arc;

use drive_metrics::cycle::DriveCycle;
use driver_calibration::closed_loop::{
    drive_table, table_markdown, ClosedLoop, ClosedLoopRun, CycleSpan, DriverSetup, Exchange,
};
use driver_calibration::interface::InterfaceMap;
use driver_calibration::CalibrationError;
use fmi_host::cosim::ParameterValue;
use fmu_tools::scenario::{builtin_variant, FmuCache, RunOverrides, Scenario, ScenarioContext};

mod common;

use common::{fmu_dir, packaged, workspace};

/// How much of the ARB transient the truck drives \[s\]: two launches and stops.
const TRUCK_SPAN_S: f64 = 120.0;

fn cycle(name: &str) -> Arc<DriveCycle> {
    Arc::new(
        DriveCycle::read_csv(&workspace().join("tools/cycles").join(name)).expect("bundled cycle"),
    )
}

fn map(text: &str) -> InterfaceMap {
    InterfaceMap::from_toml(text).expect("map parses")
}

fn vehicle_map(file: &str) -> InterfaceMap {
    InterfaceMap::load(&workspace().join("tools/vehicles").join(file)).expect("map")
}

fn truck(map: &InterfaceMap) -> ClosedLoop {
    ClosedLoop::open(&packaged("Driver.fmu"), &packaged("Vehicle.fmu"), map).expect("opens")
}

/// The suite's `pi_ff_human`, from the variants the controllers declare.
fn pi_ff_human() -> DriverSetup {
    let variant = builtin_variant("pi_ff_human").expect("a built-in variant");
    variant.parameters.into_iter().fold(
        DriverSetup::controller(&variant.controller).named("pi_ff_human"),
        |setup, (name, value)| setup.with(&name, value),
    )
}

fn largest_difference(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The PID on the first 120 s of the ARB transient through the closed loop, on the truck of the default
/// interface (this project's names, the 9 L engine at 40 t by its start values).
fn truck_pid(exchange: Exchange) -> ClosedLoopRun {
    let mut closed_loop = truck(&InterfaceMap::default());
    closed_loop.exchange = exchange;
    closed_loop
        .run(
            &CycleSpan::first(cycle("arb_transient.csv"), TRUCK_SPAN_S),
            &DriverSetup::controller("pid"),
        )
        .expect("runs")
}

#[test]
fn on_the_truck_the_loop_steps_exactly_as_fmu_tools_runs_the_scenario() {
    let run = truck_pid(Exchange::ConnectWherePossible);
    assert!(
        run.relayed.is_empty(),
        "every signal of the truck connects: {:?}",
        run.relayed
    );
    assert_eq!((run.driver_step_s, run.vehicle_step_s), (0.02, 0.01));

    let mut scenario =
        Scenario::from_file(&workspace().join("tools/scenarios/arb_transient_dc09.toml"))
            .expect("scenario");
    scenario.stop_time = Some(TRUCK_SPAN_S);
    let context = ScenarioContext {
        repo_root: workspace(),
        fmu_dir: fmu_dir(),
    };
    let prepared = scenario
        .prepare(
            &context,
            &FmuCache::default(),
            Some("pid"),
            &RunOverrides::default(),
        )
        .expect("prepares");
    let settings = fmu_tools::suite::metric_settings(&prepared.vehicle_parameters);
    let (roles, from_s) = (prepared.roles.clone(), prepared.metrics_from_s);
    let result = prepared.cosimulation.run().expect("runs");
    assert!(result.outcome.is_completed(), "{}", result.outcome);
    let (trace, metrics) =
        fmu_tools::suite::run_metrics(&result.recording, &roles, &settings, from_s);
    let (reference, metrics) = (trace.expect("a trace"), metrics.expect("metrics"));

    assert_eq!(run.trace.time_s, reference.time_s, "the same rows");
    let speed = largest_difference(&run.trace.speed_mps, &reference.speed_mps);
    let accelerator = largest_difference(&run.trace.accelerator_pct, &reference.accelerator_pct);
    let brake = largest_difference(&run.trace.brake_pct, &reference.brake_pct);
    eprintln!(
        "closed loop RMSSE {:.4} km/h, fmu-tools run {:.4} km/h; largest differences: speed {speed} m/s, \
         accelerator {accelerator} %, brake {brake} %; wall {:.3} s",
        run.metrics.rmsse_kmh, metrics.rmsse_kmh, run.wall_time_s
    );
    // The same FMUs stepped in the same order with the same inputs: the same numbers.
    assert_eq!((speed, accelerator, brake), (0.0, 0.0, 0.0));
    assert_eq!(run.metrics.rmsse_kmh, metrics.rmsse_kmh);
    assert_eq!(run.metrics.j2951.iwr_pct, metrics.j2951.iwr_pct);
    assert_eq!(run.metrics.band.events, metrics.band.events);
    // The truck does drive the span: two launches, speeds to 15 km/h.
    let top_kmh = run.trace.speed_mps.iter().copied().fold(0.0, f64::max) * 3.6;
    assert!((12.0..18.0).contains(&top_kmh), "{top_kmh} km/h");
    assert!(
        (0.5..4.0).contains(&run.metrics.rmsse_kmh),
        "{}",
        run.metrics.rmsse_kmh
    );
}

#[test]
fn relaying_every_signal_delays_only_the_pedals_and_costs_little() {
    let connected = truck_pid(Exchange::ConnectWherePossible);
    let relayed = truck_pid(Exchange::RelayAll);
    assert_eq!(relayed.relayed.len(), 5, "{:?}", relayed.relayed);
    let speed = largest_difference(&connected.trace.speed_mps, &relayed.trace.speed_mps);
    let rmsse = relayed.metrics.rmsse_kmh - connected.metrics.rmsse_kmh;
    eprintln!(
        "RMSSE connected {:.4} km/h, relayed {:.4} km/h; largest speed difference {:.4} km/h",
        connected.metrics.rmsse_kmh,
        relayed.metrics.rmsse_kmh,
        speed * 3.6
    );
    assert!(speed > 0.0, "the pedals' delay must show");
    assert!(speed * 3.6 < 0.5, "{} km/h", speed * 3.6);
    assert!(rmsse.abs() < 0.05, "{rmsse} km/h");
}

#[test]
fn the_van_pulls_away_and_tracks_through_its_own_units() {
    let closed_loop = ClosedLoop::open(
        &packaged("Driver.fmu"),
        &packaged("test-vehicles/DeliveryVan.fmu"),
        &vehicle_map("deliveryvan.toml"),
    )
    .expect("opens");
    let span = CycleSpan::first(cycle("udds.csv"), 60.0);
    let run = closed_loop
        .run(&span, &DriverSetup::controller("pid"))
        .expect("runs");
    eprintln!(
        "van, UDDS 0-60 s, PID: RMSSE {:.2} km/h, largest error {:.2} km/h, relayed {:?}",
        run.metrics.rmsse_kmh, run.metrics.max_abs_error_kmh, run.relayed
    );
    for signal in ["speed", "accelerator_pedal", "brake_pedal"] {
        assert!(
            run.relayed.iter().any(|r| r.starts_with(signal)),
            "{signal} must be converted: {:?}",
            run.relayed
        );
    }
    let trace = &run.trace;
    let top_kmh = trace.speed_mps.iter().copied().fold(0.0, f64::max) * 3.6;
    let cycle_top_kmh = trace.desired_speed_mps.iter().copied().fold(0.0, f64::max) * 3.6;
    // Reading its km/h as m/s, the driver would hold the van below 14 km/h (a 36 km/h top of the cycle's 0-60 s).
    assert!(
        (top_kmh - cycle_top_kmh).abs() < 0.1 * cycle_top_kmh,
        "top {top_kmh} km/h against the cycle's {cycle_top_kmh} km/h"
    );
    // 1.32 km/h; with the pedals fed per cent into the 0-1 inputs 3.25 km/h (it overspeeds).
    assert!(run.metrics.rmsse_kmh < 2.0, "{}", run.metrics.rmsse_kmh);
    assert!(trace.gear.iter().any(|&g| g >= 2.0), "the van shifts up");
    assert!(
        trace.brake_pct.iter().any(|&b| b > 0.0),
        "the driver brakes"
    );
}

#[test]
fn a_vehicle_that_fails_is_reported_with_the_run_and_its_message() {
    let closed_loop = truck(&map(
        "[parameters]\nfault_stop_kind = \"error\"\nfault_stop_time = 5.0\n",
    ));
    let e = closed_loop
        .run(
            &CycleSpan::first(cycle("arb_transient.csv"), 20.0),
            &DriverSetup::controller("pid"),
        )
        .expect_err("the vehicle fails at 5 s");
    assert!(matches!(e, CalibrationError::Experiment { .. }), "{e}");
    let text = e.to_string();
    eprintln!("{text}");
    for part in [
        "Driver.fmu",
        "Vehicle",
        "arb_transient",
        "pid",
        "t = 5",
        "fmi2Error",
    ] {
        assert!(text.contains(part), "`{part}` missing from: {text}");
    }
}

#[test]
fn the_table_runs_every_setup_on_every_cycle_in_order() {
    let closed_loop = truck(&InterfaceMap::default());
    let setups = [DriverSetup::controller("pid"), pi_ff_human()];
    let spans = [
        CycleSpan::first(cycle("arb_transient.csv"), 30.0),
        CycleSpan::first(cycle("udds.csv"), 40.0),
    ];
    let rows = drive_table(&closed_loop, &setups, &spans).expect("every run");
    eprintln!("{}", table_markdown("Driver.fmu as shipped", &rows));
    let order: Vec<(&str, &str)> = rows
        .iter()
        .map(|r| (r.cycle.as_str(), r.controller.as_str()))
        .collect();
    assert_eq!(
        order,
        [
            ("arb_transient", "pid"),
            ("arb_transient", "pi_ff_human"),
            ("udds", "pid"),
            ("udds", "pi_ff_human"),
        ]
    );
    let alone = closed_loop.run(&spans[1], &setups[1]).expect("runs");
    assert_eq!(
        rows[3].rmsse_kmh, alone.metrics.rmsse_kmh,
        "runs in parallel as alone"
    );
    // pi_ff_human sets human_limits: it must drive differently from pi_ff.
    let pi_ff = closed_loop
        .run(&spans[1], &DriverSetup::controller("pi_ff"))
        .expect("runs");
    assert_ne!(pi_ff.metrics.rmsse_kmh, alone.metrics.rmsse_kmh);
    assert!(matches!(
        setups[1].parameters.last(),
        Some((name, ParameterValue::Boolean(true))) if name == "human_limits"
    ));
}
