//! What the mission nodes show: the estimate as `rung_msgs/RungEstimate`, and markers of the
//! measurement (the point count's sphere, the rung and its axis, the image-edge outlines) and
//! of the plan (the claw's poses at pre-insert, insertion and lift).

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rung_hook::Measured;
use rung_msgs::builtin_interfaces::Duration;
use rung_msgs::geometry_msgs::Vector3 as V3;
use rung_msgs::std_msgs::{ColorRGBA, Header};
use rung_msgs::visualization_msgs::{Marker, MarkerArray};
use rung_plan::{HookPlan, RungEstimate};

use crate::convert::{point_msg, pose_msg};

fn marker(header: &Header, ns: &str, id: i32, type_: i32, color: [f32; 4]) -> Marker {
    Marker {
        header: header.clone(),
        ns: ns.into(),
        id,
        type_,
        action: Marker::ADD,
        color: ColorRGBA { r: color[0], g: color[1], b: color[2], a: color[3] },
        lifetime: Duration::default(),
        ..Default::default()
    }
}

/// Markers in odom: the sphere of the point count, the rung as a cylinder along its axis and
/// the axis line, the image-edge outlines, and (with a plan) the planned claw poses at
/// pre-insert, insert and lift as arrows along the TCP's x axis. The rung drawn is the plan's
/// estimate when there is a plan, else the measurement's.
pub fn markers(m: &Measured, plan: Option<&HookPlan>, header: &Header) -> MarkerArray {
    let mut out = vec![Marker { header: header.clone(), action: Marker::DELETEALL, ..Default::default() }];
    let e = plan.map_or(&m.estimate, |p| &p.estimate);
    if let Some((c, r)) = m.sphere {
        let mut s = marker(header, "sphere", 0, Marker::SPHERE, [0.2, 0.6, 1.0, 0.25]);
        s.pose = pose_msg(&Isometry3::translation(c.x, c.y, c.z));
        s.scale = V3 { x: 2.0 * r, y: 2.0 * r, z: 2.0 * r };
        out.push(s);
    }
    let along_z = UnitQuaternion::rotation_between(&Vector3::z(), &e.axis).unwrap_or_else(UnitQuaternion::identity);
    let mut rung = marker(header, "rung", 1, Marker::CYLINDER, [1.0, 0.8, 0.0, 0.8]);
    rung.pose = pose_msg(&Isometry3::from_parts(e.centre.coords.into(), along_z));
    rung.scale = V3 { x: e.diameter_m, y: e.diameter_m, z: 0.3 };
    rung.text = format!("{:.1} mm", e.diameter_m * 1e3);
    out.push(rung);
    let mut axis = marker(header, "axis", 0, Marker::LINE_STRIP, [1.0, 0.0, 0.0, 1.0]);
    axis.pose = pose_msg(&Isometry3::identity());
    axis.scale.x = 0.003;
    axis.points =
        vec![point_msg(&(e.centre - e.axis.into_inner() * 0.25)), point_msg(&(e.centre + e.axis.into_inner() * 0.25))];
    out.push(axis);
    if !m.edges.is_empty() {
        let mut edges = marker(header, "edges", 0, Marker::LINE_LIST, [0.0, 1.0, 0.3, 1.0]);
        edges.pose = pose_msg(&Isometry3::identity());
        edges.scale.x = 0.002;
        edges.points = m.edges.iter().flat_map(|[a, b]| [point_msg(a), point_msg(b)]).collect();
        out.push(edges);
    }
    if let Some(plan) = plan {
        let goal = rung_robot::Pose2::new(plan.base_goal.x_m, plan.base_goal.y_m, plan.base_goal.theta_rad).isometry();
        for (id, (tcp, color)) in [
            (&plan.pre_insert_tcp, [0.6, 0.6, 0.6, 0.9]),
            (&plan.insert_tcp, [0.1, 0.9, 0.1, 0.9]),
            (&plan.lift_tcp, [0.1, 0.4, 0.9, 0.9]),
        ]
        .into_iter()
        .enumerate()
        {
            let mut claw = marker(header, "claw", id as i32, Marker::ARROW, color);
            claw.pose = pose_msg(&(goal * tcp.isometry()));
            claw.scale = V3 { x: 0.1, y: 0.01, z: 0.01 };
            out.push(claw);
        }
    }
    MarkerArray { markers: out }
}

/// The rung's estimate as `rung_msgs/RungEstimate` in the optical frame of `camera_odom`.
pub fn estimate_msg(
    estimate: &RungEstimate,
    fusion: &rung_cylinder::Fusion,
    camera_odom: &Isometry3<f64>,
    header: rung_msgs::std_msgs::Header,
    frames_fused: usize,
) -> rung_msgs::RungEstimate {
    let centre = camera_odom.inverse_transform_point(&estimate.centre);
    let axis = camera_odom.inverse_transform_vector(&estimate.axis);
    let rotation = UnitQuaternion::rotation_between(&Vector3::x(), &axis).unwrap_or_else(UnitQuaternion::identity);
    let pose = Isometry3::from_parts(centre.coords.into(), rotation);
    let stats =
        |m: &Option<rung_cylinder::MethodStats>| m.as_ref().map_or((f64::NAN, f64::NAN), |m| (m.mean_m, m.std_m));
    let (point_mean_m, point_std_m) = stats(&fusion.point);
    let (edge_mean_m, edge_std_m) = stats(&fusion.edge);
    rung_msgs::RungEstimate {
        header,
        pose: pose_msg(&pose),
        diameter_m: estimate.diameter_m,
        point_mean_m,
        point_std_m,
        edge_mean_m,
        edge_std_m,
        weight_point: fusion.weight_point,
        weight_edge: fusion.weight_edge,
        frames_fused: frames_fused as u32,
        method: "fused".into(),
    }
}
