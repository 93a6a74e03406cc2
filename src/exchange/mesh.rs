//! Triangle meshes of as-built links: read from STL (binary and ASCII), Wavefront OBJ and PLY
//! with faces, written as binary STL (`digitus mesh`). Millimetres, in the link's frame (see
//! [`crate::scenario::PhalanxGeometry::mesh`]).
//!
//! Reading checks what a ray caster and a user need: finite coordinates, at least four
//! triangles, indices in range, no degenerate triangle, and a closed surface (every edge shared
//! by exactly two triangles), so that a ray entering the link also leaves it. The plausibility
//! of the mesh's size against the nominal link is the scenario loader's check, which knows the
//! link.

use std::io::Cursor;

use super::error::ExchangeError;
use super::ply::read_ply_faces;

/// An indexed triangle mesh, mm.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleMesh {
    pub vertices: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

impl TriangleMesh {
    /// The axis-aligned bounds, (least, greatest) per coordinate; zeros for an empty mesh.
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        if self.vertices.is_empty() {
            return ([0.0; 3], [0.0; 3]);
        }
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for v in &self.vertices {
            for a in 0..3 {
                lo[a] = lo[a].min(v[a]);
                hi[a] = hi[a].max(v[a]);
            }
        }
        (lo, hi)
    }

    /// The enclosed volume, mm³ (positive when the triangles wind outwards).
    pub fn volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| glam::DVec3::from_array(self.vertices[i as usize]));
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }
}

/// The mesh formats, by file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshFormat {
    Stl,
    Obj,
    Ply,
}

impl MeshFormat {
    /// The format a file name's extension names (case-insensitive), if any.
    pub fn of(file: &str) -> Option<MeshFormat> {
        let ext = std::path::Path::new(file)
            .extension()?
            .to_str()?
            .to_ascii_lowercase();
        Some(match ext.as_str() {
            "stl" => MeshFormat::Stl,
            "obj" => MeshFormat::Obj,
            "ply" => MeshFormat::Ply,
            _ => return None,
        })
    }
}

/// Reads and checks a mesh from the bytes of `file` (its extension names the format).
pub fn read_mesh(bytes: &[u8], file: &str) -> Result<TriangleMesh, ExchangeError> {
    let err = |m: String| ExchangeError::Mesh {
        file: file.to_string(),
        message: m,
    };
    let Some(format) = MeshFormat::of(file) else {
        return Err(err(
            "expected a mesh file ending in .stl, .obj or .ply".into()
        ));
    };
    let mesh = match format {
        MeshFormat::Stl => read_stl(bytes),
        MeshFormat::Obj => read_obj(bytes),
        MeshFormat::Ply => read_ply_faces(bytes).map(|(vertices, triangles)| TriangleMesh {
            vertices,
            triangles,
        }),
    }
    .map_err(&err)?;
    check_mesh(&mesh).map_err(&err)?;
    Ok(mesh)
}

/// The length of a binary STL of `n` triangles.
fn binary_stl_len(n: u64) -> u64 {
    84 + 50 * n
}

fn read_stl(bytes: &[u8]) -> Result<TriangleMesh, String> {
    // A binary file's header may begin with "solid" like an ASCII one; its length decides.
    let binary = bytes.len() >= 84 && {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]);
        binary_stl_len(n as u64) == bytes.len() as u64
    };
    if !binary && !bytes.trim_ascii_start().starts_with(b"solid") {
        return Err(if bytes.len() >= 84 {
            let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]);
            format!(
                "not a readable STL file: a binary STL declaring {n} triangles is {} bytes long, this one {} (truncated?), and it does not begin with `solid` as an ASCII one does",
                binary_stl_len(n as u64),
                bytes.len()
            )
        } else {
            "not a readable STL file: shorter than a binary STL's header and not ASCII (`solid …`)"
                .to_string()
        });
    }
    let mesh = stl_io::read_stl(&mut Cursor::new(bytes)).map_err(|e| {
        format!(
            "not a readable {} STL file: {e}",
            if binary { "binary" } else { "ASCII" }
        )
    })?;
    Ok(TriangleMesh {
        vertices: mesh
            .vertices
            .iter()
            .map(|v| v.0.map(|c| c as f64))
            .collect(),
        triangles: mesh
            .faces
            .iter()
            .map(|f| f.vertices.map(|i| i as u32))
            .collect(),
    })
}

