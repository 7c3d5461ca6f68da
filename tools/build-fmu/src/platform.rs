//! The platforms an FMU carries binaries for, and the folder each goes into.
//!
//! FMI 2.0 (section 2.1.13) names `win32`, `win64`, `linux32`, `linux64`, `darwin32` and
//! `darwin64`, and nothing for ARM. Importers of FMI 2 FMUs look in the folder of their bitness,
//! whatever the architecture: FMPy 0.3.32 (`fmpy/__init__.py` sets `platform = 'linux' + '64'`
//! for `machine()` in {aarch64, arm64}; `_FMU.__init__` in `fmpy/fmi1.py`, which `FMU2Slave`
//! inherits, loads `binaries/<platform>/<modelIdentifier>.so`) and the Reference FMUs' fmusim
//! (`FMIPlatformBinaryPath` in `src/FMI.c` uses `FMI_PLATFORM`, i.e. "linux" "64", for FMI < 3,
//! and the platform tuple `FMI_PLATFORM_TUPLE` = "aarch64-linux" only for FMI 3) both look in
//! `binaries/linux64/` on aarch64 Linux. That folder holds the x86-64 library, which every
//! x86-64 importer needs, so the aarch64 library cannot go there too.
//!
//! It goes into `binaries/aarch64-linux/`: the FMI 3.0 platform tuple `<arch>-<system>`, the
//! name both tools compute for the same machine (FMPy's `platform_tuple`, fmusim's
//! `FMI_PLATFORM_TUPLE`) and look in for FMI 3 FMUs. On aarch64 an importer is pointed at it
//! (FMPy: `FMU2Slave(..., libraryPath=...)`); `platforms/fmi_host.c` loads it from there.

use object::{Architecture, BinaryFormat};

/// A platform of the FMU's `binaries/` folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Platform {
    /// x86-64 Linux, `binaries/linux64/`: built by the cargo that runs the packager, for the
    /// host (so `cargo build-fmu` must run on x86-64 Linux).
    Linux64,
    /// x86-64 Windows, `binaries/win64/`: `x86_64-pc-windows-gnu`, a DLL linked by MinGW-w64.
    Win64,
    /// aarch64 Linux (glibc), `binaries/aarch64-linux/`: `aarch64-unknown-linux-gnu`.
    Aarch64Linux,
}

impl Platform {
    /// The platforms `--all-platforms` adds to linux64, in archive order.
    pub const CROSS: [Platform; 2] = [Platform::Win64, Platform::Aarch64Linux];

    /// The folder under `binaries/`.
    pub fn folder(self) -> &'static str {
        match self {
            Platform::Linux64 => "linux64",
            Platform::Win64 => "win64",
            Platform::Aarch64Linux => "aarch64-linux",
        }
    }

    /// The shared library's extension (without the dot).
    pub fn extension(self) -> &'static str {
        match self {
            Platform::Linux64 | Platform::Aarch64Linux => "so",
            Platform::Win64 => "dll",
        }
    }

    /// The Rust target triple of a cross build (`None` for linux64, the host build).
    pub fn target(self) -> Option<&'static str> {
        match self {
            Platform::Linux64 => None,
            Platform::Win64 => Some("x86_64-pc-windows-gnu"),
            Platform::Aarch64Linux => Some("aarch64-unknown-linux-gnu"),
        }
    }

    /// The C compiler that links a cross build (a Debian package of `scripts/cross-setup`).
    pub fn linker(self) -> Option<&'static str> {
        match self {
            Platform::Linux64 => None,
            Platform::Win64 => Some("x86_64-w64-mingw32-gcc"),
            Platform::Aarch64Linux => Some("aarch64-linux-gnu-gcc"),
        }
    }

    /// The file cargo writes for the cdylib `lib_name`: `lib<name>.so` or `<name>.dll`.
    pub fn cargo_file_name(self, lib_name: &str) -> String {
        match self {
            Platform::Win64 => format!("{lib_name}.dll"),
            _ => format!("lib{lib_name}.so"),
        }
    }

    /// The library's path inside the FMU.
    pub fn fmu_path(self, model_identifier: &str) -> String {
        format!(
            "binaries/{}/{model_identifier}.{}",
            self.folder(),
            self.extension()
        )
    }

    /// What the platform's library is: an ELF shared object or a PE DLL, for which machine.
    pub fn binary(self) -> (BinaryFormat, Architecture) {
        match self {
            Platform::Linux64 => (BinaryFormat::Elf, Architecture::X86_64),
            Platform::Aarch64Linux => (BinaryFormat::Elf, Architecture::Aarch64),
            Platform::Win64 => (BinaryFormat::Pe, Architecture::X86_64),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names() {
        assert_eq!(Platform::Linux64.fmu_path("M"), "binaries/linux64/M.so");
        assert_eq!(Platform::Win64.fmu_path("M"), "binaries/win64/M.dll");
        assert_eq!(
            Platform::Aarch64Linux.fmu_path("M"),
            "binaries/aarch64-linux/M.so"
        );
        assert_eq!(Platform::Win64.cargo_file_name("m_x"), "m_x.dll");
        assert_eq!(Platform::Aarch64Linux.cargo_file_name("m_x"), "libm_x.so");
        for p in Platform::CROSS {
            assert!(p.target().is_some() && p.linker().is_some(), "{p:?}");
        }
        assert_eq!(Platform::Linux64.target(), None);
    }
}
