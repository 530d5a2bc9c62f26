//! Readers for triangle meshes: STL (binary and ASCII) and Wavefront OBJ (`v` and `f` lines;
//! polygons are fanned into triangles, `v/vt/vn` indices and negative indices are
//! understood) by hand, COLLADA (`.dae`, what most ROS-Industrial robot packages ship)
//! through the `mesh-loader` crate, the only module that names it. Coordinates are returned
//! scaled by `scale` (the file's length unit, or a URDF `<mesh scale="x y z">`).
//!
//! COLLADA: the file's `<unit meter="...">` and its node transforms are applied;
//! `<up_axis>` is not (ROS tools differ on it; robot packages export Z_UP). Every mesh of
//! the file is merged into one; the first material with a diffuse colour is the colour a
//! drawing may use when the robot file gives none.
//!
//! Plain data, no geometry library: the robot files (explicit link and tool shapes, URDF
//! collision and visual meshes) and the world layer's scene file read meshes through here,
//! by [`load_mesh`] / [`load_mesh_file`]: the name is resolved inside the referring file's
//! directory (for a URDF's `package://` names: inside the package's directory) by the rule
//! of [`crate::files`] (regular files only, at most [`crate::files::MAX_MESH_FILE_BYTES`]),
//! and parsing stops at [`super::MAX_MESH_TRIANGLES`] triangles or
//! [`super::MAX_MESH_VERTICES`] vertices. Errors name what is wrong and where in the mesh
//! file, never the file's bytes.

use super::{MAX_MESH_TRIANGLES, MAX_MESH_VERTICES};
use crate::math::{Real, Vec3};
use std::path::Path;

/// A parsed mesh: vertices and triangles (indices into the vertices).
pub type MeshData = (Vec<Vec3>, Vec<[u32; 3]>);

/// A mesh file as read for drawing and collision: triangles, and the colour the file gives
/// its surface if it gives one (COLLADA materials; STL and OBJ give none here).
#[derive(Debug, Clone, PartialEq)]
pub struct MeshFile {
    pub vertices: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
    /// Red, green, blue, alpha in 0 … 1.
    pub rgba: Option<[f32; 4]>,
}

/// Reads mesh `name` (relative to `dir`, the directory of the scene or robot file naming
/// it): OBJ if the name ends in `.obj`, COLLADA if it ends in `.dae` (any case), else STL
/// (binary or ASCII); coordinates times `scale`. The error says what is wrong (callers add
/// their file:line:column).
pub fn load_mesh(dir: &Path, name: &str, scale: Real) -> Result<MeshData, String> {
    let m = load_mesh_file(dir, name, Vec3::repeat(scale))?;
    Ok((m.vertices, m.triangles))
}

/// Reads mesh `name` as [`load_mesh`] does, with a scale per axis (a URDF mesh's `scale`)
/// and the file's own colour. A mesh that cannot be found gives an error starting with
/// `cannot read mesh`; one the path rule refuses, `mesh … refused`.
pub fn load_mesh_file(dir: &Path, name: &str, scale: Vec3) -> Result<MeshFile, String> {
    let path = crate::files::resolve(dir, name, crate::files::Access::Read).map_err(|e| {
        if e.starts_with("no file") {
            format!("cannot read mesh {name:?}: {e}")
        } else {
            format!("mesh {name:?} refused: {e}")
        }
    })?;
    let bytes = crate::files::read_regular(&path, crate::files::MAX_MESH_FILE_BYTES)
        .map_err(|e| format!("cannot read mesh {name:?}: {e}"))?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    parse_mesh(&bytes, ext.as_deref(), scale).map_err(|m| format!("mesh {name:?}: {m}"))
}

