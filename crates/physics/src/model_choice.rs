//! The physics plant's model choices: who simulates the arm's dynamics, and who its
//! contacts with the cannula.

/// How the arm's dynamics are simulated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ArmModel {
    /// Pivot's joint-space dynamics ([`crate::ArmDynamics`]: mass matrix, velocity-product
    /// and gravity forces of the chain, motors implicit in stiffness and damping), the
    /// links kinematic bodies in Rapier that the cannula meets; the contact forces act on
    /// the arm one step later. About 1.5× faster a period than the multibody; the motors'
    /// implicit law is solved exactly, so the joints track their command 25–40× more
    /// closely than the multibody's one solver iteration lets them.
    JointSpace,
    /// Rapier's multibody: its joint-space mass matrix rebuilt every step, the motors as
    /// constraints of its solver (one iteration: the joints lag about one period).
    #[default]
    Multibody,
}

/// Who solves the contacts of the joint-space arm's links with the cannula.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ContactModel {
    /// Rapier's step: its contact solver, the cannula its dynamic body.
    #[default]
    Rapier,
    /// Pivot's (`free_body_contact`): Parry's contacts solved on the cannula alone, the
    /// cannula integrated by pivot, no Rapier step. Joint-space arm only.
    Pivot,
}
