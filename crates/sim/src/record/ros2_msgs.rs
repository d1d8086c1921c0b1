//! The ROS 2 messages the recorder writes, as serde structs serialised to CDR by
//! `cdr-encoding`, and their `ros2msg` schema texts.
//!
//! Field order and types follow the ROS 2 Humble / Jazzy interface definitions
//! (`std_msgs`, `builtin_interfaces`, `geometry_msgs`, `sensor_msgs`, `tf2_msgs`,
//! `trajectory_msgs`, `visualization_msgs`); the CDR layout is the field order, so the
//! structs must not be reordered. The schema texts are built by [`schema_text`] in the layout
//! the MCAP registry specifies for `ros2msg`: the top-level definition, then every
//! dependency (depth first, each once) after a line of 80 `=` and `MSG: pkg/Type`.

use serde::{Deserialize, Serialize};

/// `builtin_interfaces/msg/Time`: seconds and nanoseconds since the recording's clock start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Time {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds, `0..1e9`.
    pub nanosec: u32,
}

impl Time {
    /// The time `ns` nanoseconds after zero (saturating at `i32::MAX` seconds).
    pub fn from_ns(ns: u64) -> Self {
        Self {
            sec: i32::try_from(ns / 1_000_000_000).unwrap_or(i32::MAX),
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// `builtin_interfaces/msg/Duration` (same layout as [`Time`]).
pub type Duration = Time;

/// `std_msgs/msg/Header`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Header {
    /// Time stamp.
    pub stamp: Time,
    /// Frame the data is in.
    pub frame_id: String,
}

/// `std_msgs/msg/String`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct StringMsg {
    /// The text.
    pub data: String,
}

/// `sensor_msgs/msg/JointState`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointState {
    /// Stamp and (empty) frame.
    pub header: Header,
    /// Joint names.
    pub name: Vec<String>,
    /// Joint positions, rad.
    pub position: Vec<f64>,
    /// Joint velocities, rad/s.
    pub velocity: Vec<f64>,
    /// Joint efforts (empty: not recorded).
    pub effort: Vec<f64>,
}

/// `geometry_msgs/msg/Vector3` (also the layout of `geometry_msgs/msg/Point`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// `geometry_msgs/msg/Point`, metres.
pub type Point = Vector3;

/// `geometry_msgs/msg/Quaternion`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// `geometry_msgs/msg/Transform`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Transform {
    /// Translation, m.
    pub translation: Vector3,
    /// Rotation.
    pub rotation: Quaternion,
}

/// `geometry_msgs/msg/Pose`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    /// Position, m.
    pub position: Point,
    /// Orientation.
    pub orientation: Quaternion,
}

/// `geometry_msgs/msg/TransformStamped`: `header.frame_id → child_frame_id`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TransformStamped {
    /// Stamp and parent frame.
    pub header: Header,
    /// Child frame.
    pub child_frame_id: String,
    /// Parent → child.
    pub transform: Transform,
}

/// `tf2_msgs/msg/TFMessage`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TfMessage {
    /// The transforms.
    pub transforms: Vec<TransformStamped>,
}

/// `trajectory_msgs/msg/JointTrajectoryPoint`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointTrajectoryPoint {
    /// Joint positions, rad.
    pub positions: Vec<f64>,
    /// Joint velocities, rad/s.
    pub velocities: Vec<f64>,
    /// Joint accelerations, rad/s² (empty: not given).
    pub accelerations: Vec<f64>,
    /// Efforts (empty).
    pub effort: Vec<f64>,
    /// Time of this point after the trajectory's start.
    pub time_from_start: Duration,
}

/// `trajectory_msgs/msg/JointTrajectory`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointTrajectory {
    /// Stamp (zero: start now) and frame.
    pub header: Header,
    /// Joint names, parallel to each point's values.
    pub joint_names: Vec<String>,
    /// The timed points.
    pub points: Vec<JointTrajectoryPoint>,
}

/// `std_msgs/msg/ColorRGBA`, components in `[0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ColorRgba {
    /// Red.
    pub r: f32,
    /// Green.
    pub g: f32,
    /// Blue.
    pub b: f32,
    /// Alpha (opacity).
    pub a: f32,
}

/// `sensor_msgs/msg/CompressedImage` (only as the unused `Marker::texture`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CompressedImage {
    /// Header.
    pub header: Header,
    /// Image format.
    pub format: String,
    /// Image bytes.
    pub data: Vec<u8>,
}