/// Parses a mesh file's bytes by its (lower-case) extension: `obj`, `dae`, else STL. A
/// mirroring scale (an odd number of negative factors) reverses every triangle, so the
/// surface keeps facing outwards. A mesh without triangles is an error.
pub fn parse_mesh(bytes: &[u8], ext: Option<&str>, scale: Vec3) -> Result<MeshFile, String> {
    if let Some(bad) = scale.iter().find(|s| !(s.is_finite() && **s != 0.0)) {
        return Err(format!("scale must be non-zero finite numbers, got {bad}"));
    }
    let mut mesh = match ext {
        Some("obj") => parse_obj(&String::from_utf8_lossy(bytes), 1.0).map(plain),
        Some("dae") => parse_collada(bytes),
        _ => parse_stl(bytes, 1.0).map(plain),
    }?;
    if mesh.triangles.is_empty() {
        return Err("no triangles".into());
    }
    if scale != Vec3::repeat(1.0) {
        for v in &mut mesh.vertices {
            *v = v.component_mul(&scale);
        }
        if scale.x * scale.y * scale.z < 0.0 {
            for t in &mut mesh.triangles {
                t.swap(1, 2);
            }
        }
    }
    Ok(mesh)
}

fn plain((vertices, triangles): MeshData) -> MeshFile {
    MeshFile {
        vertices,
        triangles,
        rgba: None,
    }
}

/// Reads a COLLADA (`.dae`) file's bytes: every mesh of the scene merged into one, in metres
/// (the file's `<unit>` applied), and the first diffuse material colour.
///
/// The unit is applied here, not by mesh-loader: mesh-loader 0.1.13 scales the vertices but
/// not the translations of the scene's nodes (a node at 5 units stays at 5 m), so the file
/// is handed over with `meter="1"` and every coordinate is scaled afterwards, which scales
/// vertices and node translations alike.
pub fn parse_collada(bytes: &[u8]) -> Result<MeshFile, String> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| format!("COLLADA: not UTF-8 text (at byte {})", e.valid_up_to()))?;
    let (text, unit) = collada_unit(text)?;
    // mesh-loader indexes some references without checking them; a malformed file must be
    // an error, not a crash of the program that reads it.
    let scene = std::panic::catch_unwind(|| mesh_loader::collada::from_str(&text))
        .map_err(|_| {
            "COLLADA: the file's references are inconsistent (the reader gave up)".to_string()
        })?
        .map_err(|e| format!("COLLADA: {e}"))?;
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for m in &scene.meshes {
        let offset = u32::try_from(vertices.len())
            .map_err(|_| "COLLADA: more than 2^32 vertices".to_string())?;
        let n = m.vertices.len();
        if let Some(f) = m.faces.iter().find(|f| f.iter().any(|i| *i as usize >= n)) {
            return Err(format!(
                "COLLADA mesh {:?}: face {f:?} indexes past its {n} vertices",
                m.name
            ));
        }
        vertices.extend(
            m.vertices
                .iter()
                .map(|v| Vec3::new(v[0] as Real, v[1] as Real, v[2] as Real) * unit),
        );
        triangles.extend(m.faces.iter().map(|f| f.map(|i| i + offset)));
        if triangles.len() > MAX_MESH_TRIANGLES {
            return Err(format!("COLLADA: {}", too_many("triangles")));
        }
        if vertices.len() > MAX_MESH_VERTICES {
            return Err(format!("COLLADA: {}", too_many("vertices")));
        }
    }
    if let Some(bad) = vertices.iter().find(|v| !v.iter().all(|c| c.is_finite())) {
        return Err(format!("COLLADA: a vertex is not finite: {bad:?}"));
    }
    let rgba = scene
        .materials
        .iter()
        .find_map(|m| m.color.diffuse)
        .filter(|c| c.iter().all(|x| x.is_finite()));
    Ok(MeshFile {
        vertices,
        triangles,
        rgba,
    })
}

