"""Python side of the manipulator fault-diagnosis project: the co-simulation master that couples
ManipulatorPlant.fmu and ManipulatorFD.fmu through FMPy, the paper's scenarios, metrics and plots."""
