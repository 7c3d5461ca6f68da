//! The packager's error: every variant says which model, file or command it is about.

use std::fmt;
use std::io;
use std::path::PathBuf;
use std::process::ExitStatus;

/// What went wrong while packaging.
#[derive(Debug)]
pub enum Error {
    /// Bad command line.
    Usage(String),
    /// `--only` named a model that is not in the table.
    UnknownModel {
        /// The name given.
        name: String,
        /// The model names of the table.
        known: Vec<&'static str>,
    },
    /// `SOURCE_DATE_EPOCH` is set but not an integer.
    SourceDateEpoch(String),
    /// A program could not be started.
    Spawn {
        /// The command line.
        command: String,
        /// Why.
        source: io::Error,
    },
    /// `cargo build` of a model's crate failed.
    Cargo {
        /// `modelName`.
        model: String,
        /// The command line.
        command: String,
        /// Its exit status.
        status: ExitStatus,
    },
    /// `--all-platforms` needs programs or files that are not installed.
    CrossSetup {
        /// What is missing (paths, or program names not found in `PATH`).
        missing: Vec<String>,
    },
    /// The shared library cargo should have written is not there.
    MissingLibrary {
        /// `modelName`.
        model: String,
        /// Where it was expected.
        path: PathBuf,
    },
    /// The shared library is not a usable FMU binary (not an ELF shared object or DLL of its
    /// platform, without the `fmi2*` exports, or a DLL importing non-system DLLs).
    BadLibrary {
        /// `modelName`.
        model: String,
        /// The library.
        path: PathBuf,
        /// What is wrong.
        detail: String,
    },
    /// `inspect`: the file is no ELF or PE file `object` can read.
    Unreadable {
        /// The file.
        path: PathBuf,
        /// Why.
        detail: String,
    },
    /// `--robot`: the URDF or side file makes no robot the FMUs can be built for.
    Robot(String),
    /// The SSP's SystemStructure.ssd could not be written.
    Ssp(String),
    /// The modelDescription could not be written.
    ModelDescription {
        /// `modelName`.
        model: String,
        /// The cause.
        source: model_description::Error,
    },
    /// A file could not be read or written.
    Io {
        /// `modelName`, or empty when not about one model.
        model: String,
        /// What was being done ("reading", "writing", ...).
        action: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        source: io::Error,
    },
    /// The zip writer failed.
    Zip {
        /// `modelName`.
        model: String,
        /// The FMU being written.
        path: PathBuf,
        /// The cause.
        source: zip::result::ZipError,
    },
}

impl Error {
    /// Exit code: 2 for a bad command line, 1 for everything else.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Usage(_) | Error::UnknownModel { .. } => 2,
            _ => 1,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Usage(m) => write!(f, "{m}\n\n{}", crate::USAGE),
            Error::UnknownModel { name, known } => {
                write!(
                    f,
                    "--only {name}: no such model (known: {})",
                    known.join(", ")
                )
            }
            Error::SourceDateEpoch(m) => f.write_str(m),
            Error::Spawn { command, source } => write!(f, "cannot run `{command}`: {source}"),
            Error::Cargo {
                model,
                command,
                status,
            } => {
                write!(f, "{model}: `{command}` failed ({status})")
            }
            Error::CrossSetup { missing } => write!(
                f,
                "--all-platforms needs {}, which are missing: run scripts/cross-setup (it \
                 installs Debian's Rust toolchain with its std sources, the MinGW-w64 and \
                 aarch64 cross compilers, qemu-user and wine)",
                missing.join(", ")
            ),
            Error::MissingLibrary { model, path } => write!(
                f,
                "{model}: cargo finished but the shared library {} does not exist",
                path.display()
            ),
            Error::BadLibrary {
                model,
                path,
                detail,
            } => {
                write!(
                    f,
                    "{model}: {} is not a usable FMU binary: {detail}",
                    path.display()
                )
            }
            Error::Unreadable { path, detail } => write!(f, "{}: {detail}", path.display()),
            Error::ModelDescription { model, source } => {
                write!(f, "{model}: modelDescription.xml: {source}")
            }
            Error::Robot(m) => write!(f, "--robot {m}"),
            Error::Ssp(e) => write!(f, "ManipulatorFD.ssp: SystemStructure.ssd: {e}"),
            Error::Io {
                model,
                action,
                path,
                source,
            } => {
                if !model.is_empty() {
                    write!(f, "{model}: ")?;
                }
                write!(f, "{action} {}: {source}", path.display())
            }
            Error::Zip {
                model,
                path,
                source,
            } => {
                write!(f, "{model}: writing {}: {source}", path.display())
            }
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Spawn { source, .. } | Error::Io { source, .. } => Some(source),
            Error::ModelDescription { source, .. } => Some(source),
            Error::Zip { source, .. } => Some(source),
            _ => None,
        }
    }
}
