//! Mesh files a URDF's visuals name: where a `filename` points (`package://`, `file://`,
//! or a path relative to the URDF's folder), and an STL file (binary or ASCII) read into a
//! drawable [`Mesh`] with smooth normals. A file that is missing, empty, not an STL or too
//! large to draw is refused with a message, never a panic or an unbounded read.

use std::io::{BufReader, Read, Seek};
use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use crate::mesh::{Mesh, Vertex};

/// The most triangles a drawn mesh may have: a software renderer draws a few million a
/// frame at best, and a binary STL of this many is already 100 MB.
pub const MAX_TRIANGLES: u64 = 2_000_000;
/// The largest ASCII STL read (bytes): about 2 million triangles' text.
const MAX_ASCII_BYTES: u64 = 600_000_000;

/// Where a URDF's mesh filenames are looked for: the URDF's own folder, and for
/// `package://name/...` each search folder (a folder named `name` in it, or the folder
/// itself when it is that package), then the URDF's folder and its parents.
#[derive(Clone, Debug, Default)]
pub struct MeshSearch {
    pub urdf_dir: PathBuf,
    pub package_paths: Vec<PathBuf>,
}

impl MeshSearch {
    /// The file `filename` names, if it exists.
    pub fn resolve(&self, filename: &str) -> Result<PathBuf, String> {
        if let Some(rest) = filename.strip_prefix("package://") {
            let (package, inner) = rest.split_once('/').unwrap_or((rest, ""));
            let roots = self.package_paths.iter().map(PathBuf::as_path);
            let mut first = None;
            for root in roots.chain(self.urdf_dir.ancestors()) {
                for candidate in [root.join(package).join(inner), root.join(inner)] {
                    if candidate.is_file() {
                        return Ok(candidate);
                    }
                    first.get_or_insert(candidate);
                }
            }
            return Err(format!(
                "package \"{package}\" not found (looked for {}); add its folder to the \
                 scene's robot.package_paths",
                first.map_or("nothing".into(), |p: PathBuf| p.display().to_string())
            ));
        }
        let path = match filename.strip_prefix("file://") {
            Some(absolute) => PathBuf::from(absolute),
            None => self.urdf_dir.join(filename),
        };
        if path.is_file() {
            Ok(path)
        } else {
            Err(format!("no file {}", path.display()))
        }
    }
}

/// Reads an STL file, scaled by the URDF's `scale`, with one normal per vertex: the
/// area-weighted mean of its triangles' normals (the file's own normals are not trusted).
pub fn read_stl(path: &Path, scale: &Vector3<f64>) -> Result<Mesh, String> {
    let file = std::fs::File::open(path).map_err(|e| format!("cannot read: {e}"))?;
    let bytes = file.metadata().map_err(|e| e.to_string())?.len();
    let mut reader = BufReader::new(file);
    check_size(&mut reader, bytes)?;
    let indexed = stl_io::read_stl(&mut reader).map_err(|e| format!("not an STL file: {e}"))?;
    if indexed.faces.is_empty() {
        return Err("the STL file has no triangles".into());
    }
    let s = scale.map(|v| v as f32);
    let positions: Vec<[f32; 3]> = indexed
        .vertices
        .iter()
        .map(|v| [v[0] * s.x, v[1] * s.y, v[2] * s.z])
        .collect();
    if positions.iter().flatten().any(|c| !c.is_finite()) {
        return Err("a vertex is not finite".into());
    }
    // A mirroring scale turns the triangles inside out: their order flips back.
    let mirrored = s.x * s.y * s.z < 0.0;
    let triangles: Vec<[u32; 3]> = indexed
        .faces
        .iter()
        .map(|f| {
            let [a, b, c] = f.vertices.map(|i| i as u32);
            if mirrored {
                [a, c, b]
            } else {
                [a, b, c]
            }
        })
        .collect();
    Ok(smooth(positions, &triangles))
}

