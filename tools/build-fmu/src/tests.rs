//! Packager tests without cargo: a tiny model, a temporary workspace, and as its library a
//! copy of one that `cargo build-fmu` built (or of the committed test DLLs).

use super::*;
use crate::binary::tests::{built_library, test_dll, with_elf_machine};
use crate::package::{assemble, fmu_files, read_library, resource_files};
use crate::platform::Platform;
use fmi2::{
    DefaultExperiment, InstanceContext, Logger, Model, ModelError, ModelInfo, Shape, Table,
    Variable,
};
use serde::{Deserialize, Serialize};
use std::io::{Cursor, Read};
use std::path::Path;

#[derive(Clone, Serialize, Deserialize)]
struct Dummy {
    u: f64,
    y: f64,
    k: f64,
}

impl Model for Dummy {
    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "DummyModel",
            model_identifier: "DummyId",
            description: "A dummy for the packager's tests",
            author: "",
            version: "1.0",
            license: "MIT",
            units: vec![],
            enumerations: vec![],
            log_categories: vec![],
            default_experiment: DefaultExperiment {
                start_time: 0.0,
                stop_time: 1.0,
                step_size: 0.01,
            },
            documentation: "Dummy.",
        }
    }
    fn variables() -> Vec<Variable<Self>> {
        let mut t = Table::<Dummy>::new();
        t.real("u", Shape::Scalar, "Input", |m, _| m.u)
            .input(|m, _, v| m.u = v);
        t.real("y", Shape::Scalar, "Output", |m, _| m.y).output();
        t.real("k", Shape::Scalar, "Gain", |m, _| m.k)
            .parameter(|m, _, v| m.k = v);
        t.build()
    }
    fn new(_: &InstanceContext) -> Self {
        Dummy {
            u: 0.0,
            y: 0.0,
            k: 2.0,
        }
    }
    fn fixed_step(&self) -> f64 {
        0.01
    }
    fn initialize(&mut self, _: f64, _: &mut Logger<'_>) -> Result<(), ModelError> {
        Ok(())
    }
    fn step(&mut self, _: f64, _: f64, _: &mut Logger<'_>) -> Result<(), ModelError> {
        self.y = self.k * self.u;
        Ok(())
    }
}

const SPEC: ModelSpec = ModelSpec {
    package: "dummy-model",
    lib_name: "dummy_model",
    dir: "dummy",
};

/// A fresh temporary folder, removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let p = std::env::temp_dir().join(format!("build-fmu-test-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        TempDir(p)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The bytes of a real FMU library (the plant's, the smallest).
fn fmu_library() -> Vec<u8> {
    std::fs::read(built_library("manipulator_plant")).unwrap()
}

/// A workspace with a built library and a resources folder; returns the context.
fn workspace(tmp: &Path, with_resources: bool) -> Context {
    let target = tmp.join("target");
    std::fs::create_dir_all(target.join("release")).unwrap();
    std::fs::write(SPEC.library_path(&target), fmu_library()).unwrap();
    if with_resources {
        let r = tmp.join("dummy/resources");
        std::fs::create_dir_all(r.join("sub")).unwrap();
        std::fs::write(r.join("zeta.txt"), "z").unwrap();
        std::fs::write(r.join("alpha.csv"), "a,b\n1,2\n").unwrap();
        std::fs::write(r.join("sub/data.bin"), [0u8, 1, 2]).unwrap();
    }
    Context {
        cargo: "cargo".into(),
        workspace: tmp.to_path_buf(),
        target_dir: target,
        out_dir: tmp.join("dist"),
        epoch: None,
        cross: None,
    }
}

fn names(fmu: &[u8]) -> Vec<String> {
    let mut z = zip::ZipArchive::new(Cursor::new(fmu)).unwrap();
    (0..z.len())
        .map(|i| z.by_index(i).unwrap().name().unwrap().to_string())
        .collect()
}

fn entry(fmu: &[u8], name: &str) -> Vec<u8> {
    let mut z = zip::ZipArchive::new(Cursor::new(fmu)).unwrap();
    let mut out = Vec::new();
    z.by_name(name).unwrap().read_to_end(&mut out).unwrap();
    out
}

#[test]
fn library_path_is_cargos_lib_name() {
    assert_eq!(
        SPEC.library_path(Path::new("/t")),
        PathBuf::from("/t/release/libdummy_model.so")
    );
}

