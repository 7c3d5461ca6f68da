//! Running cargo: the release build of a model's cdylib, and where cargo puts it; for
//! `--all-platforms` also its cross builds with Debian's Rust toolchain.

use crate::error::Error;
use crate::platform::Platform;
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The cargo to run: `$CARGO` (set by `cargo run`), else `cargo` from `PATH`.
pub fn cargo_program() -> OsString {
    std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into())
}

fn command_line(cmd: &Command) -> String {
    std::iter::once(cmd.get_program())
        .chain(cmd.get_args())
        .map(|a| a.to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join(" ")
}

/// The value of the string field `key` of the top-level object of a JSON document such as
/// `cargo metadata` prints (a minimal reader: finds `"key":` and decodes the string after it).
pub fn json_string_field(json: &str, key: &str) -> Option<String> {
    let needle = format!("\"{key}\"");
    let mut from = 0;
    while let Some(at) = json[from..].find(&needle) {
        let rest = json[from + at + needle.len()..].trim_start();
        from += at + needle.len();
        let Some(rest) = rest.strip_prefix(':') else {
            continue;
        };
        let rest = rest.trim_start().strip_prefix('"')?;
        let mut out = String::new();
        let mut chars = rest.chars();
        loop {
            match chars.next()? {
                '"' => return Some(out),
                '\\' => match chars.next()? {
                    'n' => out.push('\n'),
                    't' => out.push('\t'),
                    'r' => out.push('\r'),
                    'b' => out.push('\u{8}'),
                    'f' => out.push('\u{c}'),
                    'u' => {
                        let hex: String = chars.by_ref().take(4).collect();
                        let mut code = u32::from_str_radix(&hex, 16).ok()?;
                        if (0xD800..0xDC00).contains(&code) {
                            // A surrogate pair: \uD8xx\uDCxx.
                            let low: String = chars.by_ref().take(6).collect();
                            let low = u32::from_str_radix(low.strip_prefix("\\u")?, 16).ok()?;
                            code = 0x10000 + ((code - 0xD800) << 10) + (low - 0xDC00);
                        }
                        out.push(char::from_u32(code)?);
                    }
                    c => out.push(c), // \" \\ \/
                },
                c => out.push(c),
            }
        }
    }
    None
}

/// Cargo's target directory for the workspace at `workspace`: `target_directory` of
/// `cargo metadata` (which honours `CARGO_TARGET_DIR` and cargo's config); when that cannot be
/// run or read, `$CARGO_TARGET_DIR`, else `<workspace>/target`.
pub fn target_dir(cargo: &OsString, workspace: &Path) -> PathBuf {
    let out = Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
            "--manifest-path",
        ])
        .arg(workspace.join("Cargo.toml"))
        .output();
    if let Ok(out) = out
        && out.status.success()
        && let Some(dir) =
            json_string_field(&String::from_utf8_lossy(&out.stdout), "target_directory")
    {
        return PathBuf::from(dir);
    }
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(d) => {
            let d = PathBuf::from(d);
            if d.is_absolute() {
                d
            } else {
                std::env::current_dir().unwrap_or_default().join(d)
            }
        }
        None => workspace.join("target"),
    }
}

/// `cargo rustc --release --lib -p <package> --features fmu-exports --target-dir <target_dir>
/// --crate-type cdylib` in `workspace`, with cargo's output shown. The model crates are rlibs;
/// only this build makes a cdylib of one, so a model that links others (the system FMU) never
/// builds or overwrites their shared libraries (file names without a hash), and a second run
/// rebuilds nothing. The export feature is off by default so that the model crates can be
/// linked side by side (a workspace build unifies features).
pub fn build_release_lib(
    cargo: &OsString,
    workspace: &Path,
    target_dir: &Path,
    package: &str,
    model: &str,
) -> Result<(), Error> {
    run(
        cdylib_command(cargo, &[], workspace, target_dir, package, "fmu-exports"),
        model,
    )
}

/// The cdylib of a robot's FMU (`--robot`): as [`build_release_lib`] with the feature
/// `chain-fmu-exports` and `MANIPULATOR_JOINTS = joints`, the number of joints the model is
/// compiled for. The caller gives each N its own `target_dir`.
pub fn build_chain_lib(
    cargo: &OsString,
    workspace: &Path,
    target_dir: &Path,
    package: &str,
    model: &str,
    joints: usize,
) -> Result<(), Error> {
    let mut cmd = cdylib_command(
        cargo,
        &[],
        workspace,
        target_dir,
        package,
        "chain-fmu-exports",
    );
    cmd.env("MANIPULATOR_JOINTS", joints.to_string());
    run(cmd, model)
}

/// The one cargo invocation of every FMU library, host or cross (`target_args` before the
/// common ones): `<cargo> rustc <target_args> --release --lib -p <package> --features
/// <features> --target-dir <target_dir> --crate-type cdylib`, run in `workspace`.
fn cdylib_command(
    cargo: impl AsRef<std::ffi::OsStr>,
    target_args: &[&str],
    workspace: &Path,
    target_dir: &Path,
    package: &str,
    features: &str,
) -> Command {
    let mut cmd = Command::new(cargo);
    cmd.arg("rustc")
        .args(target_args)
        .args(["--release", "--lib", "-p", package])
        .args(["--features", features, "--target-dir"])
        .arg(target_dir)
        .args(["--crate-type", "cdylib"])
        .current_dir(workspace);
    cmd
}

/// Run `cmd` (a cargo build of `model`), cargo's output shown.
fn run(mut cmd: Command, model: &str) -> Result<(), Error> {
    let command = command_line(&cmd);
    let status = cmd.status().map_err(|source| Error::Spawn {
        command: command.clone(),
        source,
    })?;
    if status.success() {
        Ok(())
    } else {
        Err(Error::Cargo {
            model: model.to_string(),
            command,
            status,
        })
    }
}