fn read_obj(bytes: &[u8]) -> Result<TriangleMesh, String> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ..Default::default()
    };
    let (models, _) = tobj::load_obj_buf(&mut Cursor::new(bytes), &options, |_| {
        // Materials do not change a shape: none is read.
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| format!("not a readable OBJ file: {e}"))?;
    let mut mesh = TriangleMesh::default();
    for m in &models {
        let base = mesh.vertices.len() as u32;
        let p = &m.mesh.positions;
        mesh.vertices.extend(
            p.chunks_exact(3)
                .map(|c| [c[0] as f64, c[1] as f64, c[2] as f64]),
        );
        mesh.triangles.extend(
            m.mesh
                .indices
                .chunks_exact(3)
                .map(|t| [base + t[0], base + t[1], base + t[2]]),
        );
    }
    Ok(mesh)
}

/// The checks every mesh passes before a ray is cast against it.
pub fn check_mesh(mesh: &TriangleMesh) -> Result<(), String> {
    if mesh.triangles.len() < 4 {
        return Err(format!(
            "expected a closed surface of at least 4 triangles, found {} (empty?)",
            mesh.triangles.len()
        ));
    }
    if let Some((i, v)) = mesh
        .vertices
        .iter()
        .enumerate()
        .find(|(_, v)| v.iter().any(|c| !c.is_finite()))
    {
        return Err(format!(
            "vertex {i}: expected finite coordinates, found {v:?}"
        ));
    }
    let n = mesh.vertices.len();
    let mut edges: Vec<(u32, u32, bool)> = Vec::with_capacity(3 * mesh.triangles.len());
    for (k, t) in mesh.triangles.iter().enumerate() {
        if let Some(&i) = t.iter().find(|&&i| i as usize >= n) {
            return Err(format!(
                "triangle {k}: vertex index {i} is out of range ({n} vertices)"
            ));
        }
        let [a, b, c] = t.map(|i| glam::DVec3::from_array(mesh.vertices[i as usize]));
        if (b - a).cross(c - a).length_squared() == 0.0 {
            return Err(format!(
                "triangle {k}: degenerate (its vertices {t:?} are collinear or repeated)"
            ));
        }
        for (u, v) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            edges.push((u.min(v), u.max(v), u < v));
        }
    }
    edges.sort_unstable();
    let mut i = 0;
    while i < edges.len() {
        let mut j = i;
        while j < edges.len() && edges[j].0 == edges[i].0 && edges[j].1 == edges[i].1 {
            j += 1;
        }
        let (u, v, _) = edges[i];
        if j - i != 2 {
            return Err(format!(
                "not a closed surface: the edge between vertices {u} and {v} belongs to {} triangle{} (expected 2; a hole, a seam of unshared vertices, or a non-manifold edge)",
                j - i,
                if j - i == 1 { "" } else { "s" }
            ));
        }
        if edges[i].2 == edges[i + 1].2 {
            return Err(format!(
                "inconsistent winding: the two triangles on the edge between vertices {u} and {v} face opposite ways"
            ));
        }
        i = j;
    }
    Ok(())
}

/// The mesh as a binary STL (single precision, as the format is), normals from the winding.
pub fn write_stl(mesh: &TriangleMesh) -> Result<Vec<u8>, ExchangeError> {
    let triangles = mesh.triangles.iter().map(|t| {
        let [a, b, c] = t.map(|i| glam::DVec3::from_array(mesh.vertices[i as usize]));
        let n = (b - a).cross(c - a).normalize_or_zero();
        stl_io::Triangle {
            normal: stl_io::Normal::new(n.to_array().map(|x| x as f32)),
            vertices: [a, b, c].map(|p| stl_io::Vertex::new(p.to_array().map(|x| x as f32))),
        }
    });
    let mut out = Vec::with_capacity(84 + 50 * mesh.triangles.len());
    stl_io::write_stl(&mut out, triangles).map_err(|e| ExchangeError::Mesh {
        file: "<stl>".into(),
        message: e.to_string(),
    })?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed, outward-wound tetrahedron.
    pub(crate) fn tetrahedron() -> TriangleMesh {
        TriangleMesh {
            vertices: vec![
                [0.0, 0.0, 0.0],
                [10.0, 0.0, 0.0],
                [0.0, 10.0, 0.0],
                [0.0, 0.0, 10.0],
            ],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        }
    }

    #[test]
    fn a_tetrahedron_is_closed_and_has_its_volume() {
        let t = tetrahedron();
        check_mesh(&t).unwrap();
        assert!((t.volume() - 1000.0 / 6.0).abs() < 1e-9);
    }

    #[test]
    fn binary_stl_round_trips() {
        let t = tetrahedron();
        let bytes = write_stl(&t).unwrap();
        assert_eq!(bytes.len(), 84 + 50 * 4);
        let back = read_mesh(&bytes, "t.stl").unwrap();
        assert_eq!(back.triangles.len(), 4);
        assert!((back.volume() - t.volume()).abs() < 1e-9);
    }
}
