//! A check, without `ldd`/`nm`, that a built library is an ELF shared object of the expected
//! machine (x86-64, or aarch64 for `--all-platforms`) exporting every FMI 2.0 Co-Simulation
//! function: an importer (FMPy among them) refuses a library that lacks one, and a library built
//! with the model crate's `fmu-exports` feature off exports none.

use std::collections::BTreeSet;

/// Every function of the FMI 2.0 common and Co-Simulation API.
pub use fmi2::ffi::FUNCTIONS as FMI2_CS_FUNCTIONS;

/// The `e_machine` of an ELF library.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ElfMachine {
    /// EM_X86_64 (62).
    X86_64,
    /// EM_AARCH64 (183).
    Aarch64,
}

impl ElfMachine {
    fn code(self) -> u16 {
        match self {
            ElfMachine::X86_64 => 62,
            ElfMachine::Aarch64 => 183,
        }
    }

    fn name(self) -> &'static str {
        match self {
            ElfMachine::X86_64 => "x86-64",
            ElfMachine::Aarch64 => "aarch64",
        }
    }
}

fn u16_at(b: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_le_bytes(b.get(at..at + 2)?.try_into().ok()?))
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?))
}

fn u64_at(b: &[u8], at: usize) -> Option<usize> {
    usize::try_from(u64::from_le_bytes(b.get(at..at + 8)?.try_into().ok()?)).ok()
}

/// The names of the defined, default-visibility global or weak symbols of the dynamic symbol
/// table of a 64-bit little-endian ELF shared object for the machine `expected`.
pub fn exported_symbols(elf: &[u8], expected: ElfMachine) -> Result<BTreeSet<String>, String> {
    const TRUNCATED: &str = "truncated or corrupt ELF file";
    if elf.get(..4) != Some(b"\x7fELF") {
        return Err("not an ELF file".into());
    }
    if elf[4] != 2 || elf.get(5) != Some(&1) {
        return Err("not a 64-bit little-endian ELF file".into());
    }
    let e_type = u16_at(elf, 0x10).ok_or(TRUNCATED)?;
    let machine = u16_at(elf, 0x12).ok_or(TRUNCATED)?;
    if e_type != 3 {
        return Err(format!("ELF type {e_type}, not a shared object (3)"));
    }
    if machine != expected.code() {
        return Err(format!(
            "ELF machine {machine}, not {} ({})",
            expected.name(),
            expected.code()
        ));
    }
    let shoff = u64_at(elf, 0x28).ok_or(TRUNCATED)?;
    let shentsize = usize::from(u16_at(elf, 0x3A).ok_or(TRUNCATED)?);
    let shnum = usize::from(u16_at(elf, 0x3C).ok_or(TRUNCATED)?);
    let section = |i: usize| -> Option<(u32, usize, usize, usize, usize)> {
        let h = shoff.checked_add(i.checked_mul(shentsize)?)?;
        Some((
            u32_at(elf, h + 4)?,             // sh_type
            u64_at(elf, h + 0x18)?,          // sh_offset
            u64_at(elf, h + 0x20)?,          // sh_size
            u32_at(elf, h + 0x28)? as usize, // sh_link
            u64_at(elf, h + 0x38)?,          // sh_entsize
        ))
    };
    const SHT_DYNSYM: u32 = 11;
    let mut names = BTreeSet::new();
    let mut found = false;
    for i in 0..shnum {
        let (ty, off, size, link, entsize) = section(i).ok_or(TRUNCATED)?;
        if ty != SHT_DYNSYM {
            continue;
        }
        found = true;
        let (_, str_off, str_size, _, _) = section(link).ok_or(TRUNCATED)?;
        let strtab = elf
            .get(str_off..str_off.checked_add(str_size).ok_or(TRUNCATED)?)
            .ok_or(TRUNCATED)?;
        let entsize = if entsize == 0 { 24 } else { entsize };
        let syms = elf
            .get(off..off.checked_add(size).ok_or(TRUNCATED)?)
            .ok_or(TRUNCATED)?;
        for sym in syms.chunks_exact(entsize) {
            let name = u32_at(sym, 0).ok_or(TRUNCATED)? as usize;
            let info = sym[4];
            let visibility = sym[5] & 3;
            let shndx = u16_at(sym, 6).ok_or(TRUNCATED)?;
            let binding = info >> 4;
            if shndx == 0 || visibility != 0 || !(binding == 1 || binding == 2) {
                continue;
            }
            let rest = strtab.get(name..).ok_or(TRUNCATED)?;
            let end = rest.iter().position(|&c| c == 0).ok_or(TRUNCATED)?;
            names.insert(String::from_utf8_lossy(&rest[..end]).into_owned());
        }
    }
    if !found {
        return Err("no dynamic symbol table".into());
    }
    Ok(names)
}

/// The FMI 2.0 Co-Simulation functions the library `elf` for `machine` does not export (empty:
/// all there).
pub fn missing_fmi2_functions(
    elf: &[u8],
    machine: ElfMachine,
) -> Result<Vec<&'static str>, String> {
    Ok(missing_of(&exported_symbols(elf, machine)?))
}

