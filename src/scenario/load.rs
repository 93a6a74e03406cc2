//! Parsing and validation. Serde reports malformed TOML, unknown keys and wrong types; a second
//! pass checks ranges and consistency. Both map their fault to the key's line and column.

use std::ops::Range;
use std::path::{Path, PathBuf};

use toml::Spanned;
use toml::de::{DeTable, DeValue};

use super::error::ScenarioError;
use super::model::Scenario;
use crate::Phalanx;

/// How deep `extends` chains may go.
const MAX_EXTENDS: usize = 8;

/// Reads and validates a scenario file. A file may start from another with
/// `extends = "other.toml"` (relative to itself): its tables are merged key by key over the
/// other's, arrays and values replaced. A fault is reported in the file that sets the key.
pub fn load_file(path: &Path) -> Result<Scenario, ScenarioError> {
    let mut layers = Vec::new();
    read_layers(path, &mut layers)?;
    let files: Vec<(&Path, &str)> = layers
        .iter()
        .map(|(f, t, _)| (f.as_path(), t.as_str()))
        .collect();
    if layers.len() == 1 {
        let (file, text, _) = &layers[0];
        let mut s = parse_str(text, file)?;
        attach_meshes(&mut s, &files)?;
        return Ok(s);
    }
    let mut merged = toml::Table::new();
    for (_, _, table) in layers.iter().rev() {
        merge_tables(&mut merged, table.clone());
    }
    let text = toml::to_string(&merged).map_err(|e| ScenarioError::Syntax {
        file: path.to_path_buf(),
        line: 1,
        column: 1,
        key: "<document>".into(),
        message: e.to_string(),
    })?;
    let mut s = load_text(&text, path).map_err(|e| relocate(e, &layers))?;
    attach_meshes(&mut s, &files)?;
    Ok(s)
}

/// The most triangles a link's mesh may have (paper.toml's as-built links have about 80 000).
pub const MAX_MESH_TRIANGLES: usize = 5_000_000;

/// The most flats an as-built link may have (paper.toml's have four).
const MAX_FLATS: usize = 16;

/// Reads each phalanx's `mesh`, its path relative to the layer (of `layers`, the file first)
/// that sets it, and checks that it is a closed surface of about the link's size in mm.
fn attach_meshes(s: &mut Scenario, layers: &[(&Path, &str)]) -> Result<(), ScenarioError> {
    for p in Phalanx::ALL {
        let key = format!("phalanges.{p}.mesh");
        let nominal = s.phalanges[p].clone();
        let Some(mesh) = s.phalanges[p].mesh.as_mut() else {
            continue;
        };
        let set_in = layers
            .iter()
            .find(|(_, t)| sets_key(t, &key))
            .unwrap_or(&layers[0]);
        let (file, text) = *set_in;
        let invalid = |message: String| {
            let span = span_of_key(text, &key).unwrap_or(0..0);
            let (line, column) = line_column(text, span.start);
            ScenarioError::Invalid {
                file: file.to_path_buf(),
                line,
                column,
                key: key.clone(),
                message,
            }
        };
        let path = file.parent().unwrap_or(Path::new(".")).join(&mesh.path);
        let shown = path.display().to_string();
        let bytes = crate::input::read(&path, crate::input::MESH)
            .map_err(|e| invalid(format!("{shown}: cannot read: {e}")))?;
        let triangles =
            crate::exchange::read_mesh(&bytes, &shown).map_err(|e| invalid(e.to_string()))?;
        plausible_mesh(&triangles, &nominal).map_err(|m| invalid(format!("{shown}: {m}")))?;
        mesh.path = path;
        mesh.triangles = Some(std::sync::Arc::new(triangles));
    }
    Ok(())
}

/// Whether a link mesh is about the size of its nominal link, in mm, in the link frame, and
/// wound outwards. The bounds are wide: a knuckle may reach a radius past each pin, a feature
/// may stand out; a mesh in metres or inches, or placed elsewhere, does not pass.
fn plausible_mesh(
    m: &crate::exchange::TriangleMesh,
    nominal: &super::model::PhalanxGeometry,
) -> Result<(), String> {
    if m.triangles.len() > MAX_MESH_TRIANGLES {
        return Err(format!(
            "{} triangles, expected at most {MAX_MESH_TRIANGLES}",
            m.triangles.len()
        ));
    }
    let (lo, hi) = m.bounds();
    let (l, r) = (nominal.length_mm, nominal.radius_mm);
    let span = hi[0] - lo[0];
    let expected = format!(
        "expected mm in the link frame (x from the proximal pin at 0 to the next at {l} mm, radius about {r} mm)"
    );
    if !(0.5 * l..=l + 4.0 * r).contains(&span) || lo[0] > 0.25 * l || hi[0] < 0.75 * l {
        return Err(format!(
            "implausibly scaled or placed: x spans {:.4}–{:.4} mm; {expected}",
            lo[0], hi[0]
        ));
    }
    for a in [1, 2] {
        let reach = lo[a].abs().max(hi[a].abs());
        if !(0.25 * r..=4.0 * r).contains(&reach) || lo[a] > 0.0 || hi[a] < 0.0 {
            return Err(format!(
                "implausibly scaled or placed: {} spans {:.4}–{:.4} mm; {expected}",
                ["x", "y", "z"][a],
                lo[a],
                hi[a]
            ));
        }
    }
    let v = m.volume();
    let cylinder = std::f64::consts::PI * r * r * l;
    if v <= 0.0 {
        return Err(format!(
            "inside out: its triangles wind inwards (volume {v:.4} mm³); expected them counter-clockwise seen from outside"
        ));
    }
    if !(0.2 * cylinder..=5.0 * cylinder).contains(&v) {
        return Err(format!(
            "implausible volume {v:.1} mm³ against the nominal cylinder's {cylinder:.1} mm³; {expected}"
        ));
    }
    Ok(())
}

/// The file and its bases, the file first; each as (path, text, table without `extends`).
fn read_layers(
    path: &Path,
    layers: &mut Vec<(PathBuf, String, toml::Table)>,
) -> Result<(), ScenarioError> {
    let text = crate::input::read_text(path, crate::input::SCENARIO).map_err(|source| {
        ScenarioError::Io {
            file: path.to_path_buf(),
            source,
        }
    })?;
    let mut table: toml::Table = match toml::from_str(&text) {
        Ok(t) => t,
        Err(e) => return Err(syntax_error(&text, path, &e)),
    };
    let base = table.remove("extends");
    layers.push((path.to_path_buf(), text, table));
    let Some(base) = base else { return Ok(()) };
    let (file, text) = {
        let (f, t, _) = layers.last().unwrap();
        (f.clone(), t.clone())
    };
    let invalid = |message: String| {
        let span = span_of_key(&text, "extends").unwrap_or(0..0);
        let (line, column) = line_column(&text, span.start);
        ScenarioError::Invalid {
            file: file.clone(),
            line,
            column,
            key: "extends".into(),
            message,
        }
    };
    let Some(name) = base.as_str() else {
        return Err(invalid("expected the path of a scenario file".into()));
    };
    // Only scenario files: a base that is not TOML would have its text quoted in the errors.
    if Path::new(name).extension().and_then(|e| e.to_str()) != Some("toml") {
        return Err(invalid(format!(
            "expected the path of a scenario file ending in .toml, found `{name}`"
        )));
    }
    let base_path = file.parent().unwrap_or(Path::new(".")).join(name);
    if layers.len() > MAX_EXTENDS || layers.iter().any(|(f, _, _)| *f == base_path) {
        return Err(invalid(format!(
            "`extends` chains loop or go deeper than {MAX_EXTENDS} files ({})",
            base_path.display()
        )));
    }
    read_layers(&base_path, layers)
}

/// `over` merged into `into`: tables key by key, everything else replaced.
fn merge_tables(into: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (into.get_mut(&k), v) {
            (Some(toml::Value::Table(a)), toml::Value::Table(b)) => merge_tables(a, b),
            (_, v) => {
                into.insert(k, v);
            }
        }
    }
}

/// A fault found in the merged text, placed in the first layer (the file itself, then its
/// bases) that sets the key.
fn relocate(e: ScenarioError, layers: &[(PathBuf, String, toml::Table)]) -> ScenarioError {
    let place = |key: &str| {
        layers.iter().find_map(|(f, t, _)| {
            let span = span_of_key(t, key)?;
            let found = key_at(t, &span).is_some_and(|k| is_key(&k, key));
            found.then(|| (f.clone(), line_column(t, span.start)))
        })
    };
    match e {
        ScenarioError::Syntax {
            key, message, file, ..
        } => {
            let (file, (line, column)) = place(&key).unwrap_or((file, (1, 1)));
            ScenarioError::Syntax {
                file,
                line,
                column,
                key,
                message,
            }
        }
        ScenarioError::Invalid {
            key, message, file, ..
        } => {
            let texts: Vec<&str> = layers.iter().map(|(_, t, _)| t.as_str()).collect();
            let key = one_key(&key, &texts);
            let (file, (line, column)) = place(&key).unwrap_or((file, (1, 1)));
            ScenarioError::Invalid {
                file,
                line,
                column,
                key,
                message,
            }
        }
        e => e,
    }
}

