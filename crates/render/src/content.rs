//! What one frame shows: instances of the unit meshes and of loaded mesh files with a pose,
//! a scale and a colour, opaque ones and see-through ones (drawn after, far to near).

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};
use nalgebra::{Isometry3, Matrix3, Matrix4, Point3, Vector3};

use crate::mesh::Mesh;

/// Which mesh an instance scales: one of the unit primitives, or one of the meshes the
/// frame carries (a URDF's mesh files, loaded once per view).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MeshKind(usize);

impl MeshKind {
    pub const CYLINDER: MeshKind = MeshKind(0);
    pub const SPHERE: MeshKind = MeshKind(1);
    pub const CUBE: MeshKind = MeshKind(2);
    /// A coarse open tube for thin things a few pixels wide (the tip path).
    pub const ROD: MeshKind = MeshKind(3);
    /// How many unit primitives come before the loaded meshes.
    pub const PRIMITIVES: usize = 4;

    /// The `index`-th of the frame's loaded meshes ([`FrameContent::set_meshes`]).
    pub fn loaded(index: usize) -> MeshKind {
        MeshKind(Self::PRIMITIVES + index)
    }

    /// Position among all meshes, primitives first.
    pub fn index(self) -> usize {
        self.0
    }

    /// The mesh at `index` among all meshes, primitives first.
    pub fn from_index(index: usize) -> MeshKind {
        MeshKind(index)
    }
}

/// A solid in the scene: its mesh, its frame and size (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Solid {
    /// Along the frame's z axis, centred on the frame.
    Cylinder {
        radius: f64,
        length: f64,
    },
    Sphere {
        radius: f64,
    },
    /// Full side lengths along the frame's axes.
    Box {
        size: Vector3<f64>,
    },
    /// A thin cylinder drawn coarsely, along z.
    Rod {
        radius: f64,
        length: f64,
    },
    /// A loaded mesh in its own frame (the URDF's scale already applied when it was read).
    Mesh {
        mesh: MeshKind,
    },
}

impl Solid {
    /// The unit mesh this solid scales, and the scale (m).
    pub fn kind_and_scale(&self) -> (MeshKind, Vector3<f64>) {
        match *self {
            Solid::Cylinder { radius, length } => {
                (MeshKind::CYLINDER, Vector3::new(radius, radius, length))
            }
            Solid::Sphere { radius } => (MeshKind::SPHERE, Vector3::repeat(radius)),
            Solid::Box { size } => (MeshKind::CUBE, size),
            Solid::Rod { radius, length } => (MeshKind::ROD, Vector3::new(radius, radius, length)),
            Solid::Mesh { mesh } => (mesh, Vector3::repeat(1.0)),
        }
    }
}

/// The rotation taking z onto a direction: the unit meshes lie along z.
pub use pivot_kinematics::z_onto;

/// Linear RGB in [0, 1] with opacity.
pub type Rgba = [f32; 4];

/// One instance as the shader reads it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct Instance {
    /// Unit mesh → world, columns.
    pub model: [[f32; 4]; 4],
    /// Normals: the inverse transpose of the model's 3×3 part, columns (w unused).
    pub normal: [[f32; 4]; 3],
    pub colour: Rgba,
}

impl Instance {
    /// The instance of a unit mesh scaled by `scale` (m) and placed at `pose`.
    pub fn new(pose: &Isometry3<f64>, scale: &Vector3<f64>, colour: Rgba) -> Instance {
        let r: Matrix3<f64> = pose.rotation.to_rotation_matrix().into_inner();
        let m = r * Matrix3::from_diagonal(scale);
        let inv = scale.map(|s| if s.abs() > 1e-12 { 1.0 / s } else { 0.0 });
        let n = r * Matrix3::from_diagonal(&inv);
        let t = pose.translation.vector;
        let mut model = Matrix4::identity();
        model.fixed_view_mut::<3, 3>(0, 0).copy_from(&m);
        model.fixed_view_mut::<3, 1>(0, 3).copy_from(&t);
        let col4 = |c: usize| {
            let v = model.column(c);
            [v[0] as f32, v[1] as f32, v[2] as f32, v[3] as f32]
        };
        let col3 = |c: usize| {
            let v = n.column(c);
            [v[0] as f32, v[1] as f32, v[2] as f32, 0.0]
        };
        Instance {
            model: [col4(0), col4(1), col4(2), col4(3)],
            normal: [col3(0), col3(1), col3(2)],
            colour,
        }
    }

    fn centre(&self) -> Point3<f64> {
        let t = self.model[3];
        Point3::new(t[0] as f64, t[1] as f64, t[2] as f64)
    }
}

