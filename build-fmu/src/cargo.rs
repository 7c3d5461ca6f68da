//! Running cargo: the release build of a model's cdylib, and where cargo puts it.

use crate::error::Error;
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

/// `cargo build --release --lib -p <package> --features fmu-exports --target-dir <target_dir>`
/// in `workspace`, with cargo's output shown. The export feature is off by default so that the
/// model crates can be linked side by side as rlibs (a workspace build unifies features).
pub fn build_release_lib(
    cargo: &OsString,
    workspace: &Path,
    target_dir: &Path,
    package: &str,
    model: &str,
) -> Result<(), Error> {
    let mut cmd = Command::new(cargo);
    cmd.args([
        "build",
        "--release",
        "--lib",
        "-p",
        package,
        "--features",
        "fmu-exports",
        "--target-dir",
    ])
    .arg(target_dir)
    .current_dir(workspace);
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

#[cfg(test)]
mod tests {
    use super::*;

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