/// Refuses a file no renderer should read: empty, or more triangles than
/// [`MAX_TRIANGLES`] (from a binary STL's count, or an ASCII one's size).
fn check_size(reader: &mut (impl Read + Seek), bytes: u64) -> Result<(), String> {
    if bytes == 0 {
        return Err("the file is empty".into());
    }
    let mut head = Vec::with_capacity(84);
    reader
        .by_ref()
        .take(84)
        .read_to_end(&mut head)
        .map_err(|e| e.to_string())?;
    reader.rewind().map_err(|e| e.to_string())?;
    let n = head.len();
    // Binary files may begin "solid" too (CAD exporters write the part's name): text
    // has no NUL bytes, and a binary file's size matches its count.
    let count = (n == 84).then(|| u32::from_le_bytes([head[80], head[81], head[82], head[83]]));
    let binary_sized = count.is_some_and(|c| bytes == 84 + 50 * c as u64);
    let ascii =
        head[..n.min(5)].eq_ignore_ascii_case(b"solid") && !head.contains(&0) && !binary_sized;
    if n < 84 && !ascii {
        return Err(format!(
            "{bytes} bytes: not an STL file (shorter than a binary STL's 84-byte header, and \
             not ASCII): no triangles"
        ));
    }
    if let (false, Some(count)) = (ascii, count) {
        let count = count as u64;
        if count > MAX_TRIANGLES {
            return Err(format!(
                "{count} triangles: more than {MAX_TRIANGLES} cannot be drawn (decimate it)"
            ));
        }
        if bytes < 84 + 50 * count {
            return Err(format!("cut short: {bytes} bytes for {count} triangles"));
        }
    } else if bytes > MAX_ASCII_BYTES {
        return Err(format!(
            "{bytes} bytes of ASCII STL: more than {MAX_TRIANGLES} triangles cannot be drawn"
        ));
    }
    Ok(())
}

/// Indexed triangles with per-vertex normals: each vertex the area-weighted mean of its
/// triangles' normals (a vertex of degenerate triangles only keeps +z).
pub fn smooth(positions: Vec<[f32; 3]>, triangles: &[[u32; 3]]) -> Mesh {
    let p = |i: u32| Vector3::from(positions[i as usize]);
    let mut normals = vec![Vector3::<f32>::zeros(); positions.len()];
    for t in triangles {
        // The cross product's length is twice the area: the weights come with it.
        let n = (p(t[1]) - p(t[0])).cross(&(p(t[2]) - p(t[0])));
        for &i in t {
            normals[i as usize] += n;
        }
    }
    let vertices = positions
        .iter()
        .zip(&normals)
        .map(|(&position, n)| Vertex {
            position,
            normal: n.try_normalize(0.0).unwrap_or(Vector3::z()).into(),
        })
        .collect();
    Mesh {
        vertices,
        indices: triangles.iter().flatten().copied().collect(),
    }
}

/// `mesh` with as few triangles as keep its surface about `tolerance_m` from the original
/// (meshoptimizer's edge collapse with its quadric error estimate, absolute; the file's
/// vertices stay where they are, and on Kinova's meshes none ends farther than 1.5× the
/// tolerance from the simplified surface), normals recomputed. A software renderer's cost
/// goes with the triangle count; a tolerance below a pixel's footprint changes no picture.
/// 0 leaves the mesh as it is.
pub fn simplified(mesh: &Mesh, tolerance_m: f64) -> Mesh {
    if tolerance_m <= 0.0 || mesh.indices.is_empty() {
        return mesh.clone();
    }
    let positions: Vec<[f32; 3]> = mesh.vertices.iter().map(|v| v.position).collect();
    let adapter = match meshopt::VertexDataAdapter::new(
        bytemuck::cast_slice(&positions),
        std::mem::size_of::<[f32; 3]>(),
        0,
    ) {
        Ok(a) => a,
        Err(_) => return mesh.clone(),
    };
    let indices = meshopt::simplify(
        &mesh.indices,
        &adapter,
        0,
        tolerance_m as f32,
        meshopt::SimplifyOptions::ErrorAbsolute | meshopt::SimplifyOptions::LockBorder,
        None,
    );
    // Keep only the vertices the simplified triangles use.
    let mut remap = vec![u32::MAX; positions.len()];
    let mut kept = Vec::new();
    let triangles: Vec<[u32; 3]> = indices
        .chunks_exact(3)
        .map(|t| {
            [t[0], t[1], t[2]].map(|i| {
                let slot = &mut remap[i as usize];
                if *slot == u32::MAX {
                    *slot = kept.len() as u32;
                    kept.push(positions[i as usize]);
                }
                *slot
            })
        })
        .collect();
    smooth(kept, &triangles)
}
