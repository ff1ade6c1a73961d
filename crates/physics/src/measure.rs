//! What really happens at the port, measured on the twin's truth with Parry each period —
//! never fed to the controller.

use nalgebra::Point3;
use rapier3d_f64::parry::query::PointQuery;
use rapier3d_f64::parry::shape::Segment;

use crate::convert;

/// One period's measurement at the port.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PortMeasurement {
    /// Distance from the cannula's actual centre to the shaft axis (m).
    pub lateral_offset_m: f64,
    /// Shaft length beyond the cannula's centre (m).
    pub insertion_depth_m: f64,
    /// Contact force between the robot and the cannula (N).
    pub contact_force_n: f64,
    /// How far the cannula has moved from where it was placed (m).
    pub trocar_displacement_m: f64,
    /// The cannula's load on the body wall: force (N) and torque (N m) about the
    /// cannula's centre, in the cannula's frame (z along the port axis).
    pub wall_force_n: [f64; 3],
    pub wall_torque_n_m: [f64; 3],
}

/// Lateral offset and insertion depth of `centre` against the shaft segment start → end.
pub fn port_geometry(start: &Point3<f64>, end: &Point3<f64>, centre: &Point3<f64>) -> (f64, f64) {
    let shaft = Segment::new(convert::point(start), convert::point(end));
    let p = convert::point(centre);
    let projection = shaft.project_local_point(p, true).point;
    (
        (p - projection).length(),
        (convert::point(end) - projection).length(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offset_and_depth_against_closed_forms() {
        let (a, b) = (Point3::new(0.0, 0.0, 1.0), Point3::new(0.0, 0.0, 0.6));
        let (off, depth) = port_geometry(&a, &b, &Point3::new(0.003, -0.004, 0.7));
        assert!((off - 0.005).abs() < 1e-15 && (depth - 0.1).abs() < 1e-15);
        // Beyond the shaft end: distance to the end point, depth 0.
        let (off, depth) = port_geometry(&a, &b, &Point3::new(0.0, 0.03, 0.56));
        assert!((off - 0.05).abs() < 1e-12 && depth.abs() < 1e-15);
    }
}
