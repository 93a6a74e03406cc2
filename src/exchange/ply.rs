//! Point clouds as PLY (the `ply-rs-bw` crate): `x y z` as doubles in mm, with an integer
//! `label` (0 proximal, 1 medial, 2 distal) for laser clouds or `red green blue` (uchar) for
//! white-light clouds. Binary little-endian or ASCII. A pose's cloud ([`PoseCloud`]) becomes a
//! PLY cloud and back here, and nowhere else.

use ply_rs_bw::parser::Parser;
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

fn number(p: &Property) -> Option<f64> {
    Some(match p {
        Property::Char(v) => *v as f64,
        Property::UChar(v) => *v as f64,
        Property::Short(v) => *v as f64,
        Property::UShort(v) => *v as f64,
        Property::Int(v) => *v as f64,
        Property::UInt(v) => *v as f64,
        Property::Float(v) => *v as f64,
        Property::Double(v) => *v,
        _ => return None,
    })
}

/// Reads a cloud: any scalar types, `x y z` required, `label` and `red green blue` optional.
pub fn read_ply(bytes: &[u8], file: &str) -> Result<PlyCloud, ExchangeError> {
    let err = |m: String| ExchangeError::Ply {
        file: file.to_string(),
        message: m,
    };
    let mut reader = std::io::Cursor::new(bytes);
    let ply = Parser::<DefaultElement>::new()
        .read_ply(&mut reader)
        .map_err(|e| err(format!("not a readable PLY file: {e}")))?;
    let vertices = ply
        .payload
        .get("vertex")
        .ok_or_else(|| err("no `vertex` element".into()))?;
    let def = ply
        .header
        .elements
        .get("vertex")
        .ok_or_else(|| err("no `vertex` element".into()))?;
    let has = |n: &str| def.properties.contains_key(n);
    for n in ["x", "y", "z"] {
        if !has(n) {
            return Err(err(format!("the vertex element has no `{n}` property")));
        }
    }
    let labelled = has("label");
    let coloured = has("red") && has("green") && has("blue");
    let mut cloud = PlyCloud {
        comments: ply.header.comments.clone(),
        ..Default::default()
    };
    let mut labels = Vec::new();
    let mut colours = Vec::new();
    for (i, v) in vertices.iter().enumerate() {
        let get = |n: &str| {
            v.get(n)
                .and_then(number)
                .ok_or_else(|| err(format!("vertex {i}: `{n}` is not a number")))
        };
        let p = [get("x")?, get("y")?, get("z")?];
        cloud.points.push(p);
        if labelled {
            labels.push(get("label")? as i32);
        }
        if coloured {
            colours.push([get("red")? as u8, get("green")? as u8, get("blue")? as u8]);
        }
    }
    if labelled {
        cloud.labels = Some(labels);
    }
    if coloured {
        cloud.colours = Some(colours);
    }
    Ok(cloud)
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

    #[test]
    fn rejects_garbage_with_the_file_name() {
        let e = read_ply(b"not a ply", "bad.ply").unwrap_err().to_string();
        assert!(e.starts_with("bad.ply:"), "{e}");
    }
}
