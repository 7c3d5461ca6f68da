//! The check of a built library before it goes into an FMU, read with the `object` crate (no
//! external tool, on any host): an ELF shared object of the platform's machine (x86-64 for
//! linux64, AArch64 for aarch64-linux) or a PE32+ x86-64 DLL (win64), exporting every FMI 2.0
//! Co-Simulation function (an importer, FMPy among them, refuses a library that lacks one, and a
//! library built with the model crate's `fmu-exports` feature off exports none). A DLL must
//! import only Windows system DLLs, so that it loads on a Windows machine with nothing else
//! installed (no `libgcc_s_seh-1.dll`, `libwinpthread-1.dll` or MinGW C runtime next to it).
//!
//! `cargo build-fmu inspect FILE...` prints what [`Library::read`] finds ([`Library::describe`]),
//! for the tests of tests/python and tests/platforms.

use object::{Architecture, BinaryFormat, Export, ExportFlags, NameOrOrdinal, Object, ObjectKind};
use std::collections::BTreeSet;

/// Every function of the FMI 2.0 common and Co-Simulation API.
pub use fmi2::ffi::FUNCTIONS as FMI2_CS_FUNCTIONS;

/// What a library file is, read from its headers and dynamic tables.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Library {
    /// ELF or PE (COFF for a bare object file).
    pub format: BinaryFormat,
    /// The machine.
    pub architecture: Architecture,
    /// Whether the file is little-endian (every platform of the FMU is).
    pub little_endian: bool,
    /// A shared library is [`ObjectKind::Dynamic`]: ELF type ET_DYN, or a PE with the DLL
    /// characteristic.
    pub kind: ObjectKind,
    /// The exported functions: ELF, the defined global and weak functions of the dynamic symbol
    /// table with default or protected visibility; PE, the names of the export table.
    pub exports: BTreeSet<String>,
    /// The libraries it loads, as written: ELF `DT_NEEDED`, PE the imported (and delay-loaded)
    /// DLLs.
    pub needed: Vec<String>,
    /// The versions of the imported symbols, e.g. `GLIBC_2.2.5` (ELF only).
    pub versions: BTreeSet<String>,
}

/// The DLLs every Windows since 7 has in System32, that Rust's std (windows-gnu) imports, and a
/// few more of the same kind. `api-ms-win-*` API sets are system DLLs too.
const SYSTEM_DLLS: &[&str] = &[
    "advapi32.dll",
    "bcrypt.dll",
    "bcryptprimitives.dll",
    "kernel32.dll",
    "msvcrt.dll",
    "ntdll.dll",
    "ole32.dll",
    "shell32.dll",
    "ucrtbase.dll",
    "user32.dll",
    "userenv.dll",
    "ws2_32.dll",
];

/// Whether `dll` is a Windows system DLL (case-insensitive, as Windows resolves them).
pub fn is_system_dll(dll: &str) -> bool {
    let dll = dll.to_ascii_lowercase();
    dll.starts_with("api-ms-win-") || SYSTEM_DLLS.contains(&dll.as_str())
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// The name of `e` if it is an exported function (see [`Library::exports`]).
fn exported_function(e: &Export<'_>) -> Option<String> {
    use object::elf::{STT_FUNC, STT_GNU_IFUNC, STV_DEFAULT, STV_PROTECTED};
    if let ExportFlags::Elf {
        st_info, st_other, ..
    } = e.flags()
    {
        let (ty, vis) = (st_info.st_type(), st_other.visibility());
        let function = ty == STT_FUNC || ty == STT_GNU_IFUNC;
        let visible = vis == STV_DEFAULT || vis == STV_PROTECTED;
        if !(function && visible) {
            return None;
        }
    }
    match e.name() {
        NameOrOrdinal::Name(n) => Some(text(n)),
        NameOrOrdinal::Ordinal(_) => None,
    }
}

/// A name for an architecture in messages: the platform's spelling for ours.
fn machine(a: Architecture) -> String {
    match a {
        Architecture::X86_64 => "x86-64".into(),
        Architecture::Aarch64 => "aarch64".into(),
        other => format!("{other:?}"),
    }
}

/// A name for a format in messages.
fn format_name(f: BinaryFormat) -> String {
    match f {
        BinaryFormat::Elf => "ELF".into(),
        BinaryFormat::Pe => "PE".into(),
        other => format!("{other:?}"),
    }
}

/// A name for a kind of file in messages.
fn kind_name(k: ObjectKind) -> &'static str {
    match k {
        ObjectKind::Dynamic => "shared library",
        ObjectKind::Executable => "executable",
        ObjectKind::Relocatable => "relocatable object file",
        ObjectKind::Core => "core dump",
        _ => "file of unknown kind",
    }
}

