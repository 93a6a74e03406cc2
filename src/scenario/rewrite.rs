//! Writing a changed scenario back into its file without losing the file's comments and
//! layout: only the values that changed are replaced, and a key the file does not set is added
//! only where the value changed (a layer that `extends` another keeps inheriting the rest).

use toml_edit::{DocumentMut, Item, Value};

use super::model::Scenario;

/// The text of `original` (the file `before` was loaded from) with every value that differs in
/// `updated` written: replaced where the file sets it, added where it does not.
pub fn rewrite(original: &str, before: &Scenario, updated: &Scenario) -> Result<String, String> {
    let mut doc: DocumentMut = original
        .parse()
        .map_err(|e: toml_edit::TomlError| e.to_string())?;
    let old: toml::Value = toml::Value::try_from(before).map_err(|e| e.to_string())?;
    let new: toml::Value = toml::Value::try_from(updated).map_err(|e| e.to_string())?;
    merge(doc.as_table_mut(), Some(&old), &new);
    Ok(doc.to_string())
}

fn merge(table: &mut toml_edit::Table, old: Option<&toml::Value>, new: &toml::Value) {
    let Some(map) = new.as_table() else { return };
    for (key, value) in map {
        // How a link was built is never rewritten: calibration changes the statics only.
        if key == "as_built" || key == "mesh" || key == "pin" {
            continue;
        }
        let before = old.and_then(|o| o.get(key));
        if !table.contains_key(key) && before == Some(value) {
            // Unchanged and not set here: it stays inherited (or defaulted).
            continue;
        }
        match value {
            toml::Value::Table(_) => {
                if !table.contains_key(key) {
                    // Its header is written only if it gets a value of its own.
                    let mut t = toml_edit::Table::new();
                    t.set_implicit(true);
                    table.insert(key, Item::Table(t));
                }
                if let Some(sub) = table.get_mut(key).and_then(Item::as_table_mut) {
                    merge(sub, before, value);
                }
            }
            _ => {
                let replacement = to_edit(value);
                let same = table
                    .get(key)
                    .and_then(Item::as_value)
                    .is_some_and(|old| same_value(old, &replacement));
                if !same {
                    // Keep the comment that followed the old value on its line.
                    let decor = table
                        .get(key)
                        .and_then(Item::as_value)
                        .map(|v| v.decor().clone());
                    let mut v = replacement;
                    if let Some(d) = decor {
                        *v.decor_mut() = d;
                    }
                    table.insert(key, Item::Value(v));
                }
            }
        }
    }
}

fn to_edit(v: &toml::Value) -> Value {
    match v {
        toml::Value::String(s) => Value::from(s.as_str()),
        toml::Value::Integer(i) => Value::from(*i),
        toml::Value::Float(f) => Value::from(shortest(*f)),
        toml::Value::Boolean(b) => Value::from(*b),
        toml::Value::Datetime(d) => Value::from(*d),
        toml::Value::Array(a) => Value::Array(a.iter().map(to_edit).collect()),
        toml::Value::Table(_) => Value::InlineTable(toml_edit::InlineTable::new()),
    }
}

/// Rounds a fitted value to 9 significant digits, far below any physical meaning, so that the
/// file stays readable.
fn shortest(f: f64) -> f64 {
    if f == 0.0 || !f.is_finite() {
        return f;
    }
    format!("{f:.8e}").parse().unwrap_or(f)
}

fn same_value(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Float(x), Value::Float(y)) => x.value() == y.value(),
        (Value::Integer(x), Value::Float(y)) => (*x.value() as f64) == *y.value(),
        (Value::Integer(x), Value::Integer(y)) => x.value() == y.value(),
        (Value::String(x), Value::String(y)) => x.value() == y.value(),
        (Value::Boolean(x), Value::Boolean(y)) => x.value() == y.value(),
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y.iter()).all(|(a, b)| same_value(a, b))
        }
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_comments_and_replaces_changed_values_only() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper.toml");
        let text = std::fs::read_to_string(&path).unwrap();
        let before = super::super::load_str(&text, &path).unwrap();
        let mut s = before.clone();
        let same = rewrite(&text, &before, &s).unwrap();
        assert_eq!(
            same, text,
            "an unchanged scenario must rewrite to the same text"
        );
        s.joints.medial.spring_stiffness_nmm_per_deg = 1.25;
        let changed = rewrite(&text, &before, &s).unwrap();
        assert!(changed.contains("spring_stiffness_nmm_per_deg = 1.25"));
        assert_eq!(changed.lines().count(), text.lines().count());
        assert!(changed.contains("# §3.1: 18° steps, 11 poses"));
        let back = super::super::load_str(&changed, &path).unwrap();
        assert_eq!(back, s);
    }

    /// Regression: calibrating a layer (`extends`) wrote every resolved key of its base into
    /// it, so the layer stopped inheriting.
    #[test]
    fn a_layer_gets_only_the_values_that_changed() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
        let path = dir.join("ci/ideal.toml");
        let text = std::fs::read_to_string(&path).unwrap();
        let before = super::super::load_file(&path).unwrap();
        let mut s = before.clone();
        s.joints.distal.moment_arm_mm = 4.5;
        let changed = rewrite(&text, &before, &s).unwrap();
        let added: Vec<&str> = changed
            .lines()
            .filter(|l| !text.lines().any(|t| t == *l))
            .collect();
        assert_eq!(
            added,
            ["[joints.distal]", "moment_arm_mm = 4.5"],
            "{changed}"
        );
    }
}
