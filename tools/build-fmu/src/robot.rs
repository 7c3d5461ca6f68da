//! `cargo build-fmu --robot PATH.urdf [--robot-config PATH.toml]`: the FD and plant FMUs of any
//! serial arm, `dist/ManipulatorFD_<robot>.fmu` and `dist/ManipulatorPlant_<robot>.fmu`.
//!
//! The URDF is read here first (a malformed one stops the build with the element named), its
//! number of moving joints N picks the models `ChainFd<N>` and `ChainPlant<N>` (2 ≤ N ≤ 7),
//! and their cdylibs are built with `MANIPULATOR_JOINTS = N`. The binary knows only N: the
//! robot itself (kinematics, inertias, drives, name) is the FMU's `resources/robot.urdf` and
//! `resources/robot.toml`, read at fmi2Instantiate. The modelDescription is written from the
//! model instantiated from those very resources, so its start values are the robot's and its
//! GUID (which hashes them) ties the XML to the resources: an FMU whose URDF was edited after
//! packaging is refused at fmi2Instantiate instead of running with start values that lie.
//! The packager names the model after the robot (`modelName` = `modelIdentifier` =
//! `ManipulatorFD_<robot>`), so two robots' FMUs never share a binary name in one importer.

use crate::cargo;
use crate::design;
use crate::error::Error;
use crate::fmu_zip::FmuFile;
use crate::package::{self, Context, ModelSpec, Packaged, fmu_files_of, write_fmu};
use crate::platform::Platform;
use fmi2::{InstanceContext, Model};
use manipulator_fd::fmu::ChainFd;
use manipulator_plant::ChainPlant;
use robot::ChainDescription;
use std::fs;
use std::path::{Path, PathBuf};

/// The numbers of moving joints the robot FMUs are built for.
pub const JOINTS: std::ops::RangeInclusive<usize> = 2..=7;

/// What `--robot` was given.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RobotArgs {
    /// The URDF.
    pub urdf: PathBuf,
    /// The TOML side file (`--robot-config`).
    pub config: Option<PathBuf>,
}

/// The robot's name as a C identifier for `modelIdentifier` and file names: every character
/// outside `[A-Za-z0-9_]` becomes `_`.
pub fn identifier(robot_name: &str) -> String {
    let s: String = robot_name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if s.is_empty() { "robot".into() } else { s }
}

/// Read and check the robot: the URDF and side file parse and make a chain of 2..=7 joints.
pub fn describe(args: &RobotArgs) -> Result<ChainDescription, Error> {
    let d = ChainDescription::from_files(&args.urdf, args.config.as_deref())
        .map_err(|e| Error::Robot(format!("{}: {e}", args.urdf.display())))?;
    if !JOINTS.contains(&d.dof()) {
        return Err(Error::Robot(format!(
            "{}: robot {:?} has {} moving joints; the robot FMUs are built for {} to {}",
            args.urdf.display(),
            d.name,
            d.dof(),
            JOINTS.start(),
            JOINTS.end()
        )));
    }
    Ok(d)
}

/// The resources of the robot's FMUs, `resources/robot.urdf` and (when given)
/// `resources/robot.toml`, byte copies of the files given.
fn resources(args: &RobotArgs) -> Result<Vec<FmuFile>, Error> {
    let read = |p: &Path| {
        fs::read(p).map_err(|source| Error::Io {
            model: String::new(),
            action: "reading",
            path: p.to_path_buf(),
            source,
        })
    };
    let mut files = vec![FmuFile {
        name: format!("resources/{}", robot::fmi::URDF_FILE),
        mode: 0o644,
        data: read(&args.urdf)?,
    }];
    if let Some(c) = &args.config {
        files.push(FmuFile {
            name: format!("resources/{}", robot::fmi::SIDE_FILE),
            mode: 0o644,
            data: read(c)?,
        });
    }
    Ok(files)
}

/// Write `files` (the `resources/...` entries) into `dir` as the FMU would unpack them, for
/// the instantiation the modelDescription is written from; `fresh`: empty `dir` first.
fn stage(dir: &Path, files: &[FmuFile], fresh: bool) -> Result<(), Error> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| Error::Io {
            model: String::new(),
            action: "writing",
            path,
            source,
        }
    };
    if fresh && dir.exists() {
        fs::remove_dir_all(dir).map_err(io(dir))?;
    }
    fs::create_dir_all(dir).map_err(io(dir))?;
    for f in files {
        let rel = f.name.strip_prefix("resources/").unwrap_or(&f.name);
        let path = dir.join(rel);
        fs::write(&path, &f.data).map_err(io(&path))?;
    }
    Ok(())
}

/// Build and package the FD and plant FMUs of the robot of `args`.
pub fn build(args: &RobotArgs, ctx: &Context) -> Result<Vec<Packaged>, Error> {
    let d = describe(args)?;
    let id = identifier(&d.name);
    let files = resources(args)?;
    let staged = ctx.target_dir.join("robots").join(&id).join("resources");
    stage(&staged, &files, true)?;
    let job = Job {
        ctx,
        description: &d,
        urdf: &args.urdf,
        staged: &staged,
        resources: &files,
        id: &id,
        joints: d.dof(),
    };
    match d.dof() {
        2 => job.both::<2>(),
        3 => job.both::<3>(),
        4 => job.both::<4>(),
        5 => job.both::<5>(),
        6 => job.both::<6>(),
        7 => job.both::<7>(),
        n => unreachable!("describe() admits 2..=7 joints, not {n}"),
    }
}