/// The `meter` of a COLLADA file's `<unit>` (1 if none), and the text with it set to 1.
fn collada_unit(text: &str) -> Result<(std::borrow::Cow<'_, str>, Real), String> {
    let Some(start) = text.find("<unit") else {
        return Ok((text.into(), 1.0));
    };
    let end = text[start..].find('>').map_or(text.len(), |e| start + e);
    let tag = &text[start..end];
    let Some(attr) = tag.find("meter=") else {
        return Ok((text.into(), 1.0));
    };
    let value_start = start + attr + "meter=".len() + 1;
    let quote = text.as_bytes().get(value_start - 1).copied();
    let value_end = match quote {
        Some(q @ (b'"' | b'\'')) => text[value_start..end]
            .find(q as char)
            .map(|e| value_start + e)
            .ok_or_else(|| "COLLADA: unterminated <unit meter>".to_string())?,
        _ => return Err("COLLADA: <unit meter> needs a quoted number".into()),
    };
    let raw = &text[value_start..value_end];
    let unit: Real = raw
        .trim()
        .replace(',', ".")
        .parse()
        .map_err(|_| format!("COLLADA: <unit meter=\"{raw}\"> is not a number"))?;
    if !(unit.is_finite() && unit > 0.0) {
        return Err(format!(
            "COLLADA: <unit meter=\"{raw}\"> must be a positive number"
        ));
    }
    let mut fixed = String::with_capacity(text.len());
    fixed.push_str(&text[..value_start]);
    fixed.push('1');
    fixed.push_str(&text[value_end..]);
    Ok((fixed.into(), unit))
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

    /// One triangle in a hand-written COLLADA file with a millimetre unit, a node translation
    /// and a red material: the reader applies the unit and the node transform.
    const TRIANGLE_DAE: &str = r##"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="millimeter" meter="0.001"/><up_axis>Z_UP</up_axis></asset>
  <library_effects>
    <effect id="red-fx"><profile_COMMON><technique sid="common"><phong>
      <diffuse><color sid="diffuse">1 0 0 1</color></diffuse>
    </phong></technique></profile_COMMON></effect>
  </library_effects>
  <library_materials><material id="red" name="red"><instance_effect url="#red-fx"/></material></library_materials>
  <library_geometries>
    <geometry id="tri" name="tri"><mesh>
      <source id="tri-pos"><float_array id="tri-pos-array" count="9">0 0 0 10 0 0 0 20 0</float_array>
        <technique_common><accessor source="#tri-pos-array" count="3" stride="3">
          <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
        </accessor></technique_common></source>
      <vertices id="tri-vtx"><input semantic="POSITION" source="#tri-pos"/></vertices>
      <triangles material="red" count="1"><input semantic="VERTEX" source="#tri-vtx" offset="0"/><p>0 1 2</p></triangles>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="scene"><node id="n" name="n"><translate>0 0 5</translate>
      <instance_geometry url="#tri"><bind_material><technique_common>
        <instance_material symbol="red" target="#red"/></technique_common></bind_material></instance_geometry>
    </node></visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
"##;

    #[test]
    fn collada_applies_its_unit_and_node_transform() {
        let m = parse_collada(TRIANGLE_DAE.as_bytes()).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
        let expect = [[0.0, 0.0, 0.005], [0.01, 0.0, 0.005], [0.0, 0.02, 0.005]];
        for (v, e) in m.vertices.iter().zip(expect) {
            assert!((v - Vec3::from(e)).norm() < 1e-9, "{v} vs {e:?}");
        }
        assert_eq!(m.rgba, Some([1.0, 0.0, 0.0, 1.0]));
        assert!(parse_collada(b"<COLLADA><unclosed").is_err());
        assert!(parse_collada(b"\xff\xfe\x00garbage").is_err());
    }

    #[test]
    fn a_mirroring_scale_reverses_the_triangles() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.dae");
        std::fs::write(&path, TRIANGLE_DAE).unwrap();
        let m = load_mesh_file(dir.path(), "t.dae", Vec3::new(-2.0, 1.0, 1.0)).unwrap();
        assert_eq!(m.triangles, vec![[0, 2, 1]]);
        assert!((m.vertices[1] - Vec3::new(-0.02, 0.0, 0.005)).norm() < 1e-9);
        let e = load_mesh_file(dir.path(), "t.dae", Vec3::new(0.0, 1.0, 1.0)).unwrap_err();
        assert!(e.contains("non-zero"), "{e}");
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
