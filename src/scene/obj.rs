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
    if let Some(bad) = bad_face_index(&text) {
        // tobj's own message names neither the line nor the index.
        return Err(format!("{}: {bad}", files.display(rel).display()));
    }
    let asked = usemtl_names(&text);
    // tobj's error loses the MTL's name; remember it for the message.
    let failed_mtl = RefCell::new(None);
    // Nor does it keep why a file could not be read (a FIFO, a directory).
    let mtl_unread = RefCell::new(None);
    let load_mtl = |mtl: &Path| {
        let mtl_rel = dir.join(mtl);
        let mtl_rel = mtl_rel.to_string_lossy();
        *failed_mtl.borrow_mut() = Some(files.display(&mtl_rel));
        *mtl_unread.borrow_mut() = None;
        let data = files
            .read(&mtl_rel, crate::output::MAX_MESH_BYTES)
            .map_err(|e| {
                *mtl_unread.borrow_mut() = Some(e.to_string());
                tobj::LoadError::OpenFileFailed
            })?;
        let data = String::from_utf8_lossy(&data).into_owned();
        let parsed = tobj::load_mtl_buf(&mut BufReader::new(Cursor::new(data)))?;
        *failed_mtl.borrow_mut() = None;
        Ok(parsed)
    };
    let parse = |single_index| {
        let options = tobj::LoadOptions {
            triangulate: true,
            single_index,
            ..Default::default()
        };
        tobj::load_obj_buf(&mut BufReader::new(Cursor::new(&text)), &options, load_mtl)
    };
    let (models, materials) = parse(true).map_err(|e| {
        format!(
            "{}: not a valid OBJ file: {e}",
            files.display(rel).display()
        )
    })?;
    // Normals made here are smooth across the OBJ's own shared vertices (its
    // `v` lines), which tobj's one index per vertex splits wherever the
    // texture coordinates do (a textured sphere's seam). The file read again
    // with an index per attribute says which `v` each vertex came from.
    let sources = if models.iter().any(|m| m.mesh.normals.is_empty()) {
        parse(false).ok().map(|(multi, _)| multi)
    } else {
        None
    };
    let materials = materials.map_err(|e| {
        let why = mtl_unread
            .borrow_mut()
            .take()
            .unwrap_or_else(|| e.to_string());
        match failed_mtl.into_inner() {
            Some(mtl) => format!("its MTL file {} could not be loaded: {why}", mtl.display()),
            None => format!("its MTL file could not be loaded: {why}"),
        }
    });
    let mut parts = Vec::new();
    for (index, model) in models.into_iter().enumerate() {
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
            let model = sources.as_ref().and_then(|multi| multi.get(index));
            match model.and_then(|multi| position_sources(m, &multi.mesh)) {
                Some(source) => mesh.compute_normals_shared(&source),
                None => mesh.compute_normals(),
            }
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

/// For each vertex of `single` (a model loaded with one index per vertex),
/// the OBJ position it came from, as numbered in `multi` (the same model
/// loaded with an index per attribute). Both loads triangulate the same
/// faces in the same order; a corner whose positions differ (or a count)
/// says they do not correspond, and gives `None`.
fn position_sources(single: &tobj::Mesh, multi: &tobj::Mesh) -> Option<Vec<u32>> {
    if single.indices.len() != multi.indices.len() {
        return None;
    }
    let corner = |positions: &[f32], i: u32| {
        let i = 3 * i as usize;
        positions
            .get(i..i + 3)
            .map(|p| [p[0], p[1], p[2]].map(f32::to_bits))
    };
    let mut source = vec![u32::MAX; single.positions.len() / 3];
    for (&s, &m) in single.indices.iter().zip(&multi.indices) {
        let same = corner(&single.positions, s)?;
        if corner(&multi.positions, m)? != same {
            return None;
        }
        *source.get_mut(s as usize)? = m;
    }
    Some(source)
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

/// The first face index that can refer to nothing, as "line N: ...", judged
/// as tobj resolves them: a vertex index of 0, a negative index reaching
/// back past the first line of its kind, or a positive one past those read
/// when its object ends (tobj resolves an object's faces at its next `o`,
/// `g` or `usemtl` line, or at the end of the file). A texture-coordinate or
/// normal index that tobj takes as missing (0, one reaching back too far,
/// any in a file without such lines) is left to it.
fn bad_face_index(text: &str) -> Option<String> {
    const KINDS: [(&str, &str); 3] = [
        ("v", "vertex"),
        ("vt", "texture coordinate"),
        ("vn", "normal"),
    ];
    let has = KINDS.map(|(k, _)| text.lines().any(|l| l.split_whitespace().next() == Some(k)));
    let nothing = |line: usize, i: usize, index: i64, lines: i64, why: &str| {
        let (kind, name) = KINDS[i];
        format!(
            "line {line}: face {name} index {index} refers to nothing (the file has {lines} `{kind}` lines {why})"
        )
    };
    let mut so_far = [0i64; 3];
    // Positive indices, checked where their object ends: (line, kind, index).
    let mut pending: Vec<(usize, usize, i64)> = Vec::new();
    let resolve = |pending: &mut Vec<(usize, usize, i64)>, so_far: &[i64; 3]| {
        let bad = pending.iter().find(|&&(_, i, index)| index > so_far[i]);
        let message = bad
            .map(|&(line, i, index)| nothing(line, i, index, so_far[i], "before its object ends"));
        pending.clear();
        message
    };
    for (n, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let corners = match words.next() {
            Some("f") => words,
            Some("o" | "g" | "usemtl") => {
                if let Some(m) = resolve(&mut pending, &so_far) {
                    return Some(m);
                }
                continue;
            }
            Some(k) => {
                if let Some(i) = KINDS.iter().position(|(kind, _)| *kind == k) {
                    so_far[i] += 1;
                }
                continue;
            }
            None => continue,
        };
        let parts = corners.flat_map(|c| c.split('/').take(3).enumerate());
        for (i, index) in parts.filter_map(|(i, p)| Some((i, p.parse::<i64>().ok()?))) {
            // Empty parts (`1//3`) and words that are not numbers are tobj's
            // to judge, as are its "missing" texture coordinates and normals.
            let reaches_back = index < 0 && index.unsigned_abs() > so_far[i] as u64;
            let missing = index == 0 || reaches_back;
            if i > 0 && (!has[i] || missing) {
                continue;
            }
            if index == 0 {
                return Some(format!(
                    "line {}: face vertex index 0 refers to nothing (OBJ indices count from 1)",
                    n + 1
                ));
            }
            if reaches_back {
                let why = "above it, where a negative index counts back";
                return Some(nothing(n + 1, i, index, so_far[i], why));
            }
            if index > 0 {
                pending.push((n + 1, i, index));
            }
        }
    }
    resolve(&mut pending, &so_far)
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
    fn face_indices_are_judged_as_tobj_resolves_them() {
        let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
        // Fine: a vertex defined later in the same object, texture
        // coordinates in a file without any (tobj drops them), negative.
        assert_eq!(bad_face_index("v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\n"), None);
        assert_eq!(bad_face_index(&format!("{tri}f 1/1 2/2 3/3\n")), None);
        assert_eq!(bad_face_index(&format!("{tri}f -3 -2 -1\n")), None);
        // Refused, with the line: past the object's end, zero, too far back
        // (i64::MIN too, whose absolute value does not fit an i64).
        let later = bad_face_index("v 0 0 0\nv 1 0 0\nf 1 2 3\ng x\nv 0 1 0\n").unwrap();
        assert!(later.starts_with("line 3: face vertex index 3"), "{later}");
        let zero = bad_face_index(&format!("{tri}f 0 1 2\n")).unwrap();
        assert!(
            zero.starts_with("line 4:") && zero.contains("count from 1"),
            "{zero}"
        );
        let min = bad_face_index(&format!("{tri}f -9223372036854775808 1 2\n")).unwrap();
        assert!(min.starts_with("line 4:"), "{min}");
        let vt = bad_face_index(&format!("{tri}vt 0 0\nf 1/1 2/5 3/1\n")).unwrap();
        assert!(vt.contains("texture coordinate index 5"), "{vt}");
    }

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
    /// A tent of two slopes sharing its ridge's `v`s, with texture
    /// coordinates that differ on either side (a seam): the ridge's normals
    /// are those of the same tent without texture coordinates, smooth across
    /// it. Split by its texture coordinates, each side had its own slope's
    /// normal (a crease). Duplicated `v` lines, the OBJ's own hard edge,
    /// stay a crease.
    #[test]
    fn computed_normals_are_smooth_across_a_texture_seam() {
        let dir = tempfile::tempdir().unwrap();
        let v = "v -1 0 -1\nv -1 0 1\nv 0 0.5 -1\nv 0 0.5 1\nv 1 0 -1\nv 1 0 1\n";
        let vt = "vt 0 0\nvt 0 1\nvt 0.5 0\nvt 0.5 1\nvt 0.6 0\nvt 0.6 1\nvt 1 0\nvt 1 1\n";
        let seam = "f 1/1 2/2 4/4\nf 1/1 4/4 3/3\nf 3/5 4/6 6/8\nf 3/5 6/8 5/7\n";
        std::fs::write(dir.path().join("seam.obj"), format!("{v}{vt}{seam}")).unwrap();
        let plain = "f 1 2 4\nf 1 4 3\nf 3 4 6\nf 3 6 5\n";
        std::fs::write(dir.path().join("plain.obj"), format!("{v}{plain}")).unwrap();
        // The ridge's v lines repeated (7, 8) for the right slope: a hard edge.
        let hard = "v 0 0.5 -1\nv 0 0.5 1\nf 1 2 4\nf 1 4 3\nf 7 8 6\nf 7 6 5\n";
        std::fs::write(dir.path().join("hard.obj"), format!("{v}{hard}")).unwrap();
        // (position, normal) of each vertex on the ridge.
        let ridge = |name: &str| {
            let file = load(&Files::disk(dir.path()), name).unwrap_or_else(|e| panic!("{e}"));
            let mesh = &file.parts[0].mesh;
            (0..mesh.positions.len())
                .filter(|&i| mesh.positions[i].y > 0.25)
                .map(|i| (mesh.positions[i], mesh.normals[i]))
                .collect::<Vec<_>>()
        };
        let smooth = ridge("plain.obj");
        assert_eq!(smooth.len(), 2);
        let seam = ridge("seam.obj");
        assert_eq!(seam.len(), 4, "each ridge end on either side of the seam");
        for (p, n) in seam {
            let (_, want) = smooth.iter().find(|(q, _)| *q == p).unwrap();
            assert!(n.abs_diff_eq(*want, 1e-6), "at {p}: {n}, smooth: {want}");
        }
        for (p, n) in ridge("hard.obj") {
            let slope = Vec3::new(if n.x < 0.0 { -1.0 } else { 1.0 }, 2.0, 0.0).normalize();
            assert!(n.abs_diff_eq(slope, 1e-6), "hard edge at {p}: {n}");
        }
    }
}
