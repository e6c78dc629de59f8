//! Errors of the library: every bad input names the field, the value and what was expected.

use std::path::PathBuf;

/// Everything that can go wrong in vmitune's library.
///
/// Bad input never panics: it becomes one of these, whose message names the field,
/// the value given and what was expected.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A parameter is out of its physical or numerical domain.
    #[error("{field} = {value}: expected {expected}")]
    InvalidParameter {
        /// The parameter's name as the user spells it (flag or problem-file key).
        field: String,
        /// The value given, as text.
        value: String,
        /// What would have been accepted.
        expected: String,
    },
    /// A required value was given neither on the command line nor in the problem file.
    #[error("{field} is missing: {hint}")]
    Missing {
        /// The parameter's name.
        field: String,
        /// How to give it.
        hint: String,
    },
    /// A problem or report file could not be read.
    #[error("{path}: {message}")]
    File {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A problem or report file is not valid JSON of the expected shape.
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message, naming the field or position.
        message: String,
    },
    /// A numerical procedure did not reach its tolerance.
    #[error("numerical failure in {what}: {message}")]
    Numerical {
        /// The procedure.
        what: &'static str,
        /// What went wrong.
        message: String,
    },
    /// An output file could not be written.
    #[error("cannot write {path}: {message}")]
    Output {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// An output names the same file as an input or as another output.
    #[error(
        "{first} and {second} name the same file ({path}): an output never overwrites an \
         input or another output; give another path"
    )]
    SameFile {
        /// The flag of the output.
        first: String,
        /// The flag of the input or other output it would overwrite.
        second: String,
        /// The path as the first flag gave it.
        path: PathBuf,
    },
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// An [`Error::InvalidParameter`] from displayable parts.
    pub fn invalid(
        field: impl Into<String>,
        value: impl ToString,
        expected: impl Into<String>,
    ) -> Self {
        Error::InvalidParameter {
            field: field.into(),
            value: value.to_string(),
            expected: expected.into(),
        }
    }
}

/// A number as a person reads it in a message: plain for ordinary magnitudes, in
/// scientific notation for very large or small ones (never 301 digits for `1e300`).
pub fn number(v: f64) -> String {
    let a = v.abs();
    if v.is_finite() && a != 0.0 && !(1e-4..1e7).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// A limit of an accepted range as a person reads it in a message: the shorter of the
/// plain and the scientific form (`0`, `1`, `0.5`, `100`, `1e3`, `1e-6`, `1e12`, `1.5e7`),
/// the plain one on a tie. Every message that states a range formats its ends with this.
pub fn limit(v: f64) -> String {
    let plain = format!("{v}");
    let sci = format!("{v:e}");
    if v.is_finite() && sci.len() < plain.len() {
        sci
    } else {
        plain
    }
}

/// A range `[lo, hi]` (or `(lo, hi]` when `lo_open`) with its ends formatted by [`limit`].
pub fn interval(lo: f64, lo_open: bool, hi: f64) -> String {
    let bracket = if lo_open { "(" } else { "[" };
    format!("{bracket}{}, {}]", limit(lo), limit(hi))
}

/// Checks that `value` is finite and lies in `[lo, hi]` (or `(lo, hi]` when `lo_open`),
/// naming `field` otherwise. Used by every model type's `validate`.
///
/// Inlined, with the refusal out of line: every simulation validates its scenario, and
/// the checks that pass should cost a comparison each.
#[inline]
pub(crate) fn check_range(
    field: &str,
    value: f64,
    lo: f64,
    lo_open: bool,
    hi: f64,
    unit: &str,
) -> Result<()> {
    let ok = value.is_finite() && (if lo_open { value > lo } else { value >= lo }) && value <= hi;
    if ok {
        Ok(())
    } else {
        Err(out_of_range(field, value, lo, lo_open, hi, unit))
    }
}

/// The refusal of [`check_range`].
#[cold]
#[inline(never)]
fn out_of_range(field: &str, value: f64, lo: f64, lo_open: bool, hi: f64, unit: &str) -> Error {
    // An unbounded range (`-f64::MAX..=f64::MAX`) only asks for a finite number: its ends,
    // 17 digits each, say nothing a person needs. No unit leaves no trailing space.
    let expected = if lo == -f64::MAX && hi == f64::MAX {
        "a finite number".to_string()
    } else {
        format!("a finite number in {}", interval(lo, lo_open, hi))
    };
    let expected = if unit.is_empty() {
        expected
    } else {
        format!("{expected} {unit}")
    };
    Error::invalid(field, number(value), expected)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_read_as_a_person_writes_them() {
        let cases = [
            (0.0, "0"),
            (1.0, "1"),
            (0.5, "0.5"),
            (100.0, "100"),
            (1e3, "1e3"),
            (1e-6, "1e-6"),
            (1e-9, "1e-9"),
            (1e7, "1e7"),
            (1e12, "1e12"),
            (-1e3, "-1e3"),
            (1.5e7, "1.5e7"),
            (0.03, "0.03"),
        ];
        for (v, s) in cases {
            assert_eq!(limit(v), s, "{v}");
        }
        assert_eq!(interval(0.0, true, 1.0), "(0, 1]");
        assert_eq!(interval(1e-6, false, 1e8), "[1e-6, 1e8]");
        assert_eq!(interval(0.0, false, 1e12), "[0, 1e12]");
        let e = check_range("restitution", 0.0, 0.0, true, 1.0, "(dimensionless)").unwrap_err();
        assert_eq!(
            e.to_string(),
            "restitution = 0: expected a finite number in (0, 1] (dimensionless)"
        );
        let e = check_range("from", f64::NAN, -f64::MAX, false, f64::MAX, "").unwrap_err();
        assert_eq!(e.to_string(), "from = NaN: expected a finite number");
        let e = check_range("x", 2.0, 0.0, false, 1.0, "").unwrap_err();
        assert_eq!(e.to_string(), "x = 2: expected a finite number in [0, 1]");
    }
}
