//! Rebuild the chain FD's cdylib when its number of joints changes (`option_env!` in
//! fmus/fd/src/fmu.rs reads it at compile time).
fn main() {
    println!("cargo:rerun-if-env-changed=MANIPULATOR_JOINTS");
}