#[test]
fn fmu_layout_renames_the_library_and_orders_entries() {
    let tmp = TempDir::new("layout");
    let ctx = workspace(&tmp.0, true);
    let p = assemble::<Dummy>(&SPEC, &ctx, &SPEC.library_path(&ctx.target_dir), &[]).unwrap();
    assert_eq!(p.path, tmp.0.join("dist/DummyModel.fmu"));
    assert_eq!(p.model, "DummyModel");
    let bytes = std::fs::read(&p.path).unwrap();
    assert_eq!(p.size, bytes.len() as u64);
    assert_eq!(
        names(&bytes),
        [
            "modelDescription.xml",
            "binaries/linux64/DummyId.so",
            "documentation/index.html",
            "resources/alpha.csv",
            "resources/sub/data.bin",
            "resources/zeta.txt",
        ]
    );
    assert_eq!(
        entry(&bytes, "binaries/linux64/DummyId.so"),
        std::fs::read(SPEC.library_path(&ctx.target_dir)).unwrap()
    );
    assert_eq!(entry(&bytes, "resources/sub/data.bin"), [0, 1, 2]);
    let xml = String::from_utf8(entry(&bytes, "modelDescription.xml")).unwrap();
    assert_eq!(
        xml,
        model_description::to_xml(&model_description::model_description_at::<Dummy>(None)).unwrap()
    );
    assert!(xml.contains("modelIdentifier=\"DummyId\""));
    let html = String::from_utf8(entry(&bytes, "documentation/index.html")).unwrap();
    assert!(html.contains("<h1>DummyModel</h1>"));
    // Permissions: the library executable, the rest not.
    let mut z = zip::ZipArchive::new(Cursor::new(&bytes)).unwrap();
    for i in 0..z.len() {
        let e = z.by_index(i).unwrap();
        let want = if e.name().unwrap().ends_with(".so") {
            0o755
        } else {
            0o644
        };
        assert_eq!(
            e.unix_mode().unwrap() & 0o777,
            want,
            "{}",
            e.name().unwrap()
        );
    }
    // No partial file left behind.
    assert_eq!(std::fs::read_dir(tmp.0.join("dist")).unwrap().count(), 1);
}

#[test]
fn packaging_twice_gives_identical_bytes() {
    let tmp = TempDir::new("twice");
    let ctx = workspace(&tmp.0, true);
    let so = SPEC.library_path(&ctx.target_dir);
    let a = std::fs::read(assemble::<Dummy>(&SPEC, &ctx, &so, &[]).unwrap().path).unwrap();
    // Touch the inputs: new mtimes must not matter.
    std::thread::sleep(std::time::Duration::from_millis(1100));
    std::fs::write(&so, std::fs::read(&so).unwrap()).unwrap();
    std::fs::write(tmp.0.join("dummy/resources/zeta.txt"), "z").unwrap();
    let b = std::fs::read(assemble::<Dummy>(&SPEC, &ctx, &so, &[]).unwrap().path).unwrap();
    assert_eq!(a, b);
    // SOURCE_DATE_EPOCH changes the timestamps and generationDateAndTime, reproducibly.
    let ctx2 = Context {
        epoch: Some(model_description::UtcDateTime::from_unix(1_700_000_000)),
        ..ctx
    };
    let c = std::fs::read(assemble::<Dummy>(&SPEC, &ctx2, &so, &[]).unwrap().path).unwrap();
    let d = std::fs::read(assemble::<Dummy>(&SPEC, &ctx2, &so, &[]).unwrap().path).unwrap();
    assert_ne!(a, c);
    assert_eq!(c, d);
    let xml = String::from_utf8(entry(&c, "modelDescription.xml")).unwrap();
    assert!(xml.contains("generationDateAndTime=\"2023-11-14T22:13:20Z\""));
}

#[test]
fn no_resources_folder_is_fine() {
    let tmp = TempDir::new("nores");
    let ctx = workspace(&tmp.0, false);
    assert!(
        resource_files("DummyModel", &tmp.0.join("dummy/resources"))
            .unwrap()
            .is_empty()
    );
    let files = fmu_files::<Dummy>(None, vec![(Platform::Linux64, vec![1, 2, 3])], vec![]).unwrap();
    assert_eq!(files.len(), 3);
    let p = assemble::<Dummy>(&SPEC, &ctx, &SPEC.library_path(&ctx.target_dir), &[]).unwrap();
    assert_eq!(names(&std::fs::read(p.path).unwrap()).len(), 3);
}