/// `visualization_msgs/msg/UVCoordinate`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct UvCoordinate {
    /// u.
    pub u: f32,
    /// v.
    pub v: f32,
}

/// `visualization_msgs/msg/MeshFile`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MeshFile {
    /// File name.
    pub filename: String,
    /// File bytes.
    pub data: Vec<u8>,
}

/// `visualization_msgs/msg/Marker` (the Humble / Jazzy layout, with texture and mesh file).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Marker {
    /// Stamp and frame of `pose` and `points`.
    pub header: Header,
    /// Namespace.
    pub ns: String,
    /// Id, unique within `ns`.
    pub id: i32,
    /// Shape (`Marker::CUBE`, ...).
    #[serde(rename = "type")]
    pub kind: i32,
    /// `Marker::ADD`, ...
    pub action: i32,
    /// Pose of the shape in `header.frame_id`.
    pub pose: Pose,
    /// Size, m (meaning depends on `kind`).
    pub scale: Vector3,
    /// Colour.
    pub color: ColorRgba,
    /// Lifetime (zero: forever).
    pub lifetime: Duration,
    /// Re-transform with the frame every time.
    pub frame_locked: bool,
    /// Points of line strips and lists, m.
    pub points: Vec<Point>,
    /// Per-point colours (empty: `color`).
    pub colors: Vec<ColorRgba>,
    /// Texture resource (unused).
    pub texture_resource: String,
    /// Texture (unused).
    pub texture: CompressedImage,
    /// Texture coordinates (unused).
    pub uv_coordinates: Vec<UvCoordinate>,
    /// Text of `TEXT_VIEW_FACING`.
    pub text: String,
    /// Mesh resource (unused).
    pub mesh_resource: String,
    /// Mesh file (unused).
    pub mesh_file: MeshFile,
    /// Use the mesh's materials (unused).
    pub mesh_use_embedded_materials: bool,
}

impl Marker {
    /// `type`: a box, `scale` = full size.
    pub const CUBE: i32 = 1;
    /// `type`: a sphere / ellipsoid, `scale` = diameters.
    pub const SPHERE: i32 = 2;
    /// `type`: a cylinder along z, `scale` = (diameter, diameter, height).
    pub const CYLINDER: i32 = 3;
    /// `type`: a polyline through `points`, `scale.x` = line width.
    pub const LINE_STRIP: i32 = 4;
    /// `type`: triangles, three `points` each, in the marker's pose.
    pub const TRIANGLE_LIST: i32 = 11;
    /// `action`: add or replace.
    pub const ADD: i32 = 0;
}

/// `visualization_msgs/msg/MarkerArray`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MarkerArray {
    /// The markers.
    pub markers: Vec<Marker>,
}

/// One message definition: its full name (`pkg/msg/Type`), its `.msg` body (fields and
/// constants, one per line) and the definitions its fields use.
struct MsgDef {
    name: &'static str,
    body: &'static str,
    deps: &'static [&'static MsgDef],
}

