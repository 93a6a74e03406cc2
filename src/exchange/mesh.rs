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
        MeshFormat::Ply => read_ply_faces(bytes),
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

    /// The mesh as ASCII STL, OBJ and PLY text, written here from the formats' specifications.
    fn ascii_stl(m: &TriangleMesh) -> String {
        let mut s = String::from("solid t\n");
        for t in &m.triangles {
            s += "facet normal 0 0 0\n outer loop\n";
            for &i in t {
                let v = m.vertices[i as usize];
                s += &format!("  vertex {} {} {}\n", v[0], v[1], v[2]);
            }
            s += " endloop\nendfacet\n";
        }
        s + "endsolid t\n"
    }

    fn obj(m: &TriangleMesh) -> String {
        let mut s = String::from("# a tetrahedron\n");
        for v in &m.vertices {
            s += &format!("v {} {} {}\n", v[0], v[1], v[2]);
        }
        for t in &m.triangles {
            s += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
        }
        s
    }

    fn ply(m: &TriangleMesh) -> String {
        let mut s = format!(
            "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
            m.vertices.len(),
            m.triangles.len()
        );
        for v in &m.vertices {
            s += &format!("{} {} {}\n", v[0], v[1], v[2]);
        }
        for t in &m.triangles {
            s += &format!("3 {} {} {}\n", t[0], t[1], t[2]);
        }
        s
    }

    #[test]
    fn ascii_stl_obj_and_ply_round_trip() {
        let t = tetrahedron();
        for (text, file) in [
            (ascii_stl(&t), "t.stl"),
            (obj(&t), "t.obj"),
            (ply(&t), "t.ply"),
            (ply(&t), "T.PLY"),
        ] {
            let back = read_mesh(text.as_bytes(), file).unwrap_or_else(|e| panic!("{file}: {e}"));
            assert_eq!(back.triangles.len(), 4, "{file}");
            assert!((back.volume() - t.volume()).abs() < 1e-9, "{file}");
        }
        // A quad face is split into two triangles.
        let cube = "ply\nformat ascii 1.0\nelement vertex 8\nproperty double x\nproperty double y\nproperty double z\nelement face 6\nproperty list uchar uint vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n0 3 2 1\n4 5 6 7\n0 1 5 4\n1 2 6 5\n2 3 7 6\n3 0 4 7\n";
        let c = read_mesh(
            cube.replace("0 3 2 1\n", "4 0 3 2 1\n")
                .replace("\n4 5 6 7", "\n4 4 5 6 7")
                .replace("\n0 1 5 4", "\n4 0 1 5 4")
                .replace("\n1 2 6 5", "\n4 1 2 6 5")
                .replace("\n2 3 7 6", "\n4 2 3 7 6")
                .replace("\n3 0 4 7", "\n4 3 0 4 7")
                .as_bytes(),
            "cube.ply",
        )
        .unwrap();
        assert_eq!(c.triangles.len(), 12);
        assert!((c.volume() - 1.0).abs() < 1e-12);
    }

    /// One broken mesh per class, each refused with its fault.
    #[test]
    fn broken_meshes_are_refused_with_the_fault() {
        let t = tetrahedron();
        let stl = write_stl(&t).unwrap();
        // An octahedron with one face missing.
        let mut open = TriangleMesh {
            vertices: vec![
                [1.0, 0.0, 0.0],
                [-1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, -1.0, 0.0],
                [0.0, 0.0, 1.0],
                [0.0, 0.0, -1.0],
            ],
            triangles: vec![
                [0, 2, 4],
                [2, 1, 4],
                [1, 3, 4],
                [3, 0, 4],
                [2, 0, 5],
                [1, 2, 5],
                [3, 1, 5],
                [0, 3, 5],
            ],
        };
        check_mesh(&open).unwrap();
        open.triangles.pop();
        let mut nan = t.clone();
        nan.vertices[1][2] = f64::NAN;
        let mut flipped = t.clone();
        flipped.triangles[0].swap(1, 2);
        let mut degenerate = t.clone();
        degenerate.vertices.push([5.0, 0.0, 0.0]);
        degenerate.triangles.push([0, 1, 4]);
        let mut far = t.clone();
        far.triangles[3] = [1, 2, 9];
        let cases: Vec<(Vec<u8>, &str, &str)> = vec![
            (Vec::new(), "empty.stl", "not a readable STL file"),
            (b"solid e\nendsolid e\n".to_vec(), "empty.stl", "at least 4 triangles"),
            (stl[..stl.len() - 7].to_vec(), "truncated.stl", "truncated"),
            (ascii_stl(&open).into_bytes(), "open.stl", "not a closed surface"),
            (obj(&open).into_bytes(), "open.obj", "not a closed surface"),
            (ply(&nan).into_bytes(), "nan.ply", "expected finite coordinates"),
            (ply(&flipped).into_bytes(), "flipped.ply", "inconsistent winding"),
            (ply(&degenerate).into_bytes(), "degenerate.ply", "triangle 4: degenerate"),
            (ply(&far).into_bytes(), "index.ply", "out of range"),
            (b"v 0 0 0\nf 1 2 3\n".to_vec(), "bad.obj", "not a readable OBJ file"),
            (ply(&t).replace("element face 4", "element face 9").into_bytes(), "short.ply", "face 4: the file ends inside it (truncated?)"),
            (b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n".to_vec(), "cloud.ply", "no `face` element"),
            (obj(&t).into_bytes(), "t.step", "expected a mesh file ending in .stl, .obj or .ply"),
            (format!("{}3 0 1 2\n", ply(&t)).into_bytes(), "long.ply", "after the declared 4 vertices and 4 `face` elements"),
        ];
        for (bytes, file, fault) in cases {
            let e = read_mesh(&bytes, file).expect_err(file).to_string();
            assert!(e.starts_with(file), "{e}");
            assert!(e.contains(fault), "{file}: expected `{fault}` in `{e}`");
        }
        // A vertex on an edge: the triangles through it are degenerate, however closed.
        let mut squashed = t.clone();
        squashed.vertices[3] = [5.0, 0.0, 0.0];
        let e = check_mesh(&squashed).unwrap_err();
        assert!(e.contains("triangle 1: degenerate"), "{e}");
    }

    proptest::proptest! {
        /// Any bytes, under any of the three names: a mesh or an error, never a panic.
        #[test]
        fn any_bytes_give_a_mesh_or_an_error(
            bytes in proptest::collection::vec(proptest::num::u8::ANY, 0..400),
            kind in 0usize..3,
        ) {
            let file = ["m.stl", "m.obj", "m.ply"][kind];
            let _ = read_mesh(&bytes, file);
        }

        /// A valid file cut or with one byte changed: a mesh or an error, never a panic.
        #[test]
        fn damaged_files_give_a_mesh_or_an_error(
            kind in 0usize..4,
            cut in 0usize..2000,
            at in 0usize..2000,
            byte in proptest::num::u8::ANY,
        ) {
            let t = tetrahedron();
            let (mut bytes, file) = match kind {
                0 => (write_stl(&t).unwrap(), "m.stl"),
                1 => (ascii_stl(&t).into_bytes(), "m.stl"),
                2 => (obj(&t).into_bytes(), "m.obj"),
                _ => (ply(&t).into_bytes(), "m.ply"),
            };
            if !bytes.is_empty() {
                let i = at % bytes.len();
                bytes[i] = byte;
            }
            bytes.truncate(cut.min(bytes.len()));
            let _ = read_mesh(&bytes, file);
        }
    }
}
