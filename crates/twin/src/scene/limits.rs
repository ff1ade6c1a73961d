//! The limits in force: the URDF's, the scene's default acceleration, per-joint overrides.

use pivot_kinematics::Chain;
use pivot_sns::JointLimits;

use super::locate::Locator;
use super::schema::SceneFile;
use super::SceneError;

/// Default acceleration limit when neither the joint nor the scene gives one (rad/s²).
pub const DEFAULT_ACCELERATION: f64 = 10.0;

/// URDF limits, then the scene's default acceleration, then per-joint overrides.
pub(super) fn joint_limits(
    chain: &Chain,
    file: &SceneFile,
    at: &Locator,
) -> Result<Vec<JointLimits>, SceneError> {
    let default_acc = file
        .limits
        .acceleration_rad_s2
        .unwrap_or(DEFAULT_ACCELERATION);
    let names: Vec<&str> = chain.joints().iter().map(|j| j.name.as_str()).collect();
    for name in file.limits.joints.keys() {
        if !names.contains(&name.as_str()) {
            return Err(at.error(
                &format!("limits.joints.{name}"),
                format!(
                    "no joint \"{name}\" on the chain; joints: {}",
                    names.join(", ")
                ),
            ));
        }
    }
    let mut out = Vec::with_capacity(chain.dof());
    for j in chain.joints() {
        let mut l = JointLimits {
            position_min: j.lower,
            position_max: j.upper,
            velocity_max: j.velocity,
            acceleration_max: default_acc,
        };
        let key = format!("limits.joints.{}", j.name);
        if let Some(o) = file.limits.joints.get(&j.name) {
            if let Some([lo, hi]) = o.position {
                l.position_min = lo;
                l.position_max = hi;
            }
            if let Some(v) = o.velocity {
                l.velocity_max = v;
            }
            if let Some(a) = o.acceleration {
                l.acceleration_max = a;
            }
        }
        if !(l.velocity_max.is_finite() && l.velocity_max > 0.0) {
            return Err(at.error(
                &format!("{key}.velocity"),
                format!(
                    "{}: velocity limit {} must be positive (the URDF gives none?)",
                    j.name,
                    super::checks::readable(l.velocity_max)
                ),
            ));
        }
        l.validate()
            .map_err(|m| at.error(&key, format!("{}: {m}", j.name)))?;
        if !l.acceleration_max.is_finite() {
            return Err(at.error(&key, format!("{}: acceleration must be finite", j.name)));
        }
        out.push(l);
    }
    Ok(out)
}
