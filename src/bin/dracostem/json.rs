//! The `--json` outputs: `serde_json` values, objects built key by key in insertion order
//! (serde_json's `preserve_order`), printed compact.

/// A JSON value.
pub type Json = serde_json::Value;

/// Building objects key by key.
pub trait JsonObject {
    /// An empty object.
    fn object() -> Self;
    /// Adds `key: value` to an object (no-op on other values).
    fn with(self, key: &str, value: impl Into<Json>) -> Self;
    /// Adds `key: value` to an object in place.
    fn push(&mut self, key: &str, value: impl Into<Json>);
    /// The compact text.
    fn to_text(&self) -> String;
}

impl JsonObject for Json {
    fn object() -> Json {
        Json::Object(serde_json::Map::new())
    }

    fn with(mut self, key: &str, value: impl Into<Json>) -> Json {
        self.push(key, value);
        self
    }

    fn push(&mut self, key: &str, value: impl Into<Json>) {
        if let Json::Object(entries) = self {
            entries.insert(key.to_string(), value.into());
        }
    }

    fn to_text(&self) -> String {
        self.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn objects_keep_their_key_order_and_nan_is_null() {
        let j = Json::object()
            .with("shape", [2usize, 3, 4])
            .with("name", "a\"b\n")
            .with("x", 0.5)
            .with("bad", f64::NAN)
            .with("none", None::<u32>)
            .with("pairs", vec![[1u32, 2], [2, 3]]);
        assert_eq!(
            j.to_text(),
            r#"{"shape":[2,3,4],"name":"a\"b\n","x":0.5,"bad":null,"none":null,"pairs":[[1,2],[2,3]]}"#
        );
    }
}
