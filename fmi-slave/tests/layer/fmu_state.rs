//! FMU state: save, restore, serialize, and the refusal of states no master could have saved.

use super::*;

// ---- FMU state ------------------------------------------------------------------------------------------

fn get_state<M: SlaveModel>(h: &Handle<M>) -> sys::fmi2FMUstate {
    let mut state: sys::fmi2FMUstate = ptr::null_mut();
    // SAFETY: live instance, one output slot.
    let status = unsafe { api::get_fmu_state::<M>(h.c, &mut state) };
    assert_eq!(status, OK, "{:?}", h.errors());
    state
}

fn serialize<M: SlaveModel>(h: &Handle<M>, state: sys::fmi2FMUstate) -> Vec<u8> {
    let mut size = 0;
    // SAFETY: live instance, one output slot, then a buffer of the size it gave.
    unsafe {
        assert_eq!(
            api::serialized_fmu_state_size::<M>(h.c, state, &mut size),
            OK
        );
        let mut bytes = vec![0u8; size];
        assert_eq!(
            api::serialize_fmu_state::<M>(h.c, state, bytes.as_mut_ptr().cast(), size),
            OK
        );
        bytes
    }
}

fn deserialize<M: SlaveModel>(h: &Handle<M>, bytes: &[u8]) -> (sys::fmi2Status, sys::fmi2FMUstate) {
    let mut state: sys::fmi2FMUstate = ptr::null_mut();
    // SAFETY: live instance, a buffer of `len` bytes, one output slot.
    let status = unsafe {
        api::deserialize_fmu_state::<M>(h.c, bytes.as_ptr().cast(), bytes.len(), &mut state)
    };
    (status, state)
}

fn run_steps(h: &Handle<Physical>, from_s: f64, steps: usize) -> f64 {
    let mut t = from_s;
    for k in 0..steps {
        assert_eq!(h.set_real(&[INPUT], &[((k % 5) as f64) - 1.5]), OK);
        assert_eq!(h.step(t, 0.01), OK);
        t += 0.01;
    }
    t
}

#[test]
fn a_restored_state_repeats_the_run_bit_for_bit() {
    let h = Handle::<Physical>::new("rollback", false);
    h.init(None);
    let t1 = run_steps(&h, 0.0, 50);
    let saved = get_state(&h);
    let t2 = run_steps(&h, t1, 70);
    let first = (h.real(SUM).1, h.integer(STEPS).1);
    // SAFETY: live instance, a token it gave.
    assert_eq!(unsafe { api::set_fmu_state::<Physical>(h.c, saved) }, OK);
    assert_eq!(h.integer(STEPS).1, 500, "back at t1");
    let t2_again = run_steps(&h, t1, 70);
    assert_eq!(t2.to_bits(), t2_again.to_bits());
    assert_eq!(
        (h.real(SUM).1.to_bits(), h.integer(STEPS).1),
        (first.0.to_bits(), first.1)
    );
}

#[test]
fn a_serialized_state_restores_in_a_fresh_instance() {
    let h = Handle::<Physical>::new("serialize_from", false);
    h.init(None);
    let t1 = run_steps(&h, 0.0, 40);
    let bytes = serialize(&h, get_state(&h));
    run_steps(&h, t1, 60);
    let expected = h.real(SUM).1;

    let fresh = Handle::<Physical>::new("serialize_into", false);
    let (status, state) = deserialize(&fresh, &bytes);
    assert_eq!(status, OK, "{:?}", fresh.errors());
    // SAFETY: live instance, a token it gave.
    let status = unsafe { api::set_fmu_state::<Physical>(fresh.c, state) };
    assert_eq!(status, OK);
    run_steps(&fresh, t1, 60);
    assert_eq!(fresh.real(SUM).1.to_bits(), expected.to_bits());
}

