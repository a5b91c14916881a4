//! FMI 2.0 `modelDescription.xml`: the types, the reader and its checks are `fmi-schema`'s, the same ones the
//! FMI layer writes with; the host re-exports them so that `fmi_host::model_description::*` names every type
//! a master's user meets.

pub use fmi_schema::*;