/// `s` with the numbers at dotted keys replaced (a parameter sweep's grid point), validated.
/// The key must name a number the scenario has (set or defaulted).
pub fn with_overrides(s: &Scenario, overrides: &[(String, f64)]) -> Result<Scenario, String> {
    let mut v = toml::Value::try_from(s).map_err(|e| e.to_string())?;
    for (key, value) in overrides {
        let mut node = &mut v;
        for part in key.split('.') {
            node = match node {
                toml::Value::Table(t) => t
                    .get_mut(part)
                    .ok_or_else(|| format!("{key}: the scenario has no such key"))?,
                toml::Value::Array(a) => part
                    .parse::<usize>()
                    .ok()
                    .and_then(|i| a.get_mut(i))
                    .ok_or_else(|| format!("{key}: the scenario has no such key"))?,
                _ => return Err(format!("{key}: the scenario has no such key")),
            };
        }
        *node = match node {
            toml::Value::Float(_) => toml::Value::Float(*value),
            toml::Value::Integer(_) if value.fract() == 0.0 && value.abs() < 9.0e15 => {
                toml::Value::Integer(*value as i64)
            }
            toml::Value::Integer(_) => {
                return Err(format!("{key}: expected a whole number, found {value}"));
            }
            _ => return Err(format!("{key}: expected the key of a number")),
        };
    }
    let mut out: Scenario = v.try_into().map_err(|e: toml::de::Error| e.to_string())?;
    // The meshes were read once; a grid point changes numbers only.
    for p in Phalanx::ALL {
        out.phalanges[p].mesh = s.phalanges[p].mesh.clone();
    }
    if let Some((key, message)) = validate(&out).into_iter().next() {
        return Err(format!("{key}: {message}"));
    }
    Ok(out)
}

/// Parses and validates scenario text; `file` names it in error messages, and a phalanx's
/// `mesh` path is read relative to it.
pub fn load_str(text: &str, file: &Path) -> Result<Scenario, ScenarioError> {
    let mut s = parse_str(text, file)?;
    attach_meshes(&mut s, &[(file, text)])?;
    Ok(s)
}

/// [`load_str`] without reading the meshes.
fn parse_str(text: &str, file: &Path) -> Result<Scenario, ScenarioError> {
    load_text(text, file).map_err(|e| match e {
        ScenarioError::Invalid {
            file, key, message, ..
        } if key.contains('|') => {
            let key = one_key(&key, &[text]);
            let span = span_of_key(text, &key).unwrap_or(0..0);
            let (line, column) = line_column(text, span.start);
            ScenarioError::Invalid {
                file,
                line,
                column,
                key,
                message,
            }
        }
        e => e,
    })
}

/// Whether `text` sets `key` itself (or an element of it), not only a key that contains it.
fn sets_key(text: &str, key: &str) -> bool {
    span_of_key(text, key).is_some_and(|span| key_at(text, &span).is_some_and(|k| is_key(&k, key)))
}

/// A fault about several keys together (`a|b|c`, the work a scenario implies) is reported at
/// the first of them that the first layer sets, then its base, and so on; or at the first.
fn one_key(keys: &str, texts: &[&str]) -> String {
    texts
        .iter()
        .find_map(|t| keys.split('|').find(|k| sets_key(t, k)))
        .unwrap_or_else(|| keys.split('|').next().unwrap_or(keys))
        .to_string()
}

/// Whether the innermost key found at a span, `found`, is `key` (or an element of its array,
/// `key.0`).
fn is_key(found: &str, key: &str) -> bool {
    found == key
        || found
            .strip_prefix(key)
            .is_some_and(|rest| rest.starts_with('.'))
}

/// As [`load_str`], with a fault about several keys left as `a|b|c` for the caller to place.
fn load_text(text: &str, file: &Path) -> Result<Scenario, ScenarioError> {
    let scenario: Scenario = match toml::from_str(text) {
        Ok(s) => s,
        Err(e) => return Err(syntax_error(text, file, &e)),
    };
    if let Some((key, message)) = validate(&scenario).into_iter().next() {
        let first = key.split('|').next().unwrap_or(&key);
        let span = span_of_key(text, first).unwrap_or(0..0);
        let (line, column) = line_column(text, span.start);
        return Err(ScenarioError::Invalid {
            file: file.to_path_buf(),
            line,
            column,
            key,
            message,
        });
    }
    Ok(scenario)
}

fn syntax_error(text: &str, file: &Path, e: &toml::de::Error) -> ScenarioError {
    let span = e.span().unwrap_or(0..0);
    let (mut line, mut column) = line_column(text, span.start);
    let mut key = key_at(text, &span).unwrap_or_default();
    let message = e.message().trim().to_string();
    // An unknown field is reported on the unknown key itself; name it in full.
    if let Some(field) = message
        .strip_prefix("unknown field `")
        .and_then(|rest| rest.split('`').next())
        && !key.ends_with(field)
    {
        key = if key.is_empty() {
            field.to_string()
        } else {
            format!("{key}.{field}")
        };
    }
    // A missing field is reported at its table's header.
    if key.is_empty()
        && let Some(header) = text
            .lines()
            .nth(line - 1)
            .map(str::trim)
            .filter(|l| l.starts_with('['))
    {
        key = header
            .trim_matches(|c| c == '[' || c == ']')
            .trim()
            .to_string();
    }
    if let Some(field) = message
        .strip_prefix("missing field `")
        .and_then(|rest| rest.split('`').next())
    {
        key = if key.is_empty() {
            field.to_string()
        } else {
            format!("{key}.{field}")
        };
    }
    // A map keyed by an enum and flattened into its table (`[gates.budget]`'s terms) reports a
    // key it does not know at the table, not at the key: find the key below the table.
    if let Some(variant) = message
        .strip_prefix("unknown variant `")
        .and_then(|rest| rest.split('`').next())
    {
        let full = if key.is_empty() {
            variant.to_string()
        } else {
            format!("{key}.{variant}")
        };
        if let Some(at) = key_span(text, &full) {
            (line, column) = line_column(text, at.start);
            key = full;
        }
    }
    if key.is_empty() {
        key = "<document>".to_string();
    }
    ScenarioError::Syntax {
        file: PathBuf::from(file),
        line,
        column,
        key,
        message,
    }
}

/// 1-based line and column of a byte offset (column counted in characters).
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = text[line_start..offset].chars().count() + 1;
    (line, column)
}

/// The span of the value at a dotted key path (`joints.medial.lower_limit_deg`), or of the
/// deepest table on the path that exists (a missing key is reported at its table).
fn span_of_key(text: &str, key: &str) -> Option<Range<usize>> {
    let root = parse_document(text)?;
    let mut node: &Spanned<DeValue> = &root;
    let mut best = None;
    // An element of an array is written `name[i]` in messages, or as a part of its own.
    let parts = key.split('.').flat_map(|part| match part.split_once('[') {
        Some((name, rest)) if rest.ends_with(']') => vec![name, &rest[..rest.len() - 1]],
        _ => vec![part],
    });
    for part in parts {
        let next = match part.parse::<usize>() {
            Ok(i) => node.get_ref().get(i),
            Err(_) => node.get_ref().get(part),
        };
        match next {
            Some(n) => {
                node = n;
                best = Some(n.span());
            }
            None => break,
        }
    }
    best
}

/// The span of the last key of a dotted path (`gates.budget.as_built`: the `as_built` the text
/// writes, in a header or a dotted key), if the text has that path.
fn key_span(text: &str, key: &str) -> Option<Range<usize>> {
    let root = parse_document(text)?;
    let mut node: &Spanned<DeValue> = &root;
    let mut span = None;
    for part in key.split('.') {
        let DeValue::Table(table) = node.get_ref() else {
            return None;
        };
        let (k, v) = table.iter().find(|(k, _)| k.get_ref() == part)?;
        span = Some(k.span());
        node = v;
    }
    span
}

/// The whole document as one spanned table value, recovering from syntax errors.
fn parse_document(text: &str) -> Option<Spanned<DeValue<'_>>> {
    let (table, _errors) = DeTable::parse_recoverable(text);
    let span = table.span();
    Some(Spanned::new(span, DeValue::Table(table.into_inner())))
}

/// The dotted path of the innermost key whose value contains `span`.
fn key_at(text: &str, span: &Range<usize>) -> Option<String> {
    let root = parse_document(text)?;
    let mut path = Vec::new();
    descend(&root, span, &mut path);
    Some(path.join("."))
}

/// Depth-first search of the whole tree (table spans of dotted headers do not enclose their
/// keys, so no subtree is pruned). Returns true when `span` was found below `node`.
fn descend(node: &Spanned<DeValue>, span: &Range<usize>, path: &mut Vec<String>) -> bool {
    let contains = |s: Range<usize>| s.start <= span.start && span.start < s.end.max(s.start + 1);
    match node.get_ref() {
        DeValue::Table(table) => {
            for (k, v) in table.iter() {
                path.push(k.get_ref().to_string());
                if descend(v, span, path) {
                    return true;
                }
                // A span in no element of an array (its brackets, the array as a whole) is
                // the array's key.
                let is_leaf = !matches!(v.get_ref(), DeValue::Table(_));
                if contains(k.span()) || (is_leaf && contains(v.span())) {
                    return true;
                }
                path.pop();
            }
            false
        }
        DeValue::Array(items) => {
            for (i, v) in items.iter().enumerate() {
                path.push(i.to_string());
                if descend(v, span, path) || contains(v.span()) {
                    return true;
                }
                path.pop();
            }
            false
        }
        _ => false,
    }
}