#[test]
fn library_errors_name_model_and_file() {
    let tmp = TempDir::new("badlib");
    let missing = tmp.0.join("libnothing.so");
    let e = read_library("DummyModel", &missing).unwrap_err();
    assert!(matches!(e, Error::MissingLibrary { .. }));
    assert!(e.to_string().contains("DummyModel") && e.to_string().contains("libnothing.so"));

    // An x86-64 ELF without a single fmi2 function: this test program.
    let no_exports = tmp.0.join("libnoexports.so");
    std::fs::copy(std::env::current_exe().unwrap(), &no_exports).unwrap();
    let e = read_library("DummyModel", &no_exports)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("does not export 34 of the FMI 2.0 Co-Simulation functions"),
        "{e}"
    );
    assert!(e.contains("fmu-exports"), "{e}");

    assert!(
        e.contains("DummyModel: ") && e.contains("libnoexports.so"),
        "{e}"
    );

    let text = tmp.0.join("libtext.so");
    std::fs::write(&text, "not a library").unwrap();
    let e = read_library("DummyModel", &text).unwrap_err().to_string();
    assert!(
        e.contains("libtext.so") && e.contains("not an ELF or PE file"),
        "{e}"
    );

    let dll = tmp.0.join("m.dll");
    std::fs::write(&dll, test_dll("fmi2_stub.dll")).unwrap();
    let e = read_library("DummyModel", &dll).unwrap_err().to_string();
    assert!(
        e.contains("m.dll") && e.contains("a PE file, not an ELF shared object"),
        "{e}"
    );
}

#[test]
fn command_line() {
    let args = |a: &[&str]| parse_args(a.iter().map(|s| s.to_string()));
    assert_eq!(args(&[]).unwrap(), Args::default());
    let a = args(&["--out", "/tmp/x", "--only", "A", "--only=B"]).unwrap();
    assert_eq!(a.out, Some(PathBuf::from("/tmp/x")));
    assert_eq!(a.only, ["A", "B"]);
    assert_eq!(args(&["--out=d"]).unwrap().out, Some(PathBuf::from("d")));
    assert!(args(&["-h"]).unwrap().help);
    assert!(args(&["--all-platforms"]).unwrap().all_platforms);
    assert!(!a.all_platforms);
    for bad in [
        &["--out"][..],
        &["--only="],
        &["--frobnicate"],
        &["extra"],
        &["--all-platforms=yes"],
        &["--robot-config", "r.toml"],
        &["--robot", "r.urdf", "--only", "ManipulatorFD"],
        &["--robot", "r.urdf", "--all-platforms"],
        &["--robot"],
    ] {
        let e = args(bad).unwrap_err();
        assert_eq!(e.exit_code(), 2, "{bad:?}");
        assert!(e.to_string().contains("usage: cargo build-fmu"));
    }
}

#[test]
fn robot_command_line_and_names() {
    let args = |a: &[&str]| parse_args(a.iter().map(|s| s.to_string()));
    let a = args(&[
        "--robot",
        "ur5.urdf",
        "--robot-config=ur5.toml",
        "--out",
        "d",
    ])
    .unwrap();
    assert_eq!(a.robot, Some(PathBuf::from("ur5.urdf")));
    assert_eq!(a.robot_config, Some(PathBuf::from("ur5.toml")));
    assert_eq!(crate::robot::identifier("ur5"), "ur5");
    assert_eq!(crate::robot::identifier("my-arm 2.0"), "my_arm_2_0");
    assert_eq!(crate::robot::identifier(""), "robot");
}