impl Library {
    /// Read the library `bytes`: `Err` says why it is none.
    pub fn read(bytes: &[u8]) -> Result<Library, String> {
        let file =
            object::File::parse(bytes).map_err(|e| format!("not an ELF or PE file ({e})"))?;
        let bad = |what: &'static str| move |e: object::Error| format!("unreadable {what} ({e})");
        let mut exports = BTreeSet::new();
        for e in file.exports().map_err(bad("export table"))? {
            exports.extend(exported_function(&e.map_err(bad("export"))?));
        }
        let mut needed = Vec::new();
        for l in file.import_libraries().map_err(bad("import table"))? {
            needed.push(text(l.map_err(bad("needed library"))?.name()));
        }
        let mut versions = BTreeSet::new();
        for i in file.imports().map_err(bad("import table"))? {
            if let object::ImportFlags::Elf {
                version: Some(v), ..
            } = i.map_err(bad("import"))?.flags()
            {
                versions.insert(text(v));
            }
        }
        Ok(Library {
            format: file.format(),
            architecture: file.architecture(),
            little_endian: file.is_little_endian(),
            kind: file.kind(),
            exports,
            needed,
            versions,
        })
    }

    /// The FMI 2.0 Co-Simulation functions this library does not export (empty: all there).
    pub fn missing_fmi2_functions(&self) -> Vec<&'static str> {
        FMI2_CS_FUNCTIONS
            .iter()
            .copied()
            .filter(|f| !self.exports.contains(*f))
            .collect()
    }

    /// Check that this is a library of `format` for `architecture` that an importer can load:
    /// `Err` says every problem found.
    pub fn check(&self, format: BinaryFormat, architecture: Architecture) -> Result<(), String> {
        let want = match format {
            BinaryFormat::Pe => "a PE DLL",
            _ => "an ELF shared object",
        };
        if self.format != format {
            return Err(format!(
                "{} file, not {want}",
                match self.format {
                    BinaryFormat::Elf => "an ELF".to_string(),
                    f => format!("a {}", format_name(f)),
                }
            ));
        }
        if self.architecture != architecture || !self.little_endian {
            return Err(format!(
                "machine {}{}, not {}",
                machine(self.architecture),
                if self.little_endian {
                    ""
                } else {
                    " big-endian"
                },
                machine(architecture),
            ));
        }
        if self.kind != ObjectKind::Dynamic {
            return Err(format!(
                "{} {}, not {want}",
                format_name(self.format),
                kind_name(self.kind)
            ));
        }
        let mut problems = Vec::new();
        let missing = self.missing_fmi2_functions();
        if !missing.is_empty() {
            problems.push(format!(
                "it does not export {} of the FMI 2.0 Co-Simulation functions ({}{}); was it \
                 built without the crate's `fmu-exports` feature?",
                missing.len(),
                missing[..missing.len().min(5)].join(", "),
                if missing.len() > 5 { ", ..." } else { "" }
            ));
        }
        if format == BinaryFormat::Pe {
            let foreign: Vec<&str> = self
                .needed
                .iter()
                .map(String::as_str)
                .filter(|d| !is_system_dll(d))
                .collect();
            if !foreign.is_empty() {
                problems.push(format!(
                    "it imports {}, not Windows system DLLs: a Windows machine without MinGW \
                     does not have them",
                    foreign.join(", ")
                ));
            }
        }
        if problems.is_empty() {
            Ok(())
        } else {
            Err(problems.join("; "))
        }
    }

    /// One `key value` line per fact, what `cargo build-fmu inspect` prints: `format`,
    /// `machine`, `kind`, then the `export` lines (sorted), `needed` (in file order) and
    /// `version` (sorted).
    pub fn describe(&self) -> String {
        let mut out = format!(
            "format {}\nmachine {}{}\nkind {}\n",
            format_name(self.format),
            machine(self.architecture),
            if self.little_endian {
                ""
            } else {
                " big-endian"
            },
            kind_name(self.kind)
        );
        for (key, values) in [
            ("export", self.exports.iter().collect::<Vec<_>>()),
            ("needed", self.needed.iter().collect()),
            ("version", self.versions.iter().collect()),
        ] {
            for v in values {
                out += &format!("{key} {v}\n");
            }
        }
        out
    }
}

#[cfg(test)]
pub mod tests {
    use super::*;
    use std::path::{Path, PathBuf};

    /// The library `cargo build-fmu` built for the cargo package `lib_name`; panics with the
    /// command to run when it is missing.
    pub fn built_library(lib_name: &str) -> PathBuf {
        let workspace = crate::workspace_root();
        let p = crate::cargo::target_dir(&crate::cargo::cargo_program(), &workspace)
            .join("fmu/release")
            .join(format!("lib{lib_name}.so"));
        assert!(
            p.is_file(),
            "{} is missing: run `cargo build-fmu` first (./test does)",
            p.display()
        );
        p
    }

    /// A small committed win64 DLL of tools/build-fmu/testdata/ (made from stub_dll.c there).
    pub fn test_dll(name: &str) -> Vec<u8> {
        let p = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("testdata")
            .join(name);
        std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
    }

    /// `elf` with its header's `e_machine` (bytes 18-19, little-endian) set to `machine`.
    pub fn with_elf_machine(mut elf: Vec<u8>, machine: object::elf::Machine) -> Vec<u8> {
        elf[18..20].copy_from_slice(&machine.0.to_le_bytes());
        elf
    }

