//! pivot-render's tests, one module per subject in a single test binary.

mod mesh_files;
mod pixels;
mod urdf_meshes;
mod video;
