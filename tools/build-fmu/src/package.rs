//! Packaging one model: build its cdylib, write its modelDescription and documentation, zip
//! the FMU.

use crate::binary::Library;
use crate::cargo::{self, CrossToolchain};
use crate::error::Error;
use crate::fmu_zip::{FmuFile, write_zip};
use crate::platform::Platform;
use fmi2::Model;
use model_description::UtcDateTime;
use std::ffi::OsString;
use std::fs;
use std::path::{Path, PathBuf};

/// Where a model's FMU comes from: its cargo package. The model type itself is the type
/// parameter of [`package`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ModelSpec {
    /// The cargo package that builds the model's cdylib, e.g. `manipulator-plant`.
    pub package: &'static str,
    /// Its lib target's name: cargo writes `lib<lib_name>.so`.
    pub lib_name: &'static str,
    /// The package's folder relative to the workspace root; its `resources/` folder, if any,
    /// goes into the FMU.
    pub dir: &'static str,
}

impl ModelSpec {
    /// The shared library cargo writes for a release build into `target_dir`.
    pub fn library_path(&self, target_dir: &Path) -> PathBuf {
        target_dir
            .join("release")
            .join(format!("lib{}.so", self.lib_name))
    }

    /// The library a cross build for `platform` writes into `cross_dir`:
    /// `<cross_dir>/<target triple>/release/<file>`.
    pub fn cross_library_path(&self, cross_dir: &Path, platform: Platform) -> PathBuf {
        cross_dir
            .join(platform.target().unwrap_or("host"))
            .join("release")
            .join(platform.cargo_file_name(self.lib_name))
    }
}

/// The cross builds of `--all-platforms`: Debian's toolchain and their target directory.
#[derive(Clone, Debug)]
pub struct Cross {
    /// The toolchain.
    pub toolchain: CrossToolchain,
    /// `<cargo's target dir>/cross`: Debian's rustc is another compiler than the host build's,
    /// so it gets a target directory of its own (sharing one would rebuild each time).
    pub target_dir: PathBuf,
}

/// What every model's packaging shares: where things are and the reproducible-build time.
#[derive(Clone, Debug)]
pub struct Context {
    /// The cargo program.
    pub cargo: OsString,
    /// The workspace root.
    pub workspace: PathBuf,
    /// The target directory of the FMU builds: `<cargo's target dir>/fmu`. A separate one,
    /// because this packager links the model crates as rlibs *without* their `fmu-exports`
    /// feature while the FMU needs the cdylib *with* it: a cdylib crate's artifacts carry no
    /// hash in their file names, so in one target directory the two builds overwrite each other
    /// and each run would rebuild both.
    pub target_dir: PathBuf,
    /// Where the `.fmu` files go.
    pub out_dir: PathBuf,
    /// `SOURCE_DATE_EPOCH`: the modelDescription's `generationDateAndTime` and the zip
    /// timestamps (a fixed date when `None`).
    pub epoch: Option<UtcDateTime>,
    /// `--all-platforms`: also build and package the [`Platform::CROSS`] binaries.
    pub cross: Option<Cross>,
}

/// A packaged FMU.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Packaged {
    /// `modelName`.
    pub model: String,
    /// The `.fmu` file.
    pub path: PathBuf,
    /// Its size in bytes.
    pub size: u64,
}

/// `M`'s `modelName`, for the model table.
pub fn model_name<M: Model>() -> &'static str {
    M::info().model_name
}

/// Build `M`'s cdylib with cargo (`--release --lib -p <spec.package> --features fmu-exports`)
/// and package it as `<out_dir>/<modelName>.fmu`; with `ctx.cross`, also its cross builds.
pub fn package<M: Model>(spec: &ModelSpec, ctx: &Context) -> Result<Packaged, Error> {
    let model = model_name::<M>();
    cargo::build_release_lib(
        &ctx.cargo,
        &ctx.workspace,
        &ctx.target_dir,
        spec.package,
        model,
    )?;
    let mut extra = Vec::new();
    if let Some(cross) = &ctx.cross {
        for platform in Platform::CROSS {
            cargo::build_cross_lib(
                &cross.toolchain,
                &ctx.workspace,
                &cross.target_dir,
                platform,
                spec.package,
                model,
            )?;
            extra.push((
                platform,
                spec.cross_library_path(&cross.target_dir, platform),
            ));
        }
    }
    assemble::<M>(spec, ctx, &spec.library_path(&ctx.target_dir), &extra)
}

