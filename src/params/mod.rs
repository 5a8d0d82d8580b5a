//! Vehicle parameters: the typed table ([`table`]), the live store, the
//! `.parm` file it persists to ([`file`]), and the thread that writes it
//! durably off the control path ([`persist`]), and the
//! reference page generated from the table ([`reference`]).
//!
//! Values come in from PARAM_SET frames, `.parm` files and `rovpilot params
//! import`; they go out as PARAM_VALUE frames and to the file. Every value is
//! checked against its definition's type and range before it is stored.
//! The daemon's own code reads values by [`Param`] handle (an array index);
//! names are looked up only for what arrives by name (PARAM_SET, files).

pub mod file;
pub mod persist;
pub mod reference;
#[macro_use]
mod table_depth;
#[macro_use]
mod table_sensors;
#[macro_use]
mod table_ardusub;
pub mod table;

pub use table::{Param, ParamDef, ParamKind, PARAMS};

/// Why a parameter was not set.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ParamError {
    #[error("unknown parameter {0}")]
    Unknown(String),
    #[error("{name}: {value} is not a finite number")]
    NotFinite { name: &'static str, value: f32 },
    #[error("{name}: {value} is outside {min}..{max}")]
    OutOfRange {
        name: &'static str,
        value: f32,
        min: f32,
        max: f32,
    },
    #[error("{name}: {value} is not a whole number")]
    NotInteger { name: &'static str, value: f32 },
}

/// The live parameter values, one per entry of [`PARAMS`], in table order.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamStore {
    /// Current values, indexed like [`PARAMS`].
    values: Vec<f32>,
}

impl Default for ParamStore {
    fn default() -> Self {
        ParamStore {
            values: PARAMS.iter().map(|p| p.default).collect(),
        }
    }
}

impl ParamStore {
    pub fn len(&self) -> usize {
        self.values.len()
    }

    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Index of a parameter by its name.
    pub fn index_of(name: &str) -> Option<usize> {
        PARAMS.iter().position(|p| p.name == name)
    }

    /// Definition and value at `index`.
    pub fn get_index(&self, index: usize) -> Option<(&'static ParamDef, f32)> {
        PARAMS.get(index).map(|d| (d, self.values[index]))
    }

    /// Value by name.
    pub fn get(&self, name: &str) -> Option<f32> {
        Self::index_of(name).map(|i| self.values[i])
    }

    /// Value of a parameter by its handle: an array index.
    pub fn value(&self, p: Param) -> f32 {
        self.values[p as usize]
    }

    /// Checks and stores a value; returns the parameter's index and whether it changed.
    pub fn set(&mut self, name: &str, value: f32) -> Result<(usize, bool), ParamError> {
        let i = Self::index_of(name).ok_or_else(|| ParamError::Unknown(name.to_string()))?;
        let def = &PARAMS[i];
        let v = def.check(value)?;
        let changed = self.values[i].to_bits() != v.to_bits();
        self.values[i] = v;
        Ok((i, changed))
    }

    /// All (definition, value) pairs in table order.
    pub fn iter(&self) -> impl Iterator<Item = (&'static ParamDef, f32)> + '_ {
        PARAMS.iter().zip(self.values.iter().copied())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_within_their_own_ranges_and_names_fit_mavlink() {
        for p in PARAMS {
            assert!(p.check(p.default).is_ok(), "{}", p.name);
            assert!(p.name.len() <= 16, "{} too long for PARAM_VALUE", p.name);
            assert!(!p.description.is_empty());
        }
        let mut names: Vec<_> = PARAMS.iter().map(|p| p.name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), PARAMS.len(), "duplicate names");
    }

    #[test]
    fn handles_index_the_table_by_their_own_names() {
        let s = ParamStore::default();
        for (p, name) in [
            (Param::SYSID_THISMAV, "SYSID_THISMAV"),
            (Param::YAW_KP, "YAW_KP"),
            (Param::BRD_TIMEOUT_MS, "BRD_TIMEOUT_MS"),
        ] {
            assert_eq!(p.name(), name);
            assert_eq!(ParamStore::index_of(name), Some(p as usize));
            assert_eq!(s.value(p), p.def().default);
        }
    }

    #[test]
    fn set_refuses_bad_values_and_keeps_the_old_one() {
        let mut s = ParamStore::default();
        let old = s.get("MOT_PWM_MIN").unwrap();
        assert!(matches!(
            s.set("MOT_PWM_MIN", f32::NAN),
            Err(ParamError::NotFinite { .. })
        ));
        assert!(matches!(
            s.set("MOT_PWM_MIN", 5.0),
            Err(ParamError::OutOfRange { .. })
        ));
        assert!(matches!(
            s.set("MOT_PWM_MIN", 1150.5),
            Err(ParamError::NotInteger { .. })
        ));
        assert_eq!(s.get("MOT_PWM_MIN"), Some(old));
        assert_eq!(s.set("MOT_PWM_MIN", 1150.0), Ok((1, true)));
        assert!(matches!(s.set("NO_SUCH", 1.0), Err(ParamError::Unknown(_))));
    }
}
