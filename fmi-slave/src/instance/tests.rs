use super::*;
use crate::model::{DefaultExperiment, ModelInfo};

/// The least model there is: for the header checks, which read nothing else.
struct Tiny;

impl SlaveModel for Tiny {
    const INFO: ModelInfo = ModelInfo {
        model_name: "Tiny",
        model_identifier: "Tiny",
        description: "",
        author: "",
        version: "1",
        license: "MIT",
        default_experiment: DefaultExperiment {
            start_time_s: 0.0,
            stop_time_s: 1.0,
            step_size_s: 0.1,
        },
        enum_types: &[],
    };
    const TIMING: StepTiming = StepTiming::CompleteSteps;
    fn variables() -> &'static [Variable<Self>] {
        &[]
    }
    fn instantiate(_: &InstanceContext) -> Result<Self, String> {
        Ok(Tiny)
    }
    fn exit_initialization(&mut self, _: &Log<'_>) -> Result<(), String> {
        Ok(())
    }
    fn step_size_s(&self) -> f64 {
        0.1
    }
    fn step(&mut self, _: &Log<'_>) -> Result<(), StepError> {
        Ok(())
    }
}

fn accepted(mut header: Header) -> bool {
    let c = std::ptr::addr_of_mut!(header).cast::<std::ffi::c_void>();
    // SAFETY: `c` points at a whole header; the result is only compared, never dereferenced.
    unsafe { instance_ptr::<Tiny>(c) }.is_some()
}

#[test]
fn only_a_header_of_this_model_and_this_library_is_accepted() {
    let ours = Instance::<Tiny>::header();
    assert!(accepted(ours));
    // Another build of the same model in the same process: same magic and tag, another library image.
    assert!(!accepted(Header {
        image: ours.image ^ 0x10,
        ..ours
    }));
    assert!(!accepted(Header {
        model: ours.model ^ 1,
        ..ours
    }));
    // A freed instance, and one of an older build of this layer (its magic alone, "FMI2SLAV").
    assert!(!accepted(Header { magic: 0, ..ours }));
    assert!(!accepted(Header {
        magic: 0x464d_4932_534c_4156,
        ..ours
    }));
}

#[test]
fn file_uris_of_every_common_form_give_the_folder() {
    assert_eq!(
        path_from_file_uri("file:///tmp/a%20b/resources"),
        Some(PathBuf::from("/tmp/a b/resources"))
    );
    assert_eq!(
        path_from_file_uri("file:/tmp/r"),
        Some(PathBuf::from("/tmp/r"))
    );
    assert_eq!(
        path_from_file_uri("file://localhost/tmp/r"),
        Some(PathBuf::from("/tmp/r"))
    );
    assert_eq!(path_from_file_uri("http://x/tmp"), None);
    assert_eq!(path_from_file_uri("file://otherhost/tmp"), None);
}

#[test]
fn windows_drive_paths_lose_the_slash_before_the_drive_letter() {
    use super::pointers::without_slash_before_drive;
    assert_eq!(
        without_slash_before_drive("/C:/Users/a b/resources"),
        "C:/Users/a b/resources"
    );
    assert_eq!(without_slash_before_drive("/d:"), "d:");
    assert_eq!(without_slash_before_drive("/tmp/r"), "/tmp/r");
    assert_eq!(without_slash_before_drive("/C:x"), "/C:x");
    assert_eq!(without_slash_before_drive("/ab:/x"), "/ab:/x");
    if cfg!(windows) {
        assert_eq!(
            path_from_file_uri("file:///C%3A/Temp/fmu/resources"),
            Some(PathBuf::from("C:/Temp/fmu/resources"))
        );
    }
}

#[test]
fn communication_points_match_with_fmpy_like_rounding() {
    assert!(is_close(0.1, 0.04999999999999999 + 0.05));
    assert!(is_close(86_400.0, 86_400.0 + 1e-6));
    assert!(!is_close(1.0, 1.001));
}
