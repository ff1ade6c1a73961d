//! The ROS 2 message definitions the recording's channels use, in the `ros2msg` form
//! MCAP readers expect: the message's fields, then each type it uses after a line of 80
//! `=` and `MSG: package/Type`. Field lists are ROS 2's public interfaces (Humble), every type named with its package.

const SEPARATOR: &str =
    "================================================================================\n";

const TIME: &str = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";
const DURATION: &str = "MSG: builtin_interfaces/Duration\nint32 sec\nuint32 nanosec\n";
const HEADER: &str = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n";
const VECTOR3: &str = "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n";
const POINT: &str = "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n";
const QUATERNION: &str =
    "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n";
const TRANSFORM: &str =
    "MSG: geometry_msgs/Transform\ngeometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n";
const TRANSFORM_STAMPED: &str = "MSG: geometry_msgs/TransformStamped\nstd_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n";
const TWIST: &str =
    "MSG: geometry_msgs/Twist\ngeometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n";
const POSE: &str =
    "MSG: geometry_msgs/Pose\ngeometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n";
const WRENCH: &str =
    "MSG: geometry_msgs/Wrench\ngeometry_msgs/Vector3 force\ngeometry_msgs/Vector3 torque\n";
const COLOR: &str = "MSG: std_msgs/ColorRGBA\nfloat32 r\nfloat32 g\nfloat32 b\nfloat32 a\n";
const MARKER: &str = "MSG: visualization_msgs/Marker\nint32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\nint32 ADD=0\nstd_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\ngeometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\nbuiltin_interfaces/Duration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\nstring text\nstring mesh_resource\nbool mesh_use_embedded_materials\n";

/// A message type: its ROS 2 name and its full definition.
#[derive(Clone, Copy, Debug)]
pub struct Schema {
    pub name: &'static str,
    /// The message's own fields (the first block of the definition).
    pub fields: &'static str,
    /// The blocks of the types it uses, each starting `MSG: `.
    pub uses: &'static [&'static str],
}

impl Schema {
    /// The definition as MCAP's `ros2msg` encoding stores it.
    pub fn text(&self) -> String {
        let mut text = self.fields.to_string();
        for block in self.uses {
            text.push_str(SEPARATOR);
            text.push_str(block);
        }
        text
    }
}

pub const STRING: Schema = Schema {
    name: "std_msgs/msg/String",
    fields: "string data\n",
    uses: &[],
};

pub const JOINT_STATE: Schema = Schema {
    name: "sensor_msgs/msg/JointState",
    fields: "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
    uses: &[HEADER, TIME],
};

pub const TF_MESSAGE: Schema = Schema {
    name: "tf2_msgs/msg/TFMessage",
    fields: "geometry_msgs/TransformStamped[] transforms\n",
    uses: &[
        TRANSFORM_STAMPED,
        HEADER,
        TIME,
        TRANSFORM,
        VECTOR3,
        QUATERNION,
    ],
};

pub const TWIST_STAMPED: Schema = Schema {
    name: "geometry_msgs/msg/TwistStamped",
    fields: "std_msgs/Header header\ngeometry_msgs/Twist twist\n",
    uses: &[HEADER, TIME, TWIST, VECTOR3],
};

pub const MARKER_ARRAY: Schema = Schema {
    name: "visualization_msgs/msg/MarkerArray",
    fields: "visualization_msgs/Marker[] markers\n",
    uses: &[
        MARKER, HEADER, TIME, POSE, POINT, QUATERNION, VECTOR3, COLOR, DURATION,
    ],
};

pub const WRENCH_STAMPED: Schema = Schema {
    name: "geometry_msgs/msg/WrenchStamped",
    fields: "std_msgs/Header header\ngeometry_msgs/Wrench wrench\n",
    uses: &[HEADER, TIME, WRENCH, VECTOR3],
};

/// pivot's own record of a period: log.csv's row as a typed ROS 2 message, so that a
/// bag reader (rosbags, `ros2 bag`) takes the whole file and a plot panel every field.
pub const PERIOD: Schema = Schema {
    name: "pivot_msgs/msg/Period",
    fields: include_str!("Period.msg"),
    uses: &[HEADER, TIME],
};

/// A safety event's start or end.
pub const EVENT: Schema = Schema {
    name: "pivot_msgs/msg/Event",
    fields: include_str!("Event.msg"),
    uses: &[HEADER, TIME],
};
