//! The tasks of tele-operated minimally invasive surgery, as SNS task pairs (J, ẋ)
//! (docs/SNS.md §3, paper eqs. (2)–(4)):
//!
//! - [`RcmTask`], priority 1: keep the instrument's straight shaft passing through the
//!   trocar. Two rows: the lateral offset at the port, in a plane orthogonal to the shaft.
//! - [`TipTask`], priority 2: move the tool tip with the surgeon's commanded twist (6 rows,
//!   or the 3 linear rows for translation-only input).
//!
//! Everything is in the robot base frame; the Jacobians are written into caller-owned
//! buffers, so evaluating a task each period allocates nothing.
//!
//! ```
//! use nalgebra::Point3;
//! use pivot_kinematics::Chain;
//! use pivot_tasks::RcmTask;
//!
//! let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/robots/gen3_7dof_instrument.urdf");
//! let chain = Chain::from_urdf_file(urdf, "base_link", "tool_tip_link")?;
//! let mut data = chain.new_data();
//! chain.forward_kinematics(&[0.0, 0.7, 0.0, 1.9, 0.0, 0.9, 0.0, 0.0, 0.0], &mut data)?;
//! let rcm = RcmTask::new(&chain, "shaft_start_link", "shaft_end_link", 10.0, 0.0)?;
//! // A trocar 1 mm beside the shaft's midpoint: the task sees that 1 mm across the shaft,
//! // 0.2 m from the shaft's end.
//! let at = |name: &str| data.link_pose(chain.link(name).unwrap()).translation.vector;
//! let (start, end) = (at("shaft_start_link"), at("shaft_end_link"));
//! let side = (end - start).cross(&nalgebra::Vector3::z()).normalize();
//! let trocar = Point3::from((start + end) / 2.0 + side * 1e-3);
//! let state = rcm.state(&data, &trocar);
//! assert!((state.error.norm() - 1e-3).abs() < 1e-12);
//! assert!(state.error.dot(&state.axis).abs() < 1e-12);
//! assert!((state.depth - 0.2).abs() < 1e-9);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod rcm;
mod rows;
mod tip;

pub use rcm::{RcmAccelerationGains, RcmState, RcmTask};
pub use rows::BiasedRows;
pub use tip::TipTask;

/// A named link is not on the chain the task was asked to use.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownFrame {
    pub role: &'static str,
    pub link: String,
}

impl std::fmt::Display for UnknownFrame {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the {} link \"{}\" is not on the chain",
            self.role, self.link
        )
    }
}

impl std::error::Error for UnknownFrame {}

pub(crate) fn find_link(
    chain: &pivot_kinematics::Chain,
    name: &str,
    role: &'static str,
) -> Result<pivot_kinematics::LinkId, UnknownFrame> {
    chain.link(name).ok_or_else(|| UnknownFrame {
        role,
        link: name.to_string(),
    })
}
