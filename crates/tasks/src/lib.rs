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

mod rcm;
mod tip;

pub use rcm::{RcmAccelerationGains, RcmState, RcmTask};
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
