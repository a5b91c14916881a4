//! `Driver::sample` allocates nothing: a counting global allocator watches the sampling loop of every
//! controller. The MPC allocates only what Clarabel's solve itself allocates (its timers): exactly the programs it
//! solved times what one solve of a bare program allocates. (One test in this binary, so no other test allocates
//! meanwhile.)

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use driver_model::mpc::qp::{upper_index, PedalBounds, PedalQp};
use driver_model::{
    pi_ff::PiFfSettings, ControllerKind, Driver, DriverInputs, DriverSettings, IdentifiedModel,
    PREVIEW_POINTS,
};

struct CountingAllocator;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Only this thread's allocations inside the watched loop count (the test harness has threads of its own).
    static WATCHING: Cell<bool> = const { Cell::new(false) };
}

// SAFETY: every call is passed on unchanged to the system allocator; the counter has no effect on the memory.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if WATCHING.with(Cell::get) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: the caller's contract for `alloc` is passed on as is.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this layout (see `alloc`).
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn inputs(k: usize, speed_mps: f64) -> DriverInputs {
    let desired_mps = if k % 2000 < 1000 { 15.0 } else { 5.0 };
    DriverInputs {
        desired_speed_mps: desired_mps,
        desired_speed_ahead_mps: [desired_mps; PREVIEW_POINTS],
        speed_mps,
        gear: if k % 700 < 25 { 0 } else { 6 },
        engine_speed_rpm: 600.0 + 60.0 * speed_mps,
    }
}

fn next_speed_mps(speed_mps: f64, accelerator_pct: f64, brake_pct: f64) -> f64 {
    (speed_mps + 0.02 * (0.01 * accelerator_pct - 0.05 * brake_pct)).max(0.0)
}

/// What one Clarabel solve of a bare pedal program (8 moves) allocates, after a first solve.
fn allocations_of_one_solve() -> usize {
    let mut qp = PedalQp::new(8, 50);
    let mut p = vec![0.0; 36];
    for j in 0..8 {
        p[upper_index(j, j)] = 2.0;
    }
    qp.set_data(&p, &[-1.0; 8], &PedalBounds::open(8));
    qp.solve();
    // Clarabel's solve, not the active-set warm start's (which would solve the same data again).
    qp.forget_active_set();
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    WATCHING.with(|watching| watching.set(true));
    qp.solve();
    WATCHING.with(|watching| watching.set(false));
    ALLOCATIONS.load(Ordering::Relaxed) - before
}

#[test]
fn sampling_allocates_nothing() {
    for (controller, human_limits) in [
        (ControllerKind::Pid, true),
        (ControllerKind::PiFeedForward, true),
        (ControllerKind::PiFeedForward, false),
    ] {
        let settings = DriverSettings {
            controller,
            pi_ff: PiFfSettings {
                human_limits,
                ..PiFfSettings::DEFAULT
            },
            ..Default::default()
        };
        let mut driver = Driver::new(settings).expect("valid settings");
        let mut speed_mps: f64 = 0.0;
        WATCHING.with(|watching| watching.set(true));
        for k in 0..20_000 {
            let out = driver.sample(&inputs(k, speed_mps));
            speed_mps = next_speed_mps(speed_mps, out.accelerator_pedal_pct, out.brake_pedal_pct);
        }
        WATCHING.with(|watching| watching.set(false));
        assert_eq!(
            ALLOCATIONS.load(Ordering::Relaxed),
            0,
            "{controller:?} allocated while sampling"
        );
    }

    let per_solve = allocations_of_one_solve();
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fmu-vehicle/resources/simplified_model.json");
    let model = IdentifiedModel::load(&path).expect("the shipped model");
    let settings = DriverSettings {
        controller: ControllerKind::Mpc,
        ..Default::default()
    };
    let mut driver = Driver::with_prediction_model(settings, &model).expect("valid settings");
    let mut speed_mps: f64 = 0.0;
    // The first samples fill Clarabel's timer maps; then count.
    for k in 0..50 {
        let out = driver.sample(&inputs(k, speed_mps));
        speed_mps = next_speed_mps(speed_mps, out.accelerator_pedal_pct, out.brake_pedal_pct);
    }
    // Clarabel's solves: the programs the active-set warm start did not solve.
    let clarabel_solves = |driver: &Driver| {
        driver
            .mpc_stats()
            .map_or(0, |s| s.programs_solved - s.programs_certified)
    };
    let solved_before = clarabel_solves(&driver);
    let programs_before = driver.mpc_stats().map_or(0, |s| s.programs_solved);
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    WATCHING.with(|watching| watching.set(true));
    for k in 50..5050 {
        let out = driver.sample(&inputs(k, speed_mps));
        speed_mps = next_speed_mps(speed_mps, out.accelerator_pedal_pct, out.brake_pedal_pct);
    }
    WATCHING.with(|watching| watching.set(false));
    let allocations = ALLOCATIONS.load(Ordering::Relaxed) - before;
    let solved = clarabel_solves(&driver) - solved_before;
    let programs = driver.mpc_stats().map_or(0, |s| s.programs_solved) - programs_before;
    println!(
        "MPC: {allocations} allocations over 5000 samples, {programs} programs, {solved} of them Clarabel's; one \
         bare solve allocates {per_solve}"
    );
    assert!(programs >= 5000);
    assert!(solved > 0, "Clarabel solved none of {programs} programs");
    assert_eq!(
        per_solve, 1,
        "one bare Clarabel solve allocates once (its timers' map), as the README says"
    );
    // Equal, not at most: fewer would mean a solve that allocates differently from a bare one, so the count would
    // no longer tell the MPC's own allocations apart.
    assert_eq!(
        allocations as u64,
        solved * per_solve as u64,
        "the MPC allocated {allocations} times for {solved} solves of {per_solve} allocations each"
    );
}
