//! A model file (or a driver sample time) can no longer make the MPC allocate without limit (issue 16 item 2):
//! a sample time of 1e-9 or 1e6 s, huge state counts and tick ratios beyond the MPC's are refused with a
//! message naming the field, and the MPCs at the corners of the allowed ranges stay small. A global allocator
//! records the largest single request and refuses (as a failed allocation, which aborts the test) anything
//! above [`LIMIT_BYTES`], so a regression shows as a failure here, not as a machine out of memory. (One test
//! in this binary, so that no other test allocates meanwhile.)

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use driver_model::mpc::MAX_TICKS_PER_SAMPLE;
use driver_model::{
    mpc::MpcSettings, CommonSettings, ControllerKind, Driver, DriverInputs, DriverSettings,
    IdentifiedModel, PREVIEW_POINTS,
};

/// Largest single allocation allowed in this binary [bytes]: far above what any MPC at the bounds needs.
const LIMIT_BYTES: usize = 64 << 20;

static LARGEST: AtomicUsize = AtomicUsize::new(0);

struct BoundedAllocator;

// SAFETY: every call within the limit is passed on unchanged to the system allocator; one beyond it gets
// null, which `GlobalAlloc` allows (the caller then reports the failed allocation).
unsafe impl GlobalAlloc for BoundedAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        if layout.size() > LIMIT_BYTES {
            return std::ptr::null_mut();
        }
        // SAFETY: the caller's contract for `alloc` is passed on as is.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        if layout.size() > LIMIT_BYTES {
            return std::ptr::null_mut();
        }
        // SAFETY: as for `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System` with this layout (see `alloc`).
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: BoundedAllocator = BoundedAllocator;

fn shipped_model() -> IdentifiedModel {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fmu-vehicle/resources/simplified_model.json");
    IdentifiedModel::load(&path).expect("the shipped model file loads")
}

fn mpc(sample_time_s: f64) -> DriverSettings {
    DriverSettings {
        controller: ControllerKind::Mpc,
        // A preview long enough for the reaction time rounded up to a whole sample of up to 1 s.
        common: CommonSettings {
            sample_time_s,
            preview_step_s: 1.0,
            ..CommonSettings::DEFAULT
        },
        ..DriverSettings::default()
    }
}

/// The refusal of `model` by `Driver::with_prediction_model`, as text.
fn refusal(settings: DriverSettings, model: &IdentifiedModel) -> String {
    match Driver::with_prediction_model(settings, model) {
        Ok(_) => panic!("the MPC was built"),
        Err(e) => e.to_string(),
    }
}

/// A few samples of a built MPC: it runs, and its pedals are within 0-100 %.
fn runs(mut driver: Driver) {
    let inputs = DriverInputs {
        desired_speed_mps: 10.0,
        desired_speed_ahead_mps: [10.0; PREVIEW_POINTS],
        speed_mps: 5.0,
        gear: 4,
        engine_speed_rpm: 1200.0,
    };
    for _ in 0..5 {
        let out = driver.sample(&inputs);
        assert!((0.0..=100.0).contains(&out.accelerator_pedal_pct));
        assert!((0.0..=100.0).contains(&out.brake_pedal_pct));
    }
}

#[test]
fn model_files_and_sample_times_at_and_beyond_the_bounds_never_allocate_without_limit() {
    let shipped = shipped_model();

    // Extreme sample times in the file: refused when read, naming the field ...
    let json = shipped.to_json().unwrap();
    for extreme in ["1e-9", "1000000.0"] {
        let text = json.replacen(
            "\"sample_time_s\": 0.1",
            &format!("\"sample_time_s\": {extreme}"),
            1,
        );
        assert_ne!(text, json);
        let e = IdentifiedModel::from_json(&text).unwrap_err();
        assert_eq!(e.field, "sample_time_s", "{extreme}: {e}");
    }
    // ... and by the MPC when given a model that was never read from a file.
    for sample_time_s in [1e-9, 1e6] {
        let mut model = shipped.clone();
        model.sample_time_s = sample_time_s;
        let text = refusal(mpc(0.02), &model);
        assert!(
            text.contains("model_file") && text.contains("sample_time_s"),
            "{sample_time_s}: {text}"
        );
    }

    // Huge state counts: refused before the matrices are walked.
    let mut model = shipped.clone();
    model.linear.a = vec![Vec::new(); 100_000];
    let text = refusal(mpc(0.02), &model);
    assert!(
        text.contains("linear.a") && text.contains("at most"),
        "{text}"
    );

    // A model sample of 10 s (the file's longest) in 1 ms driver samples: 10 000 ticks per model sample, more
    // than the MPC takes; refused naming the driver's sample time.
    let mut slow = shipped.clone();
    slow.sample_time_s = 10.0;
    let text = refusal(mpc(0.001), &slow);
    assert!(
        text.contains("parameter `sample_time`")
            && text.contains(&MAX_TICKS_PER_SAMPLE.to_string()),
        "{text}"
    );

    // The corners that are allowed build and run: 10 s model samples in 20 ms driver samples (500 ticks per
    // model sample), and 1 ms model samples in 1 s driver samples (1000 ticks per driver sample).
    runs(Driver::with_prediction_model(mpc(0.02), &slow).expect("10 s model, 20 ms driver"));
    let mut fast = shipped.clone();
    fast.sample_time_s = 1e-3;
    // (A 4 s horizon holds 4 samples of 1 s: 4 moves at most.)
    let one_second = DriverSettings {
        mpc: MpcSettings {
            control_moves: 4,
            ..mpc(1.0).mpc
        },
        ..mpc(1.0)
    };
    runs(Driver::with_prediction_model(one_second, &fast).expect("1 ms model, 1 s driver"));

    let largest = LARGEST.load(Ordering::Relaxed);
    assert!(
        largest <= LIMIT_BYTES,
        "the largest single allocation asked for {largest} bytes"
    );
    eprintln!("largest single allocation: {largest} bytes");
}