fn io(model: &str, action: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> Error {
    let (model, path) = (model.to_string(), path.to_path_buf());
    move |source| Error::Io {
        model,
        action,
        path,
        source,
    }
}

/// Read the built linux64 library at `so` and check it exports every FMI 2.0 CS function.
pub fn read_library(model: &str, so: &Path) -> Result<Vec<u8>, Error> {
    read_platform_library(model, Platform::Linux64, so)
}

/// Read the library `so` built for `platform` and check it ([`Library::check`]): an ELF shared
/// object of the platform's machine or a PE32+ x86-64 DLL importing only system DLLs, exporting
/// every FMI 2.0 CS function.
pub fn read_platform_library(model: &str, platform: Platform, so: &Path) -> Result<Vec<u8>, Error> {
    if !so.is_file() {
        return Err(Error::MissingLibrary {
            model: model.to_string(),
            path: so.to_path_buf(),
        });
    }
    let bytes = fs::read(so).map_err(io(model, "reading", so))?;
    let bad = |detail: String| Error::BadLibrary {
        model: model.to_string(),
        path: so.to_path_buf(),
        detail,
    };
    let (format, architecture) = platform.binary();
    Library::read(&bytes)
        .and_then(|l| l.check(format, architecture))
        .map_err(bad)?;
    Ok(bytes)
}

/// The files of a `resources/` folder, as `resources/<relative path>` entries sorted by that
/// path (deterministic whatever the file system's order). A missing folder gives none.
pub fn resource_files(model: &str, dir: &Path) -> Result<Vec<FmuFile>, Error> {
    fn walk(model: &str, dir: &Path, prefix: &str, out: &mut Vec<FmuFile>) -> Result<(), Error> {
        let mut entries: Vec<(String, PathBuf)> = Vec::new();
        for e in fs::read_dir(dir).map_err(io(model, "listing", dir))? {
            let e = e.map_err(io(model, "listing", dir))?;
            let name = e.file_name().into_string().map_err(|n| Error::Io {
                model: model.to_string(),
                action: "packaging",
                path: dir.join(&n),
                source: std::io::Error::new(
                    std::io::ErrorKind::InvalidData,
                    "file name is not UTF-8",
                ),
            })?;
            entries.push((name, e.path()));
        }
        entries.sort();
        for (name, path) in entries {
            let rel = format!("{prefix}/{name}");
            let meta = fs::metadata(&path).map_err(io(model, "reading", &path))?;
            if meta.is_dir() {
                walk(model, &path, &rel, out)?;
            } else {
                let data = fs::read(&path).map_err(io(model, "reading", &path))?;
                out.push(FmuFile {
                    name: rel,
                    mode: 0o644,
                    data,
                });
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    if dir.is_dir() {
        walk(model, dir, "resources", &mut out)?;
        out.sort_by(|a, b| a.name.cmp(&b.name));
    }
    Ok(out)
}

/// The files of `M`'s FMU, in archive order: `modelDescription.xml`, the `libraries` in the
/// order given, each renamed `binaries/<platform folder>/<modelIdentifier>.<ext>` (linux64
/// first), `documentation/index.html`, then `resources/...`.
pub fn fmu_files<M: Model>(
    epoch: Option<UtcDateTime>,
    libraries: Vec<(Platform, Vec<u8>)>,
    resources: Vec<FmuFile>,
) -> Result<Vec<FmuFile>, Error> {
    let md = model_description::model_description_at::<M>(epoch);
    fmu_files_of(&md, M::info().documentation, libraries, resources)
}

/// [`fmu_files`] of the model description `md` with the documentation text `documentation`.
pub fn fmu_files_of(
    md: &model_description::FmiModelDescription,
    documentation: &str,
    libraries: Vec<(Platform, Vec<u8>)>,
    resources: Vec<FmuFile>,
) -> Result<Vec<FmuFile>, Error> {
    let xml = model_description::to_xml(md).map_err(|source| Error::ModelDescription {
        model: md.model_name.clone(),
        source,
    })?;
    let html = model_description::html::page(md, documentation);
    let mut files = vec![FmuFile {
        name: "modelDescription.xml".into(),
        mode: 0o644,
        data: xml.into_bytes(),
    }];
    files.extend(libraries.into_iter().map(|(platform, data)| FmuFile {
        name: platform.fmu_path(&md.co_simulation.model_identifier),
        mode: 0o755,
        data,
    }));
    files.push(FmuFile {
        name: "documentation/index.html".into(),
        mode: 0o644,
        data: html.into_bytes(),
    });
    files.extend(resources);
    Ok(files)
}

/// Zip `files` as `<out_dir>/<model>.fmu`, through a temporary file and a rename, so a failed
/// run never leaves a half-written FMU.
pub fn write_fmu(ctx: &Context, model: &str, files: &[FmuFile]) -> Result<Packaged, Error> {
    let path = ctx.out_dir.join(format!("{model}.fmu"));
    let bytes =
        write_zip(files, crate::fmu_zip::zip_time(ctx.epoch)).map_err(|source| Error::Zip {
            model: model.to_string(),
            path: path.clone(),
            source,
        })?;
    fs::create_dir_all(&ctx.out_dir).map_err(io(model, "creating", &ctx.out_dir))?;
    let tmp = ctx.out_dir.join(format!(".{model}.fmu.partial"));
    fs::write(&tmp, &bytes).map_err(io(model, "writing", &tmp))?;
    fs::rename(&tmp, &path).map_err(io(model, "renaming to", &path))?;
    Ok(Packaged {
        model: model.to_string(),
        path,
        size: bytes.len() as u64,
    })
}

/// Package `M` from the already built linux64 library `so` and those of `extra` (platform and
/// built file; none without `--all-platforms`), no cargo run: check each library, collect the
/// files, write `<out_dir>/<modelName>.fmu` (through a temporary file and a rename, so a failed
/// run never leaves a half-written FMU).
pub fn assemble<M: Model>(
    spec: &ModelSpec,
    ctx: &Context,
    so: &Path,
    extra: &[(Platform, PathBuf)],
) -> Result<Packaged, Error> {
    let model = model_name::<M>();
    let mut libraries = vec![(Platform::Linux64, read_library(model, so)?)];
    for (platform, path) in extra {
        libraries.push((*platform, read_platform_library(model, *platform, path)?));
    }
    let resources = resource_files(model, &ctx.workspace.join(spec.dir).join("resources"))?;
    let files = fmu_files::<M>(ctx.epoch, libraries, resources)?;
    write_fmu(ctx, model, &files)
}