/// Range and consistency checks, in file order. Returns (dotted key, what was expected).
pub(crate) fn validate(s: &Scenario) -> Vec<(String, String)> {
    let mut faults = Vec::new();
    let mut positive = |key: String, v: f64| {
        if !(v.is_finite() && v > 0.0) {
            faults.push((key, format!("expected a finite number > 0, found {v}")));
        }
    };
    positive("sweep.step_deg".into(), s.sweep.step_deg);
    positive("base.length_mm".into(), s.base.length_mm);
    positive("base.radius_mm".into(), s.base.radius_mm);
    for p in Phalanx::ALL {
        let g = s.phalanges.get(p);
        positive(format!("phalanges.{p}.length_mm"), g.length_mm);
        positive(format!("phalanges.{p}.radius_mm"), g.radius_mm);
        positive(format!("phalanges.{p}.mass_g"), g.mass_g);
    }
    for p in Phalanx::ALL {
        let j = s.joints.get(p);
        positive(
            format!("joints.{p}.spring_stiffness_nmm_per_deg"),
            j.spring_stiffness_nmm_per_deg,
        );
        positive(format!("joints.{p}.moment_arm_mm"), j.moment_arm_mm);
    }
    positive(
        "actuator.pulley_radius_mm".into(),
        s.actuator.pulley_radius_mm,
    );
    positive(
        "actuator.tendon_stiffness_n_per_mm".into(),
        s.actuator.tendon_stiffness_n_per_mm,
    );
    positive(
        "antagonist.stiffness_n_per_mm".into(),
        s.antagonist.stiffness_n_per_mm,
    );
    positive("physics.timestep_ms".into(), s.physics.timestep_ms);
    positive("physics.ramp_deg_per_s".into(), s.physics.ramp_deg_per_s);
    positive(
        "physics.settle_speed_deg_per_s".into(),
        s.physics.settle_speed_deg_per_s,
    );

    if s.name.trim().is_empty() {
        faults.push(("name".into(), "expected a non-empty name".into()));
    }
    let sw = &s.sweep;
    if !(sw.start_deg.is_finite() && sw.stop_deg.is_finite()) {
        faults.push((
            "sweep.start_deg".into(),
            "expected finite sweep bounds".into(),
        ));
    } else if sw.stop_deg < sw.start_deg {
        faults.push((
            "sweep.stop_deg".into(),
            format!(
                "expected stop_deg ≥ start_deg ({}), found {}: the sweep is empty",
                sw.start_deg, sw.stop_deg
            ),
        ));
    }
    for p in Phalanx::ALL {
        let j = s.joints.get(p);
        let key = |f: &str| format!("joints.{p}.{f}");
        let finite = [
            ("lower_limit_deg", j.lower_limit_deg),
            ("upper_limit_deg", j.upper_limit_deg),
            ("spring_rest_deg", j.spring_rest_deg),
            ("moment_arm_slope_mm_per_deg", j.moment_arm_slope_mm_per_deg),
            (
                "moment_arm_curvature_mm_per_deg2",
                j.moment_arm_curvature_mm_per_deg2,
            ),
        ];
        for (f, v) in finite {
            if !v.is_finite() {
                faults.push((key(f), format!("expected a finite number, found {v}")));
            }
        }
        if j.lower_limit_deg >= j.upper_limit_deg {
            faults.push((
                key("upper_limit_deg"),
                format!(
                    "expected upper_limit_deg > lower_limit_deg ({}), found {}: joint limits out of order",
                    j.lower_limit_deg, j.upper_limit_deg
                ),
            ));
        } else if j.lower_limit_deg < -170.0 || j.upper_limit_deg > 170.0 {
            faults.push((
                key("upper_limit_deg"),
                "expected joint limits within ±170°".into(),
            ));
        }
        if !(j.friction_nmm.is_finite() && j.friction_nmm >= 0.0) {
            faults.push((
                key("friction_nmm"),
                format!("expected a number ≥ 0, found {}", j.friction_nmm),
            ));
        }
        if !(j.antagonist_moment_arm_mm.is_finite() && j.antagonist_moment_arm_mm >= 0.0) {
            faults.push((
                key("antagonist_moment_arm_mm"),
                format!(
                    "expected a number ≥ 0, found {}",
                    j.antagonist_moment_arm_mm
                ),
            ));
        }
        // The actuator moment arm must stay positive over the whole range of motion.
        if j.moment_arm_mm > 0.0 && j.lower_limit_deg < j.upper_limit_deg {
            let span = j.upper_limit_deg - j.lower_limit_deg;
            let worst = (0..=100)
                .map(|i| {
                    let x = span * i as f64 / 100.0;
                    (
                        x,
                        j.moment_arm_mm
                            + j.moment_arm_slope_mm_per_deg * x
                            + j.moment_arm_curvature_mm_per_deg2 * x * x,
                    )
                })
                .fold((0.0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
            if worst.1 < 0.05 {
                faults.push((
                    key("moment_arm_slope_mm_per_deg"),
                    format!(
                        "expected the moment arm to stay ≥ 0.05 mm over the joint's range, but it is {:.3} mm at {:.1}°",
                        worst.1,
                        j.lower_limit_deg + worst.0
                    ),
                ));
            }
        }
    }
    if !s.actuator.pretension_mm.is_finite() {
        faults.push((
            "actuator.pretension_mm".into(),
            "expected a finite number".into(),
        ));
    }
    if !(s.antagonist.pulley_radius_mm.is_finite() && s.antagonist.pulley_radius_mm >= 0.0) {
        faults.push((
            "antagonist.pulley_radius_mm".into(),
            "expected a number ≥ 0".into(),
        ));
    }
    if !(s.antagonist.preload_n.is_finite() && s.antagonist.preload_n >= 0.0) {
        faults.push((
            "antagonist.preload_n".into(),
            "expected a number ≥ 0".into(),
        ));
    }
    let ph = &s.physics;
    if ph.gravity_mm_per_s2.iter().any(|g| !g.is_finite()) {
        faults.push((
            "physics.gravity_mm_per_s2".into(),
            "expected three finite numbers".into(),
        ));
    }
    if ph.timestep_ms > 20.0 {
        faults.push((
            "physics.timestep_ms".into(),
            format!("expected at most 20 ms, found {}", ph.timestep_ms),
        ));
    }
    if ph.settle_steps == 0 {
        faults.push((
            "physics.settle_steps".into(),
            "expected at least 1 step".into(),
        ));
    }
    if ph.max_settle_steps < ph.settle_steps {
        faults.push((
            "physics.max_settle_steps".into(),
            "expected max_settle_steps ≥ settle_steps".into(),
        ));
    }
    let v = &s.variation;
    for (f, x) in [
        ("friction_spread", v.friction_spread),
        ("channel_friction_spread", v.channel_friction_spread),
        ("servo_error_deg", v.servo_error_deg),
        ("tendon_slack_mm", v.tendon_slack_mm),
    ] {
        if !(x.is_finite() && x >= 0.0) {
            faults.push((
                format!("variation.{f}"),
                format!("expected a standard deviation ≥ 0, found {x}"),
            ));
        }
    }
    let ins = &s.instruments;
    let mut nonneg = |key: &str, v: f64| {
        if !(v.is_finite() && v >= 0.0) {
            faults.push((
                format!("instruments.{key}"),
                format!("expected a number ≥ 0, found {v}"),
            ));
        }
    };
    let l = &ins.laser;
    for (k, v) in [
        ("laser.range_noise_mm", l.range_noise_mm),
        ("laser.incidence_noise_gain", l.incidence_noise_gain),
        ("laser.outlier_range_mm", l.outlier_range_mm),
        ("laser.resolution_mm", l.resolution_mm),
        ("laser.hinge_band_mm", l.hinge_band_mm),
        ("laser.frame_jitter_deg", l.frame_jitter_deg),
        ("laser.frame_jitter_mm", l.frame_jitter_mm),
    ] {
        nonneg(k, v);
    }
    let w = &ins.white_light;
    for (k, v) in [
        ("white_light.range_noise_mm", w.range_noise_mm),
        ("white_light.incidence_noise_gain", w.incidence_noise_gain),
        ("white_light.outlier_range_mm", w.outlier_range_mm),
        ("white_light.resolution_mm", w.resolution_mm),
        ("white_light.edge_band_px", w.edge_band_px),
        ("white_light.colour_noise", w.colour_noise),
        ("white_light.baseline_mm", w.baseline_mm),
        ("white_light.frame_jitter_deg", w.frame_jitter_deg),
        ("white_light.frame_jitter_mm", w.frame_jitter_mm),
        ("white_light.background_fraction", w.background_fraction),
        ("white_light.crop_margin_mm", w.crop_margin_mm),
    ] {
        nonneg(k, v);
    }
    let c = &ins.inclinometer;
    for (k, v) in [
        ("inclinometer.mass_g", c.mass_g),
        ("inclinometer.cable_torque_nmm", c.cable_torque_nmm),
        ("inclinometer.noise_deg", c.noise_deg),
        ("inclinometer.bias_deg", c.bias_deg),
        ("inclinometer.misalignment_deg", c.misalignment_deg),
        ("inclinometer.resolution_deg", c.resolution_deg),
    ] {
        nonneg(k, v);
    }
    let (ls, ws, acc) = (&l.systematics, &w.systematics, &c.accelerometer);
    for (k, v) in [
        (
            "laser.systematics.volumetric_error_mm",
            ls.volumetric_error_mm,
        ),
        (
            "laser.systematics.volumetric_correlation_mm",
            ls.volumetric_correlation_mm,
        ),
        ("laser.systematics.registration_mm", ls.registration_mm),
        ("laser.systematics.registration_deg", ls.registration_deg),
        ("laser.systematics.hand_eye_mm", ls.hand_eye_mm),
        ("laser.systematics.hand_eye_deg", ls.hand_eye_deg),
        ("laser.systematics.speckle_noise_mm", ls.speckle_noise_mm),
        (
            "laser.systematics.speckle_correlation_mm",
            ls.speckle_correlation_mm,
        ),
        (
            "white_light.systematics.radial_distortion_px",
            ws.radial_distortion_px,
        ),
        (
            "white_light.systematics.tangential_distortion_px",
            ws.tangential_distortion_px,
        ),
        (
            "white_light.systematics.distortion_field_px",
            ws.distortion_field_px,
        ),
        (
            "white_light.systematics.distortion_correlation_px",
            ws.distortion_correlation_px,
        ),
        (
            "white_light.systematics.matching_window_px",
            ws.matching_window_px,
        ),
        ("laser.systematics.stripe_width_mm", ls.stripe_width_mm),
        ("inclinometer.accelerometer.bias_mg", acc.bias_mg),
        ("inclinometer.accelerometer.scale_ppm", acc.scale_ppm),
        (
            "inclinometer.accelerometer.cross_axis_percent",
            acc.cross_axis_percent,
        ),
        (
            "inclinometer.accelerometer.noise_ug_per_sqrt_hz",
            acc.noise_ug_per_sqrt_hz,
        ),
        ("inclinometer.accelerometer.bandwidth_hz", acc.bandwidth_hz),
        (
            "inclinometer.accelerometer.drift_mg_per_k",
            acc.drift_mg_per_k,
        ),
        (
            "inclinometer.accelerometer.temperature_spread_k",
            acc.temperature_spread_k,
        ),
    ] {
        nonneg(k, v);
    }
    // Fixed terms may have either sign, but a scale error beyond 1 % or a bias beyond a
    // millimetre is no calibrated instrument (and a typo in the units).
    let mut bounded = |key: &str, v: f64, most: f64, unit: &str| {
        if !(v.is_finite() && v.abs() <= most) {
            faults.push((
                format!("instruments.{key}"),
                format!("expected a number in [-{most}, {most}] {unit}, found {v}"),
            ));
        }
    };
    bounded(
        "laser.systematics.scale_error_ppm",
        ls.scale_error_ppm,
        1e4,
        "ppm",
    );
    bounded(
        "laser.systematics.range_bias_mm",
        ls.range_bias_mm,
        1.0,
        "mm",
    );
    bounded(
        "laser.systematics.incidence_range_bias_mm",
        ls.incidence_range_bias_mm,
        1.0,
        "mm",
    );
    bounded(
        "white_light.systematics.scale_error_ppm",
        ws.scale_error_ppm,
        1e4,
        "ppm",
    );
    bounded(
        "white_light.systematics.depth_scale_error_ppm",
        ws.depth_scale_error_ppm,
        1e4,
        "ppm",
    );
    bounded(
        "white_light.systematics.range_bias_mm",
        ws.range_bias_mm,
        1.0,
        "mm",
    );
    for (k, b) in [
        ("laser", &ls.paint_range_bias_mm),
        ("white_light", &ws.paint_range_bias_mm),
    ] {
        for (i, v) in b.iter().enumerate() {
            bounded(
                &format!("{k}.systematics.paint_range_bias_mm[{i}]"),
                *v,
                1.0,
                "mm",
            );
        }
    }
    // A random field needs a correlation length to be smooth over.
    for (k, sigma, ell) in [
        (
            "laser.systematics.volumetric_correlation_mm",
            ls.volumetric_error_mm,
            ls.volumetric_correlation_mm,
        ),
        (
            "white_light.systematics.distortion_correlation_px",
            ws.distortion_field_px,
            ws.distortion_correlation_px,
        ),
    ] {
        if sigma > 0.0 && !(ell > 0.0) {
            faults.push((
                format!("instruments.{k}"),
                format!("expected a correlation length > 0 for a field of 1σ {sigma}, found {ell}"),
            ));
        }
    }
    // The edge models' own parameters, where the model is on.
    if ls.stripe_width_mm > 0.0 {
        if !(ls.triangulation_angle_deg > 0.0 && ls.triangulation_angle_deg < 90.0) {
            faults.push((
                "instruments.laser.systematics.triangulation_angle_deg".into(),
                format!(
                    "expected an angle in (0, 90) degrees for a stripe of width {} mm, found {}",
                    ls.stripe_width_mm, ls.triangulation_angle_deg
                ),
            ));
        }
        if ls.stripe_width_mm > 10.0 {
            faults.push((
                "instruments.laser.systematics.stripe_width_mm".into(),
                format!(
                    "expected a stripe at most 10 mm wide, found {}",
                    ls.stripe_width_mm
                ),
            ));
        }
        for (i, r) in ls.paint_reflectance.iter().enumerate() {
            if !(r.is_finite() && *r > 0.0) {
                faults.push((
                    format!("instruments.laser.systematics.paint_reflectance[{i}]"),
                    format!(
                        "expected a reflectance > 0 for a stripe of width {} mm, found {r}",
                        ls.stripe_width_mm
                    ),
                ));
            }
        }
    }
    let mixed = ws.mixed_depth_window_px;
    if !(mixed.is_finite() && (0.0..=64.0).contains(&mixed)) {
        faults.push((
            "instruments.white_light.systematics.mixed_depth_window_px".into(),
            format!("expected 0 to 64 pixels, found {mixed}"),
        ));
    } else if mixed > 0.0 && !(ws.depth_edge_mm.is_finite() && ws.depth_edge_mm > 0.0) {
        faults.push((
            "instruments.white_light.systematics.depth_edge_mm".into(),
            format!(
                "expected a depth step > 0 mm for a mixing window of {mixed} px, found {}",
                ws.depth_edge_mm
            ),
        ));
    }
    let removed = ws.depth_edge_removed_fraction;
    if !(removed.is_finite() && (0.0..=1.0).contains(&removed)) {
        faults.push((
            "instruments.white_light.systematics.depth_edge_removed_fraction".into(),
            format!("expected a fraction in [0, 1], found {removed}"),
        ));
    }
    if !(acc.range_g.is_finite() && acc.range_g >= 1.0) {
        faults.push((
            "instruments.inclinometer.accelerometer.range_g".into(),
            format!(
                "expected at least 1 g (an inclinometer must read gravity), found {}",
                acc.range_g
            ),
        ));
    }
    let ia = &c.acceptance;
    if !(ia.from_deg.is_finite()
        && ia.to_deg.is_finite()
        && ia.from_deg < ia.to_deg
        && ia.from_deg >= -180.0
        && ia.to_deg <= 180.0)
    {
        faults.push((
            "instruments.inclinometer.acceptance.to_deg".into(),
            format!(
                "expected -180 ≤ from_deg < to_deg ≤ 180, found {} and {}",
                ia.from_deg, ia.to_deg
            ),
        ));
    }
    if !(ia.step_deg.is_finite() && ia.step_deg > 0.0)
        || (ia.to_deg - ia.from_deg) / ia.step_deg > 10_000.0
    {
        faults.push((
            "instruments.inclinometer.acceptance.step_deg".into(),
            format!(
                "expected a step > 0 giving at most 10 000 angles, found {}",
                ia.step_deg
            ),
        ));
    }
    if ia.mountings == 0 || ia.mountings > 1000 {
        faults.push((
            "instruments.inclinometer.acceptance.mountings".into(),
            format!("expected 1 to 1000 mountings, found {}", ia.mountings),
        ));
    }
    for (k, a) in [("laser", &l.acceptance), ("white_light", &w.acceptance)] {
        for (f, v) in [
            ("volume_mm", a.volume_mm),
            ("sphere_diameter_mm", a.sphere_diameter_mm),
            ("ball_bar_length_mm", a.ball_bar_length_mm),
            ("plane_size_mm", a.plane_size_mm),
        ] {
            if !(v.is_finite() && (0.0..=5000.0).contains(&v)) {
                faults.push((
                    format!("instruments.{k}.acceptance.{f}"),
                    format!("expected 0 (the guideline's size) or a size up to 5000 mm, found {v}"),
                ));
            }
        }
        for (f, v) in [
            ("probing_error_form_mm", a.probing_error_form_mm),
            ("probing_error_size_mm", a.probing_error_size_mm),
            ("sphere_spacing_error_mm", a.sphere_spacing_error_mm),
            ("flatness_error_mm", a.flatness_error_mm),
        ] {
            if let Some(v) = v
                && !(v.is_finite() && v > 0.0)
            {
                faults.push((
                    format!("instruments.{k}.acceptance.{f}"),
                    format!("expected a target > 0 mm, found {v}"),
                ));
            }
        }
    }
    if let Some(v) = ia.max_deviation_deg
        && !(v.is_finite() && v > 0.0)
    {
        faults.push((
            "instruments.inclinometer.acceptance.max_deviation_deg".into(),
            format!("expected a target > 0 degrees, found {v}"),
        ));
    }
    for (p, v) in c.mounting_offset_deg.iter() {
        if !(v.is_finite() && v.abs() <= 90.0) {
            faults.push((
                format!("instruments.inclinometer.mounting_offset_deg.{p}"),
                format!("expected an angle in [-90, 90], found {v}"),
            ));
        }
    }
    for (k, v) in [
        ("laser.outlier_fraction", l.outlier_fraction),
        ("white_light.outlier_fraction", w.outlier_fraction),
    ] {
        if !(0.0..=1.0).contains(&v) {
            faults.push((
                format!("instruments.{k}"),
                format!("expected a fraction in [0, 1], found {v}"),
            ));
        }
    }
    for (k, v) in [
        ("laser.grazing_dropout_deg", l.grazing_dropout_deg),
        ("white_light.grazing_dropout_deg", w.grazing_dropout_deg),
    ] {
        if !(0.0..90.0).contains(&v) {
            faults.push((
                format!("instruments.{k}"),
                format!("expected an angle in [0, 90), found {v}"),
            ));
        }
    }
    let widest = Phalanx::ALL
        .iter()
        .map(|p| s.phalanges.get(*p).radius_mm)
        .fold(0.0, f64::max);
    if !(l.standoff_mm > widest) {
        faults.push((
            "instruments.laser.standoff_mm".into(),
            format!("expected more than the widest phalanx radius ({widest} mm), found {}: the scanner would be inside the finger", l.standoff_mm),
        ));
    }
    if l.passes == 0 {
        faults.push((
            "instruments.laser.passes".into(),
            "expected at least 1 pass: zero rays".into(),
        ));
    }
    for (k, v) in [
        ("laser.line_pitch_mm", l.line_pitch_mm),
        ("laser.point_pitch_mm", l.point_pitch_mm),
        ("laser.line_half_length_mm", l.line_half_length_mm),
    ] {
        if !(v.is_finite() && v > 0.0) {
            faults.push((
                format!("instruments.{k}"),
                format!("expected a number > 0, found {v}: zero rays"),
            ));
        }
    }
    if !(w.working_distance_mm.is_finite() && w.working_distance_mm > 100.0) {
        faults.push((
            "instruments.white_light.working_distance_mm".into(),
            format!(
                "expected more than 100 mm (§3.1: 30–40 cm), found {}",
                w.working_distance_mm
            ),
        ));
    }
    if !(w.field_of_view_mm.is_finite() && w.field_of_view_mm > 0.0) {
        faults.push((
            "instruments.white_light.field_of_view_mm".into(),
            "expected a number > 0".into(),
        ));
    }
    if w.pixel_step == 0 || w.pixels[0] == 0 || w.pixels[1] == 0 {
        faults.push((
            "instruments.white_light.pixel_step".into(),
            "expected pixels and pixel_step ≥ 1: zero rays".into(),
        ));
    }
    if !(0.0..=1.0).contains(&c.position) {
        faults.push((
            "instruments.inclinometer.position".into(),
            format!(
                "expected a fraction of the phalanx length in [0, 1], found {}",
                c.position
            ),
        ));
    }
    let r = &s.reconstruct;
    for (key, v, zero_ok) in [
        ("loss_scale_sigmas", r.loss_scale_sigmas, false),
        ("constraint_weight", r.constraint_weight, false),
        ("purge_radius_mm", r.purge_radius_mm, false),
        ("vote_radius_mm", r.vote_radius_mm, true),
        ("cluster_gap_mm", r.cluster_gap_mm, true),
    ] {
        if !(v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0))) {
            let bound = if zero_ok { "≥ 0" } else { "> 0" };
            faults.push((
                format!("reconstruct.{key}"),
                format!("expected a finite number {bound}, found {v}"),
            ));
        }
    }
    // A day per pose is more than any reconstructor needs; beyond it the run would simply
    // never end.
    if !(r.external_timeout_s > 0.0 && r.external_timeout_s <= 86_400.0) {
        faults.push((
            "reconstruct.external_timeout_s".into(),
            format!(
                "expected a timeout in seconds in (0, 86400] (a day), found {}",
                r.external_timeout_s
            ),
        ));
    }
    let mc = &s.montecarlo;
    for (key, v, least) in [
        ("trials", mc.trials, 2),
        ("batch", mc.batch, 2),
        ("max_trials", mc.max_trials, 2),
    ] {
        if v < least {
            faults.push((
                format!("montecarlo.{key}"),
                format!(
                    "expected at least {least} (a standard deviation needs two trials), found {v}"
                ),
            ));
        }
    }
    if !(1..=6).contains(&mc.ndig) {
        faults.push((
            "montecarlo.ndig".into(),
            format!("expected 1 to 6 significant digits, found {}", mc.ndig),
        ));
    }
    for (i, p) in mc.sweep.iter().enumerate() {
        if p.values.is_empty() || p.values.iter().any(|v| !v.is_finite()) {
            faults.push((
                format!("montecarlo.sweep.{i}.values"),
                "expected a non-empty list of finite numbers".into(),
            ));
        }
    }
    if let Some(g) = &s.gates {
        let mut bound = |key: String, v: f64| {
            if !(v.is_finite() && v > 0.0) {
                faults.push((key, format!("expected a finite bound > 0, found {v}")));
            }
        };
        let mut sources = |prefix: &str, b: &super::SourceBounds| {
            for (src, pb) in b.iter() {
                for (p, v) in pb.unwrap_or_default().iter() {
                    if let Some(v) = *v {
                        bound(format!("{prefix}.{src}.{p}"), v);
                    }
                }
            }
        };
        if let Some(b) = &g.rms_error_deg {
            sources("gates.rms_error_deg", b);
        }
        if let Some(m) = &g.montecarlo
            && let Some(b) = &m.rms_error_upper95_deg
        {
            sources("gates.montecarlo.rms_error_upper95_deg", b);
        }
        if let Some(b) = &g.std_dev_mean_deg {
            for (p, v) in Phalanx::ALL.iter().zip(b.to_array()) {
                if let Some(v) = v
                    && !(v.is_finite() && v > 0.0)
                {
                    faults.push((
                        format!("gates.std_dev_mean_deg.{p}"),
                        format!("expected a finite bound > 0, found {v}"),
                    ));
                }
            }
        }
        if let Some(r) = g.min_r_squared
            && !(r.is_finite() && r <= 1.0)
        {
            faults.push((
                "gates.min_r_squared".into(),
                format!("expected a number ≤ 1, found {r}"),
            ));
        }
        if let Some(b) = &g.budget {
            if b.trials < 2 {
                faults.push((
                    "gates.budget.trials".into(),
                    format!("expected at least 2 trials an arm, found {}", b.trials),
                ));
            }
            for (term, sources) in &b.bounds {
                if let Some(terms) = &b.terms
                    && !terms.contains(term)
                {
                    faults.push((
                        format!("gates.budget.{}", term.name()),
                        format!(
                            "a bound on a term the budget leaves out: expected one of gates.budget.terms ({})",
                            terms.iter().map(|t| t.name()).collect::<Vec<_>>().join(", ")
                        ),
                    ));
                }
                for (src, phalanges) in sources.iter() {
                    for (p, tb) in phalanges.unwrap_or_default().iter() {
                        let Some(tb) = tb else { continue };
                        for (q, v) in [("rms_deg", tb.rms_deg), ("share", tb.share)] {
                            if let Some(v) = v
                                && !(v.is_finite() && v > 0.0)
                            {
                                faults.push((
                                    format!("gates.budget.{}.{src}.{p}.{q}", term.name()),
                                    format!("expected a finite bound > 0, found {v}"),
                                ));
                            }
                        }
                    }
                }
            }
        }
        if let Some(m) = &g.montecarlo
            && m.trials < 2
        {
            faults.push((
                "gates.montecarlo.trials".into(),
                format!("expected at least 2 trials, found {}", m.trials),
            ));
        }
    }
    if !(0.0..=1.0).contains(&r.cluster_min_share) {
        faults.push((
            "reconstruct.cluster_min_share".into(),
            format!(
                "expected a share of the largest cluster in [0, 1], found {}",
                r.cluster_min_share
            ),
        ));
    }
    physical_ranges(s, &mut faults);
    as_built_ranges(s, &mut faults);
    pin_ranges(s, &mut faults);
    friction_ranges(s, &mut faults);
    work_bounds(s, &mut faults);
    faults
}

