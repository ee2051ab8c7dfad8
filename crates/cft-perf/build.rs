//! Compiles the generated C export of the dynamics (csrc/dynamics_cse.c, written by
//! tools/dynamics_codegen.py) with -O2 and links it into the crate, for the benchmark that
//! compares it with cft-model's `forward_dynamics`.
//!
//! (The native loop links both models into one executable; their rlibs define no fmi2*
//! symbols, since `fmi_runtime::export_fmi2!` is behind the FMU crates' feature `export`,
//! which only fmu-pack turns on.)

fn main() {
    println!("cargo:rerun-if-changed=csrc/dynamics_cse.c");
    cc::Build::new()
        .file("csrc/dynamics_cse.c")
        .opt_level(2)
        .flag_if_supported("-std=c99")
        .warnings(true)
        .compile("cft_dynamics_cse");
}