const TIME: MsgDef = MsgDef {
    name: "builtin_interfaces/msg/Time",
    body: "int32 sec\nuint32 nanosec\n",
    deps: &[],
};
const DURATION: MsgDef = MsgDef {
    name: "builtin_interfaces/msg/Duration",
    body: "int32 sec\nuint32 nanosec\n",
    deps: &[],
};
const HEADER: MsgDef = MsgDef {
    name: "std_msgs/msg/Header",
    body: "builtin_interfaces/Time stamp\nstring frame_id\n",
    deps: &[&TIME],
};
const STRING: MsgDef = MsgDef {
    name: "std_msgs/msg/String",
    body: "string data\n",
    deps: &[],
};
const COLOR_RGBA: MsgDef = MsgDef {
    name: "std_msgs/msg/ColorRGBA",
    body: "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n",
    deps: &[],
};
const JOINT_STATE: MsgDef = MsgDef {
    name: "sensor_msgs/msg/JointState",
    body: "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
    deps: &[&HEADER],
};
const COMPRESSED_IMAGE: MsgDef = MsgDef {
    name: "sensor_msgs/msg/CompressedImage",
    body: "std_msgs/Header header\nstring format\nuint8[] data\n",
    deps: &[&HEADER],
};
const VECTOR3: MsgDef = MsgDef {
    name: "geometry_msgs/msg/Vector3",
    body: "float64 x\nfloat64 y\nfloat64 z\n",
    deps: &[],
};
const POINT: MsgDef = MsgDef {
    name: "geometry_msgs/msg/Point",
    body: "float64 x\nfloat64 y\nfloat64 z\n",
    deps: &[],
};
const QUATERNION: MsgDef = MsgDef {
    name: "geometry_msgs/msg/Quaternion",
    body: "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n",
    deps: &[],
};
const POSE: MsgDef = MsgDef {
    name: "geometry_msgs/msg/Pose",
    body: "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
    deps: &[&POINT, &QUATERNION],
};
const TRANSFORM: MsgDef = MsgDef {
    name: "geometry_msgs/msg/Transform",
    body: "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n",
    deps: &[&VECTOR3, &QUATERNION],
};
const TRANSFORM_STAMPED: MsgDef = MsgDef {
    name: "geometry_msgs/msg/TransformStamped",
    body: "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n",
    deps: &[&HEADER, &TRANSFORM],
};
const TF_MESSAGE: MsgDef = MsgDef {
    name: "tf2_msgs/msg/TFMessage",
    body: "geometry_msgs/TransformStamped[] transforms\n",
    deps: &[&TRANSFORM_STAMPED],
};
const JOINT_TRAJECTORY_POINT: MsgDef = MsgDef {
    name: "trajectory_msgs/msg/JointTrajectoryPoint",
    body: "float64[] positions\nfloat64[] velocities\nfloat64[] accelerations\nfloat64[] effort\nbuiltin_interfaces/Duration time_from_start\n",
    deps: &[&DURATION],
};
const JOINT_TRAJECTORY: MsgDef = MsgDef {
    name: "trajectory_msgs/msg/JointTrajectory",
    body: "std_msgs/Header header\nstring[] joint_names\ntrajectory_msgs/JointTrajectoryPoint[] points\n",
    deps: &[&HEADER, &JOINT_TRAJECTORY_POINT],
};
const UV_COORDINATE: MsgDef = MsgDef {
    name: "visualization_msgs/msg/UVCoordinate",
    body: "float32 u\nfloat32 v\n",
    deps: &[],
};
const MESH_FILE: MsgDef = MsgDef {
    name: "visualization_msgs/msg/MeshFile",
    body: "string filename\nuint8[] data\n",
    deps: &[],
};
const MARKER: MsgDef = MsgDef {
    name: "visualization_msgs/msg/Marker",
    body: "int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\n\
int32 LINE_LIST=5\nint32 CUBE_LIST=6\nint32 SPHERE_LIST=7\nint32 POINTS=8\n\
int32 TEXT_VIEW_FACING=9\nint32 MESH_RESOURCE=10\nint32 TRIANGLE_LIST=11\nint32 ARROW_STRIP=12\n\
int32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\nint32 DELETEALL=3\n\
std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\n\
geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\n\
builtin_interfaces/Duration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\n\
std_msgs/ColorRGBA[] colors\nstring texture_resource\nsensor_msgs/CompressedImage texture\n\
visualization_msgs/UVCoordinate[] uv_coordinates\nstring text\nstring mesh_resource\n\
visualization_msgs/MeshFile mesh_file\nbool mesh_use_embedded_materials\n",
    deps: &[
        &HEADER,
        &POSE,
        &VECTOR3,
        &COLOR_RGBA,
        &DURATION,
        &POINT,
        &COMPRESSED_IMAGE,
        &UV_COORDINATE,
        &MESH_FILE,
    ],
};
const MARKER_ARRAY: MsgDef = MsgDef {
    name: "visualization_msgs/msg/MarkerArray",
    body: "visualization_msgs/Marker[] markers\n",
    deps: &[&MARKER],
};

/// The message types the recorder writes (schema names as in the MCAP `ros2` profile).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MsgType {
    /// `std_msgs/msg/String`.
    String,
    /// `sensor_msgs/msg/JointState`.
    JointState,
    /// `tf2_msgs/msg/TFMessage`.
    TfMessage,
    /// `trajectory_msgs/msg/JointTrajectory`.
    JointTrajectory,
    /// `visualization_msgs/msg/MarkerArray`.
    MarkerArray,
}

impl MsgType {
    /// Every type, in a fixed order.
    pub const ALL: [MsgType; 5] = [
        MsgType::String,
        MsgType::JointState,
        MsgType::TfMessage,
        MsgType::JointTrajectory,
        MsgType::MarkerArray,
    ];