/// The as-built features: finite, and small enough against the nominal link that the body
/// stays star-shaped about its centre line and a prong about its own (every bound is an assumption of
/// digitus, not a figure of a standard: a feature half the radius deep is no longer a
/// deviation).
fn as_built_ranges(s: &Scenario, faults: &mut Vec<(String, String)>) {
    for p in Phalanx::ALL {
        let g = &s.phalanges[p];
        let a = &g.as_built;
        let (l, r) = (g.length_mm, g.radius_mm);
        let key = |k: &str| format!("phalanges.{p}.as_built.{k}");
        let mut within = |k: &str, v: f64, lo: f64, hi: f64, what: &str| {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                faults.push((
                    key(k),
                    format!("expected {lo:.4}–{hi:.4} mm ({what}), found {v}"),
                ));
            }
        };
        within(
            "radius_error_mm",
            a.radius_error_mm,
            -0.25 * r,
            0.25 * r,
            "within a quarter of the radius",
        );
        within(
            "taper_mm",
            a.taper_mm,
            -0.25 * r,
            0.25 * r,
            "within a quarter of the radius",
        );
        within(
            "ovality_mm",
            a.ovality_mm,
            0.0,
            0.25 * r,
            "0 to a quarter of the radius",
        );
        within(
            "bow_mm",
            a.bow_mm,
            -0.25 * r,
            0.25 * r,
            "within a quarter of the radius",
        );
        within(
            "groove_width_mm",
            a.groove_width_mm,
            0.0,
            r,
            "0 to the radius",
        );
        within(
            "groove_depth_mm",
            a.groove_depth_mm,
            0.0,
            0.25 * r,
            "0 to a quarter of the radius",
        );
        within(
            "groove_inset_mm",
            a.groove_inset_mm,
            0.0,
            0.5 * l,
            "0 to half the length",
        );
        within(
            "knuckle_radius_mm",
            a.knuckle_radius_mm,
            0.0,
            2.0 * r,
            "0 to twice the radius",
        );
        within(
            "waviness_mm",
            a.waviness_mm,
            0.0,
            0.05 * r,
            "0 to a twentieth of the radius",
        );
        within(
            "form_error_rms_mm",
            a.form_error_rms_mm,
            0.0,
            0.05 * r,
            "0 to a twentieth of the radius",
        );
        within(
            "tongue_width_mm",
            a.tongue_width_mm,
            0.0,
            1.6 * r,
            "0 to 1.6 radii",
        );
        within(
            "tongue_length_mm",
            a.tongue_length_mm,
            0.0,
            0.5 * l,
            "0 to half the length",
        );
        within(
            "fork_slot_width_mm",
            a.fork_slot_width_mm,
            0.0,
            1.6 * r,
            "0 to 1.6 radii",
        );
        within(
            "fork_slot_depth_mm",
            a.fork_slot_depth_mm,
            0.0,
            0.5 * l,
            "0 to half the length",
        );
        within(
            "pin_boss_radius_mm",
            a.pin_boss_radius_mm,
            0.0,
            0.75 * r,
            "0 to three quarters of the radius",
        );
        within(
            "pin_boss_height_mm",
            a.pin_boss_height_mm,
            0.0,
            0.25 * r,
            "0 to a quarter of the radius",
        );
        within(
            "fillet_radius_mm",
            a.fillet_radius_mm,
            0.0,
            0.25 * r,
            "0 to a quarter of the radius",
        );
        // Features that take two keys: both or neither.
        for (width, depth, wk, dk, what) in [
            (
                a.tongue_width_mm,
                a.tongue_length_mm,
                "tongue_width_mm",
                "tongue_length_mm",
                "a tongue's width and length",
            ),
            (
                a.fork_slot_width_mm,
                a.fork_slot_depth_mm,
                "fork_slot_width_mm",
                "fork_slot_depth_mm",
                "a fork slot's width and depth",
            ),
            (
                a.pin_boss_radius_mm,
                a.pin_boss_height_mm,
                "pin_boss_radius_mm",
                "pin_boss_height_mm",
                "a boss's radius and height",
            ),
        ] {
            // Named at the one missing: where a layer zeroes it, or where it was left out.
            if (width > 0.0) != (depth > 0.0) {
                let (missing, set, v) = if width > 0.0 {
                    (dk, wk, width)
                } else {
                    (wk, dk, depth)
                };
                let found = if width > 0.0 { depth } else { width };
                faults.push((
                    key(missing),
                    format!(
                        "expected both of {what} or neither: {set} is {v}, found {missing} {found}"
                    ),
                ));
            }
        }
        // The fork's prongs: the slot's face (with its fillet) inside the prong's outer face
        // wherever the link's size, its flats facing along the pin and its bow can put it, by
        // a tenth of the radius.
        if a.fork_slot_width_mm > 0.0 {
            let from = l - a.fork_slot_depth_mm;
            let cheek = a
                .flats
                .iter()
                .filter(|f| f.azimuth_deg.to_radians().sin().abs() > 0.5 && f.to_mm > from)
                .map(|f| f.depth_mm)
                .fold(0.0, f64::max);
            let outer = r
                - a.radius_error_mm.abs()
                - a.taper_mm.abs()
                - 0.5 * a.ovality_mm
                - a.bow_mm.abs()
                - cheek;
            let needed = 0.5 * a.fork_slot_width_mm + a.fillet_radius_mm + 0.1 * r;
            if !(needed <= outer) {
                faults.push((
                    key("fork_slot_width_mm"),
                    format!(
                        "expected a slot whose half-width, with the fillet and a tenth of the radius, stays inside the prongs' outer faces ({outer:.4} mm from the axis at the least, with the flats along the pin, the size errors and the bow), found half of {} + {} + {:.4} mm",
                        a.fork_slot_width_mm,
                        a.fillet_radius_mm,
                        0.1 * r
                    ),
                ));
            }
            // The full section between a tongue and the slot's bottom, so the prongs hold on.
            let full = l - a.tongue_length_mm - a.fork_slot_depth_mm - 2.0 * a.fillet_radius_mm;
            if a.tongue_width_mm > 0.0 && !(full >= a.edge_mm().max(0.1 * l)) {
                faults.push((
                    key("fork_slot_depth_mm"),
                    format!(
                        "expected the full section to run at least {:.4} mm between the tongue ({} mm) and the slot's bottom ({} mm before the far pin), fillets included, found {full:.4}",
                        a.edge_mm().max(0.1 * l),
                        a.tongue_length_mm,
                        a.fork_slot_depth_mm
                    ),
                ));
            }
        }
        // A boss sits on its pin inside the knuckle round it.
        if a.pin_boss_radius_mm > 0.0 && !(a.pin_boss_radius_mm < a.knuckle_radius_mm) {
            faults.push((
                key("pin_boss_radius_mm"),
                format!(
                    "expected a boss smaller than the knuckle round its pin (knuckle_radius_mm {}), found {}",
                    a.knuckle_radius_mm, a.pin_boss_radius_mm
                ),
            ));
        }
        if a.fork_slot_width_mm > 0.0 && a.fillet_radius_mm >= 0.5 * a.fork_slot_width_mm {
            faults.push((
                key("fillet_radius_mm"),
                format!(
                    "expected a fillet under half the fork's slot ({:.4} mm), found {}",
                    0.5 * a.fork_slot_width_mm,
                    a.fillet_radius_mm
                ),
            ));
        }
        for (k, v) in [
            ("ovality_azimuth_deg", a.ovality_azimuth_deg),
            ("bow_azimuth_deg", a.bow_azimuth_deg),
        ] {
            if !(v.is_finite() && v.abs() <= 360.0) {
                faults.push((
                    key(k),
                    format!("expected an azimuth within ±360°, found {v}"),
                ));
            }
        }
        if a.knuckle_radius_mm > 0.0 && a.knuckle_radius_mm < 0.5 * r {
            faults.push((
                key("knuckle_radius_mm"),
                format!(
                    "expected 0 (square ends) or at least half the radius ({:.4} mm), found {}",
                    0.5 * r,
                    a.knuckle_radius_mm
                ),
            ));
        }
        let edge = a.edge_mm();
        if !(a.tessellation_mm == 0.0 || (0.02..=2.0).contains(&a.tessellation_mm)) {
            faults.push((
                key("tessellation_mm"),
                format!(
                    "expected 0 (0.25 mm) or 0.02–2 mm, found {}",
                    a.tessellation_mm
                ),
            ));
        }
        if a.waviness_mm > 0.0
            && !(a.waviness_pitch_mm.is_finite() && a.waviness_pitch_mm >= 2.0 * edge)
        {
            faults.push((
                key("waviness_pitch_mm"),
                format!(
                    "expected a pitch of at least two tessellation edges ({:.4} mm) for a waviness of {} mm, found {}",
                    2.0 * edge,
                    a.waviness_mm,
                    a.waviness_pitch_mm
                ),
            ));
        }
        if a.form_error_rms_mm > 0.0
            && !(a.form_error_correlation_mm.is_finite()
                && (2.0 * edge..=10.0 * l).contains(&a.form_error_correlation_mm))
        {
            faults.push((
                key("form_error_correlation_mm"),
                format!(
                    "expected a correlation length of {:.4}–{:.4} mm (two tessellation edges to ten lengths) for a form error of {} mm, found {}",
                    2.0 * edge,
                    10.0 * l,
                    a.form_error_rms_mm,
                    a.form_error_correlation_mm
                ),
            ));
        }
        for (i, f) in a.flats.iter().enumerate() {
            let k = |n: &str| key(&format!("flats.{i}.{n}"));
            if !(f.depth_mm.is_finite() && f.depth_mm > 0.0 && f.depth_mm <= 0.5 * r) {
                faults.push((
                    k("depth_mm"),
                    format!(
                        "expected 0–{:.4} mm (half the radius), found {}",
                        0.5 * r,
                        f.depth_mm
                    ),
                ));
            }
            if !(f.azimuth_deg.is_finite() && f.azimuth_deg.abs() <= 360.0) {
                faults.push((
                    k("azimuth_deg"),
                    format!("expected an azimuth within ±360°, found {}", f.azimuth_deg),
                ));
            }
            let reach = -a.knuckle_radius_mm..=l + a.knuckle_radius_mm;
            if !(f.from_mm.is_finite()
                && f.to_mm.is_finite()
                && f.from_mm < f.to_mm
                && reach.contains(&f.from_mm)
                && reach.contains(&f.to_mm))
            {
                faults.push((
                    k("from_mm|to_mm"),
                    format!(
                        "expected from_mm < to_mm within the link ({:.4}–{:.4} mm, knuckles included), found {}–{}",
                        reach.start(), reach.end(), f.from_mm, f.to_mm
                    ),
                ));
            }
        }
        if a.flats.len() > MAX_FLATS {
            faults.push((
                key("flats"),
                format!(
                    "expected at most {MAX_FLATS} flats, found {}",
                    a.flats.len()
                ),
            ));
        }
        // The work the tessellation implies, bounded before any vertex is made: about
        // 2·(2πr/edge)·((length + 2 knuckles)/edge) triangles.
        if !a.is_nominal() && edge > 0.0 && l.is_finite() && r.is_finite() {
            let around = (std::f64::consts::TAU * r / edge / 4.0).ceil() * 4.0;
            let along = ((l + 2.0 * a.knuckle_radius_mm.max(0.0)) / edge).ceil();
            // A fork adds two prongs, each an arc and a face (about π + 2 radii round) over
            // the slot and the knuckle.
            let prongs = if a.fork_slot_width_mm > 0.0 {
                let round = ((std::f64::consts::PI + 2.0) * r / edge).ceil();
                let run = ((a.fork_slot_depth_mm + a.knuckle_radius_mm.max(0.0)) / edge).ceil();
                4.0 * round * (run + 2.0)
            } else {
                0.0
            };
            let triangles = 2.0 * around * (along + 1.0) + prongs;
            if !(triangles <= MAX_MESH_TRIANGLES as f64) {
                faults.push((
                    key("tessellation_mm"),
                    format!(
                        "a tessellation of {edge} mm makes about {triangles:.3e} triangles of this link, expected at most {MAX_MESH_TRIANGLES}: a coarser edge"
                    ),
                ));
            }
        }
        if g.mesh.is_some() && !a.is_nominal() {
            faults.push((
                format!("phalanges.{p}.mesh|phalanges.{p}.as_built"),
                "expected either a mesh or as-built features, not both: a mesh is the link as built".into(),
            ));
        }
    }
    clevis_pairs(s, faults);
}

