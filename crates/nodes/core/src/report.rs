//! What a core says besides its messages: log records (the shell hands them
//! to `log`, hence stderr and `/rosout`), `/diagnostics` statuses, and the
//! rate limit of repeated warnings, all on the time passed in.

use std::time::Duration;
use wl_control::guard::Severity;
use wl_control::Faults;

/// The level of a log record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum LogLevel {
    /// Something failed: the machine is not controlled as it should be.
    Error,
    /// Something is off, and handled.
    Warn,
    /// How things go.
    Info,
}

/// The level of a `/diagnostics` status (`diagnostic_msgs/DiagnosticStatus`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum DiagLevel {
    /// Fine.
    Ok,
    /// Degraded.
    Warn,
    /// Failed.
    Error,
}

impl DiagLevel {
    /// The message's `level` byte (OK 0, WARN 1, ERROR 2).
    pub fn byte(self) -> u8 {
        match self {
            Self::Ok => 0,
            Self::Warn => 1,
            Self::Error => 2,
        }
    }
}

/// One node's `/diagnostics` status.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    /// The header stamp (the plant's time the node last saw), seconds.
    pub stamp_s: f64,
    /// Level.
    pub level: DiagLevel,
    /// What it says.
    pub message: String,
    /// Key/value pairs.
    pub values: Vec<(String, String)>,
}

impl Diagnostic {
    /// The value of `key`, if reported.
    pub fn value(&self, key: &str) -> Option<&str> {
        self.values
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
}

/// A key/value pair of a [`Diagnostic`] from anything printable.
pub fn kv(key: &str, value: impl ToString) -> (String, String) {
    (key.to_string(), value.to_string())
}

/// One thing a core has to say.
#[derive(Debug, Clone, PartialEq)]
pub enum Out<M> {
    /// A message of the node's own (the node's message type `M`).
    Publish(M),
    /// A log record.
    Log(LogLevel, String),
    /// A `/diagnostics` status.
    Diagnostic(Diagnostic),
}

/// What a core has said since the shell last drained it, in order.
#[derive(Debug, Clone)]
pub struct Outbox<M> {
    items: Vec<Out<M>>,
}

impl<M> Default for Outbox<M> {
    fn default() -> Self {
        Self { items: Vec::new() }
    }
}

impl<M> Outbox<M> {
    /// A message to publish.
    pub fn publish(&mut self, m: M) {
        self.items.push(Out::Publish(m));
    }

    /// A log record.
    pub fn log(&mut self, level: LogLevel, text: impl Into<String>) {
        self.items.push(Out::Log(level, text.into()));
    }

    /// An ERROR record.
    pub fn error(&mut self, text: impl Into<String>) {
        self.log(LogLevel::Error, text);
    }

    /// A WARN record.
    pub fn warn(&mut self, text: impl Into<String>) {
        self.log(LogLevel::Warn, text);
    }

    /// An INFO record.
    pub fn info(&mut self, text: impl Into<String>) {
        self.log(LogLevel::Info, text);
    }

    /// A WARN record unless `throttle` held it back.
    pub fn warn_limited(&mut self, throttle: &mut Throttle, now: Duration, text: &str) {
        if let Some(t) = throttle.admit(now, text) {
            self.warn(t);
        }
    }

    /// A `/diagnostics` status.
    pub fn diagnostic(&mut self, d: Diagnostic) {
        self.items.push(Out::Diagnostic(d));
    }

    /// Everything said so far, oldest first; the outbox is empty after.
    pub fn drain(&mut self) -> std::vec::Drain<'_, Out<M>> {
        self.items.drain(..)
    }

    /// Nothing to say.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }
}

/// At most one line per `every` of the node's time, counting the ones it
/// held back (a flood of bad samples is one line a second, not thousands).
#[derive(Debug, Clone)]
pub struct Throttle {
    every: Duration,
    last: Option<Duration>,
    held: u64,
}

impl Throttle {
    /// At most one line per `every`.
    pub fn new(every: Duration) -> Self {
        Self {
            every,
            last: None,
            held: 0,
        }
    }

    /// One a second.
    pub fn per_second() -> Self {
        Self::new(Duration::from_secs(1))
    }

    /// The line to write for `msg` at `now`, or `None` when one went out
    /// less than `every` ago.
    pub fn admit(&mut self, now: Duration, msg: &str) -> Option<String> {
        if self
            .last
            .is_some_and(|l| now.saturating_sub(l) < self.every)
        {
            self.held += 1;
            return None;
        }
        let line = if self.held > 0 {
            format!("{msg} (and {} more since the last warning)", self.held)
        } else {
            msg.to_string()
        };
        self.held = 0;
        self.last = Some(now);
        Some(line)
    }

    /// Lines held back since the last one written.
    pub fn held(&self) -> u64 {
        self.held
    }
}

/// `/diagnostics` level and message for the faults seen since the last
/// report (`extra` names other problems, e.g. refused samples).
pub fn fault_report(faults: Faults, extra: Option<&str>) -> (DiagLevel, String) {
    let names: Vec<&str> = faults.iter().map(|f| f.name()).collect();
    let level = match faults.severity() {
        Some(Severity::Error) => DiagLevel::Error,
        Some(Severity::Warn) => DiagLevel::Warn,
        None if extra.is_some() => DiagLevel::Warn,
        None => DiagLevel::Ok,
    };
    let mut msg = names.join(", ");
    if let Some(e) = extra {
        if !msg.is_empty() {
            msg.push_str("; ");
        }
        msg.push_str(e);
    }
    if msg.is_empty() {
        msg = "running".into();
    }
    (level, msg)
}

/// The names of `faults`, comma-separated (the diagnostics' `faults` value).
pub fn fault_names(faults: Faults) -> String {
    faults
        .iter()
        .map(|f| f.name())
        .collect::<Vec<_>>()
        .join(",")
}

#[cfg(test)]
mod tests {
    use super::*;
    use wl_control::Fault;

    #[test]
    fn the_report_is_as_bad_as_the_worst_fault() {
        let mut f = Faults::default();
        assert_eq!(fault_report(f, None), (DiagLevel::Ok, "running".into()));
        f.set(Fault::SetpointRejected, true);
        assert_eq!(fault_report(f, None).0, DiagLevel::Warn);
        f.set(Fault::Deadman, true);
        let (level, msg) = fault_report(f, Some("2 bad samples"));
        assert_eq!(level, DiagLevel::Error);
        assert_eq!(msg, "setpoint_rejected, deadman; 2 bad samples");
    }

    #[test]
    fn a_flood_of_warnings_is_one_line_a_second_with_the_count() {
        let mut t = Throttle::per_second();
        let ms = Duration::from_millis;
        assert_eq!(t.admit(ms(0), "bad").as_deref(), Some("bad"));
        for i in 1..1000 {
            assert_eq!(t.admit(ms(i), "bad"), None);
        }
        assert_eq!(t.held(), 999);
        assert_eq!(
            t.admit(ms(1000), "bad").as_deref(),
            Some("bad (and 999 more since the last warning)")
        );
        assert_eq!(t.held(), 0);
    }
}
