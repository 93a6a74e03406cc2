//! Point clouds as PLY (written with the `ply-rs-bw` crate, read by [`read_ply`]): `x y z` as doubles in mm, with an integer
//! `label` (0 proximal, 1 medial, 2 distal) for laser clouds or `red green blue` (uchar) for
//! white-light clouds. Binary little-endian or ASCII. A pose's cloud ([`PoseCloud`]) becomes a
//! PLY cloud and back here, and nowhere else.

use ply_rs_bw::ply::{
    Addable, DefaultElement, ElementDef, Encoding, Ply, Property, PropertyDef, PropertyType,
    ScalarType,
};
use ply_rs_bw::writer::Writer;

use super::error::ExchangeError;
use crate::reconstruct::PoseCloud;

/// A cloud as stored in a file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlyCloud {
    pub points: Vec<[f64; 3]>,
    pub labels: Option<Vec<i32>>,
    pub colours: Option<Vec<[u8; 3]>>,
    pub comments: Vec<String>,
}

/// How a PLY file stores its vertices.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlyEncoding {
    BinaryLittleEndian,
    Ascii,
}

impl PlyCloud {
    /// A pose's cloud as stored: a laser pose's three clouds one after the other, each point
    /// labelled with its phalanx; a white-light cloud with its colours.
    pub fn of_pose(cloud: &PoseCloud, comments: Vec<String>) -> PlyCloud {
        match cloud {
            PoseCloud::Labelled(c) => PlyCloud {
                points: c.iter().flatten().copied().collect(),
                labels: Some(
                    c.iter()
                        .enumerate()
                        .flat_map(|(j, v)| std::iter::repeat_n(j as i32, v.len()))
                        .collect(),
                ),
                colours: None,
                comments,
            },
            PoseCloud::Coloured { points, colours } => PlyCloud {
                points: points.clone(),
                labels: None,
                colours: Some(colours.clone()),
                comments,
            },
        }
    }
}

impl PlyCloud {
    /// A laser pose: the points labelled 0, 1, 2 (proximal, medial, distal) as the three
    /// phalanx clouds; points with other labels are not the finger and are left out. None if
    /// the file has no labels.
    pub fn into_labelled(self) -> Option<PoseCloud> {
        let labels = self.labels?;
        let mut clouds: [Vec<[f64; 3]>; 3] = Default::default();
        for (p, l) in self.points.into_iter().zip(labels) {
            if (0..3).contains(&l) {
                clouds[l as usize].push(p);
            }
        }
        Some(PoseCloud::Labelled(clouds))
    }

    /// A white-light pose: the points with their colours. None if the file has no colours.
    pub fn into_coloured(self) -> Option<PoseCloud> {
        Some(PoseCloud::Coloured {
            colours: self.colours?,
            points: self.points,
        })
    }
}

/// Serialises a cloud.
pub fn write_ply(cloud: &PlyCloud, encoding: PlyEncoding) -> Result<Vec<u8>, ExchangeError> {
    let err = |m: String| ExchangeError::Ply {
        file: "<output>".into(),
        message: m,
    };
    let mut ply = Ply::<DefaultElement>::new();
    ply.header.encoding = match encoding {
        PlyEncoding::Ascii => Encoding::Ascii,
        PlyEncoding::BinaryLittleEndian => Encoding::BinaryLittleEndian,
    };
    ply.header.comments = cloud.comments.clone();
    let mut vertex = ElementDef::new("vertex".to_string());
    for name in ["x", "y", "z"] {
        vertex.properties.add(PropertyDef::new(
            name.to_string(),
            PropertyType::Scalar(ScalarType::Double),
        ));
    }
    if cloud.labels.is_some() {
        vertex.properties.add(PropertyDef::new(
            "label".to_string(),
            PropertyType::Scalar(ScalarType::Int),
        ));
    }
    if cloud.colours.is_some() {
        for name in ["red", "green", "blue"] {
            vertex.properties.add(PropertyDef::new(
                name.to_string(),
                PropertyType::Scalar(ScalarType::UChar),
            ));
        }
    }
    ply.header.elements.add(vertex);
    let mut list = Vec::with_capacity(cloud.points.len());
    for (i, p) in cloud.points.iter().enumerate() {
        let mut v = DefaultElement::new();
        v.insert("x".to_string(), Property::Double(p[0]));
        v.insert("y".to_string(), Property::Double(p[1]));
        v.insert("z".to_string(), Property::Double(p[2]));
        if let Some(l) = &cloud.labels {
            v.insert(
                "label".to_string(),
                Property::Int(
                    *l.get(i)
                        .ok_or_else(|| err("fewer labels than points".into()))?,
                ),
            );
        }
        if let Some(c) = &cloud.colours {
            let c = c
                .get(i)
                .ok_or_else(|| err("fewer colours than points".into()))?;
            v.insert("red".to_string(), Property::UChar(c[0]));
            v.insert("green".to_string(), Property::UChar(c[1]));
            v.insert("blue".to_string(), Property::UChar(c[2]));
        }
        list.push(v);
    }
    ply.payload.insert("vertex".to_string(), list);
    let mut buf = Vec::new();
    Writer::new()
        .write_ply(&mut buf, &mut ply)
        .map_err(|e| err(e.to_string()))?;
    Ok(buf)
}

