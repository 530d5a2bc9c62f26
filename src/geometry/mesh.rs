//! Small readers for triangle meshes: STL (binary and ASCII) and Wavefront OBJ (`v` and `f`
//! lines; polygons are fanned into triangles, `v/vt/vn` indices and negative indices are
//! understood). Coordinates are returned as read, scaled by `scale` (the file's length unit).
//!
//! Plain data, no geometry library: the robot file (explicit link and tool shapes) and the
//! world layer's scene file both read meshes through here, by [`load_mesh`]: the name is
//! resolved inside the referring file's directory by the rule of [`crate::files`] (regular
//! files only, at most [`crate::files::MAX_MESH_FILE_BYTES`]), and parsing stops at
//! [`super::MAX_MESH_TRIANGLES`] triangles or [`super::MAX_MESH_VERTICES`] vertices. Errors
//! name what is wrong and where in the mesh file, never the file's bytes.

use super::{MAX_MESH_TRIANGLES, MAX_MESH_VERTICES};
use crate::math::{Real, Vec3};
use std::path::Path;

/// A parsed mesh: vertices and triangles (indices into the vertices).
pub type MeshData = (Vec<Vec3>, Vec<[u32; 3]>);

/// Reads mesh `name` (relative to `dir`, the directory of the scene or robot file naming
/// it): OBJ if the name ends in `.obj` (any case), else STL (binary or ASCII); coordinates
/// times `scale`. The error says what is wrong (callers add their file:line:column).
pub fn load_mesh(dir: &Path, name: &str, scale: Real) -> Result<MeshData, String> {
    let path = crate::files::resolve(dir, name, crate::files::Access::Read).map_err(|e| {
        if e.starts_with("no file") {
            format!("cannot read mesh {name:?}: {e}")
        } else {
            format!("mesh {name:?} refused: {e}")
        }
    })?;
    let bytes = crate::files::read_regular(&path, crate::files::MAX_MESH_FILE_BYTES)
        .map_err(|e| format!("cannot read mesh {name:?}: {e}"))?;
    let is_obj = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("obj"));
    let parsed = if is_obj {
        parse_obj(&String::from_utf8_lossy(&bytes), scale)
    } else {
        parse_stl(&bytes, scale)
    };
    let (vertices, triangles) = parsed.map_err(|m| format!("mesh {name:?}: {m}"))?;
    if triangles.is_empty() {
        return Err(format!("mesh {name:?}: no triangles"));
    }
    Ok((vertices, triangles))
}

fn too_many(what: &str) -> String {
    format!(
        "more {what} than the limit ({MAX_MESH_TRIANGLES} triangles, {MAX_MESH_VERTICES} vertices)"
    )
}

/// Reads an STL file's bytes (binary or ASCII, recognised by content).
pub fn parse_stl(bytes: &[u8], scale: Real) -> Result<MeshData, String> {
    let ascii = bytes.starts_with(b"solid")
        && std::str::from_utf8(bytes).is_ok_and(|t| {
            t.contains("facet") || t.trim_end().ends_with("endsolid") || t.lines().count() <= 2
        });
    if ascii {
        parse_stl_ascii(std::str::from_utf8(bytes).unwrap_or(""), scale)
    } else {
        parse_stl_binary(bytes, scale)
    }
}

fn parse_stl_binary(bytes: &[u8], scale: Real) -> Result<MeshData, String> {
    if bytes.len() < 84 {
        return Err(format!(
            "binary STL too short ({} bytes, the header alone is 84)",
            bytes.len()
        ));
    }
    let count = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
    if count > MAX_MESH_TRIANGLES {
        return Err(format!(
            "binary STL says {count} triangles, more than the limit of {MAX_MESH_TRIANGLES}"
        ));
    }
    let need = 84 + count * 50;
    if bytes.len() < need {
        return Err(format!(
            "binary STL says {count} triangles ({need} bytes) but has {} bytes",
            bytes.len()
        ));
    }
    let f =
        |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]) as Real;
    let mut vertices = Vec::with_capacity(count * 3);
    let mut triangles = Vec::with_capacity(count);
    for t in 0..count {
        let base = 84 + t * 50 + 12;
        for v in 0..3 {
            let o = base + v * 12;
            vertices.push(Vec3::new(f(o), f(o + 4), f(o + 8)) * scale);
        }
        let i = (t * 3) as u32;
        triangles.push([i, i + 1, i + 2]);
    }
    Ok((vertices, triangles))
}