/// A fork needs a far pin (the fingertip has none), and a tongue in a fork must be narrower
/// than its slot. A fork without a tongue in it, or a tongue without a fork round it, is
/// allowed: one link's clevis can be studied alone (its neighbour's end then overlaps it, as
/// plain knuckles do). Where either link is a user's mesh, the pair is not checked.
fn clevis_pairs(s: &Scenario, faults: &mut Vec<(String, String)>) {
    let key = |p: Phalanx, k: &str| format!("phalanges.{p}.as_built.{k}");
    let ab = |p: Phalanx| &s.phalanges[p].as_built;
    if ab(Phalanx::Distal).fork_slot_width_mm > 0.0 {
        faults.push((
            key(Phalanx::Distal, "fork_slot_width_mm"),
            "expected no fork on the distal phalanx: the fingertip has no pin".into(),
        ));
    }
    for (p, next) in [
        (Phalanx::Proximal, Phalanx::Medial),
        (Phalanx::Medial, Phalanx::Distal),
    ] {
        if s.phalanges[p].mesh.is_some() || s.phalanges[next].mesh.is_some() {
            continue;
        }
        let (slot, tongue) = (ab(p).fork_slot_width_mm, ab(next).tongue_width_mm);
        if slot > 0.0 && tongue >= slot {
            faults.push((
                key(next, "tongue_width_mm"),
                format!(
                    "expected a tongue narrower than the slot of the {p} phalanx's fork ({slot} mm), found {tongue}"
                ),
            ));
        }
        // Each knuckle clears what it turns against: the tongue's the slot's bottom, the
        // prongs' the tongue's shoulder.
        if slot > 0.0 && tongue > 0.0 {
            let (depth, k_next) = (ab(p).fork_slot_depth_mm, ab(next).knuckle_radius_mm);
            if !(k_next < depth) {
                faults.push((
                    key(p, "fork_slot_depth_mm"),
                    format!(
                        "expected the slot's bottom beyond the knuckle of the {next} phalanx's tongue ({k_next} mm), found {depth}"
                    ),
                ));
            }
            let (k, length) = (ab(p).knuckle_radius_mm, ab(next).tongue_length_mm);
            if !(k < length) {
                faults.push((
                    key(next, "tongue_length_mm"),
                    format!(
                        "expected the tongue's shoulder beyond the knuckles of the {p} phalanx's prongs ({k} mm), found {length}"
                    ),
                ));
            }
        }
    }
}