/// Reads a cloud: `x y z` required, `label` and `red green blue` optional, any scalar types,
/// ASCII or binary of either byte order; other properties and other elements (faces, …) are
/// skipped. A label must be a whole number, a colour a whole number in 0–255; a header that
/// declares more vertices than the file can hold is refused before anything is allocated.
///
/// Its own reader, not `ply-rs-bw`'s: that parser builds a map of property names per vertex,
/// about 800 bytes a point (4 GB for a 5-million-point cloud); this one keeps the cloud and
/// nothing per point beyond it.
pub fn read_ply(bytes: &[u8], file: &str) -> Result<PlyCloud, ExchangeError> {
    let err = |m: String| ExchangeError::Ply {
        file: file.to_string(),
        message: m,
    };
    let (header, body) = parse_header(bytes).map_err(&err)?;
    let mut body = Body {
        bytes: &bytes[body..],
        at: 0,
        format: header.format,
    };
    let mut cloud = PlyCloud {
        comments: header.comments.clone(),
        ..Default::default()
    };
    let mut seen_vertices = false;
    for element in &header.elements {
        let most = most_elements(element, body.format, body.left());
        if element.count > most {
            return Err(err(format!(
                "the header declares {} `{}` elements, but the {} bytes after it hold at most {most}",
                element.count,
                element.name,
                body.left(),
            )));
        }
        if element.name != "vertex" {
            if element.properties.is_empty() {
                continue;
            }
            let mut values = vec![0.0; element.properties.len()];
            for i in 0..element.count {
                read_record(element, i, &mut body, &mut values).map_err(&err)?;
            }
            continue;
        }
        if seen_vertices {
            return Err(err("two `vertex` elements: expected one".into()));
        }
        seen_vertices = true;
        read_vertices(element, &mut body, &mut cloud).map_err(&err)?;
    }
    if !seen_vertices {
        return Err(err("no `vertex` element".into()));
    }
    body.end(&header.elements).map_err(&err)?;
    Ok(cloud)
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Ascii,
    Little,
    Big,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
enum PropKind {
    Scalar(Scalar),
    /// A list: the count's type, then the items'.
    List(Scalar, Scalar),
}

#[derive(Clone, Debug, PartialEq)]
struct Prop {
    name: String,
    kind: PropKind,
}

#[derive(Clone, Debug, PartialEq)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Prop>,
}

#[derive(Clone, Debug, PartialEq)]
struct Header {
    format: Format,
    elements: Vec<Element>,
    comments: Vec<String>,
}

/// The longest header read, bytes: a header is a few hundred.
const MAX_HEADER: usize = 64 * 1024;