/// Debian's Rust toolchain (packages rustc-web, cargo-web, rust-web-src): the cross builds
/// need the std sources for `-Z build-std`, which rustup's toolchain here does not have (and
/// no prebuilt std of the targets can be fetched).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CrossToolchain {
    /// `/usr/bin/cargo`.
    pub cargo: PathBuf,
    /// `/usr/bin/rustc`: cargo is told with `RUSTC`, or it would run the first `rustc` in
    /// `PATH` (rustup's).
    pub rustc: PathBuf,
    /// `/usr/bin/rustdoc`, likewise.
    pub rustdoc: PathBuf,
    /// The std sources that `-Z build-std` compiles.
    pub std_sources: PathBuf,
}

impl CrossToolchain {
    /// Debian's, checked: every program and folder `--all-platforms` needs (the toolchain,
    /// the std sources and the cross linkers), or [`Error::CrossSetup`] naming what is missing.
    pub fn debian() -> Result<Self, Error> {
        let tc = CrossToolchain {
            cargo: "/usr/bin/cargo".into(),
            rustc: "/usr/bin/rustc".into(),
            rustdoc: "/usr/bin/rustdoc".into(),
            std_sources: "/usr/lib/rustlib/src/rust/library".into(),
        };
        let mut missing: Vec<String> = [&tc.cargo, &tc.rustc, &tc.rustdoc, &tc.std_sources]
            .into_iter()
            .filter(|p| !p.exists())
            .map(|p| p.display().to_string())
            .collect();
        for tool in Platform::CROSS.iter().filter_map(|p| p.linker()) {
            if find_in_path(tool).is_none() {
                missing.push(tool.to_string());
            }
        }
        if missing.is_empty() {
            Ok(tc)
        } else {
            Err(Error::CrossSetup { missing })
        }
    }
}

/// The first `name` in `PATH` that is a file.
fn find_in_path(name: &str) -> Option<PathBuf> {
    std::env::split_paths(&std::env::var_os("PATH")?)
        .map(|d| d.join(name))
        .find(|p| p.is_file())
}

/// The `CARGO_TARGET_<TRIPLE>_<KEY>` variable of a target triple.
fn target_var(triple: &str, key: &str) -> String {
    format!(
        "CARGO_TARGET_{}_{key}",
        triple.to_ascii_uppercase().replace(['-', '.'], "_")
    )
}

/// The cross build of `package`'s cdylib for `platform`, as [`build_release_lib`] builds it for
/// the host (same release profile, `--features fmu-exports`), with Debian's toolchain:
///
/// ```text
/// RUSTC=/usr/bin/rustc RUSTDOC=/usr/bin/rustdoc RUSTC_BOOTSTRAP=1 CARGO_TARGET_<T>_LINKER=<gcc>
/// /usr/bin/cargo rustc -Z build-std=std,panic_unwind --target <T> --release --lib -p <package>
///     --features fmu-exports --target-dir <target_dir> --crate-type cdylib
/// ```
///
/// `-Z build-std` compiles std for the target from Debian's sources (with `panic_unwind`:
/// the FMU catches panics at the C boundary); `RUSTC_BOOTSTRAP=1` lets the stable toolchain
/// take the `-Z` flag. The win64 DLL is linked with `--no-insert-timestamp`, so that it does
/// not change from one link to the next (PE headers carry the link time otherwise).
pub fn build_cross_lib(
    tc: &CrossToolchain,
    workspace: &Path,
    target_dir: &Path,
    platform: Platform,
    package: &str,
    model: &str,
) -> Result<(), Error> {
    let (Some(triple), Some(linker)) = (platform.target(), platform.linker()) else {
        unreachable!("{platform:?} is the host build (build_release_lib), not a cross build");
    };
    let target_args = ["-Z", "build-std=std,panic_unwind", "--target", triple];
    let mut cmd = cdylib_command(
        &tc.cargo,
        &target_args,
        workspace,
        target_dir,
        package,
        "fmu-exports",
    );
    cmd.env("RUSTC", &tc.rustc)
        .env("RUSTDOC", &tc.rustdoc)
        .env("RUSTC_BOOTSTRAP", "1")
        .env(target_var(triple, "LINKER"), linker);
    if platform == Platform::Win64 {
        cmd.env(
            target_var(triple, "RUSTFLAGS"),
            "-C link-arg=-Wl,--no-insert-timestamp",
        );
    }
    run(cmd, model)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn target_variables() {
        assert_eq!(
            target_var("x86_64-pc-windows-gnu", "LINKER"),
            "CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER"
        );
        assert_eq!(
            target_var("aarch64-unknown-linux-gnu", "RUSTFLAGS"),
            "CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_RUSTFLAGS"
        );
    }

    #[test]
    fn reads_string_fields() {
        let json = r#"{"name":"target_directory","target_directory" : "/work/a \"b\"\\c\u00e9\ud83d\ude00/t","version":1}"#;
        // A value equal to the key is skipped: only `"key":` counts.
        assert_eq!(
            json_string_field(json, "target_directory").as_deref(),
            Some("/work/a \"b\"\\cé😀/t")
        );
        assert_eq!(json_string_field(json, "missing"), None);
        assert_eq!(json_string_field(json, "version"), None, "not a string");
        assert_eq!(json_string_field(r#"{"k":"unterminated"#, "k"), None);
    }

    #[test]
    fn metadata_of_this_workspace_names_a_target_dir() {
        let ws = crate::workspace_root();
        let dir = target_dir(&cargo_program(), &ws);
        assert!(dir.is_absolute(), "{}", dir.display());
    }
}
