//! `cargo build-fmu`: builds each model crate's cdylib in release mode, writes its
//! `modelDescription.xml` and `documentation/index.html` from the model's variable table, and
//! zips `dist/<modelName>.fmu`:
//!
//! ```text
//! modelDescription.xml
//! binaries/linux64/<modelIdentifier>.so     (cargo's lib<crate>.so, renamed)
//! binaries/win64/<modelIdentifier>.dll      (--all-platforms: x86_64-pc-windows-gnu)
//! binaries/aarch64-linux/<modelIdentifier>.so  (--all-platforms: aarch64-unknown-linux-gnu)
//! documentation/index.html
//! resources/...                             (the model crate's resources/ folder, if any)
//! ```
//!
//! The archives are reproducible: fixed entry order, one timestamp (`SOURCE_DATE_EPOCH` when
//! set, else 2020-01-01), fixed permissions, deflate; two builds of the same sources give
//! byte-identical FMUs.
//!
//! The cdylibs are built in `<target dir>/fmu/release/` (a target directory of their own: see
//! [`package::Context::target_dir`]).
//!
//! Flags: `--out <dir>` (default `<workspace>/dist`), `--only <modelName>` (repeatable),
//! `--all-platforms` (also the win64 and aarch64 Linux binaries, cross-built with Debian's Rust
//! in `<target dir>/cross/`: see [`cargo::build_cross_lib`] and, for the folder names,
//! [`platform`]; needs `scripts/cross-setup`).
//!
//! `--robot PATH.urdf [--robot-config PATH.toml]` builds, instead of the default FMUs, the FD and
//! plant FMUs of that arm, `ManipulatorFD_<robot>.fmu` and `ManipulatorPlant_<robot>.fmu`
//! (linux64; see [`robot`]).
//!
//! `cargo build-fmu inspect FILE...` prints what the packager's library check reads in each ELF
//! or PE file (format, machine, kind, exports, needed libraries, symbol versions; see
//! [`binary::Library::describe`]): the tests of the built binaries use it, so that they need no
//! binutils.

mod binary;
mod cargo;
mod design;
mod error;
mod fmu_zip;
mod package;
mod platform;
mod robot;
mod ssp;

use error::Error;
use package::{Context, ModelSpec, Packaged, model_name, package};
use std::path::PathBuf;

/// One FMU the packager makes.
struct Entry {
    spec: ModelSpec,
    name: fn() -> &'static str,
    package: fn(&ModelSpec, &Context) -> Result<Packaged, Error>,
}

/// An [`Entry`] of the model type `$ty` built by the cargo package `$package` (lib target
/// `$lib`) in the workspace folder `$dir`.
macro_rules! model {
    ($ty:ty, package = $package:literal, lib = $lib:literal, dir = $dir:literal) => {
        Entry {
            spec: ModelSpec {
                package: $package,
                lib_name: $lib,
                dir: $dir,
            },
            name: model_name::<$ty>,
            package: package::<$ty>,
        }
    };
}

/// The FMUs, in build order. The model crates are rlib dependencies of this crate; their
/// `fmu-exports` feature (off by default) is switched on only for the cdylib builds.
const MODELS: &[Entry] = &[
    model!(
        manipulator_plant::Plant,
        package = "manipulator-plant",
        lib = "manipulator_plant",
        dir = "fmus/plant"
    ),
    model!(
        manipulator_fd::fmu::ManipulatorFd,
        package = "manipulator-fd",
        lib = "manipulator_fd",
        dir = "fmus/fd"
    ),
    model!(
        manipulator_fd_system::System,
        package = "manipulator-fd-system",
        lib = "manipulator_fd_system",
        dir = "fmus/system"
    ),
];

const USAGE: &str = "usage: cargo build-fmu [--out <dir>] [--only <modelName>]... [--all-platforms]
       cargo build-fmu [--out <dir>] --robot <robot.urdf> [--robot-config <robot.toml>]
       cargo build-fmu design --robot <robot.urdf> [--robot-config <robot.toml>] [--json <file>]
       cargo build-fmu inspect <library file>...";

/// The parsed command line.
#[derive(Debug, Default, PartialEq)]
struct Args {
    out: Option<PathBuf>,
    only: Vec<String>,
    help: bool,
    all_platforms: bool,
    robot: Option<PathBuf>,
    robot_config: Option<PathBuf>,
}

fn parse_args(args: impl IntoIterator<Item = String>) -> Result<Args, Error> {
    let mut a = Args::default();
    let mut it = args.into_iter();
    while let Some(arg) = it.next() {
        let (flag, inline) = match arg.split_once('=') {
            Some((f, v)) if f.starts_with("--") => (f.to_string(), Some(v.to_string())),
            _ => (arg.clone(), None),
        };
        let mut value = |name: &str| {
            inline
                .clone()
                .or_else(|| it.next())
                .filter(|v| !v.is_empty())
                .ok_or_else(|| Error::Usage(format!("{name} needs a value")))
        };
        match flag.as_str() {
            "--out" => a.out = Some(PathBuf::from(value("--out")?)),
            "--only" => a.only.push(value("--only")?),
            "--all-platforms" if inline.is_none() => a.all_platforms = true,
            "--robot" => a.robot = Some(PathBuf::from(value("--robot")?)),
            "--robot-config" => a.robot_config = Some(PathBuf::from(value("--robot-config")?)),
            "-h" | "--help" => a.help = true,
            _ => return Err(Error::Usage(format!("unknown argument `{arg}`"))),
        }
    }
    if a.robot_config.is_some() && a.robot.is_none() {
        return Err(Error::Usage("--robot-config needs --robot".into()));
    }
    if a.robot.is_some() && (a.all_platforms || !a.only.is_empty()) {
        return Err(Error::Usage(
            "--robot builds the robot's two FMUs for linux64: it takes neither --only nor --all-platforms"
                .into(),
        ));
    }
    Ok(a)
}