/// The header and the offset of the body.
fn parse_header(bytes: &[u8]) -> Result<(Header, usize), String> {
    let not_ply = || "not a readable PLY file: expected `ply` on the first line".to_string();
    let window = &bytes[..bytes.len().min(MAX_HEADER)];
    let mut at = 0;
    let mut lines = Vec::new();
    loop {
        let rest = &window[at..];
        let Some(n) = rest.iter().position(|&b| b == b'\n') else {
            return Err(if lines.is_empty() {
                not_ply()
            } else {
                format!("not a readable PLY file: no `end_header` in the first {MAX_HEADER} bytes")
            });
        };
        let line = std::str::from_utf8(&rest[..n])
            .map_err(|_| format!("header line {}: expected ASCII text", lines.len() + 1))?
            .trim_end_matches('\r')
            .to_string();
        at += n + 1;
        if lines.is_empty() && line.trim() != "ply" {
            return Err(not_ply());
        }
        let end = line.trim() == "end_header";
        lines.push(line);
        if end {
            break;
        }
    }
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut comments = Vec::new();
    for (i, line) in lines.iter().enumerate().skip(1) {
        let no = i + 1;
        let bad = |what: &str| format!("header line {no}: expected {what}, found `{line}`");
        let mut words = line.split_whitespace();
        match words.next() {
            Some("format") => {
                format = Some(match (words.next(), words.next()) {
                    (Some("ascii"), Some("1.0")) => Format::Ascii,
                    (Some("binary_little_endian"), Some("1.0")) => Format::Little,
                    (Some("binary_big_endian"), Some("1.0")) => Format::Big,
                    _ => {
                        return Err(bad(
                            "`format ascii|binary_little_endian|binary_big_endian 1.0`",
                        ));
                    }
                })
            }
            Some("comment") => comments.push(
                line.trim_start()
                    .strip_prefix("comment")
                    .unwrap_or("")
                    .trim_start()
                    .to_string(),
            ),
            Some("obj_info") | Some("end_header") => {}
            Some("element") => {
                let (Some(name), Some(count), None) = (words.next(), words.next(), words.next())
                else {
                    return Err(bad("`element NAME COUNT`"));
                };
                let count = count.parse().map_err(|_| bad("a whole element count"))?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                });
            }
            Some("property") => {
                let element = elements
                    .last_mut()
                    .ok_or_else(|| bad("an `element` line before its properties"))?;
                let kind = match words.next() {
                    Some("list") => {
                        let count = words.next().and_then(Scalar::parse);
                        let item = words.next().and_then(Scalar::parse);
                        match (count, item) {
                            (Some(c), Some(t)) if !matches!(c, Scalar::F32 | Scalar::F64) => {
                                PropKind::List(c, t)
                            }
                            _ => return Err(bad("`property list COUNT_TYPE ITEM_TYPE NAME`")),
                        }
                    }
                    Some(t) => {
                        PropKind::Scalar(Scalar::parse(t).ok_or_else(|| bad("a scalar type"))?)
                    }
                    None => return Err(bad("`property TYPE NAME`")),
                };
                let (Some(name), None) = (words.next(), words.next()) else {
                    return Err(bad("`property TYPE NAME`"));
                };
                if element.properties.iter().any(|p| p.name == name) {
                    return Err(bad("each property once"));
                }
                element.properties.push(Prop {
                    name: name.to_string(),
                    kind,
                });
            }
            _ => {
                return Err(bad(
                    "`format`, `comment`, `obj_info`, `element`, `property` or `end_header`",
                ));
            }
        }
    }
    let format = format.ok_or("not a readable PLY file: no `format` line")?;
    Ok((
        Header {
            format,
            elements,
            comments,
        },
        at,
    ))
}

/// The body, read value by value.
struct Body<'a> {
    bytes: &'a [u8],
    at: usize,
    format: Format,
}

/// What a value read past the end of the body (or of an ASCII row) fails with.
const ENDS_INSIDE: &str = "the file ends inside it (truncated?)";

impl<'a> Body<'a> {
    fn left(&self) -> usize {
        self.bytes.len() - self.at
    }

    /// The next value as a double (integers exactly).
    fn value(&mut self, t: Scalar) -> Result<f64, String> {
        if self.format == Format::Ascii {
            return self.word().and_then(|w| {
                w.parse::<f64>()
                    .map_err(|_| format!("expected a number, found `{w}`"))
            });
        }
        let n = t.size();
        if self.left() < n {
            return Err(ENDS_INSIDE.into());
        }
        let b = &self.bytes[self.at..self.at + n];
        self.at += n;
        let mut a = [0u8; 8];
        a[..n].copy_from_slice(b);
        if self.format == Format::Big {
            a[..n].reverse();
        }
        Ok(match t {
            Scalar::I8 => a[0] as i8 as f64,
            Scalar::U8 => a[0] as f64,
            Scalar::I16 => i16::from_le_bytes([a[0], a[1]]) as f64,
            Scalar::U16 => u16::from_le_bytes([a[0], a[1]]) as f64,
            Scalar::I32 => i32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::U32 => u32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::F32 => f32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::F64 => f64::from_le_bytes(a),
        })
    }

    /// The next whitespace-separated word of an ASCII body.
    fn word(&mut self) -> Result<&str, String> {
        let b = self.bytes;
        while self.at < b.len() && b[self.at].is_ascii_whitespace() {
            self.at += 1;
        }
        let start = self.at;
        while self.at < b.len() && !b[self.at].is_ascii_whitespace() {
            self.at += 1;
        }
        if start == self.at {
            return Err(ENDS_INSIDE.into());
        }
        std::str::from_utf8(&b[start..self.at]).map_err(|_| "expected ASCII text".to_string())
    }

