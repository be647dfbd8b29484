//! From frames to a rung estimate in odom, with the markers that show it: at a pixel the
//! operator gave (assist), or at the rung the detector found (auto); and the obstacles the
//! planner gets from a frame.

use nalgebra::{Isometry3, Point3, Unit, UnitQuaternion, Vector3};
use rung_cylinder::{Fusion, WindowFrame};
use rung_msgs::builtin_interfaces::Duration;
use rung_msgs::geometry_msgs::Vector3 as V3;
use rung_msgs::std_msgs::{ColorRGBA, Header};
use rung_msgs::visualization_msgs::{Marker, MarkerArray};
use rung_plan::{HookPlan, RungEstimate};
use rung_sim::{SeenFrame, Sighting, TrialRunner};

use crate::convert::{point_msg, pose_msg};
use crate::perceive::RgbdFrame;

/// An estimate and what it was made of.
#[derive(Debug, Clone)]
pub struct Measurement {
    /// The rung in odom.
    pub estimate: RungEstimate,
    /// The window's fusion (eq. 3).
    pub fusion: Fusion,
    /// Frames that entered it.
    pub frames: usize,
    /// The newest measured frame's camera in odom, and its stamp.
    pub camera_odom: Isometry3<f64>,
    pub stamp: rung_msgs::builtin_interfaces::Time,
    /// The sphere of the point count (odom centre, m radius).
    pub sphere: Option<(Point3<f64>, f64)>,
    /// The image-edge outlines back-projected to the axis's range (odom).
    pub edges: Vec<[Point3<f64>; 2]>,
}

/// The axis pointed to +y in odom (the perception's convention: either sign is the same rung).
fn canonical(axis: Vector3<f64>) -> Unit<Vector3<f64>> {
    Unit::new_normalize(if axis.y < 0.0 { -axis } else { axis })
}

/// The diameter over `frames` at the pixel of each (`pixels[k]` for `frames[k]`); the centre
/// on the newest measured frame's ray at the edge estimate's axis range (or one radius behind
/// the surface), the axis from the points in the sphere.
pub fn at_pixels(stack: &TrialRunner, frames: &[&RgbdFrame], pixels: &[(f64, f64)]) -> Result<Measurement, String> {
    let estimator = &stack.perception.estimator;
    let window: Vec<WindowFrame> = frames
        .iter()
        .zip(pixels)
        .map(|(f, (u, v))| WindowFrame { depth: &f.depth, color: f.color.as_ref(), u: *u, v: *v })
        .collect();
    let result = estimator.estimate_window(&window);
    let fusion = result.fusion.map_err(|e| e.to_string())?;
    let Some((k, m)) =
        result.frames.iter().enumerate().rev().find_map(|(k, f)| f.measurement.as_ref().ok().map(|m| (k, m)))
    else {
        return Err("no frame of the window has a point-count measurement at the pixel".into());
    };
    let frame = frames[k];
    let (u, v) = pixels[k];
    let camera = &estimator.counter.camera;
    let r = 0.5 * fusion.diameter_m;
    let ray = camera.ray(u, v).normalize();
    let edge = result.frames[k].edge.as_ref().and_then(|e| e.as_ref().ok());
    let centre_cam = match edge {
        Some(e) => Point3::from(ray * e.axis_range_m),
        None => m.representative.point + ray * r,
    };
    let axis_cam = m.axis.map(|a| a.direction.into_inner()).unwrap_or_else(|| ray.cross(&Vector3::y()).normalize());
    let to_odom = &frame.camera_odom;
    let edges = edge
        .map(|e| {
            let range = e.axis_range_m;
            e.lines
                .iter()
                .map(|(a, b)| {
                    let at = |(u, v): (f64, f64)| to_odom * Point3::from(camera.ray(u, v).normalize() * range);
                    [at(*a), at(*b)]
                })
                .collect()
        })
        .unwrap_or_default();
    let p = &stack.perception.config;
    let spread = |s: &Option<rung_cylinder::MethodStats>| s.as_ref().map(|m| m.std_m / (m.frames as f64).sqrt());
    let diameter_std =
        spread(&fusion.point).into_iter().chain(spread(&fusion.edge)).fold(0.0, f64::max).max(p.diameter_std_floor_m);
    Ok(Measurement {
        estimate: RungEstimate {
            centre: to_odom * centre_cam,
            axis: canonical(to_odom * axis_cam),
            diameter_m: fusion.diameter_m + p.diameter_bias_m,
            diameter_std_m: diameter_std,
            centre_std_m: p.centre_std_floor_m,
        },
        frames: fusion.frames.len(),
        fusion,
        camera_odom: *to_odom,
        stamp: frame.stamp,
        sphere: Some((to_odom * m.sphere.center, m.sphere.radius)),
        edges,
    })
}

/// The detector's rung in each frame (near `known` when given), fused as the trials do.
pub fn detected(
    stack: &TrialRunner,
    frames: &[&RgbdFrame],
    known: Option<&Point3<f64>>,
) -> Result<(Measurement, Vec<rung_detect::Candidate>), String> {
    let p = &stack.perception;
    let with_color: Vec<&RgbdFrame> = frames.iter().copied().filter(|f| f.color.is_some()).collect();
    let seen: Vec<SeenFrame> = with_color
        .iter()
        .filter_map(|f| f.color.as_ref().map(|c| SeenFrame { depth: &f.depth, color: c, camera_odom: f.camera_odom }))
        .collect();
    let mut sightings: Vec<(usize, Sighting)> = Vec::new();
    let mut candidates = Vec::new();
    let mut first: Option<Point3<f64>> = known.copied();
    for (k, s) in seen.iter().enumerate() {
        let (found, sighting) = p.sight(s, first.as_ref()).map_err(|e| e.to_string())?;
        if let Some(s) = sighting {
            first.get_or_insert(s.centre_odom);
            sightings.push((k, s));
        }
        if candidates.is_empty() {
            candidates = found.candidates;
        }
    }
    if sightings.is_empty() {
        return Err(format!("no rung detected in {} frames", seen.len()));
    }
    let pairs: Vec<(&SeenFrame, &Sighting)> = sightings.iter().map(|(k, s)| (&seen[*k], s)).collect();
    let measured = p.estimate(&pairs).ok_or("the diameter could not be measured in any frame")?;
    let (k_last, _) = sightings.last().expect("not empty");
    let last = &seen[*k_last];
    Ok((
        Measurement {
            estimate: measured.estimate,
            frames: pairs.len(),
            fusion: measured.fusion,
            camera_odom: last.camera_odom,
            stamp: with_color[*k_last].stamp,
            sphere: None,
            edges: Vec::new(),
        },
        candidates,
    ))
}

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
/// pre-insert, insert and lift as arrows along the TCP's x axis.
pub fn markers(m: &Measurement, plan: Option<&HookPlan>, header: &Header) -> MarkerArray {
    let mut out = vec![Marker { header: header.clone(), action: Marker::DELETEALL, ..Default::default() }];
    let e = &m.estimate;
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
