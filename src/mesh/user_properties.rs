//! Named per-cell values attached by users (or the C API) to a mesh: [`CellProperties`].
//! Every writer that can carry them does (VTU field and cell data, PLY volume properties).

use crate::{Error, Result};
use std::collections::BTreeMap;

/// One named property: a value per cell label (cells without a value are written as NaN).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CellProperty {
    /// The property name (ASCII letter or `_` first, then letters, digits, `_`).
    pub name: String,
    /// Value per cell label.
    pub values: BTreeMap<u32, f64>,
}

impl CellProperty {
    /// The value of cell `label`, NaN when it has none.
    pub fn value_or_nan(&self, label: u32) -> f64 {
        self.values.get(&label).copied().unwrap_or(f64::NAN)
    }
}

/// Named per-cell properties, in insertion order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CellProperties {
    properties: Vec<CellProperty>,
}

/// Names the file formats use for their own fields, refused as user property names.
const RESERVED_NAMES: [&str; 5] = [
    "label",
    "face_index",
    "vertex_indices",
    "label_a",
    "label_b",
];

/// Checks that `name` can be written as a PLY property and a VTU array name.
pub fn validate_name(name: &str) -> Result<()> {
    let mut chars = name.chars();
    let first_ok = chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_');
    if !first_ok || !chars.all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(Error::invalid(format!(
            "cell property name {name:?}: use an ASCII letter or '_' followed by letters, digits or '_'"
        )));
    }
    if RESERVED_NAMES.contains(&name) {
        return Err(Error::invalid(format!(
            "cell property name {name:?} is reserved by the file formats"
        )));
    }
    Ok(())
}

impl CellProperties {
    /// No property.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets (creating the property if needed) the value of cell `label` for `name`.
    pub fn set(&mut self, name: &str, label: u32, value: f64) -> Result<()> {
        self.entry(name)?.values.insert(label, value);
        Ok(())
    }

    /// Sets the values of `name` for several cells at once.
    pub fn set_all(
        &mut self,
        name: &str,
        values: impl IntoIterator<Item = (u32, f64)>,
    ) -> Result<()> {
        self.entry(name)?.values.extend(values);
        Ok(())
    }

    fn entry(&mut self, name: &str) -> Result<&mut CellProperty> {
        validate_name(name)?;
        let i = match self.properties.iter().position(|p| p.name == name) {
            Some(i) => i,
            None => {
                self.properties.push(CellProperty {
                    name: name.to_string(),
                    values: BTreeMap::new(),
                });
                self.properties.len() - 1
            }
        };
        Ok(&mut self.properties[i])
    }

    /// The property called `name`.
    pub fn get(&self, name: &str) -> Option<&CellProperty> {
        self.properties.iter().find(|p| p.name == name)
    }

    /// The value of `name` for cell `label`.
    pub fn value(&self, name: &str, label: u32) -> Option<f64> {
        self.get(name)?.values.get(&label).copied()
    }

    /// Removes the property called `name`; whether it existed.
    pub fn remove(&mut self, name: &str) -> bool {
        let before = self.properties.len();
        self.properties.retain(|p| p.name != name);
        before != self.properties.len()
    }

    /// The properties in insertion order.
    pub fn iter(&self) -> impl Iterator<Item = &CellProperty> + '_ {
        self.properties.iter()
    }

    /// Number of properties.
    pub fn len(&self) -> usize {
        self.properties.len()
    }

    /// Whether there is no property.
    pub fn is_empty(&self) -> bool {
        self.properties.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_get_and_name_rules() {
        let mut p = CellProperties::new();
        p.set("growth_rate", 3, 0.5).unwrap();
        p.set_all("volume_img", [(2, 10.0), (3, 12.0)]).unwrap();
        p.set("growth_rate", 2, 0.25).unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!(p.value("growth_rate", 2), Some(0.25));
        assert!(p.get("growth_rate").unwrap().value_or_nan(9).is_nan());
        let names: Vec<&str> = p.iter().map(|q| q.name.as_str()).collect();
        assert_eq!(names, ["growth_rate", "volume_img"]);
        for bad in ["", "2x", "a b", "label", "é"] {
            assert!(p.set(bad, 1, 0.0).is_err(), "{bad:?}");
        }
        assert!(p.remove("volume_img") && !p.remove("volume_img"));
    }
}
