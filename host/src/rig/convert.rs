//! Numbers and units: the angle unit of a rig file and its conversion to the degrees core
//! works in, the checks every number of a file goes through before it becomes an `f32` of a
//! core type, and [`number`], which formats numbers for error messages.

use super::load::Loader;
use super::schema::Vec3File;
use super::RigError;
use std::ops::Range;
use toml::Spanned;

/// The unit of every angle in a rig file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum AngleUnit {
    /// Degrees (the default, and what core uses).
    #[default]
    Degrees,
    /// Radians.
    Radians,
}

impl AngleUnit {
    /// The unit's short name: "deg" or "rad".
    pub fn name(self) -> &'static str {
        match self {
            AngleUnit::Degrees => "deg",
            AngleUnit::Radians => "rad",
        }
    }

    /// Converts a value in this unit to degrees.
    pub fn to_degrees(self, v: f64) -> f64 {
        match self {
            AngleUnit::Degrees => v,
            AngleUnit::Radians => v.to_degrees(),
        }
    }

    /// Converts degrees to this unit.
    pub fn from_degrees(self, deg: f64) -> f64 {
        match self {
            AngleUnit::Degrees => deg,
            AngleUnit::Radians => deg.to_radians(),
        }
    }
}

/// A number for an error message: as written for ordinary magnitudes, in scientific
/// notation for huge or tiny ones (so 1e300 is not printed as 301 digits).
pub fn number(v: f64) -> String {
    if v != 0.0 && !(1e-4..1e7).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

impl Loader<'_> {
    pub(super) fn finite3(&self, v: &Vec3File, what: &str) -> Result<[f64; 3], RigError> {
        let arr = *v.get_ref();
        if let Some(bad) = arr.iter().find(|x| !x.is_finite()) {
            return Err(self.err(v.span(), format!("{what}: {bad} is not a finite number")));
        }
        Ok(arr)
    }

    pub(super) fn finite(&self, v: &Spanned<f64>, what: &str) -> Result<f64, RigError> {
        let x = *v.get_ref();
        if !x.is_finite() {
            return Err(self.err(v.span(), format!("{what}: {x} is not a finite number")));
        }
        Ok(x)
    }

    /// A finite f64 that also fits in f32 without becoming infinite.
    pub(super) fn to_f32(&self, v: f64, span: Range<usize>, what: &str) -> Result<f32, RigError> {
        let f = v as f32;
        if !f.is_finite() {
            return Err(self.err(span, format!("{what}: {v} is too large")));
        }
        Ok(f)
    }

    pub(super) fn vec3_f32(
        &self,
        v: [f64; 3],
        span: Range<usize>,
        what: &str,
    ) -> Result<[f32; 3], RigError> {
        Ok([
            self.to_f32(v[0], span.clone(), what)?,
            self.to_f32(v[1], span.clone(), what)?,
            self.to_f32(v[2], span, what)?,
        ])
    }
}
