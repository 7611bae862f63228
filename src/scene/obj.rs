//! OBJ + MTL loading via tobj, with the checks that keep bad files away from the
//! renderer: empty meshes, mismatched attribute counts, out-of-range indices.

use std::cell::RefCell;
use std::io::{BufReader, Cursor};
use std::path::Path;

use glam::{Vec2, Vec3};

use super::files::Files;
use super::mesh::Mesh;

/// One part of an OBJ file: a mesh and the MTL material it asks for.
pub struct ObjPart {
    /// The OBJ object/group name.
    pub name: String,
    /// Geometry in object space.
    pub mesh: Mesh,
    /// Index into [`ObjFile::materials`], if the part uses one.
    pub material: Option<usize>,
}

/// A loaded OBJ file.
pub struct ObjFile {
    /// Its parts, in file order.
    pub parts: Vec<ObjPart>,
    /// Materials from its MTL files (empty when it names none). An MTL that
    /// cannot be read is an error message here, raised only if it is needed.
    pub materials: Result<Vec<tobj::Material>, String>,
    /// A `usemtl` that names no material of the MTL files, as a message;
    /// an error only where the object takes the OBJ's materials.
    pub unknown_material: Option<String>,
}

/// Loads `rel` through `files`. Errors are messages; the caller adds file and key.
pub fn load(files: &Files, rel: &str) -> Result<ObjFile, String> {
    let bytes = files
        .read(rel, crate::output::MAX_MESH_BYTES)
        .map_err(|e| format!("cannot read {}: {e}", files.display(rel).display()))?;
    let dir = Path::new(rel)
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    // Text in another encoding (a Latin-1 comment, say) is read with its
    // stray bytes replaced: tobj refuses the whole file as "read error".
    let text = without_lines(&String::from_utf8_lossy(&bytes));
    if let Some(line) = short_face(&text) {
        // tobj makes a degenerate triangle of it, reported as "zero area".
        return Err(format!(
            "{}: line {line}: a face needs at least 3 vertices",
            files.display(rel).display()
        ));
    }
    let asked = usemtl_names(&text);
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    // tobj's error loses the MTL's name; remember it for the message.
    let failed_mtl = RefCell::new(None);
    let (models, materials) =
        tobj::load_obj_buf(&mut BufReader::new(Cursor::new(text)), &options, |mtl| {
            let mtl_rel = dir.join(mtl);
            let mtl_rel = mtl_rel.to_string_lossy();
            *failed_mtl.borrow_mut() = Some(files.display(&mtl_rel));
            let data = files
                .read(&mtl_rel, crate::output::MAX_MESH_BYTES)
                .map_err(|_| tobj::LoadError::OpenFileFailed)?;
            let data = String::from_utf8_lossy(&data).into_owned();
            let parsed = tobj::load_mtl_buf(&mut BufReader::new(Cursor::new(data)))?;
            *failed_mtl.borrow_mut() = None;
            Ok(parsed)
        })
        .map_err(|e| {
            format!(
                "{}: not a valid OBJ file: {e}",
                files.display(rel).display()
            )
        })?;
    let materials = materials.map_err(|e| match failed_mtl.into_inner() {
        Some(mtl) => format!("its MTL file {} could not be loaded: {e}", mtl.display()),
        None => format!("its MTL file could not be loaded: {e}"),
    });
    let mut parts = Vec::new();
    for model in models {
        let m = &model.mesh;
        let name = if model.name.is_empty() {
            "unnamed".to_string()
        } else {
            model.name.clone()
        };
        let what =
            |msg: String| format!("{}: object `{name}`: {msg}", files.display(rel).display());
        let count = m.positions.len() / 3;
        if m.positions.len() % 3 != 0 {
            return Err(what("position data is not a multiple of 3".into()));
        }
        if !m.normals.is_empty() && m.normals.len() != m.positions.len() {
            return Err(what(format!(
                "{} normals for {count} positions",
                m.normals.len() / 3
            )));
        }
        if !m.texcoords.is_empty() && m.texcoords.len() / 2 != count {
            return Err(what(format!(
                "{} texture coordinates for {count} positions",
                m.texcoords.len() / 2
            )));
        }
        if let Some(bad) = m.indices.iter().find(|&&i| i as usize >= count) {
            return Err(what(format!(
                "face index {bad} is out of range (the mesh has {count} vertices)"
            )));
        }
        if m.indices.is_empty() {
            continue; // points or lines only: nothing to render
        }
        let positions: Vec<Vec3> = m
            .positions
            .chunks_exact(3)
            .map(|p| Vec3::new(p[0], p[1], p[2]))
            .collect();
        let uvs = if m.texcoords.is_empty() {
            vec![Vec2::ZERO; count]
        } else {
            m.texcoords
                .chunks_exact(2)
                .map(|t| Vec2::new(t[0], t[1]))
                .collect()
        };
        let mut mesh = Mesh {
            positions,
            normals: Vec::new(),
            uvs,
            indices: m.indices.clone(),
        };
        if m.normals.is_empty() {
            mesh.compute_normals();
        } else {
            mesh.normals = m
                .normals
                .chunks_exact(3)
                .map(|n| Vec3::new(n[0], n[1], n[2]).normalize_or_zero())
                .collect();
        }
        parts.push(ObjPart {
            name,
            mesh,
            material: m.material_id,
        });
    }
    if parts.is_empty() {
        return Err(format!(
            "{}: the file has no faces",
            files.display(rel).display()
        ));
    }
    // tobj draws a part whose `usemtl` names no loaded material without one:
    // a typo would silently be grey.
    let unknown_material = match &materials {
        Ok(loaded) if !loaded.is_empty() => asked
            .into_iter()
            .find(|name| !loaded.iter().any(|m| &m.name == name))
            .map(|name| {
                let known: Vec<&str> = loaded.iter().map(|m| m.name.as_str()).collect();
                format!(
                    "{}: `usemtl {name}` names no material of its MTL files (they have: {})",
                    files.display(rel).display(),
                    known.join(", ")
                )
            }),
        _ => None,
    };
    Ok(ObjFile {
        parts,
        materials,
        unknown_material,
    })
}

