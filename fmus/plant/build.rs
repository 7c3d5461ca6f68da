//! The chain plant's FMU binary (feature `chain-fmu-exports`) has N = `MANIPULATOR_JOINTS`
//! joints, read at compile time: rebuild when it changes.

fn main() {
    println!("cargo:rerun-if-env-changed=MANIPULATOR_JOINTS");
}
