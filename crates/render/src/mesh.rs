//! Unit meshes every primitive is drawn from, scaled per instance: a cylinder of radius 1
//! and length 1 along z (centred), a sphere of radius 1, a cube of side 1 (centred).

use bytemuck::{Pod, Zeroable};

/// A vertex in its mesh's frame.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct Vertex {
    pub position: [f32; 3],
    /// Unit outward normal.
    pub normal: [f32; 3],
}

/// Triangles as an indexed list (counter-clockwise seen from outside).
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
}

impl Mesh {
    /// The unit primitives every renderer draws scaled, in `MeshKind`'s order: cylinder,
    /// sphere, cube, rod.
    pub fn primitives() -> [Mesh; 4] {
        [
            Mesh::cylinder(40),
            Mesh::sphere(16, 32),
            Mesh::cube(),
            Mesh::tube(8),
        ]
    }

    fn vertex(&mut self, position: [f32; 3], normal: [f32; 3]) -> u32 {
        self.vertices.push(Vertex { position, normal });
        (self.vertices.len() - 1) as u32
    }

    /// Side and both caps, `segments` around; caps have their own vertices so that the
    /// edge stays sharp.
    pub fn cylinder(segments: u32) -> Mesh {
        let mut m = Mesh::tube(segments);
        m.add_caps(segments);
        m
    }

    /// A cylinder's side alone, open at both ends: for rods a few pixels wide laid end to
    /// end, whose caps no picture shows (half the triangles of [`Mesh::cylinder`]).
    pub fn tube(segments: u32) -> Mesh {
        let mut m = Mesh::default();
        let ring = |i: u32| {
            let a = std::f32::consts::TAU * i as f32 / segments as f32;
            (a.cos(), a.sin())
        };
        for i in 0..segments {
            let (c, s) = ring(i);
            m.vertex([c, s, -0.5], [c, s, 0.0]);
            m.vertex([c, s, 0.5], [c, s, 0.0]);
        }
        for i in 0..segments {
            let j = (i + 1) % segments;
            let (a0, a1, b0, b1) = (2 * i, 2 * i + 1, 2 * j, 2 * j + 1);
            m.indices.extend_from_slice(&[a0, b0, b1, a0, b1, a1]);
        }
        m
    }

    fn add_caps(&mut self, segments: u32) {
        let m = self;
        let ring = |i: u32| {
            let a = std::f32::consts::TAU * i as f32 / segments as f32;
            (a.cos(), a.sin())
        };
        for (z, nz) in [(-0.5f32, -1.0f32), (0.5, 1.0)] {
            let centre = m.vertex([0.0, 0.0, z], [0.0, 0.0, nz]);
            let first = m.vertices.len() as u32;
            for i in 0..segments {
                let (c, s) = ring(i);
                m.vertex([c, s, z], [0.0, 0.0, nz]);
            }
            for i in 0..segments {
                let (a, b) = (first + i, first + (i + 1) % segments);
                if nz > 0.0 {
                    m.indices.extend_from_slice(&[centre, a, b]);
                } else {
                    m.indices.extend_from_slice(&[centre, b, a]);
                }
            }
        }
    }

    /// A UV sphere with `rings` bands from pole to pole and `segments` around.
    pub fn sphere(rings: u32, segments: u32) -> Mesh {
        let mut m = Mesh::default();
        for r in 0..=rings {
            let polar = std::f32::consts::PI * r as f32 / rings as f32;
            for s in 0..=segments {
                let a = std::f32::consts::TAU * s as f32 / segments as f32;
                let n = match r {
                    // Exact poles: f32 has no exact sin(π).
                    0 => [0.0, 0.0, 1.0],
                    r if r == rings => [0.0, 0.0, -1.0],
                    _ => [polar.sin() * a.cos(), polar.sin() * a.sin(), polar.cos()],
                };
                m.vertex(n, n);
            }
        }
        let row = segments + 1;
        for r in 0..rings {
            for s in 0..segments {
                let (a, b) = (r * row + s, (r + 1) * row + s);
                m.indices.extend_from_slice(&[a, b, b + 1, a, b + 1, a + 1]);
            }
        }
        m
    }

    /// Six faces with their own normals.
    pub fn cube() -> Mesh {
        let mut m = Mesh::default();
        for axis in 0..3 {
            for sign in [-1.0f32, 1.0] {
                let mut n = [0.0f32; 3];
                n[axis] = sign;
                // Two tangents with t1 × t2 = n.
                let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                let first = m.vertices.len() as u32;
                for (a, b) in [(-0.5f32, -0.5f32), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)] {
                    let mut p = [0.0f32; 3];
                    p[axis] = 0.5 * sign;
                    p[u] = a * sign;
                    p[v] = b;
                    m.vertex(p, n);
                }
                m.indices.extend_from_slice(&[
                    first,
                    first + 1,
                    first + 2,
                    first,
                    first + 2,
                    first + 3,
                ]);
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn v(a: [f32; 3]) -> Vector3<f64> {
        Vector3::new(a[0] as f64, a[1] as f64, a[2] as f64)
    }

    /// Every triangle winds counter-clockwise seen from outside: its geometric normal
    /// points the same way as its vertices' normals, and the closed surface's signed
    /// volume (divergence theorem) is the solid's.
    fn check_closed(mesh: &Mesh, volume: f64, tolerance: f64) {
        let mut signed = 0.0;
        for t in mesh.indices.chunks(3) {
            let [a, b, c] = [0, 1, 2].map(|k| v(mesh.vertices[t[k] as usize].position));
            let n = (b - a).cross(&(c - a));
            signed += a.dot(&b.cross(&c)) / 6.0;
            if n.norm() < 1e-12 {
                continue; // the sphere's pole rows
            }
            let shading = v(mesh.vertices[t[0] as usize].normal);
            assert!(n.dot(&shading) > 0.0, "triangle {t:?} faces inwards");
        }
        for vertex in &mesh.vertices {
            assert!((v(vertex.normal).norm() - 1.0).abs() < 1e-6);
        }
        assert!(
            (signed - volume).abs() < tolerance * volume,
            "volume {signed} vs {volume}"
        );
    }

    #[test]
    fn unit_meshes_are_closed_and_face_outwards() {
        let pi = std::f64::consts::PI;
        let n = 64;
        // A regular n-gon prism of circumradius 1: (n/2) sin(2π/n).
        let prism = n as f64 / 2.0 * (2.0 * pi / n as f64).sin();
        check_closed(&Mesh::cylinder(n), prism, 1e-6);
        check_closed(&Mesh::cube(), 1.0, 1e-6);
        check_closed(&Mesh::sphere(48, 96), 4.0 / 3.0 * pi, 2e-3);
    }
}
