//! `visualization_msgs`: RViz markers, in the full Humble/Jazzy layout.

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Duration;
use crate::cdr::{ros_bytes, ros_message, ros_string};
use crate::geometry_msgs::{Point, Pose, Vector3};
use crate::sensor_msgs::CompressedImage;
use crate::std_msgs::{ColorRGBA, Header};

/// `visualization_msgs/msg/UVCoordinate`: a texture coordinate.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct UVCoordinate {
    /// Horizontal position, as a fraction of the texture's width in `[0, 1]`.
    pub u: f32,
    /// Vertical position, as a fraction of the texture's height in `[0, 1]`.
    pub v: f32,
}
ros_message!(UVCoordinate, "visualization_msgs", "UVCoordinate");

/// `visualization_msgs/msg/MeshFile`: a mesh sent inline (`filename` gives its format).
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct MeshFile {
    /// The file's name, for debugging and for its extension, which picks the parser.
    #[serde(with = "ros_string")]
    pub filename: String,
    /// The raw text or binary contents of the mesh file.
    #[serde(with = "ros_bytes")]
    pub data: Vec<u8>,
}
ros_message!(MeshFile, "visualization_msgs", "MeshFile");

/// `visualization_msgs/msg/Marker`: one shape for RViz.
///
/// ```
/// use rung_msgs::visualization_msgs::Marker;
/// let m = Marker { ns: "rung".into(), type_: Marker::CYLINDER, action: Marker::ADD, ..Default::default() };
/// assert_eq!(m.pose.orientation.w, 1.0);
/// ```
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Marker {
    /// The marker's time and the frame `pose` is expressed in.
    pub header: Header,
    /// Namespace; with `id`, the marker's unique name.
    #[serde(with = "ros_string")]
    pub ns: String,
    /// Identifier within `ns`, to modify or delete the marker later.
    pub id: i32,
    /// The shape: [`Marker::ARROW`] ... [`Marker::TRIANGLE_LIST`].
    #[serde(rename = "type")]
    pub type_: i32,
    /// [`Marker::ADD`], [`Marker::DELETE`] or [`Marker::DELETEALL`].
    pub action: i32,
    /// The shape's pose in `header.frame_id`.
    pub pose: Pose,
    /// The shape's size, m (for a cylinder: x and y the diameters, z the height).
    pub scale: Vector3,
    /// The shape's colour, components in `[0, 1]`.
    pub color: ColorRGBA,
    /// How long the marker lasts before RViz deletes it. Zero: forever.
    pub lifetime: Duration,
    /// True to re-transform the marker into its frame at every time step.
    pub frame_locked: bool,
    /// Points of the list and strip types (`POINTS`, `LINE_STRIP`, ...), in `pose`'s frame, m.
    pub points: Vec<Point>,
    /// Per-point colours for those types: empty, or as many as `points`.
    pub colors: Vec<ColorRGBA>,
    /// A texture file as a resource-retriever URI, or `embedded://name` for `texture`.
    #[serde(with = "ros_string")]
    pub texture_resource: String,
    /// The texture image, used when `texture_resource` is `embedded://...`.
    pub texture: CompressedImage,
    /// Each vertex's texture coordinate.
    pub uv_coordinates: Vec<UVCoordinate>,
    /// The text of a [`Marker::TEXT_VIEW_FACING`] marker.
    #[serde(with = "ros_string")]
    pub text: String,
    /// The mesh of a [`Marker::MESH_RESOURCE`] marker, as a resource-retriever URI, or
    /// `embedded://filename` for `mesh_file`.
    #[serde(with = "ros_string")]
    pub mesh_resource: String,
    /// A mesh sent inside the message (see `mesh_resource`).
    pub mesh_file: MeshFile,
    /// True to use the mesh's embedded materials, if any.
    pub mesh_use_embedded_materials: bool,
}
ros_message!(Marker, "visualization_msgs", "Marker");

impl Marker {
    /// `type_`: an arrow (along the pose's x axis, or from `points[0]` to `points[1]`).
    pub const ARROW: i32 = 0;
    /// `type_`: a box.
    pub const CUBE: i32 = 1;
    /// `type_`: an ellipsoid.
    pub const SPHERE: i32 = 2;
    /// `type_`: a cylinder along the pose's z axis.
    pub const CYLINDER: i32 = 3;
    /// `type_`: a polyline through `points`.
    pub const LINE_STRIP: i32 = 4;
    /// `type_`: a segment for each pair of `points`.
    pub const LINE_LIST: i32 = 5;
    /// `type_`: a box at each of `points`.
    pub const CUBE_LIST: i32 = 6;
    /// `type_`: a sphere at each of `points`.
    pub const SPHERE_LIST: i32 = 7;
    /// `type_`: a point at each of `points`.
    pub const POINTS: i32 = 8;
    /// `type_`: `text`, always facing the viewer.
    pub const TEXT_VIEW_FACING: i32 = 9;
    /// `type_`: the mesh named by `mesh_resource`.
    pub const MESH_RESOURCE: i32 = 10;
    /// `type_`: a triangle for each triple of `points`.
    pub const TRIANGLE_LIST: i32 = 11;
    /// `action`: add the marker, or modify the one with the same `ns` and `id`.
    pub const ADD: i32 = 0;
    /// `action`: the same as [`Marker::ADD`].
    pub const MODIFY: i32 = 0;
    /// `action`: delete the marker with this `ns` and `id`.
    pub const DELETE: i32 = 2;
    /// `action`: delete every marker (of `ns`, when given).
    pub const DELETEALL: i32 = 3;
}

/// `visualization_msgs/msg/MarkerArray`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MarkerArray {
    /// The markers.
    pub markers: Vec<Marker>,
}
ros_message!(MarkerArray, "visualization_msgs", "MarkerArray");
