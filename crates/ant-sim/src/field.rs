//! Range checks shared by every way a value enters a run: world files, `--set`, scenarios
//! and run-time commands. A check names the field by its path and gives the valid range;
//! the world-file loader adds the file, line and column, a command reports it as it is.

/// A value outside its valid range, named by its field path (`faults[0].count`,
/// `fault.width`).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct FieldError {
    /// The field's path.
    pub path: String,
    /// What is wrong and what is expected; it names the path itself.
    pub message: String,
}

impl FieldError {
    /// `path` with `message` (which should name `path`).
    pub fn new(path: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            path: path.into(),
            message: message.into(),
        }
    }
}

/// `v` as a user would write it: plain for everyday magnitudes, in exponent form
/// (`1e300`, `2.5e-9`) when plain digits would run long.
pub fn short(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && a.is_finite() && !(1e-4..1e9).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// `Ok(v)` if `v` is finite.
pub fn finite(path: &str, v: f64) -> Result<f64, FieldError> {
    if v.is_finite() {
        Ok(v)
    } else {
        // Spelt as TOML spells them (`nan`, `inf`), not as Rust prints them.
        let spelt = if v.is_nan() {
            "nan".to_owned()
        } else {
            format!("{v}").to_lowercase()
        };
        Err(FieldError::new(
            path,
            format!("{path} = {spelt} is not a finite number"),
        ))
    }
}

/// `Ok(v)` if `v` is finite and > 0.
pub fn positive(path: &str, v: f64, unit: &str) -> Result<f64, FieldError> {
    finite(path, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(FieldError::new(
            path,
            format!("{path} = {} is out of range: expected > 0 {unit}", short(v)),
        ))
    }
}

/// `Ok(v)` if `v` is finite and ≥ 0.
pub fn non_negative(path: &str, v: f64, unit: &str) -> Result<f64, FieldError> {
    finite(path, v)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(FieldError::new(
            path,
            format!("{path} = {} is out of range: expected ≥ 0 {unit}", short(v)),
        ))
    }
}

/// `Ok(v)` if `v` is finite and at most `max`; `what` says where the bound comes from.
pub fn at_most(path: &str, v: f64, max: f64, what: &str) -> Result<f64, FieldError> {
    finite(path, v)?;
    if v <= max {
        Ok(v)
    } else {
        Err(FieldError::new(
            path,
            format!(
                "{path} = {} is out of range: expected ≤ {max:.3} ({what})",
                short(v)
            ),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_name_the_field_and_the_range() {
        assert_eq!(finite("a.b", 1.0), Ok(1.0));
        assert_eq!(
            finite("a.b", f64::NAN).unwrap_err().message,
            "a.b = nan is not a finite number"
        );
        assert_eq!(
            finite("a", f64::NEG_INFINITY).unwrap_err().message,
            "a = -inf is not a finite number"
        );
        assert!(
            positive("w", 0.0, "metres")
                .unwrap_err()
                .message
                .contains("> 0 metres")
        );
        assert!(non_negative("t", -1.0, "s").is_err());
        assert_eq!(non_negative("t", 0.0, "s"), Ok(0.0));
        assert_eq!(short(1e300), "1e300");
        assert_eq!(short(-2.5e-9), "-2.5e-9");
        assert_eq!(short(123456.5), "123456.5");
        assert_eq!(short(0.0), "0");
        let e = at_most("d", 9.0, 3.2, "the terrain's diagonal").unwrap_err();
        assert_eq!(e.path, "d");
        assert!(
            e.message.contains("≤ 3.200 (the terrain's diagonal)"),
            "{e}"
        );
    }
}