    const LIBS: [&str; 3] = [
        "manipulator_plant",
        "manipulator_fd",
        "manipulator_fd_system",
    ];

    #[test]
    fn the_built_libraries_export_exactly_the_fmi2_functions_and_need_the_c_runtime() {
        let fmi2: BTreeSet<String> = FMI2_CS_FUNCTIONS.iter().map(|f| f.to_string()).collect();
        for lib in LIBS {
            let l = Library::read(&std::fs::read(built_library(lib)).unwrap()).unwrap();
            assert_eq!(
                (l.format, l.architecture, l.kind, l.little_endian),
                (
                    BinaryFormat::Elf,
                    Architecture::X86_64,
                    ObjectKind::Dynamic,
                    true
                ),
                "{lib}"
            );
            // Exactly: the imports (malloc, memcpy, ...) are not exports.
            assert_eq!(l.exports, fmi2, "{lib}");
            assert!(l.needed.iter().any(|n| n == "libc.so.6"), "{lib}: {l:?}");
            assert!(
                l.versions.iter().any(|v| v.starts_with("GLIBC_2.")),
                "{lib}"
            );
            assert_eq!(l.check(BinaryFormat::Elf, Architecture::X86_64), Ok(()));
            let d = l.describe();
            assert!(d.starts_with("format ELF\nmachine x86-64\nkind shared library\n"));
            assert!(d.contains("\nexport fmi2DoStep\n") && d.contains("\nneeded libc.so.6\n"));
        }
    }

    #[test]
    fn the_machine_and_the_format_must_be_the_platforms() {
        let so = std::fs::read(built_library("manipulator_fd")).unwrap();
        let x86 = Library::read(&so).unwrap();
        assert_eq!(
            x86.check(BinaryFormat::Elf, Architecture::Aarch64),
            Err("machine x86-64, not aarch64".into())
        );
        assert_eq!(
            x86.check(BinaryFormat::Pe, Architecture::X86_64),
            Err("an ELF file, not a PE DLL".into())
        );
        let arm = Library::read(&with_elf_machine(so, object::elf::EM_AARCH64)).unwrap();
        assert_eq!(arm.architecture, Architecture::Aarch64);
        assert_eq!(arm.check(BinaryFormat::Elf, Architecture::Aarch64), Ok(()));
        let e = arm
            .check(BinaryFormat::Elf, Architecture::X86_64)
            .unwrap_err();
        assert!(e.starts_with("machine aarch64, not x86-64"), "{e}");
    }

    #[test]
    fn rejects_what_is_not_an_fmu_library() {
        let e = Library::read(b"#!/bin/sh\n").unwrap_err();
        assert!(e.starts_with("not an ELF or PE file"), "{e}");
        let so = std::fs::read(built_library("manipulator_plant")).unwrap();
        assert!(Library::read(&so[..so.len() / 2]).is_err(), "truncated");
        // This test program: an ELF of the right machine without a single fmi2 function.
        let exe = Library::read(&std::fs::read(std::env::current_exe().unwrap()).unwrap()).unwrap();
        let e = exe
            .check(BinaryFormat::Elf, Architecture::X86_64)
            .unwrap_err();
        assert!(
            e.contains("does not export 34 of the FMI 2.0 Co-Simulation functions")
                && e.contains("(fmi2GetTypesPlatform, fmi2GetVersion, fmi2SetDebugLogging, ")
                && e.contains("`fmu-exports` feature"),
            "{e}"
        );
    }

    #[test]
    fn a_complete_dll_of_system_imports_passes() {
        let dll = Library::read(&test_dll("fmi2_stub.dll")).unwrap();
        assert_eq!(
            (dll.format, dll.architecture, dll.kind),
            (BinaryFormat::Pe, Architecture::X86_64, ObjectKind::Dynamic)
        );
        assert_eq!(dll.missing_fmi2_functions(), Vec::<&str>::new());
        assert_eq!(dll.exports.len(), FMI2_CS_FUNCTIONS.len());
        assert_eq!(dll.needed, ["KERNEL32.dll"]);
        assert_eq!(dll.check(BinaryFormat::Pe, Architecture::X86_64), Ok(()));
        assert_eq!(
            dll.check(BinaryFormat::Elf, Architecture::X86_64),
            Err("a PE file, not an ELF shared object".into())
        );
    }

    #[test]
    fn a_dll_names_every_problem() {
        let dll = Library::read(&test_dll("foreign_import.dll")).unwrap();
        assert_eq!(dll.exports.iter().collect::<Vec<_>>(), ["fmi2DoStep"]);
        assert_eq!(dll.needed, ["libwinpthread-1.dll"]);
        let e = dll
            .check(BinaryFormat::Pe, Architecture::X86_64)
            .unwrap_err();
        assert!(e.contains("does not export 33 of the FMI 2.0"), "{e}");
        assert!(
            e.contains("; it imports libwinpthread-1.dll, not Windows system DLLs"),
            "{e}"
        );
        assert!(is_system_dll("kernel32.DLL") && is_system_dll("api-ms-win-core-synch-l1-2-0.dll"));
        assert!(!is_system_dll("libgcc_s_seh-1.dll"));
    }
}
