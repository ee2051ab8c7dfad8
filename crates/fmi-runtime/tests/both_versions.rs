//! One library can export both FMI versions: `export_fmi!` defines the functions of
//! `fmi_runtime::names` for FMI 2.0 and for FMI 3.0 (the names do not clash) over one
//! value-reference index, and both answer.
#![cfg(all(target_os = "linux", any(target_arch = "x86_64", target_arch = "aarch64")))]

#[path = "support_fmi2/mod.rs"]
mod support;

fmi_runtime::export_fmi!(support::oscillator::Oscillator);

#[test]
fn export_fmi_defines_exactly_the_functions_of_both_versions() {
    assert_eq!(FMI2_EXPORTED_FUNCTIONS, fmi_runtime::names::FMI2_FUNCTIONS);
    assert_eq!(FMI3_EXPORTED_FUNCTIONS, fmi_runtime::names::FMI3_FUNCTIONS);
}

#[test]
fn both_versions_answer_from_one_library() {
    // SAFETY: neither function takes an instance.
    let (v2, v3) = unsafe {
        (std::ffi::CStr::from_ptr(fmi2GetVersion()), std::ffi::CStr::from_ptr(fmi3GetVersion()))
    };
    assert_eq!((v2, v3), (c"2.0", c"3.0"));
}
