//! Logging to stderr and to `/rosout` (where `rqt_console`, `ros2 topic echo
//! /rosout` and rclpy subscribers see it), with the node's name.

use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

use ros2_client::log::LogLevel;
use ros2_client::rosout::{NodeLoggingHandle, RosoutRaw};

/// Severity, ordered like rcutils'.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    /// Debug.
    Debug = 10,
    /// Info.
    Info = 20,
    /// Warning.
    Warn = 30,
    /// Error.
    Error = 40,
}

impl Level {
    /// Parses `debug`, `info`, `warn`, `error` (any case).
    pub fn parse(s: &str) -> Option<Self> {
        match s.to_ascii_lowercase().as_str() {
            "debug" => Some(Self::Debug),
            "info" => Some(Self::Info),
            "warn" | "warning" => Some(Self::Warn),
            "error" | "fatal" => Some(Self::Error),
            _ => None,
        }
    }
    fn label(self) -> &'static str {
        match self {
            Self::Debug => "DEBUG",
            Self::Info => "INFO",
            Self::Warn => "WARN",
            Self::Error => "ERROR",
        }
    }
    fn ros(self) -> LogLevel {
        match self {
            Self::Debug => LogLevel::Debug,
            Self::Info => LogLevel::Info,
            Self::Warn => LogLevel::Warn,
            Self::Error => LogLevel::Error,
        }
    }
}

/// A cheap, cloneable logger of one node.
#[derive(Clone)]
pub struct Logger {
    name: Arc<str>,
    rosout: Option<Arc<NodeLoggingHandle>>,
    min_level: Arc<AtomicU8>,
}

impl std::fmt::Debug for Logger {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Logger").field("name", &self.name).finish()
    }
}

impl Logger {
    /// A logger that writes to stderr only.
    pub fn stderr(name: &str) -> Self {
        Self {
            name: name.into(),
            rosout: None,
            min_level: Arc::new(AtomicU8::new(Level::Info as u8)),
        }
    }

    pub(crate) fn with_rosout(name: &str, handle: NodeLoggingHandle, level: Level) -> Self {
        Self {
            name: name.into(),
            rosout: Some(Arc::new(handle)),
            min_level: Arc::new(AtomicU8::new(level as u8)),
        }
    }

    /// Logs `msg` at `level` from `file:line`.
    pub fn log(&self, level: Level, msg: &str, file: &str, line: u32) {
        if (level as u8) < self.min_level.load(Ordering::Relaxed) {
            return;
        }
        let now = ros2_client::builtin_interfaces::Time::now();
        let nanos = now.to_nanos();
        eprintln!(
            "[{}] [{}.{:09}] [{}]: {}",
            level.label(),
            nanos.div_euclid(1_000_000_000),
            nanos.rem_euclid(1_000_000_000),
            self.name,
            msg
        );
        if let Some(h) = &self.rosout {
            h.rosout_raw(now, level.ros(), &self.name, msg, file, "", line);
        }
    }
}

/// `log!(logger, Level::Info, "...", args)`.
#[macro_export]
macro_rules! log_at {
    ($logger:expr, $lvl:expr, $($arg:tt)+) => {
        $logger.log($lvl, &format!($($arg)+), file!(), line!())
    };
}

/// Logs at info level.
#[macro_export]
macro_rules! info {
    ($logger:expr, $($arg:tt)+) => { $crate::log_at!($logger, $crate::log::Level::Info, $($arg)+) };
}

/// Logs at warn level.
#[macro_export]
macro_rules! warn {
    ($logger:expr, $($arg:tt)+) => { $crate::log_at!($logger, $crate::log::Level::Warn, $($arg)+) };
}

/// Logs at error level.
#[macro_export]
macro_rules! error {
    ($logger:expr, $($arg:tt)+) => { $crate::log_at!($logger, $crate::log::Level::Error, $($arg)+) };
}

/// Logs at debug level.
#[macro_export]
macro_rules! debug {
    ($logger:expr, $($arg:tt)+) => { $crate::log_at!($logger, $crate::log::Level::Debug, $($arg)+) };
}

/// Records of the libraries' `log` facade that a node's log should carry:
/// ros2-client's service notes (a response held back until the client's
/// response reader is discovered, or written without it), printed like the
/// node's own lines with the library's module after the message. Other
/// library records stay silent, as before.
struct LibraryLog {
    node: String,
}

impl LibraryLog {
    const TARGET: &'static str = "ros2_client::service";
}

impl log::Log for LibraryLog {
    fn enabled(&self, m: &log::Metadata<'_>) -> bool {
        m.level() <= log::Level::Info && m.target().starts_with(Self::TARGET)
    }

    fn log(&self, r: &log::Record<'_>) {
        if !self.enabled(r.metadata()) {
            return;
        }
        let label = match r.level() {
            log::Level::Error => "ERROR",
            log::Level::Warn => "WARN",
            _ => "INFO",
        };
        let nanos = ros2_client::builtin_interfaces::Time::now().to_nanos();
        eprintln!(
            "[{label}] [{}.{:09}] [{}]: {} ({})",
            nanos.div_euclid(1_000_000_000),
            nanos.rem_euclid(1_000_000_000),
            self.node,
            r.args(),
            r.target()
        );
    }

    fn flush(&self) {}
}

/// Routes the libraries' records of [`LibraryLog`] to stderr under `node`'s
/// name (once per process; later calls do nothing).
pub(crate) fn forward_library_logs(node: &str) {
    if log::set_boxed_logger(Box::new(LibraryLog { node: node.into() })).is_ok() {
        log::set_max_level(log::LevelFilter::Info);
    }
}