fn parse_stl_ascii(text: &str, scale: Real) -> Result<MeshData, String> {
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    let mut pending = 0;
    for (n, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("vertex") => {
                let xyz: Vec<Real> = words
                    .map(|w| w.parse::<Real>())
                    .collect::<Result<_, _>>()
                    .map_err(|e| format!("line {}: bad vertex: {e}", n + 1))?;
                if xyz.len() != 3 {
                    return Err(format!(
                        "line {}: a vertex needs 3 coordinates, got {}",
                        n + 1,
                        xyz.len()
                    ));
                }
                if vertices.len() >= MAX_MESH_VERTICES {
                    return Err(format!("line {}: {}", n + 1, too_many("vertices")));
                }
                vertices.push(Vec3::new(xyz[0], xyz[1], xyz[2]) * scale);
                pending += 1;
            }
            Some("endfacet") => {
                if pending != 3 {
                    return Err(format!(
                        "line {}: a facet needs 3 vertices, got {pending}",
                        n + 1
                    ));
                }
                if triangles.len() >= MAX_MESH_TRIANGLES {
                    return Err(format!("line {}: {}", n + 1, too_many("triangles")));
                }
                let i = vertices.len() as u32 - 3;
                triangles.push([i, i + 1, i + 2]);
                pending = 0;
            }
            _ => {}
        }
    }
    Ok((vertices, triangles))
}

/// Reads an OBJ file's text.
pub fn parse_obj(text: &str, scale: Real) -> Result<MeshData, String> {
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let xyz: Vec<Real> = words
                    .take(3)
                    .map(|w| w.parse::<Real>())
                    .collect::<Result<_, _>>()
                    .map_err(|e| format!("line {}: bad vertex: {e}", n + 1))?;
                if xyz.len() != 3 {
                    return Err(format!("line {}: a vertex needs 3 coordinates", n + 1));
                }
                if vertices.len() >= MAX_MESH_VERTICES {
                    return Err(format!("line {}: {}", n + 1, too_many("vertices")));
                }
                vertices.push(Vec3::new(xyz[0], xyz[1], xyz[2]) * scale);
            }
            Some("f") => {
                let mut idx = Vec::new();
                for w in words {
                    let first = w.split('/').next().unwrap_or("");
                    let i: i64 = first
                        .parse()
                        .map_err(|e| format!("line {}: bad face index {w:?}: {e}", n + 1))?;
                    let k = if i < 0 {
                        vertices.len() as i64 + i
                    } else {
                        i - 1
                    };
                    if k < 0 || k as usize >= vertices.len() {
                        return Err(format!(
                            "line {}: face index {i} out of range ({} vertices so far)",
                            n + 1,
                            vertices.len()
                        ));
                    }
                    idx.push(k as u32);
                }
                if idx.len() < 3 {
                    return Err(format!("line {}: a face needs at least 3 vertices", n + 1));
                }
                if triangles.len() + idx.len() - 2 > MAX_MESH_TRIANGLES {
                    return Err(format!("line {}: {}", n + 1, too_many("triangles")));
                }
                for k in 1..idx.len() - 1 {
                    triangles.push([idx[0], idx[k], idx[k + 1]]);
                }
            }
            _ => {}
        }
    }
    Ok((vertices, triangles))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ascii_and_binary_stl_agree() {
        let ascii = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
        let (va, ta) = parse_stl(ascii.as_bytes(), 0.001).unwrap();
        let mut bin = vec![0u8; 80];
        bin.extend_from_slice(&1u32.to_le_bytes());
        bin.extend_from_slice(&[0u8; 12]);
        for v in [[0f32, 0., 0.], [1., 0., 0.], [0., 1., 0.]] {
            for c in v {
                bin.extend_from_slice(&c.to_le_bytes());
            }
        }
        bin.extend_from_slice(&[0u8; 2]);
        let (vb, tb) = parse_stl(&bin, 0.001).unwrap();
        assert_eq!(ta, tb);
        assert_eq!(va, vb);
        assert_eq!(va[1], Vec3::new(0.001, 0.0, 0.0));
    }

    #[test]
    fn obj_quads_fan_into_triangles() {
        let (v, t) = parse_obj(
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1/1 2/2 3/3 -1\n",
            1.0,
        )
        .unwrap();
        assert_eq!(v.len(), 4);
        assert_eq!(t, vec![[0, 1, 2], [0, 2, 3]]);
        assert!(parse_obj("v 0 0 0\nf 1 2 3\n", 1.0).is_err());
    }
}