/// `text` with its line elements (`l`) left out: tobj reads them as
/// faces, so a wireframe edge became a filled triangle (or a refused
/// zero-area one). Points (`p`) it ignores already. The line count stays.
fn without_lines(text: &str) -> String {
    text.split_inclusive('\n')
        .map(|line| match line.split_whitespace().next() {
            Some("l") => "\n",
            _ => line,
        })
        .collect()
}

/// The number (from 1) of the first `f` line with fewer than 3 vertices.
fn short_face(text: &str) -> Option<usize> {
    text.lines()
        .position(|l| {
            let mut words = l.split_whitespace();
            words.next() == Some("f") && words.count() < 3
        })
        .map(|i| i + 1)
}

/// The names of the OBJ's `usemtl` lines, read as tobj reads them.
fn usemtl_names(text: &str) -> Vec<String> {
    text.lines()
        .filter(|l| l.split_whitespace().next() == Some("usemtl"))
        .filter_map(|l| l.split_once(' ').map(|(_, n)| n.trim().to_owned()))
        .filter(|n| !n.is_empty())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_latin1_comment_or_name_does_not_refuse_the_file() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("m.obj"),
            b"# caf\xe9 mod\xe8le\nmtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl r\xf6t\nf 1 2 3\n",
        )
        .unwrap();
        std::fs::write(dir.path().join("m.mtl"), b"newmtl r\xf6t\nKd 1 0 0\n").unwrap();
        let file = load(&Files::disk(dir.path()), "m.obj").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(file.parts.len(), 1);
        assert_eq!(file.parts[0].mesh.triangle_count(), 1);
        assert_eq!(
            file.parts[0].material,
            Some(0),
            "the name matches its MTL entry"
        );
        assert!(file.unknown_material.is_none());
    }

    #[test]
    fn line_elements_are_not_faces() {
        let dir = tempfile::tempdir().unwrap();
        let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n";
        std::fs::write(
            dir.path().join("l.obj"),
            format!("{tri}l 1 2 3\nl 1 4\nf 1 2 4\n"),
        )
        .unwrap();
        let file = load(&Files::disk(dir.path()), "l.obj").unwrap_or_else(|e| panic!("{e}"));
        let triangles: usize = file.parts.iter().map(|p| p.mesh.triangle_count()).sum();
        assert_eq!(triangles, 1, "only the face");
        std::fs::write(dir.path().join("only.obj"), format!("{tri}l 1 2 3 4\n")).unwrap();
        let e = load(&Files::disk(dir.path()), "only.obj").err().unwrap();
        assert!(e.contains("no faces"), "{e}");
    }

    #[test]
    fn a_face_of_two_vertices_names_its_line() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("f.obj"),
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2\n",
        )
        .unwrap();
        let e = load(&Files::disk(dir.path()), "f.obj").err().unwrap();
        assert!(
            e.contains("line 5") && e.contains("at least 3 vertices"),
            "{e}"
        );
    }

    #[test]
    fn usemtl_names_are_read_as_tobj_reads_them() {
        assert_eq!(
            usemtl_names("usemtl Gold\nusemtl  Ruby red \n# usemtl no\nusemtl\n"),
            ["Gold", "Ruby red"]
        );
    }
}
