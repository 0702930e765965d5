//! Typed errors of the metric reductions: each names the offending value and what was allowed.

use thiserror::Error;

/// What went wrong in a metric reduction.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MetricsError {
    /// Two inputs that must pair up element by element have different lengths.
    #[error("{what}: {left} has {left_len} entries but {right} has {right_len}")]
    LengthMismatch {
        what: &'static str,
        left: &'static str,
        left_len: usize,
        right: &'static str,
        right_len: usize,
    },
    /// A parameter lies outside its allowed range.
    #[error("{name} = {value} is outside the allowed range {allowed}")]
    OutOfRange {
        name: &'static str,
        value: f64,
        allowed: &'static str,
    },
    /// An input entry is NaN or infinite.
    #[error("{what}[{index}] = {value} is not finite")]
    NonFinite {
        what: &'static str,
        index: usize,
        value: f64,
    },
    /// Too few samples (or particles) to compute the statistic.
    #[error("{what}: {got} available, at least {need} needed")]
    TooFew {
        what: &'static str,
        got: usize,
        need: usize,
    },
    /// An input that must be sorted is not.
    #[error(
        "{what} must increase strictly, but entry {index} ({value}) does not exceed the one before"
    )]
    NotIncreasing {
        what: &'static str,
        index: usize,
        value: f64,
    },
}

/// Check that `len(left) == len(right)`.
pub(crate) fn same_len(
    what: &'static str,
    left: &'static str,
    left_len: usize,
    right: &'static str,
    right_len: usize,
) -> Result<(), MetricsError> {
    if left_len == right_len {
        Ok(())
    } else {
        Err(MetricsError::LengthMismatch {
            what,
            left,
            left_len,
            right,
            right_len,
        })
    }
}

/// Check that every entry of `v` is finite.
pub(crate) fn all_finite(what: &'static str, v: &[f64]) -> Result<(), MetricsError> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(index) => Err(MetricsError::NonFinite {
            what,
            index,
            value: v[index],
        }),
    }
}

/// Check that every coordinate of `v` is finite (index is the point's index).
pub(crate) fn all_finite3(what: &'static str, v: &[[f64; 3]]) -> Result<(), MetricsError> {
    for (index, p) in v.iter().enumerate() {
        if let Some(x) = p.iter().find(|x| !x.is_finite()) {
            return Err(MetricsError::NonFinite {
                what,
                index,
                value: *x,
            });
        }
    }
    Ok(())
}

/// Check `lo <= value <= hi` (NaN fails).
pub(crate) fn in_range(
    name: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    allowed: &'static str,
) -> Result<(), MetricsError> {
    if value >= lo && value <= hi {
        Ok(())
    } else {
        Err(MetricsError::OutOfRange {
            name,
            value,
            allowed,
        })
    }
}
