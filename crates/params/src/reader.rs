//! Typed, range-checked reads from a flat parameter map, remembering which
//! keys were read so unknown keys (typos) can be reported.

use crate::error::{ParamError, ParamErrorKind};
use crate::file::Entry;
use crate::value::ParamValue;
use std::cell::RefCell;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;

/// An interval of allowed values, in the unit of the key.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// Lower bound excluded.
    pub lo_open: bool,
    /// Upper bound excluded.
    pub hi_open: bool,
}

impl Range {
    /// `[lo, hi]`
    pub const fn closed(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            hi,
            lo_open: false,
            hi_open: false,
        }
    }
    /// `(lo, hi]`
    pub const fn above(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            hi,
            lo_open: true,
            hi_open: false,
        }
    }
    /// `(0, hi]`: a strictly positive physical quantity with a sanity cap.
    pub const fn positive(hi: f64) -> Self {
        Self::above(0.0, hi)
    }
    /// Is `v` inside?
    pub fn contains(&self, v: f64) -> bool {
        let lo_ok = if self.lo_open {
            v > self.lo
        } else {
            v >= self.lo
        };
        let hi_ok = if self.hi_open {
            v < self.hi
        } else {
            v <= self.hi
        };
        lo_ok && hi_ok
    }
}

impl fmt::Display for Range {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}{}, {}{}",
            if self.lo_open { "(" } else { "[" },
            self.lo,
            self.hi,
            if self.hi_open { ")" } else { "]" }
        )
    }
}

/// What a key may hold, as the reader checked it: the source of the
/// parameter descriptors (type, range, constraints) a node declares.
#[derive(Debug, Clone, PartialEq)]
pub enum Spec {
    /// A double inside the range.
    Double(Range),
    /// A double array (of `len` values if given), each inside the range.
    DoubleArray {
        /// Every element's range.
        range: Range,
        /// Required length.
        len: Option<usize>,
    },
    /// An integer in `[lo, hi]`.
    Integer {
        /// Smallest.
        lo: i64,
        /// Largest.
        hi: i64,
    },
    /// A bool.
    Bool,
    /// Any string.
    String,
    /// One of these strings.
    Choice(Vec<String>),
}

/// Reads typed values out of one node's flat parameter map.
pub struct Reader<'a> {
    params: &'a BTreeMap<String, Entry>,
    file: String,
    used: RefCell<BTreeSet<String>>,
    specs: RefCell<BTreeMap<String, Spec>>,
}

impl<'a> Reader<'a> {
    /// `file` labels errors for keys that are missing (and so have no origin).
    pub fn new(params: &'a BTreeMap<String, Entry>, file: impl Into<String>) -> Self {
        Self {
            params,
            file: file.into(),
            used: RefCell::new(BTreeSet::new()),
            specs: RefCell::new(BTreeMap::new()),
        }
    }

    fn spec(&self, key: &str, spec: Spec) {
        self.specs.borrow_mut().insert(key.to_string(), spec);
    }

    /// What each key read so far may hold.
    pub fn specs(&self) -> BTreeMap<String, Spec> {
        self.specs.borrow().clone()
    }

    /// An error located at `key` (its file and line if it was given).
    pub fn error(&self, key: &str, kind: ParamErrorKind) -> ParamError {
        let (file, line) = match self.params.get(key) {
            Some(e) => (e.origin.file.clone(), e.origin.line),
            None => (self.file.clone(), None),
        };
        ParamError {
            file,
            line,
            key: key.into(),
            kind,
        }
    }

    fn wrong_type(&self, key: &str, expected: &'static str, found: &ParamValue) -> ParamError {
        self.error(
            key,
            ParamErrorKind::WrongType {
                expected,
                found: found.type_name().into(),
            },
        )
    }