    /// After the last element: nothing but whitespace in ASCII, nothing at all in binary.
    fn end(&self, elements: &[Element]) -> Result<(), String> {
        let rest = &self.bytes[self.at..];
        let rest = match self.format {
            Format::Ascii => rest.trim_ascii(),
            _ => rest,
        };
        if rest.is_empty() {
            return Ok(());
        }
        let declared = elements
            .iter()
            .map(|e| match (e.name.as_str(), e.count) {
                ("vertex", 1) => "1 vertex".to_string(),
                ("vertex", n) => format!("{n} vertices"),
                (name, 1) => format!("1 `{name}` element"),
                (name, n) => format!("{n} `{name}` elements"),
            })
            .collect::<Vec<_>>()
            .join(" and ");
        let lines = match self.format {
            Format::Ascii => {
                let n = rest.split(|&b| b == b'\n').count();
                format!(" ({n} more line{})", if n == 1 { "" } else { "s" })
            }
            _ => String::new(),
        };
        let bytes = match rest.len() {
            1 => "1 byte".to_string(),
            n => format!("{n} bytes"),
        };
        Err(format!(
            "{bytes}{lines} after the declared {declared}: expected the file to end there"
        ))
    }

    /// An ASCII body's next record: up to the end of the next line that is not blank (PLY
    /// gives each element its own line), and the number of values on it; None at the end.
    fn ascii_row(&mut self) -> Option<(Body<'a>, usize, bool)> {
        let b = self.bytes;
        while self.at < b.len() && b[self.at].is_ascii_whitespace() {
            self.at += 1;
        }
        if self.at == b.len() {
            return None;
        }
        let end = b[self.at..]
            .iter()
            .position(|&c| c == b'\n')
            .map_or(b.len(), |n| self.at + n);
        let words = b[self.at..end]
            .split(|c| c.is_ascii_whitespace())
            .filter(|w| !w.is_empty())
            .count();
        let last = b[end..].trim_ascii().is_empty();
        let row = Body {
            bytes: &b[..end],
            at: self.at,
            format: self.format,
        };
        self.at = end;
        Some((row, words, last))
    }

    fn skip(&mut self, p: &Prop) -> Result<(), String> {
        match p.kind {
            PropKind::Scalar(t) => self.value(t).map(|_| ()),
            PropKind::List(c, t) => {
                let n = self.value(c)?;
                if !(n >= 0.0 && n.fract() == 0.0 && n <= self.left() as f64) {
                    return Err(format!("`{}`: a list of {n} items", p.name));
                }
                for _ in 0..n as usize {
                    self.value(t)?;
                }
                Ok(())
            }
        }
    }
}

/// How many elements like `element` `left` bytes can hold at most: each takes at least its
/// binary record, or in ASCII one digit and one separator per value (none after the last).
fn most_elements(element: &Element, format: Format, left: usize) -> usize {
    let least = least_element_bytes(element, format);
    match format {
        Format::Ascii => left.saturating_add(1) / least,
        _ => left / least,
    }
}

fn least_element_bytes(element: &Element, format: Format) -> usize {
    element
        .properties
        .iter()
        .map(|p| match (format, &p.kind) {
            (Format::Ascii, _) => 2,
            (_, PropKind::Scalar(t)) => t.size(),
            (_, PropKind::List(c, _)) => c.size(),
        })
        .sum::<usize>()
        .max(1)
}