/// `design`'s arguments: `--robot`, `--robot-config`, `--json`.
fn parse_design_args(rest: &[String]) -> Result<(robot::RobotArgs, Option<PathBuf>), Error> {
    let mut json = None;
    let mut others = vec![];
    let mut it = rest.iter();
    while let Some(a) = it.next() {
        match a.split_once('=') {
            Some(("--json", v)) => json = Some(PathBuf::from(v)),
            _ if a == "--json" => {
                let v = it
                    .next()
                    .filter(|v| !v.is_empty())
                    .ok_or_else(|| Error::Usage("--json needs a value".into()))?;
                json = Some(PathBuf::from(v));
            }
            _ => others.push(a.clone()),
        }
    }
    let a = parse_args(others)?;
    let Some(urdf) = a.robot else {
        return Err(Error::Usage("design needs --robot".into()));
    };
    if a.out.is_some() || a.help {
        return Err(Error::Usage(
            "design takes --robot, --robot-config and --json".into(),
        ));
    }
    Ok((
        robot::RobotArgs {
            urdf,
            config: a.robot_config,
        },
        json,
    ))
}

/// The workspace root: the folder above `tools/`, this crate's.
fn workspace_root() -> PathBuf {
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    here.ancestors().nth(2).map(PathBuf::from).unwrap_or(here)
}

/// The entries `--only` selects (all when empty), in table order.
fn select<'a>(models: &'a [Entry], only: &[String]) -> Result<Vec<&'a Entry>, Error> {
    for name in only {
        if !models.iter().any(|m| (m.name)() == name) {
            return Err(Error::UnknownModel {
                name: name.clone(),
                known: models.iter().map(|m| (m.name)()).collect(),
            });
        }
    }
    Ok(models
        .iter()
        .filter(|m| only.is_empty() || only.iter().any(|o| o == (m.name)()))
        .collect())
}

/// `inspect FILE...`: a `file <path>` line and [`binary::Library::describe`] per file.
fn inspect(files: &[String]) -> Result<String, Error> {
    if files.is_empty() {
        return Err(Error::Usage("inspect needs a library file".into()));
    }
    let mut out = String::new();
    for f in files {
        let path = PathBuf::from(f);
        let bytes = std::fs::read(&path).map_err(|source| Error::Io {
            model: String::new(),
            action: "reading",
            path: path.clone(),
            source,
        })?;
        let lib =
            binary::Library::read(&bytes).map_err(|detail| Error::Unreadable { path, detail })?;
        out += &format!("file {f}\n{}", lib.describe());
    }
    Ok(out)
}

fn run() -> Result<(), Error> {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    if let Some(("inspect", files)) = argv.split_first().map(|(c, r)| (c.as_str(), r)) {
        print!("{}", inspect(files)?);
        return Ok(());
    }
    if let Some(("design", rest)) = argv.split_first().map(|(c, r)| (c.as_str(), r)) {
        let (args, json) = parse_design_args(rest)?;
        print!("{}", robot::design_report(&args, json.as_deref())?);
        return Ok(());
    }
    let args = parse_args(argv)?;
    if args.help {
        println!("{USAGE}");
        return Ok(());
    }
    let epoch =
        model_description::UtcDateTime::source_date_epoch().map_err(Error::SourceDateEpoch)?;
    let selected = select(MODELS, &args.only)?;
    let workspace = workspace_root();
    let cargo = cargo::cargo_program();
    let cargo_target = cargo::target_dir(&cargo, &workspace);
    let cross = if args.all_platforms {
        Some(package::Cross {
            toolchain: cargo::CrossToolchain::debian()?,
            target_dir: cargo_target.join("cross"),
        })
    } else {
        None
    };
    let target_dir = cargo_target.join("fmu");
    let out_dir = args.out.unwrap_or_else(|| workspace.join("dist"));
    let ctx = Context {
        cargo,
        workspace,
        target_dir,
        out_dir,
        epoch,
        cross,
    };
    if let Some(urdf) = args.robot {
        let robot = robot::RobotArgs {
            urdf,
            config: args.robot_config,
        };
        for p in robot::build(&robot, &ctx)? {
            println!("{}: {} ({} bytes)", p.model, p.path.display(), p.size);
        }
        return Ok(());
    }
    let mut done = Vec::new();
    for m in selected {
        done.push((m.package)(&m.spec, &ctx)?);
    }
    // The SSP package of the two component FMUs, when both were built.
    let find = |name: &str| done.iter().find(|p| p.model == name);
    if let (Some(p), Some(f)) = (find("ManipulatorPlant"), find("ManipulatorFD")) {
        let plant = ssp::Component::of::<manipulator_plant::Plant>("plant", p);
        let fd = ssp::Component::of::<manipulator_fd::fmu::ManipulatorFd>("fd", f);
        let package = ssp::write(&ctx, &plant, &fd)?;
        done.push(package);
    }
    for p in &done {
        println!("{}: {} ({} bytes)", p.model, p.path.display(), p.size);
    }
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("build-fmu: error: {e}");
        std::process::exit(e.exit_code());
    }
}

#[cfg(test)]
mod tests;