    fn entry(&self, key: &str) -> Result<&'a Entry, ParamError> {
        self.used.borrow_mut().insert(key.to_string());
        self.params
            .get(key)
            .ok_or_else(|| self.error(key, ParamErrorKind::Missing))
    }

    /// Is the key present? (Marks it read.)
    pub fn has(&self, key: &str) -> bool {
        self.used.borrow_mut().insert(key.to_string());
        self.params.contains_key(key)
    }

    fn check(&self, key: &str, v: f64, range: Range) -> Result<f64, ParamError> {
        if !v.is_finite() {
            return Err(self.error(key, ParamErrorKind::NonFinite(v.to_string())));
        }
        if !range.contains(v) {
            return Err(self.error(
                key,
                ParamErrorKind::OutOfRange {
                    value: v.to_string(),
                    range: range.to_string(),
                },
            ));
        }
        Ok(v)
    }

    /// A finite double inside `range` (integers accepted).
    pub fn f64(&self, key: &str, range: Range) -> Result<f64, ParamError> {
        self.spec(key, Spec::Double(range));
        let e = self.entry(key)?;
        let v = e
            .value
            .as_f64()
            .ok_or_else(|| self.wrong_type(key, "double", &e.value))?;
        self.check(key, v, range)
    }

    /// A double array of `len` elements (any length if `None`), each inside `range`.
    pub fn f64_array(
        &self,
        key: &str,
        len: Option<usize>,
        range: Range,
    ) -> Result<Vec<f64>, ParamError> {
        self.spec(key, Spec::DoubleArray { range, len });
        let e = self.entry(key)?;
        let v = e
            .value
            .as_f64_array()
            .ok_or_else(|| self.wrong_type(key, "double_array", &e.value))?;
        if let Some(n) = len {
            if v.len() != n {
                return Err(self.error(
                    key,
                    ParamErrorKind::Invalid(format!("needs {n} values, found {}", v.len())),
                ));
            }
        }
        for &x in &v {
            self.check(key, x, range)?;
        }
        Ok(v)
    }

    /// A bool.
    pub fn bool(&self, key: &str) -> Result<bool, ParamError> {
        self.spec(key, Spec::Bool);
        match &self.entry(key)?.value {
            ParamValue::Bool(b) => Ok(*b),
            other => Err(self.wrong_type(key, "bool", other)),
        }
    }

    /// An integer inside `[lo, hi]`.
    pub fn i64(&self, key: &str, lo: i64, hi: i64) -> Result<i64, ParamError> {
        self.spec(key, Spec::Integer { lo, hi });
        match &self.entry(key)?.value {
            ParamValue::Integer(i) if (lo..=hi).contains(i) => Ok(*i),
            ParamValue::Integer(i) => Err(self.error(
                key,
                ParamErrorKind::OutOfRange {
                    value: i.to_string(),
                    range: format!("[{lo}, {hi}]"),
                },
            )),
            other => Err(self.wrong_type(key, "integer", other)),
        }
    }

    /// A string.
    pub fn string(&self, key: &str) -> Result<String, ParamError> {
        self.spec(key, Spec::String);
        match &self.entry(key)?.value {
            ParamValue::String(s) => Ok(s.clone()),
            other => Err(self.wrong_type(key, "string", other)),
        }
    }

    /// One string out of a fixed set, mapped to its value.
    pub fn choice<T: Copy>(&self, key: &str, options: &[(&str, T)]) -> Result<T, ParamError> {
        let s = self.string(key);
        self.spec(
            key,
            Spec::Choice(options.iter().map(|(n, _)| n.to_string()).collect()),
        );
        let s = s?;
        options
            .iter()
            .find(|(name, _)| *name == s)
            .map(|(_, v)| *v)
            .ok_or_else(|| {
                let names: Vec<&str> = options.iter().map(|(n, _)| *n).collect();
                self.error(
                    key,
                    ParamErrorKind::Invalid(format!(
                        "= {s:?}: must be one of {}",
                        names.join(", ")
                    )),
                )
            })
    }

    /// Keys read so far (present or not).
    pub fn used(&self) -> BTreeSet<String> {
        self.used.borrow().clone()
    }

    /// Keys present under `prefix` that nothing read.
    pub fn unread(&self, prefix: &str) -> Vec<String> {
        let used = self.used.borrow();
        self.params
            .keys()
            .filter(|k| k.starts_with(prefix) && !used.contains(*k))
            .cloned()
            .collect()
    }

    /// Fails on the first key under `prefix` that nothing read.
    pub fn deny_unread(&self, prefix: &str) -> Result<(), ParamError> {
        match self.unread(prefix).first() {
            Some(k) => Err(self.error(k, ParamErrorKind::Unknown)),
            None => Ok(()),
        }
    }
}