/// The draw list of a frame, reused from frame to frame.
#[derive(Clone, Debug, Default)]
pub struct FrameContent {
    /// Opaque instances by mesh, primitives first.
    opaque: Vec<Vec<Instance>>,
    /// See-through solids keep their mesh kind; the renderer draws them one by one.
    translucent: Vec<(MeshKind, Instance)>,
    /// The meshes [`MeshKind::loaded`] counts in, shared with the view that loaded them;
    /// a renderer uploads them when it first sees them.
    meshes: Arc<[Mesh]>,
}

impl FrameContent {
    /// Empties the draw list; the loaded meshes stay.
    pub fn clear(&mut self) {
        self.opaque.iter_mut().for_each(Vec::clear);
        self.translucent.clear();
    }

    /// The meshes this frame's [`Solid::Mesh`] solids name.
    pub fn set_meshes(&mut self, meshes: &Arc<[Mesh]>) {
        if !Arc::ptr_eq(&self.meshes, meshes) {
            self.meshes = meshes.clone();
        }
    }

    pub fn meshes(&self) -> &Arc<[Mesh]> {
        &self.meshes
    }

    /// How many meshes the frame can draw, primitives first.
    pub fn mesh_count(&self) -> usize {
        MeshKind::PRIMITIVES + self.meshes.len()
    }

    /// Adds a solid at `pose`; opacity below 1 makes it see-through.
    pub fn solid(&mut self, pose: &Isometry3<f64>, solid: &Solid, colour: Rgba) {
        let (kind, scale) = solid.kind_and_scale();
        let instance = Instance::new(pose, &scale, colour);
        if colour[3] < 1.0 {
            self.translucent.push((kind, instance));
        } else {
            if self.opaque.len() <= kind.index() {
                self.opaque.resize_with(kind.index() + 1, Vec::new);
            }
            self.opaque[kind.index()].push(instance);
        }
    }

    /// A cylinder from `a` to `b` (coarse when `thin`); nothing when they coincide.
    pub fn rod(&mut self, a: &Point3<f64>, b: &Point3<f64>, radius: f64, thin: bool, colour: Rgba) {
        let d = b - a;
        let length = d.norm();
        if length < 1e-12 {
            return;
        }
        let pose = Isometry3::from_parts(nalgebra::center(a, b).coords.into(), z_onto(&d));
        let solid = match thin {
            true => Solid::Rod { radius, length },
            false => Solid::Cylinder { radius, length },
        };
        self.solid(&pose, &solid, colour);
    }

    pub fn sphere(&mut self, centre: &Point3<f64>, radius: f64, colour: Rgba) {
        let pose = Isometry3::translation(centre.x, centre.y, centre.z);
        self.solid(&pose, &Solid::Sphere { radius }, colour);
    }

    pub fn opaque(&self, kind: MeshKind) -> &[Instance] {
        self.opaque.get(kind.index()).map_or(&[], Vec::as_slice)
    }

    /// See-through instances in the order they were added.
    pub fn translucent(&self) -> &[(MeshKind, Instance)] {
        &self.translucent
    }

    /// See-through instances sorted far to near from `eye`, as blending needs.
    pub fn translucent_back_to_front(&mut self, eye: &Point3<f64>) -> &[(MeshKind, Instance)] {
        self.translucent.sort_by(|a, b| {
            let (da, db) = ((a.1.centre() - eye).norm(), (b.1.centre() - eye).norm());
            db.total_cmp(&da)
        });
        &self.translucent
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The model matrix moves the unit cylinder's end caps onto the rod's ends, and the
    /// normal matrix keeps the side's normals perpendicular to the rod.
    #[test]
    fn rods_span_their_end_points() {
        let (a, b) = (Point3::new(0.1, -0.2, 0.3), Point3::new(-0.4, 0.5, 0.2));
        let mut content = FrameContent::default();
        content.rod(&a, &b, 0.01, false, [1.0; 4]);
        let inst = content.opaque(MeshKind::CYLINDER)[0];
        let m = Matrix4::from_fn(|r, c| inst.model[c][r] as f64);
        let top = m * nalgebra::Vector4::new(0.0, 0.0, 0.5, 1.0);
        let bottom = m * nalgebra::Vector4::new(0.0, 0.0, -0.5, 1.0);
        assert!((top.xyz() - b.coords).norm() < 1e-6);
        assert!((bottom.xyz() - a.coords).norm() < 1e-6);
        let n = Matrix3::from_fn(|r, c| inst.normal[c][r] as f64);
        let side = n * Vector3::x();
        assert!(side.normalize().dot(&(b - a).normalize()).abs() < 1e-6);
    }
}
