//! stub
/// stub
pub fn markdown(_s: &serde_json::Value) -> String { String::new() }