/// The FMI 2.0 Co-Simulation functions not in `exported`.
pub fn missing_of(exported: &BTreeSet<String>) -> Vec<&'static str> {
    FMI2_CS_FUNCTIONS
        .iter()
        .copied()
        .filter(|f| !exported.contains(*f))
        .collect()
}

#[cfg(test)]
pub mod tests {
    use super::*;

    /// A minimal x86-64 ELF shared object whose `.dynsym` defines `defined` (global, default
    /// visibility) and references `undefined`: enough for [`exported_symbols`].
    pub fn fake_shared_object(defined: &[&str], undefined: &[&str]) -> Vec<u8> {
        let mut strtab = vec![0u8];
        let mut syms = vec![0u8; 24]; // the null symbol
        for (names, shndx) in [(defined, 7u16), (undefined, 0u16)] {
            for n in names {
                let name = strtab.len() as u32;
                strtab.extend_from_slice(n.as_bytes());
                strtab.push(0);
                let mut s = [0u8; 24];
                s[0..4].copy_from_slice(&name.to_le_bytes());
                s[4] = (1 << 4) | 2; // GLOBAL FUNC
                s[6..8].copy_from_slice(&shndx.to_le_bytes());
                syms.extend_from_slice(&s);
            }
        }
        let mut elf = vec![0u8; 64];
        elf[0..4].copy_from_slice(b"\x7fELF");
        elf[4] = 2;
        elf[5] = 1;
        elf[6] = 1;
        elf[0x10..0x12].copy_from_slice(&3u16.to_le_bytes());
        elf[0x12..0x14].copy_from_slice(&62u16.to_le_bytes());
        let sym_off = elf.len();
        elf.extend_from_slice(&syms);
        let str_off = elf.len();
        elf.extend_from_slice(&strtab);
        let shoff = elf.len();
        elf[0x28..0x30].copy_from_slice(&(shoff as u64).to_le_bytes());
        elf[0x3A..0x3C].copy_from_slice(&64u16.to_le_bytes());
        elf[0x3C..0x3E].copy_from_slice(&3u16.to_le_bytes());
        let header = |ty: u32, off: usize, size: usize, link: u32, entsize: u64| {
            let mut h = [0u8; 64];
            h[4..8].copy_from_slice(&ty.to_le_bytes());
            h[0x18..0x20].copy_from_slice(&(off as u64).to_le_bytes());
            h[0x20..0x28].copy_from_slice(&(size as u64).to_le_bytes());
            h[0x28..0x2C].copy_from_slice(&link.to_le_bytes());
            h[0x38..0x40].copy_from_slice(&entsize.to_le_bytes());
            h
        };
        elf.extend_from_slice(&header(0, 0, 0, 0, 0));
        elf.extend_from_slice(&header(11, sym_off, syms.len(), 2, 24));
        elf.extend_from_slice(&header(3, str_off, strtab.len(), 0, 0));
        elf
    }

    #[test]
    fn finds_defined_exports_only() {
        let elf = fake_shared_object(&["fmi2DoStep", "other"], &["malloc"]);
        let names = exported_symbols(&elf, ElfMachine::X86_64).unwrap();
        assert_eq!(
            names.into_iter().collect::<Vec<_>>(),
            ["fmi2DoStep", "other"]
        );
        let missing = missing_fmi2_functions(&elf, ElfMachine::X86_64).unwrap();
        assert_eq!(missing.len(), FMI2_CS_FUNCTIONS.len() - 1);
        assert!(!missing.contains(&"fmi2DoStep"));
        assert!(
            missing_fmi2_functions(
                &fake_shared_object(&FMI2_CS_FUNCTIONS, &[]),
                ElfMachine::X86_64
            )
            .unwrap()
            .is_empty()
        );
    }

    #[test]
    fn rejects_what_is_not_a_shared_object() {
        assert_eq!(
            exported_symbols(b"#!/bin/sh\n", ElfMachine::X86_64).unwrap_err(),
            "not an ELF file"
        );
        let mut elf = fake_shared_object(&["f"], &[]);
        elf[0x12] = 183; // aarch64
        assert!(
            exported_symbols(&elf, ElfMachine::X86_64)
                .unwrap_err()
                .contains("not x86-64")
        );
        assert!(
            exported_symbols(&elf, ElfMachine::Aarch64)
                .unwrap()
                .contains("f")
        );
        let e = missing_fmi2_functions(&fake_shared_object(&[], &[]), ElfMachine::Aarch64);
        assert_eq!(e.unwrap_err(), "ELF machine 62, not aarch64 (183)");
        let elf = fake_shared_object(&["f"], &[]);
        assert!(exported_symbols(&elf[..elf.len() - 10], ElfMachine::X86_64).is_err());
    }

    #[test]
    fn reads_a_real_library_when_one_is_around() {
        // The C library of this machine, if found, exports malloc.
        for p in [
            "/lib/x86_64-linux-gnu/libc.so.6",
            "/usr/lib/x86_64-linux-gnu/libc.so.6",
        ] {
            if let Ok(bytes) = std::fs::read(p) {
                assert!(
                    exported_symbols(&bytes, ElfMachine::X86_64)
                        .unwrap()
                        .contains("malloc")
                );
                return;
            }
        }
    }
}
