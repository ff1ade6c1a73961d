//! The gains of a joint's position-controlled motor, shared by both arm models.

/// Motor gains of one joint (rad-based units for revolute joints).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorGains {
    /// N m/rad (or N/m).
    pub stiffness: f64,
    /// N m s/rad (or N s/m).
    pub damping: f64,
    /// Largest motor torque (N m or N).
    pub max_force: f64,
}