/// A pin may sit off the link's axis by up to a quarter of its radius either way, along or
/// across, and its hole may be up to a tenth of the radius larger than the pin: far beyond any
/// part that would be assembled (paper.toml's figures are hundredths of a millimetre), and
/// still a link on its pins.
fn pin_ranges(s: &Scenario, faults: &mut Vec<(String, String)>) {
    for p in Phalanx::ALL {
        let g = &s.phalanges[p];
        let r = g.radius_mm;
        for (axis, v) in ["x", "y"].iter().zip(g.pin.offset_mm) {
            if !(v.is_finite() && v.abs() <= 0.25 * r) {
                faults.push((
                    format!("phalanges.{p}.pin.offset_mm"),
                    format!(
                        "expected each of x, y within ±{:.4} mm (a quarter of the radius), found {axis} = {v}",
                        0.25 * r
                    ),
                ));
            }
        }
        let c = g.pin.clearance_mm;
        if !(c.is_finite() && (0.0..=0.1 * r).contains(&c)) {
            faults.push((
                format!("phalanges.{p}.pin.clearance_mm"),
                format!(
                    "expected 0–{:.4} mm (up to a tenth of the radius), found {c}",
                    0.1 * r
                ),
            ));
        }
    }
}

/// The tendons' and pins' friction (issue 21). Each figure in a range that keeps a finger on a
/// bench (a capstan coefficient above 1 or a wrap past a full turn is no channel a tendon
/// slides in); the ranges are assumptions of digitus.
fn friction_ranges(s: &Scenario, faults: &mut Vec<(String, String)>) {
    fn check(
        faults: &mut Vec<(String, String)>,
        key: String,
        v: f64,
        lo: f64,
        hi: f64,
        unit: &str,
    ) {
        if !(v.is_finite() && (lo..=hi).contains(&v)) {
            faults.push((key, format!("expected {lo}–{hi}{unit}, found {v}")));
        }
    }
    for p in Phalanx::ALL {
        let j = &s.joints[p];
        check(
            faults,
            format!("joints.{p}.tendon_wrap_deg"),
            j.tendon_wrap_deg,
            0.0,
            360.0,
            " °",
        );
        check(
            faults,
            format!("joints.{p}.antagonist_wrap_deg"),
            j.antagonist_wrap_deg,
            0.0,
            360.0,
            " °",
        );
        let pin = &s.phalanges[p].pin;
        check(
            faults,
            format!("phalanges.{p}.pin.radius_mm"),
            pin.radius_mm,
            0.0,
            50.0,
            " mm",
        );
        check(
            faults,
            format!("phalanges.{p}.pin.friction_coefficient"),
            pin.friction_coefficient,
            0.0,
            1.0,
            "",
        );
        if pin.friction_coefficient > 0.0 && pin.radius_mm == 0.0 {
            faults.push((
                format!("phalanges.{p}.pin.radius_mm"),
                "expected a pin radius > 0 with a pin friction coefficient: the friction torque is μ·r·|reaction|".into(),
            ));
        }
    }
    let (a, n) = (&s.actuator, &s.antagonist);
    check(
        faults,
        "actuator.channel_friction".into(),
        a.channel_friction,
        0.0,
        1.0,
        "",
    );
    check(
        faults,
        "actuator.routing_length_mm".into(),
        a.routing_length_mm,
        1.0,
        2000.0,
        " mm",
    );
    check(
        faults,
        "actuator.backlash_deg".into(),
        a.backlash_deg,
        0.0,
        20.0,
        " °",
    );
    check(
        faults,
        "antagonist.channel_friction".into(),
        n.channel_friction,
        0.0,
        1.0,
        "",
    );
    check(
        faults,
        "antagonist.routing_length_mm".into(),
        n.routing_length_mm,
        1.0,
        2000.0,
        " mm",
    );
    check(
        faults,
        "antagonist.line_stiffness_n_per_mm".into(),
        n.line_stiffness_n_per_mm,
        0.0,
        1e5,
        " N/mm",
    );
    if n.channel_friction > 0.0 && n.line_stiffness_n_per_mm == 0.0 {
        faults.push((
            "antagonist.line_stiffness_n_per_mm".into(),
            "expected the line's stiffness (> 0) with antagonist channel friction: a sticking wrap holds the tension only an elastic line can share out".into(),
        ));
    }
}

