//! Compiles the generated C export of the dynamics (csrc/dynamics_cse.c, written by
//! tools/dynamics_codegen.py) with -O2 and links it into the crate, for the benchmark that
//! compares it with cft-model's `forward_dynamics`.
//!
//! It also lets the linker accept the fmi2* functions twice: `fmu-plant` and
//! `fmu-controller` both export the FMI C API (`fmi2_slave::export_fmi2!`) from their rlibs,
//! and the native loop links both models into one executable. Nothing here calls those
//! symbols by name (the FMI loops load the packaged .so files with dlopen, whose own
//! definitions dlsym finds), so which copy the linker keeps does not matter.

fn main() {
    println!("cargo:rerun-if-changed=csrc/dynamics_cse.c");
    println!("cargo:rustc-link-arg=-Wl,--allow-multiple-definition");
    cc::Build::new()
        .file("csrc/dynamics_cse.c")
        .opt_level(2)
        .flag_if_supported("-std=c99")
        .warnings(true)
        .compile("cft_dynamics_cse");
}