#[test]
fn a_robot_the_fmus_cannot_be_built_for_is_refused_naming_it() {
    let dir = std::env::temp_dir().join(format!("build-fmu-robot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let one_joint = dir.join("one.urdf");
    std::fs::write(
        &one_joint,
        r#"<robot name="one"><link name="base"/><link name="l1"><inertial><mass value="1"/>
           <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
           <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
           <limit lower="-1" upper="1" effort="10" velocity="1"/></joint></robot>"#,
    )
    .unwrap();
    let args = crate::robot::RobotArgs {
        urdf: one_joint,
        config: None,
    };
    let e = crate::robot::describe(&args).unwrap_err().to_string();
    assert!(
        e.contains("has 1 moving joints") && e.contains("2 to 7"),
        "{e}"
    );
    let missing = crate::robot::RobotArgs {
        urdf: dir.join("none.urdf"),
        config: None,
    };
    let e = crate::robot::describe(&missing).unwrap_err().to_string();
    assert!(e.starts_with("--robot ") && e.contains("none.urdf"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn selection_by_model_name() {
    let dummy = || Entry {
        spec: SPEC,
        name: model_name::<Dummy>,
        package: package::<Dummy>,
    };
    let table = [dummy()];
    assert_eq!(select(&table, &[]).unwrap().len(), 1);
    assert_eq!(select(&table, &["DummyModel".into()]).unwrap().len(), 1);
    let e = select(&table, &["Nope".into()]).err().unwrap();
    assert_eq!(
        e.to_string(),
        "--only Nope: no such model (known: DummyModel)"
    );
    assert_eq!(e.exit_code(), 2);
}

#[test]
fn the_table_is_consistent() {
    let mut seen = std::collections::BTreeSet::new();
    for m in MODELS {
        assert!(seen.insert((m.name)()), "duplicate model {}", (m.name)());
        assert_eq!(m.spec.lib_name, m.spec.package.replace('-', "_"));
        assert!(
            workspace_root()
                .join(m.spec.dir)
                .join("Cargo.toml")
                .is_file(),
            "{}",
            m.spec.dir
        );
    }
}

#[test]
fn more_platforms_go_next_to_linux64() {
    use crate::package::read_platform_library;
    let tmp = TempDir::new("platforms");
    let ctx = workspace(&tmp.0, false);
    let arm = with_elf_machine(fmu_library(), object::elf::EM_AARCH64);
    let arm_path = tmp.0.join("libdummy_model_aarch64.so");
    std::fs::write(&arm_path, &arm).unwrap();
    let so = SPEC.library_path(&ctx.target_dir);
    let dll_path = tmp.0.join("dummy_model.dll");
    std::fs::write(&dll_path, test_dll("fmi2_stub.dll")).unwrap();
    let extra = [
        (Platform::Win64, dll_path.clone()),
        (Platform::Aarch64Linux, arm_path.clone()),
    ];
    let p = assemble::<Dummy>(&SPEC, &ctx, &so, &extra).unwrap();
    let bytes = std::fs::read(&p.path).unwrap();
    assert_eq!(
        names(&bytes),
        [
            "modelDescription.xml",
            "binaries/linux64/DummyId.so",
            "binaries/win64/DummyId.dll",
            "binaries/aarch64-linux/DummyId.so",
            "documentation/index.html",
        ]
    );
    assert_eq!(entry(&bytes, "binaries/aarch64-linux/DummyId.so"), arm);
    assert_eq!(
        entry(&bytes, "binaries/win64/DummyId.dll"),
        test_dll("fmi2_stub.dll")
    );
    // A library of the wrong machine is refused, naming model, file and platform.
    let e = read_platform_library("DummyModel", Platform::Aarch64Linux, &so)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("DummyModel") && e.contains("machine x86-64, not aarch64"),
        "{e}"
    );
    let e = assemble::<Dummy>(&SPEC, &ctx, &so, &[(Platform::Linux64, arm_path)])
        .unwrap_err()
        .to_string();
    assert!(e.contains("machine aarch64, not x86-64"), "{e}");
    // A DLL that needs MinGW's runtime is refused, with every problem named.
    std::fs::write(&dll_path, test_dll("foreign_import.dll")).unwrap();
    let e = read_platform_library("DummyModel", Platform::Win64, &dll_path)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("DummyModel: ")
            && e.contains("dummy_model.dll is not a usable FMU binary: it does not export 33")
            && e.contains("it imports libwinpthread-1.dll, not Windows system DLLs"),
        "{e}"
    );
    let e = read_platform_library("DummyModel", Platform::Win64, &so)
        .unwrap_err()
        .to_string();
    assert!(e.contains("an ELF file, not a PE DLL"), "{e}");
}

#[test]
fn inspect_prints_what_the_check_reads() {
    let so = built_library("manipulator_fd");
    let files = [so.display().to_string(), test_dll_path("fmi2_stub.dll")];
    let out = inspect(&files).unwrap();
    let so_part = format!(
        "file {}\nformat ELF\nmachine x86-64\nkind shared library\n",
        files[0]
    );
    assert!(out.starts_with(&so_part), "{out}");
    let dll_part = format!(
        "file {}\nformat PE\nmachine x86-64\nkind shared library\n",
        files[1]
    );
    assert!(out.contains(&dll_part), "{out}");
    assert_eq!(out.matches("\nexport fmi2DoStep\n").count(), 2);
    assert!(out.contains("\nneeded libc.so.6\n") && out.contains("\nneeded KERNEL32.dll\n"));
    assert!(out.contains("\nversion GLIBC_2."), "{out}");
    assert!(out.ends_with('\n'));

    let e = inspect(&[]).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(
        e.to_string()
            .contains("cargo build-fmu inspect <library file>")
    );
    let manifest = format!("{}/Cargo.toml", env!("CARGO_MANIFEST_DIR"));
    let e = inspect(std::slice::from_ref(&manifest))
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with(&format!("{manifest}: not an ELF or PE file")),
        "{e}"
    );
    let e = inspect(&["/nonexistent/lib.so".into()])
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("reading /nonexistent/lib.so: "), "{e}");
}

fn test_dll_path(name: &str) -> String {
    format!("{}/testdata/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn a_missing_cross_setup_says_what_to_run() {
    let e = Error::CrossSetup {
        missing: vec!["/usr/bin/cargo".into(), "x86_64-w64-mingw32-gcc".into()],
    };
    let m = e.to_string();
    assert!(m.starts_with("--all-platforms needs /usr/bin/cargo, x86_64-w64-mingw32-gcc"));
    assert!(m.contains("run scripts/cross-setup"), "{m}");
    assert_eq!(e.exit_code(), 1);
}