/// Values that are well-formed but not a finger on a bench: each key's range is wide (most are
/// a hundred times paper.toml's value either way) and only keeps the physics finite and the
/// run finishing. The ranges are assumptions of digitus, not figures of the paper.
fn physical_ranges(s: &Scenario, faults: &mut Vec<(String, String)>) {
    let mut within = |key: String, v: f64, lo: f64, hi: f64, unit: &str| {
        // NaN and the non-positive values already have their own fault.
        if v.is_finite() && v > 0.0 && !(lo..=hi).contains(&v) {
            faults.push((
                key,
                format!(
                    "expected {lo}–{hi} {unit}, found {v}: outside what a finger on a bench can be"
                ),
            ));
        }
    };
    within("base.length_mm".into(), s.base.length_mm, 1.0, 1000.0, "mm");
    within("base.radius_mm".into(), s.base.radius_mm, 0.5, 200.0, "mm");
    for p in Phalanx::ALL {
        let g = s.phalanges.get(p);
        within(
            format!("phalanges.{p}.length_mm"),
            g.length_mm,
            1.0,
            1000.0,
            "mm",
        );
        within(
            format!("phalanges.{p}.radius_mm"),
            g.radius_mm,
            0.5,
            200.0,
            "mm",
        );
        within(
            format!("phalanges.{p}.mass_g"),
            g.mass_g,
            0.01,
            10_000.0,
            "g",
        );
        let j = s.joints.get(p);
        within(
            format!("joints.{p}.spring_stiffness_nmm_per_deg"),
            j.spring_stiffness_nmm_per_deg,
            1e-6,
            1e4,
            "N·mm/°",
        );
        within(
            format!("joints.{p}.moment_arm_mm"),
            j.moment_arm_mm,
            0.01,
            200.0,
            "mm",
        );
        within(
            format!("joints.{p}.friction_nmm"),
            j.friction_nmm,
            0.0,
            1e5,
            "N·mm",
        );
    }
    within(
        "actuator.pulley_radius_mm".into(),
        s.actuator.pulley_radius_mm,
        0.1,
        500.0,
        "mm",
    );
    within(
        "actuator.tendon_stiffness_n_per_mm".into(),
        s.actuator.tendon_stiffness_n_per_mm,
        0.01,
        1e5,
        "N/mm",
    );
    within(
        "antagonist.stiffness_n_per_mm".into(),
        s.antagonist.stiffness_n_per_mm,
        1e-6,
        1e5,
        "N/mm",
    );
    within(
        "antagonist.preload_n".into(),
        s.antagonist.preload_n,
        0.0,
        1e4,
        "N",
    );
    let ph = &s.physics;
    within(
        "physics.timestep_ms".into(),
        ph.timestep_ms,
        0.01,
        20.0,
        "ms",
    );
    within(
        "physics.ramp_deg_per_s".into(),
        ph.ramp_deg_per_s,
        0.1,
        1e5,
        "°/s",
    );
    within(
        "physics.settle_speed_deg_per_s".into(),
        ph.settle_speed_deg_per_s,
        1e-6,
        1e4,
        "°/s",
    );
    let v = &s.variation;
    within(
        "variation.servo_error_deg".into(),
        v.servo_error_deg,
        0.0,
        90.0,
        "°",
    );
    within(
        "variation.tendon_slack_mm".into(),
        v.tendon_slack_mm,
        0.0,
        50.0,
        "mm",
    );
    within(
        "variation.friction_spread".into(),
        v.friction_spread,
        0.0,
        10.0,
        "(a relative spread)",
    );
    within(
        "variation.channel_friction_spread".into(),
        v.channel_friction_spread,
        0.0,
        10.0,
        "(a relative spread)",
    );
    let sw = &s.sweep;
    for (k, x) in [("start_deg", sw.start_deg), ("stop_deg", sw.stop_deg)] {
        if x.is_finite() && x.abs() > 3600.0 {
            faults.push((
                format!("sweep.{k}"),
                format!("expected a motor angle within ±3600° (ten turns), found {x}"),
            ));
        }
    }
}

