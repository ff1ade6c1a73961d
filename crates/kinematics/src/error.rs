use std::path::PathBuf;

/// Why a chain could not be built. Every variant names the file it came from.
#[derive(Debug, thiserror::Error)]
pub enum KinematicsError {
    #[error("{}: cannot read: {source}", file.display())]
    Io {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}{}: not a valid URDF: {message}", file.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
    Parse {
        file: PathBuf,
        /// 1-based line of the fault, where it could be located.
        line: Option<usize>,
        message: String,
    },
    #[error("{}: no link named \"{link}\" (the {role} link); links in this file: {known}", file.display())]
    UnknownLink {
        file: PathBuf,
        link: String,
        role: &'static str,
        known: String,
    },
    #[error("{}: no chain from base link \"{base}\" down to tip link \"{tip}\": {detail}", file.display())]
    NoPath {
        file: PathBuf,
        base: String,
        tip: String,
        detail: String,
    },
    #[error("{}: joint \"{joint}\": unsupported joint type \"{kind}\" (supported: revolute, continuous, prismatic, fixed)", file.display())]
    UnsupportedJoint {
        file: PathBuf,
        joint: String,
        kind: String,
    },
    #[error("{}: joint \"{joint}\": {detail}", file.display())]
    InvalidJoint {
        file: PathBuf,
        joint: String,
        detail: String,
    },
    #[error("joint vector has {got} entries, the chain has {expected} joints")]
    DofMismatch { expected: usize, got: usize },
    #[error("joint {index} is not finite ({value})")]
    NonFinite { index: usize, value: f64 },
}
