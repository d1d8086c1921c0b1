//! Mesh files: STL (binary or ASCII, `stl_io`) and Wavefront OBJ (`tobj`, triangulated), scaled
//! per axis. Units are whatever the file holds times `scale` (URDF and MoveIt meshes are metres).

use std::path::Path;

use crate::error::SceneError;
use crate::shape::TriangleMesh;

/// Loads an `.stl` or `.obj` file as a triangle mesh scaled by `scale`.
pub fn load(path: &Path, scale: [f64; 3]) -> Result<TriangleMesh, SceneError> {
    let err = |message: String| SceneError::Mesh {
        path: path.display().to_string(),
        message,
    };
    if scale.iter().any(|s| !s.is_finite() || *s == 0.0) {
        return Err(err(format!("scale {scale:?} must be finite and non-zero")));
    }
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let mut mesh = match ext.as_str() {
        "stl" => {
            let mut file = std::fs::File::open(path).map_err(|e| err(e.to_string()))?;
            let m = stl_io::read_stl(&mut file)
                .map_err(|e| err(format!("not a valid STL file: {e}")))?;
            TriangleMesh {
                vertices_m: m
                    .vertices
                    .iter()
                    .map(|v| [v[0] as f64, v[1] as f64, v[2] as f64])
                    .collect(),
                triangles: m
                    .faces
                    .iter()
                    .map(|f| {
                        [
                            f.vertices[0] as u32,
                            f.vertices[1] as u32,
                            f.vertices[2] as u32,
                        ]
                    })
                    .collect(),
            }
        }
        "obj" => {
            let options = tobj::LoadOptions {
                triangulate: true,
                single_index: true,
                ..Default::default()
            };
            let (models, _materials) = tobj::load_obj(path, &options)
                .map_err(|e| err(format!("not a valid OBJ file: {e}")))?;
            let mut mesh = TriangleMesh {
                vertices_m: Vec::new(),
                triangles: Vec::new(),
            };
            for m in models {
                let base = mesh.vertices_m.len() as u32;
                mesh.vertices_m.extend(
                    m.mesh
                        .positions
                        .chunks_exact(3)
                        .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64]),
                );
                mesh.triangles.extend(
                    m.mesh
                        .indices
                        .chunks_exact(3)
                        .map(|t| [base + t[0], base + t[1], base + t[2]]),
                );
            }
            mesh
        }
        other => {
            return Err(err(format!(
                "unsupported mesh format `.{other}` (STL and OBJ are read)"
            )))
        }
    };
    for v in &mut mesh.vertices_m {
        for (c, s) in v.iter_mut().zip(scale) {
            *c *= s;
        }
    }
    if mesh.triangles.is_empty() {
        return Err(err("the mesh has no triangles".into()));
    }
    Ok(mesh)
}