/// Reads record `i` of `element` into `values` (one per property; a list is skipped and
/// reads 0). In ASCII the record is one line, with exactly its values.
fn read_record(
    element: &Element,
    i: usize,
    body: &mut Body,
    values: &mut [f64],
) -> Result<(), String> {
    let name = &element.name;
    // Err: the property, whether the values ran out, and the message.
    let read = |body: &mut Body, values: &mut [f64]| -> Result<(), (usize, bool, String)> {
        for (k, p) in element.properties.iter().enumerate() {
            values[k] = match p.kind {
                PropKind::Scalar(t) => body.value(t).map_err(|m| {
                    let out = m == ENDS_INSIDE;
                    (k, out, format!("{name} {i}, `{}`: {m}", p.name))
                })?,
                PropKind::List(..) => {
                    body.skip(p)
                        .map_err(|m| (k, m == ENDS_INSIDE, format!("{name} {i}: {m}")))?;
                    0.0
                }
            };
        }
        Ok(())
    };
    if body.format != Format::Ascii {
        return read(body, values).map_err(|(_, _, m)| m);
    }
    let Some((mut row, words, last)) = body.ascii_row() else {
        return Err(format!(
            "{name} {i}: the file ends before it (truncated?): expected {} `{name}` rows",
            element.count
        ));
    };
    let scalars = element
        .properties
        .iter()
        .all(|p| matches!(p.kind, PropKind::Scalar(_)));
    let n = element.properties.len();
    match read(&mut row, values) {
        Err((_, false, m)) => Err(m),
        Err((k, true, _)) => {
            let ends = if last {
                " (the file ends there: truncated?)"
            } else {
                ""
            };
            let expected = match scalars {
                true => format!("expected {n}"),
                false => "too few for its properties and list lengths".to_string(),
            };
            Err(format!(
                "{name} {i}, `{}`: the row has {words} values, {expected}{ends}",
                element.properties[k].name
            ))
        }
        Ok(()) => {
            let left = row.bytes[row.at..]
                .split(|c| c.is_ascii_whitespace())
                .filter(|w| !w.is_empty())
                .count();
            if left == 0 {
                return Ok(());
            }
            let expected = match scalars {
                true => format!("expected {n}"),
                false => format!("expected {} for its list lengths", words - left),
            };
            Err(format!(
                "{name} {i}: the row has {words} values, {expected} (one `{name}` per line)"
            ))
        }
    }
}

fn read_vertices(element: &Element, body: &mut Body, cloud: &mut PlyCloud) -> Result<(), String> {
    let index = |n: &str| element.properties.iter().position(|p| p.name == n);
    let (Some(x), Some(y), Some(z)) = (index("x"), index("y"), index("z")) else {
        let missing = ["x", "y", "z"].into_iter().find(|n| index(n).is_none());
        return Err(format!(
            "the vertex element has no `{}` property",
            missing.unwrap_or("x")
        ));
    };
    let label = index("label");
    let colour = match (index("red"), index("green"), index("blue")) {
        (Some(r), Some(g), Some(b)) => Some([r, g, b]),
        _ => None,
    };
    for (i, p) in element.properties.iter().enumerate() {
        let used = [Some(x), Some(y), Some(z), label].contains(&Some(i))
            || colour.is_some_and(|c| c.contains(&i));
        if used && !matches!(p.kind, PropKind::Scalar(_)) {
            return Err(format!(
                "vertex property `{}`: expected a scalar, found a list",
                p.name
            ));
        }
    }
    cloud.points.reserve_exact(element.count);
    let mut labels = label.map(|_| Vec::with_capacity(element.count));
    let mut colours = colour.map(|_| Vec::with_capacity(element.count));
    let mut values = vec![0.0; element.properties.len()];
    for v in 0..element.count {
        read_record(element, v, body, &mut values)?;
        cloud.points.push([values[x], values[y], values[z]]);
        if let (Some(l), Some(labels)) = (label, labels.as_mut()) {
            let value = values[l];
            if !(value.fract() == 0.0 && value.abs() <= i32::MAX as f64) {
                return Err(format!(
                    "vertex {v}: expected a whole-number `label`, found {value}"
                ));
            }
            labels.push(value as i32);
        }
        if let (Some(c), Some(colours)) = (colour, colours.as_mut()) {
            let mut rgb = [0u8; 3];
            for (j, &k) in c.iter().enumerate() {
                let value = values[k];
                if !(value.fract() == 0.0 && (0.0..=255.0).contains(&value)) {
                    return Err(format!(
                        "vertex {v}: expected `{}` a whole number in 0–255, found {value}",
                        element.properties[k].name
                    ));
                }
                rgb[j] = value as u8;
            }
            colours.push(rgb);
        }
    }
    cloud.labels = labels;
    cloud.colours = colours;
    Ok(())
}

/// A PLY mesh's vertices (`x y z`, mm) and triangles: the `vertex` element and a `face`
/// element with a `vertex_indices` (or `vertex_index`) list; polygons of more than three
/// corners are split into a fan. Other elements and properties are skipped. Errors are the
/// message alone; [`super::read_mesh`] adds the file.
pub(super) fn read_ply_faces(bytes: &[u8]) -> Result<super::TriangleMesh, String> {
    let (header, body) = parse_header(bytes)?;
    let mut body = Body {
        bytes: &bytes[body..],
        at: 0,
        format: header.format,
    };
    let mut cloud = None;
    let mut triangles = None;
    for element in &header.elements {
        let most = most_elements(element, body.format, body.left());
        if element.count > most {
            return Err(format!(
                "the header declares {} `{}` elements, but the {} bytes after it hold at most {most}",
                element.count,
                element.name,
                body.left(),
            ));
        }
        match element.name.as_str() {
            "vertex" => {
                let mut c = PlyCloud::default();
                read_vertices(element, &mut body, &mut c)?;
                cloud = Some(c);
            }
            "face" => triangles = Some(read_faces(element, &mut body)?),
            _ => {
                for i in 0..element.count {
                    for prop in &element.properties {
                        body.skip(prop)
                            .map_err(|m| format!("{} {i}: {m}", element.name))?;
                    }
                }
            }
        }
    }
    let Some(cloud) = cloud else {
        return Err("no `vertex` element".into());
    };
    let Some(triangles) = triangles else {
        return Err("no `face` element: a point cloud, not a mesh".into());
    };
    body.end(&header.elements)?;
    Ok(super::TriangleMesh {
        vertices: cloud.points,
        triangles,
    })
}