/// The most work a scenario may imply, each checked before anything is allocated or run. A
/// paper.toml run is 11 poses, about 45 time steps of ramp per pose, 0.2 M laser rays and 0.9 M
/// white-light pixels per scan: every bound is more than a hundred times that.
pub const MAX_POSES: usize = 1000;
/// Time steps of the motor ramp from one pose to the next, and of settling.
pub const MAX_STEPS_PER_POSE: f64 = 1e6;
/// Rays of one laser scan (all passes over the three phalanges).
pub const MAX_LASER_RAYS: f64 = 5e7;
/// Pixels of one white-light view that cast rays (after `pixel_step`).
pub const MAX_WHITE_LIGHT_PIXELS: f64 = 5e7;
/// Trials of a Monte-Carlo study.
pub const MAX_TRIALS: usize = 1_000_000;

fn work_bounds(s: &Scenario, faults: &mut Vec<(String, String)>) {
    let sw = &s.sweep;
    if sw.step_deg > 0.0 && sw.stop_deg >= sw.start_deg && sw.stop_deg.is_finite() {
        let poses = (sw.stop_deg - sw.start_deg) / sw.step_deg + 1.0;
        if poses > MAX_POSES as f64 {
            faults.push((
                "sweep.step_deg|sweep.start_deg|sweep.stop_deg".into(),
                format!("expected at most {MAX_POSES} poses, found {poses:.0}"),
            ));
        }
    }
    let ph = &s.physics;
    if ph.timestep_ms > 0.0 && ph.ramp_deg_per_s > 0.0 && sw.step_deg > 0.0 {
        let ramp = sw.step_deg / ph.ramp_deg_per_s / (ph.timestep_ms * 1e-3);
        if ramp > MAX_STEPS_PER_POSE {
            faults.push((
                "physics.ramp_deg_per_s|physics.timestep_ms|sweep.step_deg".into(),
                format!(
                    "expected at most {MAX_STEPS_PER_POSE:e} time steps of ramp per pose, found {ramp:.3e} (step_deg / ramp_deg_per_s / timestep_ms)"
                ),
            ));
        }
    }
    for (k, n) in [
        ("settle_steps", ph.settle_steps),
        ("max_settle_steps", ph.max_settle_steps),
    ] {
        if n as f64 > MAX_STEPS_PER_POSE {
            faults.push((
                format!("physics.{k}"),
                format!("expected at most {MAX_STEPS_PER_POSE:e} time steps, found {n}"),
            ));
        }
    }
    let l = &s.instruments.laser;
    if l.line_pitch_mm > 0.0 && l.point_pitch_mm > 0.0 && l.line_half_length_mm > 0.0 {
        let margin = 2.0 * (l.hinge_band_mm.max(0.0) + 1.0);
        let lines: f64 = Phalanx::ALL
            .iter()
            .map(|p| (s.phalanges.get(*p).length_mm + margin) / l.line_pitch_mm + 1.0)
            .sum();
        let rays = l.passes as f64 * lines * (2.0 * l.line_half_length_mm / l.point_pitch_mm + 1.0);
        if rays > MAX_LASER_RAYS {
            faults.push((
                "instruments.laser.passes|instruments.laser.line_pitch_mm|instruments.laser.point_pitch_mm|instruments.laser.line_half_length_mm".into(),
                format!(
                    "expected at most {MAX_LASER_RAYS:e} rays per scan, found {rays:.3e} (passes × lines × points a line: passes, line_pitch_mm, point_pitch_mm, line_half_length_mm)"
                ),
            ));
        }
    }
    let w = &s.instruments.white_light;
    if w.pixel_step > 0 {
        let pixels = (w.pixels[0] as f64 / w.pixel_step as f64).ceil()
            * (w.pixels[1] as f64 / w.pixel_step as f64).ceil();
        if pixels > MAX_WHITE_LIGHT_PIXELS {
            faults.push((
                "instruments.white_light.pixels|instruments.white_light.pixel_step".into(),
                format!(
                    "expected at most {MAX_WHITE_LIGHT_PIXELS:e} pixels cast per view, found {pixels:.3e} (pixels / pixel_step, each way)"
                ),
            ));
        }
    }
    let mc = &s.montecarlo;
    for (k, n) in [
        ("trials", mc.trials),
        ("max_trials", mc.max_trials),
        ("batch", mc.batch),
    ] {
        if n > MAX_TRIALS {
            faults.push((
                format!("montecarlo.{k}"),
                format!("expected at most {MAX_TRIALS} trials, found {n}"),
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::strategy::Strategy as _;

    fn paper_text() -> String {
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/paper.toml"))
            .unwrap()
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(96))]
        /// Any number of paper.toml replaced by any value a careless or hostile user might
        /// type: the scenario loads, or the error names the file and a key; never a panic.
        /// A scenario that loads has passed every range and work bound.
        #[test]
        fn any_value_in_paper_toml_loads_or_is_refused_by_key(
            line in 0usize..400,
            value in proptest::prop_oneof![
                proptest::num::f64::ANY.prop_map(|x| format!("{x:e}")),
                proptest::num::i64::ANY.prop_map(|x| x.to_string()),
                proptest::strategy::Just("nan".to_string()),
                proptest::strategy::Just("-inf".to_string()),
                proptest::strategy::Just("1e300".to_string()),
                proptest::strategy::Just("4000000000".to_string()),
                proptest::strategy::Just("\"text\"".to_string()),
                proptest::strategy::Just("[1, 2]".to_string()),
                proptest::strategy::Just("{ a = 1 }".to_string()),
            ],
            junk in "[ -~]{0,40}",
        ) {
            let text = paper_text();
            let lines: Vec<&str> = text.lines().collect();
            let numeric: Vec<usize> = (0..lines.len())
                .filter(|&i| {
                    lines[i].split_once('=').is_some_and(|(_, v)| {
                        let v = v.split('#').next().unwrap_or("").trim();
                        !v.is_empty() && v.parse::<f64>().is_ok()
                    })
                })
                .collect();
            let i = numeric[line % numeric.len()];
            let key = lines[i].split_once('=').unwrap().0;
            let mut changed: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
            changed[i] = format!("{key}= {value}");
            let file = Path::new("fuzz.toml");
            match load_str(&changed.join("\n"), file) {
                Ok(s) => proptest::prop_assert!(validate(&s).is_empty()),
                Err(e) => {
                    let m = e.to_string();
                    proptest::prop_assert!(m.starts_with("fuzz.toml:"), "{m}");
                    proptest::prop_assert!(e.key().is_some(), "{m}");
                }
            }
            // Arbitrary text as a whole file.
            let _ = load_str(&junk, file);
        }
    }

    #[test]
    fn line_column_counts_from_one() {
        let t = "a = 1\nbb = 2\n";
        assert_eq!(line_column(t, 0), (1, 1));
        assert_eq!(line_column(t, 6), (2, 1));
        assert_eq!(line_column(t, 9), (2, 4));
    }

    #[test]
    fn span_of_nested_key() {
        let t = "[joints.medial]\nlower_limit_deg = 14.0\n";
        let s = span_of_key(t, "joints.medial.lower_limit_deg").unwrap();
        assert_eq!(&t[s], "14.0");
    }
}
