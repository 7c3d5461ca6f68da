//! The check of a win64 DLL before it goes into an FMU, read with MinGW-w64's
//! `x86_64-w64-mingw32-objdump -p` (installed with the cross linker by `scripts/cross-setup`):
//! a PE32+ x86-64 DLL that exports every FMI 2.0 Co-Simulation function and imports only
//! Windows system DLLs, so that it loads on a Windows machine with nothing else installed (no
//! `libgcc_s_seh-1.dll`, `libwinpthread-1.dll` or a MinGW C runtime next to it).

use crate::elf::missing_of;
use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

/// The objdump of the MinGW-w64 binutils.
pub const OBJDUMP: &str = "x86_64-w64-mingw32-objdump";

/// What `objdump -p` tells of a PE file.
#[derive(Debug, Default, PartialEq, Eq)]
pub struct PeInfo {
    /// objdump's file format, `pei-x86-64` for a PE32+ x86-64 image.
    pub format: String,
    /// Whether the characteristics include `DLL`.
    pub dll: bool,
    /// The names of the export table.
    pub exports: BTreeSet<String>,
    /// The DLLs of the import tables, as written.
    pub imports: Vec<String>,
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

/// Parse the text of `objdump -p <file>`.
pub fn parse_objdump(text: &str) -> PeInfo {
    let mut info = PeInfo::default();
    let mut in_names = false;
    for line in text.lines() {
        let trimmed = line.trim();
        if let Some((_, format)) = line.split_once("file format ") {
            info.format = format.trim().to_string();
        } else if trimmed == "DLL" {
            info.dll = true;
        } else if let Some(dll) = trimmed.strip_prefix("DLL Name:") {
            info.imports.push(dll.trim().to_string());
        } else if trimmed == "[Ordinal/Name Pointer] Table" {
            in_names = true;
        } else if in_names {
            // "[   0] fmi2CancelStep"; the table ends at the first other line.
            match trimmed.strip_prefix('[').and_then(|r| r.split_once(']')) {
                Some((index, name)) if index.trim().parse::<u32>().is_ok() => {
                    info.exports.insert(name.trim().to_string());
                }
                _ => in_names = false,
            }
        }
    }
    info
}

/// What is wrong with a DLL described by `info`, if anything.
pub fn problems(info: &PeInfo) -> Option<String> {
    if info.format != "pei-x86-64" {
        return Some(format!(
            "file format `{}`, not a PE32+ x86-64 image (pei-x86-64)",
            info.format
        ));
    }
    if !info.dll {
        return Some("not a DLL (no DLL characteristic)".into());
    }
    let missing = missing_of(&info.exports);
    if !missing.is_empty() {
        return Some(format!(
            "it does not export {} of the FMI 2.0 Co-Simulation functions ({}{})",
            missing.len(),
            missing[..missing.len().min(5)].join(", "),
            if missing.len() > 5 { ", ..." } else { "" }
        ));
    }
    let foreign: Vec<&str> = info
        .imports
        .iter()
        .map(String::as_str)
        .filter(|d| !is_system_dll(d))
        .collect();
    if !foreign.is_empty() {
        return Some(format!(
            "it imports {}, not Windows system DLLs: a Windows machine without MinGW does not \
             have them",
            foreign.join(", ")
        ));
    }
    None
}

/// Run `objdump -p` on `dll`: its text, or why it could not be had.
pub fn objdump(dll: &Path) -> Result<String, String> {
    let out = Command::new(OBJDUMP)
        .arg("-p")
        .arg(dll)
        .output()
        .map_err(|e| format!("cannot run `{OBJDUMP} -p` ({e}); run scripts/cross-setup"))?;
    if !out.status.success() {
        return Err(format!(
            "`{OBJDUMP} -p` failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Check the DLL at `dll`: `Err` says what is wrong.
pub fn check_dll(dll: &Path) -> Result<(), String> {
    match problems(&parse_objdump(&objdump(dll)?)) {
        Some(p) => Err(p),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::elf::FMI2_CS_FUNCTIONS;

    /// The shape of binutils 2.40's `objdump -p` of a DLL (abridged).
    fn objdump_text(exports: &[&str], imports: &[&str]) -> String {
        let mut t = String::from(
            "\nm.dll:     file format pei-x86-64\n\nCharacteristics 0x2226\n\texecutable\n\
             \tlarge address aware\n\tDLL\n\nThe Import Tables (interpreted .idata section \
             contents)\n",
        );
        for d in imports {
            t += &format!(
                "\tDLL Name: {d}\n\tvma:  Hint/Ord Member-Name Bound-To\n\t10e1c  1 f\n\n"
            );
        }
        t += "Export Address Table -- Ordinal Base 1\n\t[   0] +base[   1] 2faf0 Export RVA\n\n\
              [Ordinal/Name Pointer] Table\n";
        for (i, e) in exports.iter().enumerate() {
            t += &format!("\t[{i:4}] {e}\n");
        }
        t + "\nThe Function Table (interpreted .pdata section contents)\nvma: Begin End\n"
    }

    #[test]
    fn reads_exports_and_imports() {
        let info = parse_objdump(&objdump_text(
            &["fmi2DoStep", "fmi2Reset"],
            &["KERNEL32.dll", "msvcrt.dll"],
        ));
        assert_eq!(info.format, "pei-x86-64");
        assert!(info.dll);
        assert_eq!(
            info.exports.iter().collect::<Vec<_>>(),
            ["fmi2DoStep", "fmi2Reset"]
        );
        assert_eq!(info.imports, ["KERNEL32.dll", "msvcrt.dll"]);
    }

    #[test]
    fn a_complete_dll_of_system_imports_passes() {
        let std_imports = [
            "KERNEL32.dll",
            "msvcrt.dll",
            "ntdll.dll",
            "USERENV.dll",
            "WS2_32.dll",
            "api-ms-win-core-synch-l1-2-0.dll",
            "bcryptprimitives.dll",
        ];
        let info = parse_objdump(&objdump_text(&FMI2_CS_FUNCTIONS, &std_imports));
        assert_eq!(problems(&info), None);
    }

    #[test]
    fn names_what_is_wrong() {
        let p = |e: &[&str], i: &[&str]| problems(&parse_objdump(&objdump_text(e, i))).unwrap();
        let e = p(&FMI2_CS_FUNCTIONS, &["KERNEL32.dll", "libgcc_s_seh-1.dll"]);
        assert!(
            e.contains("imports libgcc_s_seh-1.dll, not Windows system DLLs"),
            "{e}"
        );
        let e = p(&["fmi2DoStep"], &["KERNEL32.dll"]);
        assert!(e.contains("does not export 33 of the FMI 2.0"), "{e}");
        let e = problems(&parse_objdump("x.so:     file format elf64-x86-64\n")).unwrap();
        assert!(e.contains("not a PE32+ x86-64 image"), "{e}");
        assert!(is_system_dll("kernel32.DLL") && !is_system_dll("libwinpthread-1.dll"));
    }
}