    fn def(self) -> &'static MsgDef {
        match self {
            Self::String => &STRING,
            Self::JointState => &JOINT_STATE,
            Self::TfMessage => &TF_MESSAGE,
            Self::JointTrajectory => &JOINT_TRAJECTORY,
            Self::MarkerArray => &MARKER_ARRAY,
        }
    }

    /// The schema name, `pkg/msg/Type`.
    pub fn name(self) -> &'static str {
        self.def().name
    }
}

/// `pkg/msg/Type` → `pkg/Type`, the form used inside `.msg` texts.
fn short_name(full: &str) -> String {
    full.replacen("/msg/", "/", 1)
}

fn collect<'a>(def: &'a MsgDef, seen: &mut Vec<&'a str>, out: &mut Vec<&'a MsgDef>) {
    for d in def.deps {
        if !seen.contains(&d.name) {
            seen.push(d.name);
            out.push(*d);
            collect(d, seen, out);
        }
    }
}

/// The `ros2msg` schema text of `ty`: its definition, then each dependency (depth first, in
/// field order, each once) after a line of 80 `=` and `MSG: pkg/Type`.
pub fn schema_text(ty: MsgType) -> String {
    let def = ty.def();
    let mut seen = vec![def.name];
    let mut deps = Vec::new();
    collect(def, &mut seen, &mut deps);
    let mut s = def.body.to_string();
    for d in deps {
        s.push_str(&"=".repeat(80));
        s.push_str("\nMSG: ");
        s.push_str(&short_name(d.name));
        s.push('\n');
        s.push_str(d.body);
    }
    s
}

/// The 4-byte encapsulation header of a little-endian plain-CDR payload (`CDR_LE`).
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Serialises `msg` as a ROS 2 CDR payload: the `CDR_LE` header, then the little-endian CDR
/// of the fields (alignment counted from after the header, as ROS 2 does).
pub fn to_cdr<T: Serialize>(msg: &T) -> Result<Vec<u8>, cdr_encoding::Error> {
    let mut out = Vec::new();
    to_cdr_into(&mut out, msg)?;
    Ok(out)
}

/// [`to_cdr`] into `out` (cleared first), so that a recorder reuses one buffer.
pub fn to_cdr_into<T: Serialize>(out: &mut Vec<u8>, msg: &T) -> Result<(), cdr_encoding::Error> {
    out.clear();
    out.extend_from_slice(&CDR_LE_HEADER);
    cdr_encoding::to_writer::<T, byteorder::LittleEndian, _>(out, msg)
}

/// Borrowing twins of the messages the recorder writes per sample, serialised to the same CDR
/// bytes as the owning structs (serde writes a `&str` as a `String` and a slice as a `Vec`),
/// without cloning the joint and frame names for every message.
pub(crate) mod borrowed {
    use super::{Time, Transform};
    use serde::Serialize;

    /// `std_msgs/msg/Header`.
    #[derive(Serialize)]
    pub(crate) struct Header<'a> {
        pub stamp: Time,
        pub frame_id: &'a str,
    }

    /// `sensor_msgs/msg/JointState`.
    #[derive(Serialize)]
    pub(crate) struct JointState<'a> {
        pub header: Header<'a>,
        pub name: &'a [String],
        pub position: &'a [f64],
        pub velocity: &'a [f64],
        pub effort: &'a [f64],
    }

    /// `geometry_msgs/msg/TransformStamped`.
    #[derive(Serialize)]
    pub(crate) struct TransformStamped<'a> {
        pub header: Header<'a>,
        pub child_frame_id: &'a str,
        pub transform: Transform,
    }

    /// `tf2_msgs/msg/TFMessage`.
    #[derive(Serialize)]
    pub(crate) struct TfMessage<'a> {
        pub transforms: &'a [TransformStamped<'a>],
    }
}

/// Parses a ROS 2 CDR payload written by [`to_cdr`] (little-endian only).
pub fn from_cdr<T: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<T, String> {
    match bytes {
        [0x00, 0x01, _, _, rest @ ..] => {
            cdr_encoding::from_bytes::<T, byteorder::LittleEndian>(rest)
                .map(|(v, _)| v)
                .map_err(|e| e.to_string())
        }
        _ => Err("not a little-endian CDR payload (encapsulation header 00 01)".into()),
    }
}