#[test]
fn corrupted_foreign_and_made_up_states_are_refused_and_change_nothing() {
    let h = Handle::<Physical>::new("bad_states", false);
    h.init(None);
    let t1 = run_steps(&h, 0.0, 30);
    let bytes = serialize(&h, get_state(&h));
    let before = h.real(SUM).1;
    for index in [0, 9, 20, bytes.len() / 2, bytes.len() - 1] {
        let mut corrupted = bytes.clone();
        corrupted[index] ^= 0x40;
        assert_eq!(deserialize(&h, &corrupted).0, ERROR, "flipped byte {index}");
    }
    assert_eq!(
        deserialize(&h, &bytes[..bytes.len() - 3]).0,
        ERROR,
        "truncated"
    );
    assert_eq!(deserialize(&h, b"not a state at all").0, ERROR);
    // The same bytes from another FMU (another GUID) are refused.
    let other = Handle::<Sampled>::new("other_fmu", false);
    let foreign = serialize(&other, get_state(&other));
    assert_eq!(deserialize(&h, &foreign).0, ERROR);
    // A token that is not ours, or was freed, is refused.
    let mut token = get_state(&h);
    // SAFETY: live instances; made-up and freed tokens must be refused without being dereferenced.
    unsafe {
        assert_eq!(
            api::set_fmu_state::<Physical>(h.c, 12345usize as sys::fmi2FMUstate),
            ERROR
        );
        assert_eq!(api::set_fmu_state::<Sampled>(other.c, token), ERROR);
        assert_eq!(api::free_fmu_state::<Physical>(h.c, &mut token), OK);
        assert!(token.is_null());
        let freed = ((token as usize) | 1) as sys::fmi2FMUstate;
        assert_eq!(api::set_fmu_state::<Physical>(h.c, freed), ERROR);
    }
    let errors = h.errors();
    assert!(
        errors.iter().any(|e| e.contains("checksum mismatch")),
        "{errors:?}"
    );
    assert!(
        errors.iter().any(|e| e.contains("another FMU or build")),
        "{errors:?}"
    );
    assert!(
        errors.iter().any(|e| e.contains("not a live state")),
        "{errors:?}"
    );
    // Nothing changed: the run goes on from where it was.
    assert_eq!(h.real(SUM).1.to_bits(), before.to_bits());
    run_steps(&h, t1, 10);
}

/// `bytes` (a Physical state) with its model part edited by `edit`, checksum recomputed.
fn with_model_part(bytes: &[u8], edit: impl FnOnce(&mut Vec<u8>)) -> Vec<u8> {
    fmi_slave::fmu_state::edit_model_part(
        bytes,
        &fmi_slave::guid::<Physical>(),
        Physical::variables().len(),
        edit,
    )
    .unwrap()
}

#[test]
fn a_state_with_a_valid_checksum_but_values_no_master_could_set_is_refused_and_changes_nothing() {
    let h = Handle::<Physical>::new("invalid_values", false);
    h.init(None);
    let t1 = run_steps(&h, 0.0, 30);
    let bytes = serialize(&h, get_state(&h));
    let before = h.real(SUM).1;
    // The counter's state: input, setting, tunable, sum, step size (f64 each), then integers and the label.
    let cases: [(usize, f64, &str); 3] = [
        (8, 99.0, "`setting` = 99 is outside its range [0, 5]"),
        (24, f64::NAN, "`sum` = NaN is not a finite number"),
        (0, f64::INFINITY, "`input` = inf is not a finite number"),
    ];
    for (at, value, message) in cases {
        let edited = with_model_part(&bytes, |model| {
            model[at..at + 8].copy_from_slice(&value.to_le_bytes());
        });
        assert_eq!(deserialize(&h, &edited).0, ERROR, "{message}");
        assert!(
            h.errors().iter().any(|e| e.contains(message)),
            "{message}: {:?}",
            h.errors()
        );
    }
    assert_eq!(
        deserialize(&h, &with_model_part(&bytes, |_| {})).0,
        OK,
        "the state unedited"
    );
    assert_eq!(h.real(SUM).1.to_bits(), before.to_bits(), "nothing changed");
    run_steps(&h, t1, 10);
}

#[test]
fn a_state_whose_step_count_does_not_match_its_time_is_refused() {
    let h = Handle::<Physical>::new("invalid_clock", false);
    h.init(Some(10.0));
    run_steps(&h, 0.0, 30);
    let mut bytes = serialize(&h, get_state(&h));
    // The layer's part: magic, version, GUID length and GUID, state, start, stop flag and stop, time, steps.
    let guid_len = usize::from(u16::from_le_bytes([bytes[10], bytes[11]]));
    let steps_at = 12 + guid_len + 1 + 8 + 1 + 8 + 8;
    assert_eq!(
        u64::from_le_bytes(bytes[steps_at..steps_at + 8].try_into().unwrap()),
        300
    );
    bytes[steps_at..steps_at + 8].copy_from_slice(&5u64.to_le_bytes());
    fmi_slave::fmu_state::reseal(&mut bytes);
    assert_eq!(deserialize(&h, &bytes).0, ERROR);
    assert!(
        h.errors()
            .iter()
            .any(|e| e.contains("step count 5") && e.contains("does not match its time 0.3")),
        "{:?}",
        h.errors()
    );
}
