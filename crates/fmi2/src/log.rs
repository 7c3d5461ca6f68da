//! Logging through the importer's `fmi2CallbackLogger`.
//!
//! The logger is variadic and importers treat the message differently (printf-style or as plain
//! text), so the message is formatted here and passed as the format string with every `%`
//! doubled and no further arguments: both kinds of importer then show it as written.

use crate::ffi::{CallbackLogger, Fmi2Status};
use std::ffi::{CStr, CString, c_void};
use std::fmt;

/// A log category: an index into [`STANDARD_CATEGORIES`] followed by the model's own.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Category(pub u8);

impl Category {
    /// `logEvents`: initialization, termination, resets, state changes.
    pub const EVENTS: Category = Category(0);
    /// `logStatusWarning`.
    pub const WARNING: Category = Category(1);
    /// `logStatusError`.
    pub const ERROR: Category = Category(2);
    /// `logStatusFatal`.
    pub const FATAL: Category = Category(3);
    /// `logAll`: everything, including every FMI call.
    pub const ALL: Category = Category(4);
    /// First index free for a model's own categories.
    pub const FIRST_MODEL: u8 = 5;
}

/// The categories every FMU of this layer declares.
pub const STANDARD_CATEGORIES: [(&str, &str); 5] = [
    (
        "logEvents",
        "Initialization, termination, resets and other events",
    ),
    ("logStatusWarning", "Calls that return fmi2Warning"),
    ("logStatusError", "Calls that return fmi2Error"),
    ("logStatusFatal", "Calls that return fmi2Fatal"),
    ("logAll", "Every message, including each FMI call"),
];

/// The importer's logger and the instance's category filter.
#[derive(Clone)]
pub struct LogSink {
    pub(crate) callback: Option<CallbackLogger>,
    pub(crate) env: *mut c_void,
    pub(crate) instance_name: CString,
    /// Names of all categories (standard then model), as C strings.
    pub(crate) category_names: Vec<CString>,
    /// Bit i: category i enabled for debug messages.
    pub(crate) mask: u64,
}

// SAFETY-free reasoning: the environment pointer is only handed back to the importer's own
// logger; FMI allows an instance to be used from another thread than the one that created it.
unsafe impl Send for LogSink {}

impl LogSink {
    /// A sink that drops everything (no callback).
    pub fn silent() -> Self {
        LogSink {
            callback: None,
            env: std::ptr::null_mut(),
            instance_name: CString::default(),
            category_names: Vec::new(),
            mask: 0,
        }
    }

    /// Whether debug messages of `cat` would be sent.
    #[inline]
    pub fn enabled(&self, cat: Category) -> bool {
        // logAll switches every category on.
        self.callback.is_some() && (self.mask & ((1u64 << cat.0) | (1u64 << Category::ALL.0))) != 0
    }

    /// Send `msg` with `status` under `cat` if a logger exists. Status messages (warning, error,
    /// fatal) are always sent: a master must learn why a call failed even with debug logging off.
    pub fn send(&self, cat: Category, status: Fmi2Status, msg: fmt::Arguments<'_>) {
        let Some(cb) = self.callback else { return };
        let is_status = matches!(
            status,
            Fmi2Status::Warning | Fmi2Status::Discard | Fmi2Status::Error | Fmi2Status::Fatal
        );
        if !is_status && !self.enabled(cat) {
            return;
        }
        let text = escape_percent(&fmt::format(msg));
        let category = self
            .category_names
            .get(cat.0 as usize)
            .map(|c| c.as_c_str())
            .unwrap_or(c"logAll");
        // SAFETY: the callback comes from the importer's fmi2CallbackFunctions; all strings are
        // NUL-terminated and live for the duration of the call; no variadic arguments follow.
        unsafe {
            cb(
                self.env,
                self.instance_name.as_ptr(),
                status as i32,
                category.as_ptr(),
                text.as_ptr(),
            );
        }
    }
}

/// `%` doubled, interior NULs dropped, as a C string.
fn escape_percent(s: &str) -> CString {
    let mut out = Vec::with_capacity(s.len() + 8);
    for b in s.bytes() {
        match b {
            b'%' => out.extend_from_slice(b"%%"),
            0 => {}
            _ => out.push(b),
        }
    }
    CString::new(out).unwrap_or_default()
}

/// The logger a model sees during a call.
pub struct Logger<'a> {
    sink: &'a LogSink,
    warned: bool,
}

impl<'a> Logger<'a> {
    /// Wrap the instance's sink.
    pub fn new(sink: &'a LogSink) -> Self {
        Logger {
            sink,
            warned: false,
        }
    }

    /// Whether debug messages of `cat` are on. Check this before formatting anything costly.
    #[inline]
    pub fn enabled(&self, cat: Category) -> bool {
        self.sink.enabled(cat)
    }

    /// A debug message (sent only when `cat` is enabled; `format_args!` costs nothing otherwise).
    #[inline]
    pub fn info(&mut self, cat: Category, msg: fmt::Arguments<'_>) {
        if self.sink.enabled(cat) {
            self.sink.send(cat, Fmi2Status::Ok, msg);
        }
    }

    /// A warning: always sent, and the call that is running returns `fmi2Warning`.
    pub fn warn(&mut self, msg: fmt::Arguments<'_>) {
        self.warned = true;
        self.sink.send(Category::WARNING, Fmi2Status::Warning, msg);
    }

    /// Whether [`Logger::warn`] was called.
    pub fn warned(&self) -> bool {
        self.warned
    }
}

/// The instance name, for messages.
impl LogSink {
    /// The instance name as text.
    pub fn instance_name(&self) -> &str {
        self.instance_name.to_str().unwrap_or("")
    }

    /// The category names as text.
    pub fn category_name(&self, cat: Category) -> &str {
        self.category_names
            .get(cat.0 as usize)
            .and_then(|c| c.to_str().ok())
            .unwrap_or("logAll")
    }

    /// Look a category up by name.
    pub fn category_by_name(&self, name: &CStr) -> Option<Category> {
        self.category_names
            .iter()
            .position(|c| c.as_c_str() == name)
            .map(|i| Category(i as u8))
    }
}
