//! A wall-clock bound on a test (the test harness has none): a watchdog thread that ends the test
//! process, naming the test, when it is still running at its bound, so a hang fails fast instead
//! of holding `cargo test` (and CI) for ever. Shared through `#[path]` by the tests that couple
//! long runs (`fmus/fd/tests/`, `fmus/system/tests/`, `conformance/tests/`).

use std::io::Write;
use std::sync::mpsc::{self, RecvTimeoutError, Sender};
use std::time::Duration;

/// The watchdog of one test: dropping it (the test returned or panicked) stops the watchdog.
pub struct Bound {
    _ended: Sender<()>,
}

/// Start the watchdog of the calling test: at `limit` of wall-clock time it prints the test's
/// name (the harness names the test's thread after it) and exits with status 101, as a failed
/// test does.
#[must_use = "the bound holds as long as the guard lives"]
pub fn bound(limit: Duration) -> Bound {
    let name = std::thread::current().name().unwrap_or("a test").to_owned();
    let (ended, watch) = mpsc::channel::<()>();
    std::thread::spawn(move || {
        if let Err(RecvTimeoutError::Timeout) = watch.recv_timeout(limit) {
            // To stderr itself: the harness captures what eprintln! writes, and it would be lost.
            let _ = writeln!(
                std::io::stderr(),
                "\ntest {name}: still running at its wall-clock bound of {} s: ended",
                limit.as_secs_f64()
            );
            std::process::exit(101);
        }
    });
    Bound { _ended: ended }
}
