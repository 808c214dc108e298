//! The vocabulary of every check: [`Check`] (a value refused names its file, line, column
//! and field), the magnitudes of [`Bound`], and [`num`] for numbers in refusals.

use crate::limits::{
    MAX_ANGLE, MAX_GRAVITY, MAX_LENGTH, MAX_MAGNITUDE, max_ticks, ticks_limit_words,
};
use crate::{ScenarioError, Source};
use kairos_model::{JVec, Vec2, jvec};

pub(super) type Result<T> = std::result::Result<T, ScenarioError>;

pub(super) struct Check<'a> {
    pub(super) src: &'a Source,
    /// The longest run the tick bounds allow \[s\] (infinite until `dt` is known).
    pub(super) max_time: f64,
    /// That bound in words, for refusals.
    pub(super) max_time_words: String,
}

impl<'a> Check<'a> {
    /// Checks against `src`, before the run's length is bounded.
    pub(super) fn new(src: &'a Source) -> Self {
        Self {
            src,
            max_time: f64::INFINITY,
            max_time_words: String::new(),
        }
    }
}

impl Check<'_> {
    /// Bounds the run's times by the tick bounds for `arm_count` arms at `dt`.
    pub(super) fn limit_run(&mut self, arm_count: usize, dt: f64) {
        let ticks = max_ticks(arm_count);
        self.max_time = ticks as f64 * dt;
        self.max_time_words = format!(
            "{} s ({} at dt = {} s)",
            num(self.max_time),
            ticks_limit_words(arm_count),
            num(dt)
        );
    }

    pub(super) fn err(&self, field: &str, reason: impl Into<String>) -> ScenarioError {
        self.src.error(field, reason)
    }

    pub(super) fn finite(&self, field: &str, v: f64) -> Result<f64> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(field, format!("must be a finite number, got {v}")))
        }
    }

    pub(super) fn positive(&self, field: &str, v: f64) -> Result<f64> {
        if self.finite(field, v)? > 0.0 {
            Ok(v)
        } else {
            Err(self.err(field, format!("must be positive, got {v}")))
        }
    }

    pub(super) fn non_negative(&self, field: &str, v: f64) -> Result<f64> {
        if self.finite(field, v)? >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(field, format!("must not be negative, got {v}")))
        }
    }

    /// `v` within `±max` of its `kind` (a bound of [`crate::limits`]).
    pub(super) fn within(&self, field: &str, v: f64, kind: Bound) -> Result<f64> {
        let (max, words) = kind.limit();
        if self.finite(field, v)?.abs() <= max {
            Ok(v)
        } else {
            Err(self.err(
                field,
                format!("must lie within ±{} {words}, got {}", num(max), num(v)),
            ))
        }
    }

    /// A time of the run \[s\]: no later than the longest run the tick bounds allow.
    pub(super) fn time(&self, field: &str, v: f64) -> Result<f64> {
        if v <= self.max_time {
            Ok(v)
        } else {
            Err(self.err(
                field,
                format!(
                    "{} s is longer than the longest run allowed, {}",
                    num(v),
                    self.max_time_words
                ),
            ))
        }
    }

    pub(super) fn vec2(&self, field: &str, v: &[f64]) -> Result<Vec2> {
        if v.len() != 2 {
            return Err(self.err(field, format!("needs 2 values (x, y), got {}", v.len())));
        }
        for (i, x) in v.iter().enumerate() {
            self.finite(&format!("{field}[{i}]"), *x)?;
        }
        Ok(Vec2::new(v[0], v[1]))
    }

    /// A position or extent \[m\], each coordinate within [`MAX_LENGTH`].
    pub(super) fn point(&self, field: &str, v: &[f64]) -> Result<Vec2> {
        let p = self.vec2(field, v)?;
        for i in 0..2 {
            self.within(&format!("{field}[{i}]"), p[i], Bound::Length)?;
        }
        Ok(p)
    }

    pub(super) fn joints(&self, field: &str, v: &[f64], n: usize) -> Result<JVec> {
        if v.len() != n {
            return Err(self.err(
                field,
                format!("needs one value per joint: {n} values, got {}", v.len()),
            ));
        }
        for (i, x) in v.iter().enumerate() {
            self.finite(&format!("{field}[{i}]"), *x)?;
        }
        Ok(jvec(v))
    }

    /// One value per joint, each within `kind`'s bound.
    pub(super) fn joints_within(
        &self,
        field: &str,
        v: &[f64],
        n: usize,
        kind: Bound,
    ) -> Result<JVec> {
        let j = self.joints(field, v, n)?;
        for i in 0..n {
            self.within(&format!("{field}[{i}]"), j[i], kind)?;
        }
        Ok(j)
    }

    /// At most `max` entries of a list.
    pub(super) fn count(&self, field: &str, n: usize, max: usize, what: &str) -> Result<()> {
        if n <= max {
            Ok(())
        } else {
            Err(self.err(field, format!("at most {max} {what}, got {n}")))
        }
    }

    pub(super) fn unused(&self, field: &str, present: bool, why: &str) -> Result<()> {
        if present {
            Err(self.err(field, format!("not used {why}")))
        } else {
            Ok(())
        }
    }
}

/// A number in words: plain where that is short, in exponent form when very large or
/// small (`1e9`, `1e-12`).
pub(super) fn num(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The magnitudes a value may have (see [`crate::limits`]).
#[derive(Debug, Clone, Copy)]
pub(super) enum Bound {
    /// A joint angle \[rad\].
    Angle,
    /// A coordinate or a length \[m\].
    Length,
    /// Gravity [m/s²].
    Gravity,
    /// A mass, inertia, torque or gain.
    Magnitude,
}

impl Bound {
    fn limit(self) -> (f64, &'static str) {
        match self {
            Self::Angle => (
                MAX_ANGLE,
                "rad (about 16 turns: a joint wound further means nothing, and angles that large lose the precision the controller needs)",
            ),
            Self::Length => (MAX_LENGTH, "m (1 km: no arm's workspace is larger)"),
            Self::Gravity => (MAX_GRAVITY, "m/s^2 (100 g)"),
            Self::Magnitude => (
                MAX_MAGNITUDE,
                "(no arm's masses, inertias, torques or gains are larger, and larger products overflow the dynamics)",
            ),
        }
    }
}
