//! The fuzz target's seed corpus (fuzz/seeds/fmi_calls/) and every input the fuzzer found a
//! problem with (conformance/regressions/, one file per finding, named after it), replayed on
//! the same interpreter (`fmu_conformance::drive`, the linked models): each must run without
//! `fmi2Fatal`, without an unlogged error and without a crash.

use std::path::Path;

fn replay(dir: &Path) -> usize {
    let mut n = 0;
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file() && p.extension().is_none_or(|e| e != "md"))
        .collect();
    files.sort();
    for p in files {
        let data = std::fs::read(&p).unwrap();
        let name = p.display().to_string();
        let r = std::panic::catch_unwind(|| fmu_conformance::drive::run(&data));
        assert!(
            r.is_ok(),
            "{name} fails (replay: cargo test -p fmu-conformance --test fuzz_inputs)"
        );
        n += 1;
    }
    n
}

#[test]
fn the_seed_corpus_runs_clean() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz/seeds/fmi_calls");
    assert!(replay(&dir) >= 8, "the committed seeds are missing");
}

#[test]
fn every_fuzz_finding_stays_fixed() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("regressions");
    replay(&dir);
}