/// One robot's packaging.
struct Job<'a> {
    ctx: &'a Context,
    description: &'a ChainDescription,
    urdf: &'a Path,
    staged: &'a Path,
    resources: &'a [FmuFile],
    id: &'a str,
    joints: usize,
}

/// The FD's crate.
const FD: ModelSpec = ModelSpec {
    package: "manipulator-fd",
    lib_name: "manipulator_fd",
    dir: "fmus/fd",
};

/// The plant's crate.
const PLANT: ModelSpec = ModelSpec {
    package: "manipulator-plant",
    lib_name: "manipulator_plant",
    dir: "fmus/plant",
};

impl Job<'_> {
    fn both<const N: usize>(&self) -> Result<Vec<Packaged>, Error> {
        // Before any build: an arm the plant cannot integrate (nor the FD's model, on the same
        // step) gets no FMUs at all.
        let urdf = |e: String| Error::Robot(format!("{}: {e}", self.urdf.display()));
        let chain = self
            .description
            .build::<N>()
            .map_err(|e| urdf(e.to_string()))?;
        let plant = manipulator_plant::chain::defaults::<N>(self.description);
        manipulator_plant::check_integrable(&plant, &chain).map_err(urdf)?;
        // The FD's start values designed for this arm: resources/fd.toml of the FD FMU.
        let design = design::design::<N>(self.description, &design::Options::default())
            .map_err(|e| urdf(format!("designing the FD's gains and thresholds: {e}")))?;
        let fd_values = FmuFile {
            name: format!("resources/{}", robot::fmi::START_VALUES_FILE),
            mode: 0o644,
            data: design.toml().into_bytes(),
        };
        stage(self.staged, std::slice::from_ref(&fd_values), false)?;
        let mut fd_resources = self.resources.to_vec();
        fd_resources.push(fd_values);
        Ok(vec![
            self.one::<ChainFd<N>>(&FD, &format!("ManipulatorFD_{}", self.id), &fd_resources)?,
            self.one::<ChainPlant<N>>(
                &PLANT,
                &format!("ManipulatorPlant_{}", self.id),
                self.resources,
            )?,
        ])
    }

    /// Build `spec`'s cdylib for N joints and package it as `<name>.fmu`, with the model
    /// description of `M` instantiated from the staged resources.
    fn one<M: Model>(
        &self,
        spec: &ModelSpec,
        name: &str,
        resources: &[FmuFile],
    ) -> Result<Packaged, Error> {
        // A target directory per N: the chain cdylibs have the same file names whatever N (no
        // hash) and as the default FMUs', so a shared directory would hold whichever N was built
        // last. Here no binary for one N can ever be read for another, whatever cargo's change
        // tracking does and whichever builds run side by side.
        let target = self
            .ctx
            .target_dir
            .with_file_name("fmu-robot")
            .join(format!("n{}", self.joints));
        cargo::build_chain_lib(
            &self.ctx.cargo,
            &self.ctx.workspace,
            &target,
            spec.package,
            name,
            self.joints,
        )?;
        let so = package::read_library(name, &spec.library_path(&target))?;
        let context = InstanceContext {
            instance_name: "build-fmu".into(),
            resource_dir: Some(self.staged.to_path_buf()),
        };
        let model = M::instantiate(&context)
            .and_then(|m| fmi2::variables::check_start_values(&m).map(|()| m))
            .map_err(|e| Error::Robot(format!("{name}: {e}")))?;
        let mut md = model_description::model_description_of(self.ctx.epoch, &model);
        md.model_name = name.to_string();
        md.co_simulation.model_identifier = name.to_string();
        let files = fmu_files_of(
            &md,
            M::info().documentation,
            vec![(Platform::Linux64, so)],
            resources.to_vec(),
        )?;
        write_fmu(self.ctx, name, &files)
    }
}

/// `design --robot URDF [--robot-config TOML] [--json FILE]`: the FD start values that
/// `--robot` packages, with what they were measured on; the JSON is what `arm calibrate
/// --gains` reads.
pub fn design_report(args: &RobotArgs, json: Option<&Path>) -> Result<String, Error> {
    let d = describe(args)?;
    let report = |n: Result<(Vec<String>, String), String>| {
        n.map_err(|e| Error::Robot(format!("{}: {e}", args.urdf.display())))
    };
    let o = design::Options::default();
    let (lines, text) = report(match d.dof() {
        2 => design::design::<2>(&d, &o).map(|x| (x.report.clone(), x.json())),
        3 => design::design::<3>(&d, &o).map(|x| (x.report.clone(), x.json())),
        4 => design::design::<4>(&d, &o).map(|x| (x.report.clone(), x.json())),
        5 => design::design::<5>(&d, &o).map(|x| (x.report.clone(), x.json())),
        6 => design::design::<6>(&d, &o).map(|x| (x.report.clone(), x.json())),
        7 => design::design::<7>(&d, &o).map(|x| (x.report.clone(), x.json())),
        n => unreachable!("describe() admits 2..=7 joints, not {n}"),
    })?;
    if let Some(path) = json {
        fs::write(path, &text).map_err(|source| Error::Io {
            model: String::new(),
            action: "writing",
            path: path.to_path_buf(),
            source,
        })?;
    }
    Ok(format!("{}\n{text}", lines.join("\n")))
}