fn read_faces(element: &Element, body: &mut Body) -> Result<Vec<[u32; 3]>, String> {
    let Some(list) = element
        .properties
        .iter()
        .position(|p| p.name == "vertex_indices" || p.name == "vertex_index")
    else {
        return Err("the face element has no `vertex_indices` list".into());
    };
    let PropKind::List(count_type, item_type) = element.properties[list].kind else {
        return Err("face property `vertex_indices`: expected a list, found a scalar".into());
    };
    let mut triangles = Vec::with_capacity(element.count);
    let mut corners = Vec::new();
    for f in 0..element.count {
        for (k, p) in element.properties.iter().enumerate() {
            if k != list {
                body.skip(p).map_err(|m| format!("face {f}: {m}"))?;
                continue;
            }
            let n = body
                .value(count_type)
                .map_err(|m| format!("face {f}: {m}"))?;
            if !(n >= 3.0 && n.fract() == 0.0 && n <= body.left() as f64 + 1.0) {
                return Err(format!(
                    "face {f}: expected a polygon of at least 3 corners, found {n}"
                ));
            }
            corners.clear();
            for _ in 0..n as usize {
                let i = body
                    .value(item_type)
                    .map_err(|m| format!("face {f}: {m}"))?;
                if !(i >= 0.0 && i.fract() == 0.0 && i <= u32::MAX as f64) {
                    return Err(format!(
                        "face {f}: expected a vertex index (a whole number ≥ 0), found {i}"
                    ));
                }
                corners.push(i as u32);
            }
            for k in 1..corners.len() - 1 {
                triangles.push([corners[0], corners[k], corners[k + 1]]);
            }
        }
    }
    Ok(triangles)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> PlyCloud {
        PlyCloud {
            points: vec![[1.0, -2.5, 300.125], [0.001, 1e-3, -7.0]],
            labels: Some(vec![0, 2]),
            colours: None,
            comments: vec!["units mm".into()],
        }
    }

    #[test]
    fn round_trips_binary_and_ascii() {
        for encoding in [PlyEncoding::BinaryLittleEndian, PlyEncoding::Ascii] {
            let mut c = sample();
            let bytes = write_ply(&c, encoding).unwrap();
            assert_eq!(read_ply(&bytes, "t.ply").unwrap(), c);
            c.labels = None;
            c.colours = Some(vec![[255, 0, 3], [9, 128, 77]]);
            let bytes = write_ply(&c, encoding).unwrap();
            assert_eq!(read_ply(&bytes, "t.ply").unwrap(), c);
        }
    }

    fn header(format: &str, vertex: &str, count: usize) -> Vec<u8> {
        format!("ply\nformat {format} 1.0\nelement vertex {count}\n{vertex}end_header\n")
            .into_bytes()
    }

    #[test]
    fn other_types_byte_orders_and_elements_are_read() {
        // Big-endian floats, a uchar label and a face element before the vertices.
        let mut b = b"ply\nformat binary_big_endian 1.0\nelement face 1\nproperty list uchar int vertex_indices\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nproperty uchar label\nend_header\n".to_vec();
        b.extend([3u8]);
        for i in [0i32, 1, 2] {
            b.extend(i.to_be_bytes());
        }
        for (p, l) in [([1.5f32, -2.0, 3.25], 1u8), ([0.0, 0.5, -0.25], 7)] {
            for x in p {
                b.extend(x.to_be_bytes());
            }
            b.push(l);
        }
        let c = read_ply(&b, "t.ply").unwrap();
        assert_eq!(c.points, vec![[1.5, -2.0, 3.25], [0.0, 0.5, -0.25]]);
        assert_eq!(c.labels, Some(vec![1, 7]));
    }

    #[test]
    fn labels_and_colours_must_be_whole_numbers_in_range() {
        for (label, ok) in [("1", true), ("1.9", false), ("nan", false), ("-3", true)] {
            let mut b = header(
                "ascii",
                "property double x\nproperty double y\nproperty double z\nproperty float label\n",
                1,
            );
            b.extend(format!("0 0 0 {label}\n").bytes());
            assert_eq!(read_ply(&b, "t.ply").is_ok(), ok, "label {label}");
        }
        let mut b = header(
            "ascii",
            "property double x\nproperty double y\nproperty double z\nproperty int red\nproperty int green\nproperty int blue\n",
            1,
        );
        b.extend(b"0 0 0 255 256 0\n");
        let e = read_ply(&b, "t.ply").unwrap_err().to_string();
        assert!(e.contains("`green`") && e.contains("0–255"), "{e}");
    }

    #[test]
    fn a_header_promising_more_than_the_file_holds_is_refused_before_allocating() {
        // 10^15 vertices would be 24 PB of points: refused from the file's length alone.
        let mut b = header(
            "binary_little_endian",
            "property double x\nproperty double y\nproperty double z\n",
            1_000_000_000_000_000,
        );
        b.extend([0u8; 48]);
        let e = read_ply(&b, "big.ply").unwrap_err().to_string();
        assert!(
            e.starts_with("big.ply:") && e.contains("hold at most 2"),
            "{e}"
        );
        // A truncated body names the vertex.
        let mut b = header(
            "binary_little_endian",
            "property double x\nproperty double y\nproperty double z\n",
            2,
        );
        b.extend([0u8; 30]);
        let e = read_ply(&b, "cut.ply").unwrap_err().to_string();
        assert!(e.contains("hold at most 1"), "{e}");
        let mut b = header(
            "ascii",
            "property double x\nproperty double y\nproperty double z\n",
            2,
        );
        b.extend(b"10.5 20.5 30.5\n40.5 50.5");
        let e = read_ply(&b, "cut.ply").unwrap_err().to_string();
        assert!(
            e.contains("vertex 1, `z`") && e.contains("truncated"),
            "{e}"
        );
    }

    proptest::proptest! {
        /// The reader gives what ply-rs-bw's own parser reads from the writer's bytes (an
        /// independent implementation of the format), for any cloud and both encodings.
        #[test]
        fn reads_what_ply_rs_reads(
            points in proptest::collection::vec(proptest::array::uniform3(-1e6f64..1e6), 0..40),
            kind in 0u8..3,
            ascii in proptest::bool::ANY,
            seed in 0u64..1000,
        ) {
            let n = points.len();
            let cloud = PlyCloud {
                labels: (kind == 1).then(|| (0..n).map(|i| ((i as u64 * 7 + seed) % 5) as i32 - 1).collect()),
                colours: (kind == 2).then(|| (0..n).map(|i| [(i as u64 + seed) as u8, 3, 255]).collect()),
                points,
                comments: vec!["units mm".into()],
            };
            let encoding = if ascii { PlyEncoding::Ascii } else { PlyEncoding::BinaryLittleEndian };
            let bytes = write_ply(&cloud, encoding).unwrap();
            let theirs = ply_rs_bw::parser::Parser::<DefaultElement>::new()
                .read_ply(&mut std::io::Cursor::new(&bytes))
                .unwrap();
            let mine = read_ply(&bytes, "t.ply").unwrap();
            let vertices = theirs.payload.get("vertex").map(Vec::as_slice).unwrap_or(&[]);
            proptest::prop_assert_eq!(vertices.len(), mine.points.len());
            for (v, p) in vertices.iter().zip(&mine.points) {
                for (k, name) in ["x", "y", "z"].iter().enumerate() {
                    proptest::prop_assert_eq!(v.get(*name), Some(&Property::Double(p[k])));
                }
            }
            proptest::prop_assert_eq!(&mine, &cloud);
            // Trailing whitespace is no data; anything else after the declared vertices is.
            let mut padded = bytes.clone();
            padded.extend(if ascii { &b"\n \r\n\t\n"[..] } else { &b""[..] });
            proptest::prop_assert_eq!(read_ply(&padded, "t.ply").unwrap(), cloud);
            let mut longer = bytes.clone();
            longer.extend(if ascii { &b"1 2 3 0\n"[..] } else { &[0u8][..] });
            let e = read_ply(&longer, "t.ply").unwrap_err().to_string();
            proptest::prop_assert!(
                e.starts_with("t.ply:") && e.contains(&format!(
                    "after the declared {}",
                    if n == 1 { "1 vertex".to_string() } else { format!("{n} vertices") }
                )),
                "{}", e
            );
        }

        /// Any bytes, and any cut of a valid file: a typed error or a cloud, never a panic.
        #[test]
        fn never_panics_on_bytes_or_cuts(
            junk in proptest::collection::vec(proptest::num::u8::ANY, 0..300),
            cut in 0usize..400,
            ascii in proptest::bool::ANY,
        ) {
            let _ = read_ply(&junk, "junk.ply");
            let mut with_header = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\nproperty int label\nend_header\n".to_vec();
            with_header.extend(&junk);
            let _ = read_ply(&with_header, "junk.ply");
            let encoding = if ascii { PlyEncoding::Ascii } else { PlyEncoding::BinaryLittleEndian };
            let good = write_ply(&sample(), encoding).unwrap();
            let cut = cut.min(good.len());
            if let Err(e) = read_ply(&good[..cut], "cut.ply") {
                proptest::prop_assert!(e.to_string().starts_with("cut.ply:"));
            }
        }
    }

    #[test]
    fn data_after_the_declared_elements_is_refused() {
        let xyz = "property double x\nproperty double y\nproperty double z\n";
        let ascii = |body: &str| {
            let mut b = header("ascii", xyz, 2);
            b.extend(body.bytes());
            read_ply(&b, "a.ply").map_err(|e| e.to_string())
        };
        assert_eq!(ascii("1 2 3\n4 5 6\n\n  \n").unwrap().points.len(), 2);
        assert_eq!(ascii("1 2 3\r\n4 5 6").unwrap().points.len(), 2);
        let e = ascii("1 2 3\n4 5 6\n7 8 9\n10 11 12\n").unwrap_err();
        assert!(
            e.starts_with("a.ply:")
                && e.contains("14 bytes (2 more lines) after the declared 2 vertices"),
            "{e}"
        );
        // An element after the vertices is read too, and the file must end after it.
        let mut b = header("ascii", xyz, 1);
        b.splice(
            b.len() - "end_header\n".len()..b.len() - "end_header\n".len(),
            b"element face 1\nproperty list uchar int vertex_indices\n"
                .iter()
                .copied(),
        );
        b.extend(b"1 2 3\n3 0 0 0\n");
        assert_eq!(read_ply(&b, "f.ply").unwrap().points, vec![[1.0, 2.0, 3.0]]);
        b.extend(b"3 0 0 0\n");
        let e = read_ply(&b, "f.ply").unwrap_err().to_string();
        assert!(
            e.contains("7 bytes (1 more line) after the declared 1 vertex and 1 `face` element"),
            "{e}"
        );
        let mut b = header("binary_little_endian", xyz, 1);
        b.extend([0u8; 24]);
        assert!(read_ply(&b, "b.ply").is_ok());
        b.extend([7u8; 5]);
        let e = read_ply(&b, "b.ply").unwrap_err().to_string();
        assert!(
            e.starts_with("b.ply:") && e.contains("5 bytes after the declared 1 vertex"),
            "{e}"
        );
    }

    #[test]
    fn ascii_rows_are_one_element_per_line() {
        let ascii = |body: &str| {
            let mut b = header(
                "ascii",
                "property double x\nproperty double y\nproperty double z\nproperty int label\n",
                2,
            );
            b.extend(body.bytes());
            read_ply(&b, "a.ply").unwrap_err().to_string()
        };
        let e = ascii("1 2 3 0 7\n4 5 6 1\n");
        assert!(
            e.starts_with("a.ply:") && e.contains("vertex 0: the row has 5 values, expected 4"),
            "{e}"
        );
        let e = ascii("1 2 3 0\n4 5 6 1 7\n");
        assert!(
            e.contains("vertex 1: the row has 5 values, expected 4"),
            "{e}"
        );
        let e = ascii("1 2\n3 0\n4 5 6 1\n");
        assert!(
            e.contains("vertex 0, `z`: the row has 2 values, expected 4"),
            "{e}"
        );
        let e = ascii("1 2 3 0 4 5 6 1\n");
        assert!(
            e.contains("vertex 0: the row has 8 values, expected 4"),
            "{e}"
        );
        let e = ascii("1 2 3 0\n4 5 x 1\n");
        assert!(
            e.contains("vertex 1, `z`: expected a number, found `x`"),
            "{e}"
        );
    }

    #[test]
    fn rejects_garbage_with_the_file_name() {
        let e = read_ply(b"not a ply", "bad.ply").unwrap_err().to_string();
        assert!(e.starts_with("bad.ply:"), "{e}");
    }
}
