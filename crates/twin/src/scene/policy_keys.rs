//! Scene keys that name a policy or a model (`controller.tip_infeasible`,
//! `controller.estop`, `physics.arm`, `physics.contact`), as the scene file spells them, and the library
//! values they mean.

use serde::Deserialize;

#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum TipInfeasibleKey {
    #[default]
    Stop,
    Closest,
    Release,
}

impl From<TipInfeasibleKey> for pivot_control::TipInfeasible {
    fn from(k: TipInfeasibleKey) -> Self {
        match k {
            TipInfeasibleKey::Stop => Self::Stop,
            TipInfeasibleKey::Closest => Self::Closest,
            TipInfeasibleKey::Release => Self::Release,
        }
    }
}

#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum EstopKey {
    #[default]
    OnPath,
    PerJoint,
}

impl From<EstopKey> for pivot_control::EstopKind {
    fn from(k: EstopKey) -> Self {
        match k {
            EstopKey::OnPath => Self::OnPath,
            EstopKey::PerJoint => Self::PerJoint,
        }
    }
}

#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum VelocityFeedbackKey {
    #[default]
    Command,
    Measured,
}

impl From<VelocityFeedbackKey> for pivot_control::VelocityFeedback {
    fn from(k: VelocityFeedbackKey) -> Self {
        match k {
            VelocityFeedbackKey::Command => Self::Command,
            VelocityFeedbackKey::Measured => Self::Measured,
        }
    }
}

#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ArmModelKey {
    JointSpace,
    #[default]
    Multibody,
}

impl From<ArmModelKey> for pivot_physics::ArmModel {
    fn from(k: ArmModelKey) -> Self {
        match k {
            ArmModelKey::JointSpace => Self::JointSpace,
            ArmModelKey::Multibody => Self::Multibody,
        }
    }
}

#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ContactModelKey {
    #[default]
    Rapier,
    Pivot,
}

impl From<ContactModelKey> for pivot_physics::ContactModel {
    fn from(k: ContactModelKey) -> Self {
        match k {
            ContactModelKey::Rapier => Self::Rapier,
            ContactModelKey::Pivot => Self::Pivot,
        }
    }
}

/// Acceleration level: `"extended"` (Algorithm 1) or `"original"` (eqs. (5)–(6)).
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum AccelerationBox {
    #[default]
    Extended,
    Original,
}
