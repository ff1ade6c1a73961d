//! Scene keys that name a physics model (`physics.arm`, `physics.contact`), as the scene
//! file spells them, and the library values they mean. (The controller's policies are read
//! as `pivot_control` names them.)

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, JsonSchema, PartialEq, Eq)]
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

#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, JsonSchema, PartialEq, Eq)]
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
