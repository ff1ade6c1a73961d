//! The robot description read once from a URDF: what each link and joint carries, against
//! the values written in a small URDF (its inertia rotated by hand), and the chain inside
//! it being the one `Chain::from_urdf_str` gives.

use nalgebra::{Matrix3, Rotation3, Vector3};
use pivot_kinematics::{Chain, JointMotion, RobotDescription, Shape};

const URDF: &str = r#"<?xml version="1.0"?>
<robot name="probe">
  <material name="blue"><color rgba="0 0 1 1"/></material>
  <link name="base">
    <visual><geometry><box size="0.1 0.2 0.3"/></geometry><material name="blue"/></visual>
  </link>
  <link name="arm">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 1.5707963267948966"/>
      <mass value="2.0"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="2" iyz="0" izz="3"/>
    </inertial>
    <collision><geometry><cylinder radius="0.05" length="0.4"/></geometry></collision>
    <collision><geometry><mesh filename="arm.stl" scale="0.001 0.001 0.002"/></geometry></collision>
    <visual>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <geometry><capsule radius="0.02" length="0.3"/></geometry>
      <material name="own"><color rgba="1 0.5 0 1"/></material>
    </visual>
  </link>
  <link name="flange"/>
  <link name="slider"><visual><geometry><sphere radius="0.01"/></geometry></visual></link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 2"/>
    <limit lower="-1" upper="1" velocity="1" effort="40"/>
  </joint>
  <joint name="mount" type="fixed">
    <parent link="arm"/><child link="flange"/><origin xyz="0 0 0.4" rpy="0 0 0"/>
  </joint>
  <joint name="j2" type="prismatic">
    <parent link="flange"/><child link="slider"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.2" velocity="0.1" effort="7"/>
  </joint>
</robot>
"#;

#[test]
fn links_and_joints_carry_what_the_urdf_writes() {
    let d = RobotDescription::from_urdf_str(URDF, "probe.urdf", "base", "slider").unwrap();
    let names: Vec<&str> = d.links.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(names, ["base", "arm", "flange", "slider"]);
    assert_eq!(d.joints.len(), 3);
    let kinds: Vec<JointMotion> = d.joints.iter().map(|j| j.motion).collect();
    assert_eq!(
        kinds,
        [
            JointMotion::Revolute,
            JointMotion::Fixed,
            JointMotion::Prismatic
        ]
    );
    assert_eq!(d.joints[0].axis, Vector3::z());
    assert_eq!((d.joints[0].effort, d.joints[2].effort), (40.0, 7.0));
    // The limit line of j1 is where its <limit> is written.
    let line = URDF
        .lines()
        .position(|l| l.contains("effort=\"40\""))
        .unwrap()
        + 1;
    assert_eq!(d.joints[0].limit_line, Some(line));
    let moving: Vec<&str> = d.moving_joints().map(|(_, j)| j.name.as_str()).collect();
    assert_eq!(moving, ["j1", "j2"]);

    // The inertia turned by the origin's 90° yaw: x and y swap.
    let arm = &d.links[1];
    let m = arm.inertial.as_ref().unwrap();
    assert_eq!(m.mass_kg, 2.0);
    assert!((m.com.coords - Vector3::new(0.1, 0.0, 0.0)).norm() < 1e-15);
    let r = Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
    let want =
        r.matrix() * Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 3.0)) * r.matrix().transpose();
    assert!((m.inertia - want).amax() < 1e-12, "{}", m.inertia);
    assert!((m.inertia - Matrix3::from_diagonal(&Vector3::new(2.0, 1.0, 3.0))).amax() < 1e-12);
    assert!(d.links[2].inertial.is_none(), "a massless link");

    assert_eq!(arm.collisions.len(), 2);
    assert_eq!(
        arm.collisions[0].1,
        Shape::Cylinder {
            radius: 0.05,
            length: 0.4
        }
    );
    assert_eq!(
        arm.collisions[1].1,
        Shape::Mesh {
            filename: "arm.stl".into(),
            scale: nalgebra::Vector3::new(0.001, 0.001, 0.002),
        }
    );
    // Colours: the visual's own, a named material's, none.
    assert_eq!(arm.visuals[0].rgba, Some([1.0, 0.5, 0.0, 1.0]));
    assert_eq!(
        arm.visuals[0].shape,
        Shape::Capsule {
            radius: 0.02,
            length: 0.3
        }
    );
    assert!((arm.visuals[0].origin.translation.vector.z - 0.2).abs() < 1e-15);
    assert_eq!(d.links[0].visuals[0].rgba, Some([0.0, 0.0, 1.0, 1.0]));
    assert_eq!(d.links[3].visuals[0].rgba, None);
    // The file's order of the links (base, arm, flange, slider as written).
    let order: Vec<usize> = d.links.iter().map(|l| l.urdf_order).collect();
    assert_eq!(order, [0, 1, 2, 3]);

    // The chain inside is the one the chain reader gives.
    let chain = Chain::from_urdf_str(URDF, "probe.urdf", "base", "slider").unwrap();
    assert_eq!(d.chain.dof(), chain.dof());
    assert_eq!(d.chain.link_names(), chain.link_names());
    let (mut a, mut b) = (d.chain.new_data(), chain.new_data());
    d.chain.forward_kinematics(&[0.3, 0.1], &mut a).unwrap();
    chain.forward_kinematics(&[0.3, 0.1], &mut b).unwrap();
    let tip = chain.tip();
    assert_eq!(a.link_pose(tip), b.link_pose(tip));
}

#[test]
fn a_bad_urdf_is_refused_as_the_chain_reader_refuses_it() {
    let bad = URDF.replace("effort=\"40\"", "effort=\"x\"");
    let d = RobotDescription::from_urdf_str(&bad, "probe.urdf", "base", "slider").unwrap_err();
    let c = Chain::from_urdf_str(&bad, "probe.urdf", "base", "slider").unwrap_err();
    assert_eq!(d.to_string(), c.to_string());
    assert!(d.to_string().contains("probe.urdf"), "{d}");
}

/// A joint to a link the URDF never defines used to panic the description reader (it looked
/// the link up for its inertia): it is refused, naming the joint and the link.
#[test]
fn a_chain_through_an_undefined_link_is_refused_not_a_panic() {
    for (ghost, joint, link) in [
        (URDF.replace("<link name=\"flange\"/>", ""), "j2", "flange"),
        (
            URDF.replace("<link name=\"arm\">", "<link name=\"arm_unused\">"),
            "mount",
            "arm",
        ),
    ] {
        let err =
            RobotDescription::from_urdf_str(&ghost, "ghost.urdf", "base", "slider").unwrap_err();
        let text = err.to_string();
        assert!(text.contains(joint) && text.contains(link), "{text}");
        assert!(Chain::from_urdf_str(&ghost, "ghost.urdf", "base", "slider").is_err());
    }
}
