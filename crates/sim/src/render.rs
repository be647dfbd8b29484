//! Ray casting a scene into per-pixel geometry ([`Trace`]), then through the sensor models into
//! a colour + depth [`Frame`].
//!
//! Tracing is exact and noise-free and is done once per placement; [`Trace::sense`] draws one
//! frame of sensor noise from it, so the frames of one measurement share the tracing cost.

use std::cell::RefCell;

use nalgebra::{Point3, Vector3};
use rayon::prelude::*;
use rung_rgbd::{CameraModel, ColorImage, DepthImage};

use std::sync::Arc;

use crate::config::{DepthModel, SensorConfig};
use crate::depth_model::sense_depth;
use crate::primitive::CylinderFrom;
use crate::shading::{sense_color, Light, Lighting, Material};
use crate::speckle::{self, InfraredTrace, Projector};
use crate::{Ray, Scene, Shape, SimError};

pub(crate) const NO_PRIMITIVE: u32 = u32::MAX;
pub(crate) const NO_EDGE: u32 = u32::MAX;
/// Screen bounds are widened by this much so sub-rays up to a pixel from the centre are covered.
const BOUNDS_MARGIN_PX: f64 = 1.0;
/// Most sub-rays a pixel can get (8 per axis, the config's limit).
const MAX_SUB_RAYS: usize = 64;
/// Shadow rays start this far off the surface.
const SHADOW_OFFSET_M: f64 = 1e-6;

/// One simulated RGB-D frame: colour and depth registered to it.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// The colour image.
    pub color: ColorImage,
    /// The depth image, registered to the colour image.
    pub depth: DepthImage,
}

/// What the centre ray of a pixel sees.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PixelGeometry {
    /// Depth along the optical axis; 0 = the ray hits nothing.
    pub z: f32,
    /// Cosine of the angle between the ray and the surface normal.
    pub cos: f32,
    /// The projector lights the point (no occlusion shadow).
    pub lit: bool,
    /// The projector's light the point returns to the camera, relative to a white matte wall
    /// facing both at 1 m: albedo x cos(incidence) / range^2, plus its sheen.
    pub ret: f32,
    pub primitive: u32,
    /// Index into [`Trace::edges`] when the pixel straddles a depth edge.
    pub edge: u32,
}

/// One side of a depth edge inside a pixel's window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Layer {
    pub z: f32,
    pub cos: f32,
    /// The projector's light returned (as [`PixelGeometry::ret`]).
    pub ret: f32,
}

/// A pixel whose window straddles a depth discontinuity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct EdgePixel {
    /// The nearer side (`None`: shadowed from the projector).
    pub foreground: Option<Layer>,
    /// The farther side (`None`: shadowed, or nothing there).
    pub background: Option<Layer>,
    /// Share of the window's sub-rays on the foreground.
    pub foreground_share: f32,
    /// Mean depth of every sub-ray with a reading (0: none).
    pub mixed_z: f32,
    /// Mean projector's light returned by those sub-rays.
    pub mixed_ret: f32,
}

/// The noise-free geometry and radiance of every pixel of a scene, ready to be sensed.
#[derive(Debug, Clone)]
pub struct Trace {
    pub(crate) camera: CameraModel,
    pub(crate) sensor: SensorConfig,
    pub(crate) width: usize,
    pub(crate) height: usize,
    pub(crate) pixels: Vec<PixelGeometry>,
    pub(crate) edges: Vec<EdgePixel>,
    pub(crate) radiance: Vec<[f32; 3]>,
    /// The infrared light of the speckle depth model (`None` for the parametric model).
    pub(crate) infrared: Option<InfraredTrace>,
}

/// A trace's per-pixel geometry and radiance buffers.
type PixelBuffers = (Vec<PixelGeometry>, Vec<[f32; 3]>);

/// What sub-rays find over a pixel where primitives meet: the depth edge it straddles, its
/// colour and (speckle model) its infrared light.
type Refined = (Option<EdgePixel>, [f32; 3], Option<[f32; 2]>);

thread_local! {
    /// The per-pixel buffers of the last trace dropped on this thread, for the next trace to
    /// reuse: refilling them costs less than the page faults of 10 MB of fresh memory a frame.
    static SPARE_BUFFERS: RefCell<Option<PixelBuffers>> = const { RefCell::new(None) };
}

impl Drop for Trace {
    fn drop(&mut self) {
        let buffers = (std::mem::take(&mut self.pixels), std::mem::take(&mut self.radiance));
        // During the thread's teardown the buffers are simply freed.
        let _ = SPARE_BUFFERS.try_with(|spare| *spare.borrow_mut() = Some(buffers));
    }
}

/// Traces `scene` and senses one frame: the same as `trace(scene, sensor)?.sense(seed, frame)`.
///
/// ```
/// use nalgebra::{Point3, Vector3};
/// use rung_sim::{render, Material, Scene, SensorConfig, Shape};
/// let mut scene = Scene::new(Scene::level_camera_pose(1.0));
/// // A wall 1.2 m ahead of the camera (world +x), facing it.
/// scene.add(Shape::plane(Point3::new(1.2, 0.0, 0.0), -Vector3::x()).unwrap(), Material::matte([0.7; 3]));
/// let frame = render(&scene, &SensorConfig::default(), 1, 0).unwrap();
/// let z = frame.depth.get(320, 240) as f64;
/// assert!(z == 0.0 || (z - 1.2).abs() < 0.05);
/// assert!(frame.depth.valid_count() > 290_000);
/// ```
pub fn render(scene: &Scene, sensor: &SensorConfig, seed: u64, frame: u64) -> Result<Frame, SimError> {
    Ok(trace(scene, sensor)?.sense(seed, frame))
}

/// Casts the rays of every pixel of the sensor's camera into `scene` (exact, noise-free), with
/// sub-rays where primitives meet, and the projector's shadow test.
pub fn trace(scene: &Scene, sensor: &SensorConfig) -> Result<Trace, SimError> {
    sensor.validate("sensor config")?;
    let camera = sensor.camera_model();
    let prepared = Prepared::new(scene, sensor, &camera)?;
    let (width, height) = (camera.width as usize, camera.height as usize);

    let empty = PixelGeometry { z: 0.0, cos: 0.0, lit: false, ret: 0.0, primitive: NO_PRIMITIVE, edge: NO_EDGE };
    let (mut pixels, mut radiance) = SPARE_BUFFERS.with(|spare| spare.borrow_mut().take()).unwrap_or_default();
    pixels.clear();
    pixels.resize(width * height, empty);
    radiance.clear();
    radiance.resize(width * height, [0f32; 3]);
    // The speckle model's infrared light, pattern and ambient (empty for the parametric model).
    let infrared_len = if prepared.infrared.is_some() { width * height } else { 0 };
    let mut infrared = vec![[0f32; 2]; infrared_len];
    let mut infrared_rows: Vec<&mut [[f32; 2]]> = if infrared_len > 0 {
        infrared.chunks_mut(width).collect()
    } else {
        (0..height).map(|_| &mut [][..]).collect()
    };
    pixels
        .par_chunks_mut(width)
        .zip(radiance.par_chunks_mut(width))
        .zip(infrared_rows.par_iter_mut())
        .enumerate()
        .for_each(|(v, ((geometry, color), light))| {
            let masks = prepared.shadow_masks(v);
            for (u, (g, c)) in geometry.iter_mut().zip(color.iter_mut()).enumerate() {
                let ir;
                (*g, *c, ir) = prepared.centre_sample(u, v, &masks);
                if let Some(slot) = light.get_mut(u) {
                    *slot = ir;
                }
            }
        });
    drop(infrared_rows);

    // Pixels where primitives meet (8-neighbourhood) get sub-rays.
    // Pixels where primitives meet (8-neighbourhood) get sub-rays for colour, and for depth
    // where a neighbour's depth differs by more than the edge jump (no hit: infinitely far).
    let jump = sensor.depth.edge_jump_m as f32;
    let far = |z: f32| if z > 0.0 { z } else { f32::INFINITY };
    let classify = |u: usize, v: usize| {
        let p = &pixels[v * width + u];
        let (u0, u1) = (u.saturating_sub(1), (u + 1).min(width - 1));
        let (v0, v1) = (v.saturating_sub(1), (v + 1).min(height - 1));
        // The common case first: every neighbour on the same primitive.
        if (v0..=v1).all(|y| pixels[y * width + u0..=y * width + u1].iter().all(|q| q.primitive == p.primitive)) {
            return None;
        }
        let (mut meets, mut depth_jump) = (false, false);
        for y in v0..=v1 {
            for q in &pixels[y * width + u0..=y * width + u1] {
                if q.primitive != p.primitive {
                    meets = true;
                    let (a, b) = (far(p.z), far(q.z));
                    depth_jump |= a.is_infinite() != b.is_infinite() || (a - b).abs() > jump;
                }
            }
        }
        meets.then_some((v * width + u, depth_jump))
    };
    let mixed: Vec<(usize, bool)> =
        (0..height).into_par_iter().flat_map_iter(|v| (0..width).filter_map(move |u| classify(u, v))).collect();
    // Grouped by row, so that each row's shadow masks are built once.
    let prepared = &prepared;
    let refined: Vec<Refined> = mixed
        .par_chunk_by(|a, b| a.0 / width == b.0 / width)
        .flat_map_iter(|row| {
            let masks = prepared.shadow_masks(row[0].0 / width);
            row.iter().map(move |&(i, jump)| prepared.refine(i % width, i / width, jump, &masks))
        })
        .collect();
    let mut edges = Vec::new();
    for (&(i, _), (edge, color, ir)) in mixed.iter().zip(refined) {
        radiance[i] = color;
        if let Some(ir) = ir {
            infrared[i] = ir;
        }
        if let Some(edge) = edge {
            pixels[i].edge = edges.len() as u32;
            edges.push(edge);
        }
    }
    let infrared = prepared.infrared.as_ref().map(|setup| InfraredTrace {
        projector: setup.projector.clone(),
        projected: infrared.iter().map(|l| l[0]).collect(),
        ambient: infrared.iter().map(|l| l[1]).collect(),
    });
    Ok(Trace { camera, sensor: sensor.clone(), width, height, pixels, edges, radiance, infrared })
}

impl Trace {
    /// One frame of sensor noise: frame `frame` of the random streams of `seed`. The same
    /// arguments give the same bytes, whatever the thread count.
    pub fn sense(&self, seed: u64, frame: u64) -> Frame {
        Frame { color: self.sense_color(seed, frame), depth: self.sense_depth(seed, frame) }
    }

    /// The depth image of frame `frame` under `seed` (as in [`Trace::sense`]), by the sensor's
    /// depth model.
    pub fn sense_depth(&self, seed: u64, frame: u64) -> DepthImage {
        self.depth_of(seed, frame, false)
    }

    fn depth_of(&self, seed: u64, frame: u64, failed: bool) -> DepthImage {
        match &self.infrared {
            Some(ir) => speckle::sense_depth(ir, &self.sensor, seed, frame, failed),
            None => sense_depth(self, seed, frame, failed),
        }
    }

    /// The speckle model's infrared image of frame `frame` under `seed` (electrons per pixel,
    /// row-major), `None` for the parametric model.
    pub fn sense_infrared(&self, seed: u64, frame: u64) -> Option<Vec<f32>> {
        self.infrared.as_ref().map(|ir| speckle::sense_infrared(ir, &self.sensor, seed, frame, false))
    }

    /// Frame `frame` with failed depth, as a structured-light sensor has now and then (the
    /// paper's Fig. 9): the projector's pattern is not decoded, so only the config's
    /// `failed_frame_survival_fraction` of the pixels (stray speckle) read (parametric model),
    /// or the pattern is absent from the infrared image (speckle model); colour is normal.
    ///
    /// ```
    /// use nalgebra::{Point3, Vector3};
    /// use rung_sim::{trace, Material, Scene, SensorConfig, Shape};
    /// let mut scene = Scene::new(Scene::level_camera_pose(1.0));
    /// scene.add(Shape::plane(Point3::new(1.5, 0.0, 0.0), -Vector3::x()).unwrap(), Material::matte([0.7; 3]));
    /// let traced = trace(&scene, &SensorConfig::default()).unwrap();
    /// let failed = traced.sense_failed_depth(1, 0);
    /// assert!(failed.depth.valid_count() < 640 * 480 / 100);
    /// assert_eq!(failed.color, traced.sense(1, 0).color);
    /// ```
    pub fn sense_failed_depth(&self, seed: u64, frame: u64) -> Frame {
        Frame { color: self.sense_color(seed, frame), depth: self.depth_of(seed, frame, true) }
    }

    /// The colour image of frame `frame` under `seed` (as in [`Trace::sense`]).
    pub fn sense_color(&self, seed: u64, frame: u64) -> ColorImage {
        sense_color(&self.radiance, self.width, self.height, &self.sensor.color, seed, frame)
    }

    /// The camera the trace was made with.
    pub fn camera(&self) -> &CameraModel {
        &self.camera
    }

    /// The index of the primitive the centre ray of pixel `(u, v)` hits; `None` outside the
    /// image or when it hits nothing.
    pub fn primitive_at(&self, u: u32, v: u32) -> Option<usize> {
        let g = self.pixel(u, v)?;
        (g.primitive != NO_PRIMITIVE).then_some(g.primitive as usize)
    }

    /// The exact depth the centre ray of pixel `(u, v)` hits, if any.
    pub fn true_depth(&self, u: u32, v: u32) -> Option<f64> {
        let g = self.pixel(u, v)?;
        (g.z > 0.0).then_some(g.z as f64)
    }

    /// True when the projector lights what the centre ray of pixel `(u, v)` hits.
    pub fn is_lit(&self, u: u32, v: u32) -> bool {
        self.pixel(u, v).is_some_and(|g| g.z > 0.0 && g.lit)
    }

    /// How many pixels straddle a depth edge.
    pub fn edge_pixel_count(&self) -> usize {
        self.edges.len()
    }

    fn pixel(&self, u: u32, v: u32) -> Option<&PixelGeometry> {
        ((u as usize) < self.width && (v as usize) < self.height)
            .then(|| &self.pixels[v as usize * self.width + u as usize])
    }
}

/// Conservative image-space bounds of a primitive (pixels), and its nearest depth.
#[derive(Debug, Clone, Copy)]
struct Bounds {
    u0: f64,
    u1: f64,
    v0: f64,
    v1: f64,
    z_min: f64,
    z_max: f64,
}

impl Bounds {
    /// `1 / z_min`, infinite when the bounds reach the camera plane.
    fn inv_near(&self) -> f64 {
        if self.z_min > 1e-9 {
            1.0 / self.z_min
        } else {
            f64::INFINITY
        }
    }
}

impl Bounds {
    const EVERYWHERE: Bounds = Bounds {
        u0: f64::NEG_INFINITY,
        u1: f64::INFINITY,
        v0: f64::NEG_INFINITY,
        v1: f64::INFINITY,
        z_min: f64::NEG_INFINITY,
        z_max: f64::INFINITY,
    };

    fn of(shape: &Shape, camera: &CameraModel) -> Bounds {
        let Some((lo, hi)) = shape.aabb() else { return Bounds::EVERYWHERE };
        if camera.is_distorted() {
            return Bounds { z_min: lo.z, z_max: hi.z, ..Bounds::EVERYWHERE };
        }
        let mut b = Bounds {
            u0: f64::INFINITY,
            u1: f64::NEG_INFINITY,
            v0: f64::INFINITY,
            v1: f64::NEG_INFINITY,
            z_min: lo.z,
            z_max: hi.z,
        };
        for corner in 0..8 {
            let p = Point3::new(
                if corner & 1 == 0 { lo.x } else { hi.x },
                if corner & 2 == 0 { lo.y } else { hi.y },
                if corner & 4 == 0 { lo.z } else { hi.z },
            );
            // A box reaching behind the image plane may cover any pixel.
            let Some((u, v)) = (p.z > 1e-6).then(|| camera.project(&p)).flatten() else {
                return Bounds { z_min: lo.z, z_max: hi.z, ..Bounds::EVERYWHERE };
            };
            b.u0 = b.u0.min(u);
            b.u1 = b.u1.max(u);
            b.v0 = b.v0.min(v);
            b.v1 = b.v1.max(v);
        }
        b.u0 -= BOUNDS_MARGIN_PX;
        b.u1 += BOUNDS_MARGIN_PX;
        b.v0 -= BOUNDS_MARGIN_PX;
        b.v1 += BOUNDS_MARGIN_PX;
        b
    }
}

/// Per image row, the columns a bounded primitive may cover (`u0 > u1`: none), from spheres
/// that bound it: one for a box, a chain along the axis for a pipe. `None` where only the
/// primitive's bounding box is known (planes, lens distortion, bounds reaching the camera).
fn row_spans(shape: &Shape, bounds: &Bounds, camera: &CameraModel) -> Option<Vec<(f64, f64)>> {
    if camera.is_distorted() || !bounds.u0.is_finite() || !bounds.v0.is_finite() {
        return None;
    }
    let spheres: Vec<(Point3<f64>, f64)> = match shape {
        Shape::Plane { .. } => return None,
        Shape::Cuboid { pose, half_extents } => vec![(Point3::from(pose.translation.vector), half_extents.norm())],
        Shape::Cylinder { center, axis, radius, half_length } => {
            // Pieces no longer than twice the diameter (at least 2 cm), at most 64.
            let pieces = (2.0 * half_length / (4.0 * radius).max(0.02)).ceil().clamp(1.0, 64.0);
            let half_piece = half_length / pieces;
            let r = half_piece.hypot(*radius);
            (0..pieces as usize)
                .map(|k| (center + axis.as_ref() * (-half_length + (2.0 * k as f64 + 1.0) * half_piece), r))
                .collect()
        }
    };
    let height = camera.height as usize;
    let mut spans = vec![(f64::INFINITY, f64::NEG_INFINITY); height];
    for (c, r) in spheres {
        let d = c.coords.norm();
        // Widened so that rays up to a pixel above or below the row are covered.
        let r = r + 1.01 * (d + r) / camera.fy.min(camera.fx);
        let v_lo =
            if c.z > r { ((c.y - r) / (c.z - r).max(1e-9)).min((c.y - r) / (c.z + r)) } else { f64::NEG_INFINITY };
        let v_hi = if c.z > r { ((c.y + r) / (c.z - r).max(1e-9)).max((c.y + r) / (c.z + r)) } else { f64::INFINITY };
        let v0 = (camera.cy + camera.fy * v_lo - 1.0).max(0.0).floor();
        let v1 = (camera.cy + camera.fy * v_hi + 1.0).min(height as f64 - 1.0).ceil();
        if v0 > v1 {
            continue;
        }
        for (v, span) in spans.iter_mut().enumerate().take(v1 as usize + 1).skip(v0 as usize) {
            let (lo, hi) = sphere_row_span(&c, r, (v as f64 - camera.cy) / camera.fy);
            let (lo, hi) =
                (camera.cx + camera.fx * lo - BOUNDS_MARGIN_PX, camera.cx + camera.fx * hi + BOUNDS_MARGIN_PX);
            *span = (span.0.min(lo), span.1.max(hi));
        }
    }
    Some(spans)
}

/// The normalised x range of the rays `(x, y, 1)` (`y` fixed) that meet the sphere `(c, r)`;
/// empty (`lo > hi`) when none does, unbounded when the sphere reaches behind the camera.
fn sphere_row_span(c: &Point3<f64>, r: f64, y: f64) -> (f64, f64) {
    // The rays of the row span the plane through the camera with unit normal n; in it, the
    // coordinates along e1 = x and e2 = (0, y, 1) / |(0, y, 1)|.
    let norm = (1.0 + y * y).sqrt();
    let off_plane = (c.y - y * c.z) / norm;
    if off_plane.abs() >= r {
        return (f64::INFINITY, f64::NEG_INFINITY);
    }
    let rho = (r * r - off_plane * off_plane).sqrt();
    let (a, b) = (c.x, (y * c.y + c.z) / norm);
    let dist = a.hypot(b);
    if dist <= rho || b <= rho {
        return if b + rho <= 0.0 { (f64::INFINITY, f64::NEG_INFINITY) } else { (f64::NEG_INFINITY, f64::INFINITY) };
    }
    let (phi, delta) = (a.atan2(b), (rho / dist).asin());
    let half_pi = std::f64::consts::FRAC_PI_2;
    let lo = if phi - delta <= -half_pi { f64::NEG_INFINITY } else { (phi - delta).tan() * norm };
    let hi = if phi + delta >= half_pi { f64::INFINITY } else { (phi + delta).tan() * norm };
    (lo, hi)
}

/// A ray's hit for shading: primitive, point and normal facing the camera.
type SurfaceHit = (u32, Point3<f64>, Vector3<f64>);

/// What a single ray sees, for the depth model.
#[derive(Debug, Clone, Copy)]
struct Sample {
    z: f64,
    lit: bool,
    cos: f64,
    /// The projector's light returned (as [`PixelGeometry::ret`]).
    ret: f64,
}

/// One primitive a row's rays may hit: the columns of the row it may cover (widened by
/// [`BOUNDS_MARGIN_PX`] so that sub-rays up to a pixel away are covered) and its nearest depth.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    index: u32,
    u0: f64,
    u1: f64,
    z_min: f64,
}

/// Most candidates of a row that [`ShadowMasks`] select among; the rest are always tested.
const MASKED_CANDIDATES: usize = 64;

/// For one image row, which of the row's first [`MASKED_CANDIDATES`] candidates (bit k: the
/// k-th, nearest first) may block the projector from a point seen up to a pixel from the centre
/// of a column's pixel: the planes anywhere, the others per column.
struct ShadowMasks {
    planes: u64,
    columns: Vec<u64>,
}

/// Sets `bit` in the masks of the columns in `[lo, hi]`.
fn mark_columns(masks: &mut [u64], lo: f64, hi: f64, bit: u64) {
    let (first, last) = (lo.max(0.0).ceil(), hi.min(masks.len() as f64 - 1.0).floor());
    if first <= last {
        for m in &mut masks[first as usize..=last as usize] {
            *m |= bit;
        }
    }
}

/// The candidates of `row` selected by `mask`, then those beyond the masked ones, nearest first.
fn masked(row: &[Candidate], mut mask: u64) -> impl Iterator<Item = &Candidate> {
    let (head, tail) = row.split_at(row.len().min(MASKED_CANDIDATES));
    std::iter::from_fn(move || {
        (mask != 0).then(|| {
            let k = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            &head[k]
        })
    })
    .chain(tail)
}

/// The scene in the optical frame, with per-row candidate lists for primary and shadow rays.
struct Prepared<'a> {
    camera: &'a CameraModel,
    sensor: &'a SensorConfig,
    shapes: Vec<Shape>,
    materials: Vec<Material>,
    /// Per image row: primitives whose projection may cover it, nearest first.
    rows: Vec<Vec<Candidate>>,
    lighting: Lighting,
    background: [f64; 3],
    projector: Point3<f64>,
    side: f64,
    /// `fx * baseline`.
    fb: f64,
    /// Per primitive: `1 / z_min` and `1 / z_max` of its bounds (shadow-ray culling).
    inv_near: Vec<f64>,
    inv_far: Vec<f64>,
    /// Per primitive that is a plane: its normal, `normal . point`, and which side of it the
    /// projector is on.
    planes: Vec<Option<(Vector3<f64>, f64, f64)>>,
    /// Per bounded primitive: a sphere that holds it (colour shadow-ray culling).
    spheres: Vec<Option<(Point3<f64>, f64)>>,
    /// Per primitive that is a pipe: its ray intersection from the camera.
    cylinders: Vec<Option<CylinderFrom>>,
    /// Pixel to normalised coordinates without lens distortion: `(1/fx, 1/fy)`.
    pinhole: Option<(f64, f64)>,
    /// A point light of intensity 1 at the projector (irradiance `cos / r^2`).
    projector_light: Lighting,
    /// The speckle model's projector light.
    infrared: Option<InfraredSetup>,
}

/// The projector as a light: its pattern, position and brightness, for the infrared image.
struct InfraredSetup {
    projector: Arc<Projector>,
    /// The projector's x in the optical frame.
    projector_x: f64,
    dot_electrons: f64,
    ambient_electrons: f64,
    /// Sub-rays per axis over a pixel where primitives meet.
    samples_per_axis: usize,
}

impl<'a> Prepared<'a> {
    fn new(scene: &Scene, sensor: &'a SensorConfig, camera: &'a CameraModel) -> Result<Self, SimError> {
        if scene.primitives.len() >= NO_PRIMITIVE as usize {
            return Err(SimError::InvalidScene {
                message: format!("{} primitives; use fewer", scene.primitives.len()),
            });
        }
        let optical_from_world = scene.camera_pose.inverse();
        let shapes: Vec<Shape> = scene.primitives.iter().map(|p| p.shape.transformed(&optical_from_world)).collect();
        let materials = scene.primitives.iter().map(|p| p.material).collect();
        let bounds: Vec<Bounds> = shapes.iter().map(|s| Bounds::of(s, camera)).collect();
        let height = camera.height as usize;
        let mut rows: Vec<Vec<Candidate>> = vec![Vec::new(); height];
        for (i, (shape, b)) in shapes.iter().zip(&bounds).enumerate() {
            let spans = row_spans(shape, b, camera);
            for (v, row) in rows.iter_mut().enumerate() {
                let vf = v as f64;
                if b.v0 > vf || b.v1 < vf {
                    continue;
                }
                let (u0, u1) = spans.as_ref().map_or((b.u0, b.u1), |s| (s[v].0.max(b.u0), s[v].1.min(b.u1)));
                if u0 <= u1 {
                    row.push(Candidate { index: i as u32, u0, u1, z_min: b.z_min });
                }
            }
        }
        for row in &mut rows {
            row.sort_by(|a, b| a.z_min.total_cmp(&b.z_min));
        }
        let side = sensor.depth.projector_side.sign();
        let projector = Point3::new(side * sensor.depth.baseline_m, 0.0, 0.0);
        let inv_near = bounds.iter().map(Bounds::inv_near).collect();
        let inv_far = bounds.iter().map(|b| 1.0 / b.z_max).collect();
        let planes = shapes
            .iter()
            .map(|s| match s {
                Shape::Plane { point, normal } => {
                    let offset = normal.dot(&point.coords);
                    Some((normal.into_inner(), offset, normal.dot(&projector.coords) - offset))
                }
                _ => None,
            })
            .collect();
        let cylinders = shapes
            .iter()
            .map(|s| match s {
                Shape::Cylinder { center, axis, radius, half_length } => {
                    Some(CylinderFrom::new(center, axis, *radius, *half_length, &Point3::origin()))
                }
                _ => None,
            })
            .collect();
        let spheres = shapes
            .iter()
            .map(|s| s.aabb().map(|(lo, hi)| (nalgebra::center(&lo, &hi), (hi - lo).norm() / 2.0)))
            .collect();
        Ok(Prepared {
            camera,
            cylinders,
            spheres,
            sensor,
            shapes,
            materials,
            rows,
            lighting: scene.lighting.transformed(&optical_from_world),
            background: scene.background,
            projector,
            side,
            fb: camera.fx * sensor.depth.baseline_m,
            inv_near,
            inv_far,
            planes,
            pinhole: (!camera.is_distorted()).then(|| (1.0 / camera.fx, 1.0 / camera.fy)),
            projector_light: Lighting {
                ambient: 0.0,
                lights: vec![Light::Point { position: projector, intensity: 1.0 }],
                cast_shadows: false,
            },
            infrared: (sensor.depth.model == DepthModel::Speckle).then(|| InfraredSetup {
                projector: Projector::of(sensor),
                projector_x: projector.x,
                dot_electrons: sensor.speckle.dot_electrons_at_1m,
                ambient_electrons: sensor.speckle.ambient_electrons,
                samples_per_axis: sensor.speckle.edge_samples_per_axis as usize,
            }),
        })
    }

    /// The projector-shadow masks of row `v` (see [`ShadowMasks`]). A point at column `x` and
    /// depth `z` is shadowed by candidate `c` only if the segment's columns, within
    /// `x + side * fb * [0, 1/c.z_min - 1/z]`, meet `[c.u0, c.u1]`: so only for `x` within
    /// `fb / c.z_min` of that span on the side away from the projector.
    fn shadow_masks(&self, v: usize) -> ShadowMasks {
        let mut masks = ShadowMasks { planes: 0, columns: vec![0; self.camera.width as usize] };
        for (k, c) in self.rows[v].iter().take(MASKED_CANDIDATES).enumerate() {
            let bit = 1u64 << k;
            if self.planes[c.index as usize].is_some() {
                masks.planes |= bit;
                continue;
            }
            let reach = self.fb * self.inv_near[c.index as usize];
            let (lo, hi) = if self.side > 0.0 { (c.u0 - reach, c.u1) } else { (c.u0, c.u1 + reach) };
            mark_columns(&mut masks.columns, lo - BOUNDS_MARGIN_PX, hi + BOUNDS_MARGIN_PX, bit);
        }
        masks
    }

    /// The nearest hit of the ray through image point `(x, y)` (a sub-ray of pixel `(pu, pv)`).
    fn cast(&self, x: f64, y: f64, pu: usize, pv: usize) -> Option<(f64, u32, Vector3<f64>, Vector3<f64>)> {
        let (nx, ny) = match self.pinhole {
            Some((ifx, ify)) => ((x - self.camera.cx) * ifx, (y - self.camera.cy) * ify),
            None => self.camera.normalized(x, y),
        };
        let ray = Ray::new(Point3::origin(), Vector3::new(nx, ny, 1.0));
        let pu = pu as f64;
        let mut best: Option<(f64, u32, Vector3<f64>)> = None;
        for c in &self.rows[pv] {
            let t_max = best.map_or(f64::INFINITY, |h| h.0);
            if t_max <= c.z_min {
                break;
            }
            if pu < c.u0 || pu > c.u1 {
                continue;
            }
            if let Some((normal, offset, _)) = self.planes[c.index as usize] {
                // A plane, as in `Shape::intersect` for a ray from the origin.
                let denom = normal.dot(&ray.dir);
                let t = offset / denom;
                if denom.abs() >= 1e-300 && t > 1e-9 && t < t_max {
                    best = Some((t, c.index, normal));
                }
            } else if let Some(hit) = match &self.cylinders[c.index as usize] {
                Some(cylinder) => cylinder.intersect(&ray.dir, 1e-9, t_max),
                None => self.shapes[c.index as usize].intersect(&ray, 1e-9, t_max),
            } {
                best = Some((hit.t, c.index, hit.normal));
            }
        }
        best.map(|(t, i, n)| (t, i, n, ray.dir))
    }

    /// True when no primitive blocks the segment from `point` to the projector. The segment
    /// images on the point's own row: at depth `z` it is at column
    /// `x + side * fx * baseline * (1/z - 1/point.z)`, so only primitives whose bounds meet that
    /// column range over their depth range (among those of the pixel's shadow mask, `mask`)
    /// are tested.
    fn lit(&self, point: &Point3<f64>, normal_to_camera: &Vector3<f64>, x: f64, pv: usize, mask: u64) -> bool {
        let origin = point + normal_to_camera * SHADOW_OFFSET_M;
        let ray = Ray::new(origin, self.projector - origin);
        let inv_pz = 1.0 / point.z;
        for c in masked(&self.rows[pv], mask) {
            let i = c.index as usize;
            if c.z_min >= point.z {
                break;
            }
            if let Some((normal, offset, projector_side)) = self.planes[i] {
                // A plane blocks the segment only when the point is on its other side.
                if (normal.dot(&origin.coords) - offset) * projector_side < 0.0 {
                    return false;
                }
                continue;
            }
            let near = self.fb * (self.inv_near[i] - inv_pz);
            let far = self.fb * (self.inv_far[i].max(inv_pz) - inv_pz);
            let (lo, hi) = if self.side > 0.0 { (x + far, x + near) } else { (x - near, x - far) };
            if c.u1 < lo || c.u0 > hi {
                continue;
            }
            if self.shapes[i].intersect(&ray, 1e-12, 1.0).is_some() {
                return false;
            }
        }
        true
    }

    /// Depth, projector visibility and incidence of the ray through `(x, y)`, and its hit for
    /// shading.
    fn sample(&self, x: f64, y: f64, pu: usize, pv: usize, masks: &ShadowMasks) -> (Sample, Option<SurfaceHit>) {
        let (mut sample, hit) = self.unshadowed_sample(x, y, pu, pv);
        if let Some((_, point, facing)) = &hit {
            sample.lit = self.lit(point, facing, x, pv, masks.planes | masks.columns[pu]);
        }
        (sample, hit)
    }

    /// [`Prepared::sample`] without the projector's shadow test (`lit` false).
    fn unshadowed_sample(&self, x: f64, y: f64, pu: usize, pv: usize) -> (Sample, Option<SurfaceHit>) {
        match self.cast(x, y, pu, pv) {
            None => (Sample { z: f64::INFINITY, lit: false, cos: 0.0, ret: 0.0 }, None),
            Some((t, i, normal, dir)) => {
                let point = Point3::from(dir * t);
                let facing = if normal.dot(&dir) > 0.0 { -normal } else { normal };
                let cos = (-facing.dot(&dir) / dir.norm()).clamp(0.0, 1.0);
                let ret = self.projector_return(i, &point, &facing);
                (Sample { z: t, lit: false, cos, ret }, Some((i, point, facing)))
            }
        }
    }

    /// Linear radiance of a hit (or of the background).
    fn radiance(&self, hit: Option<SurfaceHit>) -> [f64; 3] {
        match hit {
            None => self.background,
            Some((i, point, normal)) => {
                let material = &self.materials[i as usize];
                if self.lighting.cast_shadows {
                    let reaches = |light: &Light| self.reaches(&point, &normal, light);
                    self.lighting.shade_visible(material, &point, &normal, &Point3::origin(), reaches)
                } else {
                    self.lighting.shade(material, &point, &normal, &Point3::origin())
                }
            }
        }
    }

    /// True when no primitive lies between `point` (on a surface with unit `normal` facing the
    /// light) and `light`: the shadow ray of the colour image.
    fn reaches(&self, point: &Point3<f64>, normal: &Vector3<f64>, light: &Light) -> bool {
        let origin = point + normal * SHADOW_OFFSET_M;
        let (dir, t_max) = match *light {
            Light::Directional { towards_light, .. } => (towards_light.into_inner(), f64::INFINITY),
            Light::Point { position, .. } => (position - origin, 1.0),
        };
        let ray = Ray::new(origin, dir);
        let dir2 = dir.norm_squared();
        self.shapes.iter().zip(&self.spheres).all(|(shape, sphere)| {
            if let Some((c, r)) = sphere {
                // Cheap rejection by the bounding sphere: behind the ray's origin or off its line.
                let w = c - origin;
                let along = w.dot(&dir);
                if (along < 0.0 && w.norm_squared() > r * r) || w.cross(&dir).norm_squared() > r * r * dir2 {
                    return true;
                }
            }
            shape.intersect(&ray, 1e-12, t_max).is_none()
        })
    }

    /// The projector's light that primitive `i` returns from `point` (unit `normal` facing the
    /// camera) toward the camera: the mean over the colour channels of its shading under a
    /// point light of intensity 1 at the projector (see [`PixelGeometry::ret`]).
    fn projector_return(&self, i: u32, point: &Point3<f64>, normal: &Vector3<f64>) -> f64 {
        let shade = self.projector_light.shade(&self.materials[i as usize], point, normal, &Point3::origin());
        shade.iter().sum::<f64>() / 3.0
    }

    /// The infrared light, `[pattern, ambient]` electrons, from what a ray hit (`sample.lit`:
    /// the projector reaches it): the dot at the point's projector coordinates times the
    /// projector's irradiance and the surface's reflectance (the mean of its colour channels,
    /// with its sheen toward the camera), and the ambient infrared times the albedo.
    fn infrared(&self, hit: &Option<SurfaceHit>, sample: &Sample) -> [f32; 2] {
        let (Some(setup), Some((i, point, _))) = (&self.infrared, hit) else { return [0.0; 2] };
        let material = &self.materials[*i as usize];
        let ambient = setup.ambient_electrons * material.albedo.iter().sum::<f64>() / 3.0;
        if !sample.lit || point.z <= 1e-9 {
            return [0.0, ambient as f32];
        }
        let irradiance = sample.ret;
        let x = self.camera.cx + self.camera.fx * (point.x - setup.projector_x) / point.z;
        let y = self.camera.cy + self.camera.fy * point.y / point.z;
        let dots = setup.projector.pattern.at(x, y) as f64;
        [(setup.dot_electrons * irradiance * dots) as f32, ambient as f32]
    }

    fn centre_sample(&self, u: usize, v: usize, masks: &ShadowMasks) -> (PixelGeometry, [f32; 3], [f32; 2]) {
        let (s, hit) = self.sample(u as f64, v as f64, u, v, masks);
        let g = PixelGeometry {
            z: if hit.is_some() { s.z as f32 } else { 0.0 },
            cos: s.cos as f32,
            lit: s.lit,
            ret: s.ret as f32,
            primitive: hit.map_or(NO_PRIMITIVE, |h| h.0),
            edge: NO_EDGE,
        };
        let ir = self.infrared(&hit, &s);
        (g, self.radiance(hit).map(|c| c as f32), ir)
    }

    /// The infrared light of pixel `(u, v)` as the mean over `n x n` sub-rays of its footprint.
    fn infrared_supersampled(&self, u: usize, v: usize, masks: &ShadowMasks, n: usize) -> [f32; 2] {
        let mut sum = [0f64; 2];
        for (dx, dy) in sub_pixel_offsets(n, 1.0) {
            let (sample, hit) = self.sample(u as f64 + dx, v as f64 + dy, u, v, masks);
            let ir = self.infrared(&hit, &sample);
            sum[0] += ir[0] as f64;
            sum[1] += ir[1] as f64;
        }
        let k = 1.0 / (n * n) as f64;
        sum.map(|x| (x * k) as f32)
    }

    /// Sub-rays over a pixel where primitives meet: the depth edge it straddles (when a
    /// neighbour's depth differs by more than the edge jump), its anti-aliased colour, and its
    /// infrared light (speckle model).
    fn refine(&self, u: usize, v: usize, depth_jump: bool, masks: &ShadowMasks) -> Refined {
        let depth = &self.sensor.depth;
        let edge = depth_jump
            .then(|| {
                let n = depth.edge_samples_per_axis as usize;
                let mut samples = [Sample { z: 0.0, lit: false, cos: 0.0, ret: 0.0 }; MAX_SUB_RAYS];
                let mut hits = [None; MAX_SUB_RAYS];
                let mut depths = [0f64; MAX_SUB_RAYS];
                let offsets = sub_pixel_offsets(n, depth.edge_window_px);
                for (((slot, hit), z), (dx, dy)) in samples.iter_mut().zip(&mut hits).zip(&mut depths).zip(offsets) {
                    let x = u as f64 + dx;
                    let (sample, surface) = self.unshadowed_sample(x, v as f64 + dy, u, v);
                    (*slot, *hit, *z) = (sample, surface.map(|(_, point, facing)| (x, point, facing)), sample.z);
                }
                // The shadow test only matters where the window holds an edge.
                let depths = &mut depths[..n * n];
                depths.sort_by(f64::total_cmp);
                depth_split(depths, depth.edge_jump_m)?;
                for (slot, hit) in samples.iter_mut().zip(&hits) {
                    if let Some((x, point, facing)) = hit {
                        slot.lit = self.lit(point, facing, *x, v, masks.planes | masks.columns[u]);
                    }
                }
                classify_edge(&mut samples[..n * n], depth.edge_jump_m)
            })
            .flatten();
        let m = self.sensor.color.samples_per_axis as usize;
        let mut color = [0f64; 3];
        for (dx, dy) in sub_pixel_offsets(m, 1.0) {
            let hit = self
                .cast(u as f64 + dx, v as f64 + dy, u, v)
                .map(|(t, i, normal, dir)| (i, Point3::from(dir * t), normal));
            let radiance = self.radiance(hit);
            for c in 0..3 {
                color[c] += radiance[c];
            }
        }
        let k = 1.0 / (m * m) as f64;
        let ir = self.infrared.as_ref().map(|setup| self.infrared_supersampled(u, v, masks, setup.samples_per_axis));
        (edge, color.map(|c| (c * k) as f32), ir)
    }
}

/// `n * n` sub-ray offsets over a square `window` (pixels) centred on the pixel: a skewed grid
/// whose samples all have distinct x and distinct y (`n^2` levels of coverage along either image
/// axis, for edges near horizontal or vertical).
fn sub_pixel_offsets(n: usize, window: f64) -> impl Iterator<Item = (f64, f64)> {
    let nf = n as f64;
    (0..n).flat_map(move |j| {
        (0..n).map(move |i| {
            let x = (i as f64 + (j as f64 + 0.5) / nf) / nf - 0.5;
            let y = (j as f64 + (i as f64 + 0.5) / nf) / nf - 0.5;
            (x * window, y * window)
        })
    })
}

/// Where sorted depths split at their largest gap, when it exceeds `jump_m` (an edge): the
/// count of the nearer side.
fn depth_split(sorted: &[f64], jump_m: f64) -> Option<usize> {
    let mut split = None;
    let mut largest = jump_m;
    for (k, pair) in sorted.windows(2).enumerate() {
        if pair[0].is_infinite() {
            break;
        }
        let gap = pair[1] - pair[0];
        if gap > largest {
            largest = gap;
            split = Some(k + 1);
        }
    }
    split
}

/// Splits a window's samples at their largest depth gap; an edge when it exceeds `jump_m`.
fn classify_edge(samples: &mut [Sample], jump_m: f64) -> Option<EdgePixel> {
    samples.sort_by(|a, b| a.z.total_cmp(&b.z));
    let mut depths = [0f64; MAX_SUB_RAYS];
    for (z, s) in depths.iter_mut().zip(samples.iter()) {
        *z = s.z;
    }
    let split = depth_split(&depths[..samples.len()], jump_m)?;
    let readable = |x: &&Sample| x.lit && x.z.is_finite();
    let layer = |s: &[Sample]| {
        let (count, z, cos, ret) = s
            .iter()
            .filter(readable)
            .fold((0usize, 0.0, 0.0, 0.0), |(n, z, cos, ret), x| (n + 1, z + x.z, cos + x.cos, ret + x.ret));
        if count == 0 || count * 2 < s.len() {
            return None;
        }
        let k = 1.0 / count as f64;
        Some(Layer { z: (z * k) as f32, cos: (cos * k) as f32, ret: (ret * k) as f32 })
    };
    let (count, sum, ret) =
        samples.iter().filter(readable).fold((0usize, 0.0, 0.0), |(n, z, ret), x| (n + 1, z + x.z, ret + x.ret));
    let (mixed_z, mixed_ret) = if count == 0 { (0.0, 0.0) } else { (sum / count as f64, ret / count as f64) };
    Some(EdgePixel {
        foreground: layer(&samples[..split]),
        background: layer(&samples[split..]),
        foreground_share: split as f32 / samples.len() as f32,
        mixed_z: mixed_z as f32,
        mixed_ret: mixed_ret as f32,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ProjectorSide;
    use nalgebra::Isometry3;

    /// A sensor with no noise and no random dropouts: only geometry, shadows and quantisation.
    fn ideal() -> SensorConfig {
        let mut s = SensorConfig::default();
        s.depth.disparity_noise_px = 0.0;
        s.depth.dropout_probability = 0.0;
        s.depth.dark_return_half = 0.0;
        s.depth.saturated_return_half = 0.0;
        s.depth.grazing_dropout_start_deg = 89.999;
        s.depth.edge_dropout_probability = 0.0;
        s.depth.edge_mixed_probability = 0.0;
        s.color.noise_std_levels = 0.0;
        s.color.blur_sigma_px = 0.0;
        s
    }

    /// A scene built directly in the optical frame (camera pose = identity).
    fn optical_scene() -> Scene {
        Scene::new(Isometry3::identity())
    }

    /// The nearest primitive along the centre ray of every pixel, by testing every primitive.
    fn brute_force(scene: &Scene, camera: &CameraModel) -> Vec<Option<(usize, f64)>> {
        let optical_from_world = scene.camera_pose.inverse();
        let shapes: Vec<Shape> = scene.primitives.iter().map(|p| p.shape.transformed(&optical_from_world)).collect();
        (0..camera.height * camera.width)
            .map(|i| {
                let (x, y) = camera.normalized((i % camera.width) as f64, (i / camera.width) as f64);
                let ray = Ray::new(Point3::origin(), Vector3::new(x, y, 1.0));
                let mut best: Option<(usize, f64)> = None;
                for (k, s) in shapes.iter().enumerate() {
                    if let Some(h) = s.intersect(&ray, 1e-9, best.map_or(f64::INFINITY, |b| b.1)) {
                        best = Some((k, h.t));
                    }
                }
                best
            })
            .collect()
    }

    #[test]
    fn culled_tracing_sees_what_testing_every_primitive_sees() {
        use rand::{Rng, SeedableRng};
        let sensor = ideal();
        let camera = sensor.camera_model();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        for _ in 0..3 {
            let pitch = rng.random_range(-0.6..0.6);
            let pose =
                Isometry3::rotation(Vector3::new(pitch, rng.random_range(-0.5..0.5), rng.random_range(-0.3..0.3)));
            let mut scene = Scene::new(pose);
            scene.add(
                Shape::plane(Point3::new(0.0, 0.0, 3.0), Vector3::new(0.1, 0.2, -1.0)).unwrap(),
                Material::matte([0.7; 3]),
            );
            for _ in 0..12 {
                let c =
                    Point3::new(rng.random_range(-1.5..1.5), rng.random_range(-1.2..1.2), rng.random_range(-0.5..2.5));
                let a =
                    Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
                if rng.random_bool(0.7) {
                    let shape = Shape::pipe(c, a, rng.random_range(0.01..0.1), rng.random_range(0.1..3.0)).unwrap();
                    scene.add(shape, Material::pvc([0.5; 3]));
                } else {
                    let pose = Isometry3::new(c.coords, a);
                    let size = Vector3::new(
                        rng.random_range(0.02..0.6),
                        rng.random_range(0.02..0.6),
                        rng.random_range(0.02..0.6),
                    );
                    scene.add(Shape::cuboid(pose, size).unwrap(), Material::matte([0.4; 3]));
                }
            }
            let traced = trace(&scene, &sensor).unwrap();
            let expected = brute_force(&scene, &camera);
            for (i, e) in expected.iter().enumerate() {
                let (u, v) = ((i % camera.width as usize) as u32, (i / camera.width as usize) as u32);
                assert_eq!(traced.primitive_at(u, v), e.map(|e| e.0), "pixel ({u}, {v})");
            }
        }
    }

    #[test]
    fn shadow_masks_keep_every_primitive_that_may_shadow() {
        for side in [ProjectorSide::Right, ProjectorSide::Left] {
            let mut sensor = ideal();
            sensor.depth.projector_side = side;
            let mut scene = wall_scene(2.0);
            scene.add(Shape::plane(Point3::new(0.0, 0.3, 0.0), -Vector3::y()).unwrap(), Material::matte([0.5; 3]));
            for k in 0..4 {
                let x = -0.3 + 0.2 * k as f64;
                let axis = Vector3::new(0.2 * k as f64 - 0.3, 1.0, 0.3);
                scene.add(
                    Shape::pipe(Point3::new(x, 0.0, 0.8 + 0.2 * k as f64), axis, 0.03, 0.5).unwrap(),
                    Material::pvc([0.4; 3]),
                );
                let pose = Isometry3::new(Vector3::new(-x, 0.1, 1.2), Vector3::new(0.3 * k as f64, 0.2, 0.0));
                scene.add(Shape::cuboid(pose, Vector3::new(0.08, 0.1, 0.05)).unwrap(), Material::matte([0.3; 3]));
            }
            let camera = sensor.camera_model();
            let prepared = Prepared::new(&scene, &sensor, &camera).unwrap();
            let mut shadowed = 0;
            for v in (0..480).step_by(6) {
                let masks = prepared.shadow_masks(v);
                let n = prepared.rows[v].len().min(MASKED_CANDIDATES);
                let all = if n == 64 { u64::MAX } else { (1u64 << n) - 1 };
                for u in 0..640 {
                    // Sub-rays up to 0.9 px from the centre.
                    for (dx, dy) in sub_pixel_offsets(3, 2.0) {
                        let x = u as f64 + dx;
                        let Some((_, point, facing)) = prepared.unshadowed_sample(x, v as f64 + dy, u, v).1 else {
                            continue;
                        };
                        let masked = prepared.lit(&point, &facing, x, v, masks.planes | masks.columns[u]);
                        assert_eq!(masked, prepared.lit(&point, &facing, x, v, all), "({x}, {v}) {side:?}");
                        shadowed += usize::from(!masked);
                    }
                }
            }
            assert!(shadowed > 1000, "{shadowed} shadowed sub-rays");
        }
    }

    #[test]
    fn sub_pixel_offsets_are_distinct_along_both_axes_and_centred() {
        let offsets: Vec<(f64, f64)> = sub_pixel_offsets(4, 1.5).collect();
        assert_eq!(offsets.len(), 16);
        let mut xs: Vec<f64> = offsets.iter().map(|o| o.0).collect();
        let mut ys: Vec<f64> = offsets.iter().map(|o| o.1).collect();
        xs.sort_by(f64::total_cmp);
        ys.sort_by(f64::total_cmp);
        for w in [&xs, &ys] {
            for k in 0..16 {
                // Evenly spread over the window: (k + 0.5) / 16 of it.
                assert!((w[k] - ((k as f64 + 0.5) / 16.0 - 0.5) * 1.5).abs() < 1e-12, "{w:?}");
            }
        }
    }

    #[test]
    fn plane_depth_equals_the_analytic_value_within_a_quantisation_step() {
        let sensor = ideal();
        let mut scene = optical_scene();
        let normal = Vector3::new(0.2, -0.3, -1.0);
        let p0 = Point3::new(0.0, 0.0, 1.3);
        scene.add(Shape::plane(p0, normal).unwrap(), Material::matte([0.5; 3]));
        let frame = render(&scene, &sensor, 0, 0).unwrap();
        let camera = sensor.camera_model();
        let fb = sensor.camera.fx_px * sensor.depth.baseline_m;
        for (u, v) in [(0u32, 0u32), (320, 240), (639, 479), (100, 400), (600, 30)] {
            let (x, y) = camera.normalized(u as f64, v as f64);
            let d = Vector3::new(x, y, 1.0);
            let z = normal.dot(&p0.coords) / normal.dot(&d);
            let got = frame.depth.get(u, v) as f64;
            let half_step = 0.5 * sensor.depth_step_m(z) + 1e-5;
            assert!((got - z).abs() <= half_step, "({u},{v}): {got} vs {z}");
            // And exactly the depth of the nearest 1/8 px disparity.
            let expected = fb / ((fb / z / 0.125).round() * 0.125);
            assert!((got - expected).abs() < 1e-5, "({u},{v}): {got} vs {expected}");
        }
    }

    #[test]
    fn pipe_silhouette_width_matches_f_d_over_z() {
        let sensor = ideal();
        let (d, z) = (0.032, 1.2);
        let mut scene = optical_scene();
        scene.add(Shape::plane(Point3::new(0.0, 0.0, 2.0), -Vector3::z()).unwrap(), Material::matte([0.8; 3]));
        // Horizontal pipe whose axis passes through the optical axis at depth z, slightly
        // rolled so that the edge's sub-pixel phase varies along it.
        let axis = Vector3::new(1.0, 0.01, 0.0);
        scene.add(Shape::pipe(Point3::new(0.0, 0.0, z), axis, d, 1.0).unwrap(), Material::pvc([0.4; 3]));
        let traced = trace(&scene, &sensor).unwrap();
        let f = sensor.camera.fx_px;
        let analytic = 2.0 * f * (d / 2.0 / z).asin().tan();
        assert!((analytic - f * d / z).abs() < 0.01);
        let columns = 200..440u32;
        let mut depth_count = 0usize;
        let frame = traced.sense(5, 0);
        for u in columns.clone() {
            let n = (0..480).filter(|&v| traced.primitive_at(u, v) == Some(1)).count() as f64;
            assert!((n - analytic).abs() <= 1.0, "column {u}: {n} px vs {analytic}");
            depth_count +=
                (0..480).filter(|&v| (frame.depth.get(u, v) as f64) < 1.5 && frame.depth.get(u, v) > 0.0).count();
        }
        // With foreground chosen by coverage, the mean width in depth is unbiased.
        let mean = depth_count as f64 / columns.len() as f64;
        assert!((mean - analytic).abs() < 0.35, "{mean} vs {analytic}");
        assert!(traced.edge_pixel_count() > 2 * columns.len());
    }

    /// The occlusion shadow left (projector right) or right of a box 1 m away on a wall at 2 m.
    fn shadow_run(side: ProjectorSide) -> (usize, usize, f64) {
        let mut sensor = ideal();
        sensor.depth.projector_side = side;
        let (zp, zw) = (1.0, 2.0);
        let mut scene = optical_scene();
        scene.add(Shape::plane(Point3::new(0.0, 0.0, zw), -Vector3::z()).unwrap(), Material::matte([0.8; 3]));
        // Box spanning x in [-0.02, 0.08] (its side faces hidden from the camera at x = 0 only
        // partly; the row used is through its front face).
        let pose = Isometry3::translation(0.03, 0.0, zp + 0.05);
        scene.add(Shape::cuboid(pose, Vector3::new(0.1, 0.2, 0.1)).unwrap(), Material::matte([0.3; 3]));
        let traced = trace(&scene, &sensor).unwrap();
        let v = 240;
        let on_box: Vec<u32> = (0..640).filter(|&u| traced.primitive_at(u, v) == Some(1)).collect();
        let (first, last) = (on_box[0], *on_box.last().unwrap());
        let left = (0..first).rev().take_while(|&u| !traced.is_lit(u, v)).count();
        let right = (last + 1..640).take_while(|&u| !traced.is_lit(u, v)).count();
        let f = sensor.camera.fx_px;
        let predicted = f * sensor.depth.baseline_m * (1.0 / zp - 1.0 / zw);
        (left, right, predicted)
    }

    #[test]
    fn shadow_falls_on_the_predicted_side_with_the_predicted_width() {
        let (left, right, predicted) = shadow_run(ProjectorSide::Right);
        assert!((predicted - 21.39).abs() < 0.01);
        assert!((left as f64 - predicted).abs() <= 1.0, "left {left} vs {predicted}");
        assert_eq!(right, 0);
        let (left, right, predicted) = shadow_run(ProjectorSide::Left);
        assert!((right as f64 - predicted).abs() <= 1.0, "right {right} vs {predicted}");
        assert_eq!(left, 0);
    }

    #[test]
    fn pipe_shadow_width_follows_the_baseline_formula() {
        let sensor = ideal();
        let (d, zp, zw) = (0.048, 0.9, 1.7);
        let mut scene = optical_scene();
        scene.add(Shape::plane(Point3::new(0.0, 0.0, zw), -Vector3::z()).unwrap(), Material::matte([0.8; 3]));
        scene.add(Shape::pipe(Point3::new(0.0, 0.0, zp), Vector3::y(), d, 1.0).unwrap(), Material::pvc([0.4; 3]));
        let traced = trace(&scene, &sensor).unwrap();
        let f = sensor.camera.fx_px;
        let b = sensor.depth.baseline_m;
        let predicted = b * (zw - zp) / zp * f / zw;
        let v = 240;
        let on_pipe: Vec<u32> = (0..640).filter(|&u| traced.primitive_at(u, v) == Some(1)).collect();
        let wall_shadow = (0..on_pipe[0]).rev().take_while(|&u| !traced.is_lit(u, v)).count();
        assert!((wall_shadow as f64 - predicted).abs() <= 1.5, "{wall_shadow} vs {predicted}");
        let right = (on_pipe.last().unwrap() + 1..640).take_while(|&u| !traced.is_lit(u, v)).count();
        assert_eq!(right, 0);
    }

    fn wall_scene(z: f64) -> Scene {
        let mut scene = optical_scene();
        scene.add(Shape::plane(Point3::new(0.0, 0.0, z), -Vector3::z()).unwrap(), Material::matte([0.7; 3]));
        scene
    }

    #[test]
    fn random_and_grazing_dropouts_happen_at_their_rates() {
        let mut sensor = ideal();
        sensor.depth.dropout_probability = 0.1;
        let frame = render(&wall_scene(1.2), &sensor, 9, 0).unwrap();
        let dropped = 1.0 - frame.depth.valid_count() as f64 / (640.0 * 480.0);
        assert!((dropped - 0.1).abs() < 0.005, "{dropped}");

        // A plane seen at 75 deg incidence at the image centre: p = ((75-60)/30)^2 = 0.25.
        let mut sensor = ideal();
        sensor.depth.grazing_dropout_start_deg = 60.0;
        let mut scene = optical_scene();
        let a = 75f64.to_radians();
        scene.add(
            Shape::plane(Point3::new(0.0, 0.0, 1.5), Vector3::new(a.sin(), 0.0, -a.cos())).unwrap(),
            Material::matte([0.7; 3]),
        );
        let frame = render(&scene, &sensor, 9, 0).unwrap();
        let patch: Vec<f32> =
            (230..250).flat_map(|v| (318..322).map(move |u| (u, v))).map(|(u, v)| frame.depth.get(u, v)).collect();
        let dropped = patch.iter().filter(|&&z| z == 0.0).count() as f64 / patch.len() as f64;
        assert!((dropped - 0.25).abs() < 0.1, "{dropped}");
    }

    #[test]
    fn dark_and_shiny_pipes_lose_their_flanks_and_a_pvc_one_does_not() {
        // A level 40 mm pipe `z` ahead before a white wall; the share of its own pixels (those
        // its centre rays hit, edges aside) that read, in the middle third of its height and in
        // the outer thirds.
        let sensor = {
            let mut s = SensorConfig::default();
            s.depth.dropout_probability = 0.0;
            s
        };
        let radius = 0.02;
        let shares = |material: Material, z: f64| {
            let mut scene = wall_scene(z + 0.5);
            scene.add(Shape::pipe(Point3::new(0.0, 0.0, z), Vector3::x(), 2.0 * radius, 1.0).unwrap(), material);
            let traced = trace(&scene, &sensor).unwrap();
            let depth = traced.sense_depth(4, 0);
            let half_px = radius * sensor.camera.fy_px / z;
            let (mut middle, mut flanks) = ((0, 0), (0, 0));
            for v in 180..300usize {
                for u in 200..440usize {
                    let g = &traced.pixels[v * traced.width + u];
                    if g.primitive != 1 || g.edge != NO_EDGE {
                        continue;
                    }
                    let across = (v as f64 - sensor.camera.cy_px).abs() / half_px;
                    let tally = if across < 1.0 / 3.0 { &mut middle } else { &mut flanks };
                    tally.0 += usize::from(depth.get(u as u32, v as u32) > 0.0);
                    tally.1 += 1;
                }
            }
            (middle.0 as f64 / middle.1 as f64, flanks.0 as f64 / flanks.1 as f64)
        };
        // What a matte pipe of `albedo` should read from `lo` to `hi` of its radius across its
        // image: at a fraction x the surface turns by asin(x), its return is albedo cos / range^2.
        let expected = |albedo: f64, z: f64, lo: f64, hi: f64| {
            let n = 1000;
            let xs = (0..n).map(|k| lo + (hi - lo) * (k as f64 + 0.5) / n as f64);
            let p = |x: f64| {
                let cos = (1.0 - x * x).sqrt();
                crate::return_read_probability(albedo * cos / (z - radius * cos).powi(2), &sensor.depth)
            };
            xs.map(p).sum::<f64>() / n as f64
        };
        let pvc = shares(Material::pvc([0.4; 3]), 1.5);
        assert!(pvc.0 > 0.99 && pvc.1 > 0.95, "pvc {pvc:?}");
        // Black rubber, 3 %: facing at 1.5 m it returns 0.013, above the half point 0.008, so
        // its middle reads and its flanks turned beyond about 53 deg do not; at 2 m it returns
        // 0.0077 facing, and most of it is lost.
        for z in [1.5, 2.0] {
            let dark = shares(Material::matte([0.03; 3]), z);
            let (middle, flanks) = (expected(0.03, z, 0.0, 1.0 / 3.0), expected(0.03, z, 1.0 / 3.0, 0.97));
            assert!(
                (dark.0 - middle).abs() < 0.08 && (dark.1 - flanks).abs() < 0.06,
                "dark at {z} m {dark:?}, expected {middle:.2} and {flanks:.2}"
            );
        }
        // Polished metal: 1.5 % diffuse; the mirror lobe about the normal facing the camera.
        let shiny = shares(Material::polished_metal([0.015; 3]), 1.5);
        assert!(shiny.0 > 0.9 && shiny.1 < 0.3, "shiny {shiny:?}");
    }

    #[test]
    fn a_dark_surface_in_view_leaves_every_other_reading_as_it_was() {
        // The light returned is drawn from a stream of its own: losing a dark pipe's pixels
        // moves no other pixel's noise, edge or dropout.
        let mut scene = wall_scene(2.0);
        scene
            .add(Shape::pipe(Point3::new(0.0, 0.0, 1.8), Vector3::x(), 0.04, 1.0).unwrap(), Material::matte([0.02; 3]));
        let with_loss = SensorConfig::default();
        let mut without = SensorConfig::default();
        without.depth.dark_return_half = 0.0;
        let traced = trace(&scene, &with_loss).unwrap();
        let (a, b) = (traced.sense_depth(6, 0), trace(&scene, &without).unwrap().sense_depth(6, 0));
        let (mut lost, mut other) = (0, 0);
        for (i, g) in traced.pixels.iter().enumerate() {
            if g.primitive == 1 {
                lost += usize::from(a.data[i] == 0.0 && b.data[i] > 0.0);
            } else if g.edge == NO_EDGE {
                // (An edge pixel beside the pipe may read the pipe's side of its window.)
                assert_eq!(a.data[i], b.data[i], "pixel {i}");
                other += 1;
            }
        }
        assert!(lost > 500 && other > 250_000, "{lost} lost, {other} others");
    }

    #[test]
    fn edge_pixels_drop_or_mix_by_their_probabilities() {
        let scene = {
            let mut s = wall_scene(2.0);
            s.add(Shape::pipe(Point3::new(0.0, 0.0, 1.0), Vector3::x(), 0.04, 1.0).unwrap(), Material::pvc([0.4; 3]));
            s
        };
        let mut sensor = ideal();
        sensor.depth.edge_mixed_probability = 1.0;
        let traced = trace(&scene, &sensor).unwrap();
        let frame = traced.sense(1, 0);
        let between = frame.depth.data.iter().filter(|&&z| z > 1.1 && z < 1.9).count();
        assert!(between > 400, "{between} mixed pixels");
        let mut sensor = ideal();
        sensor.depth.edge_dropout_probability = 1.0;
        let traced = trace(&scene, &sensor).unwrap();
        let frame = traced.sense(1, 0);
        let zeros = frame.depth.data.iter().filter(|&&z| z == 0.0).count();
        let shadowed = traced.pixels.iter().filter(|g| !g.lit && g.edge == NO_EDGE).count();
        assert_eq!(zeros, traced.edge_pixel_count() + shadowed);
        assert_eq!(frame.depth.data.iter().filter(|&&z| z > 1.1 && z < 1.9).count(), 0);
    }

    #[test]
    fn lambertian_colour_at_a_known_pixel() {
        let sensor = ideal();
        let mut scene = Scene::new(Scene::level_camera_pose(1.0));
        scene.add(Shape::plane(Point3::new(1.5, 0.0, 0.0), -Vector3::x()).unwrap(), Material::matte([0.6, 0.5, 0.4]));
        let frame = render(&scene, &sensor, 0, 0).unwrap();
        let towards = Vector3::new(-0.6f64, 0.4, 0.7).normalize();
        let diffuse = 0.35 + 0.7 * towards.dot(&-Vector3::x());
        let expected = [0.6, 0.5, 0.4].map(|a: f64| ((a * diffuse).powf(1.0 / 2.2) * 255.0).round() as u8);
        assert_eq!(frame.color.get(320, 240), expected);
    }

    #[test]
    fn a_cast_shadow_is_darker_than_its_lit_neighbour_by_the_lambert_ratio() {
        let sensor = ideal();
        let mut scene = optical_scene();
        let albedo = [0.6, 0.5, 0.4];
        scene.add(Shape::plane(Point3::new(0.0, 0.0, 2.0), -Vector3::z()).unwrap(), Material::matte(albedo));
        let occluder = Isometry3::translation(0.3, 0.0, 1.2);
        scene.add(Shape::cuboid(occluder, Vector3::new(0.2, 0.2, 0.05)).unwrap(), Material::matte([0.3; 3]));
        let towards = Vector3::new(0.5, -0.3, -1.0);
        let (ambient, intensity) = (0.3, 0.6);
        scene.lighting = Lighting {
            ambient,
            lights: vec![Light::Directional { towards_light: nalgebra::Unit::new_normalize(towards), intensity }],
            cast_shadows: true,
        };
        let traced = trace(&scene, &sensor).unwrap();
        // The occluder's centre cast along the light onto the wall.
        let shadow = Point3::new(0.3, 0.0, 1.2) - towards * (0.8 / -towards.z);
        let (u, v) = sensor.camera_model().project(&shadow).unwrap();
        let (u, v) = (u.round() as usize, v.round() as usize);
        let radiance = |u: usize, v: usize| traced.radiance[v * traced.width + u];
        let cos = towards.normalize().dot(&-Vector3::z());
        for (k, &a) in albedo.iter().enumerate() {
            let (dark, lit) = (radiance(u, v)[k] as f64, radiance(u - 80, v)[k] as f64);
            assert!((dark - a * ambient).abs() < 1e-6, "{dark}");
            assert!((lit - a * (ambient + intensity * cos)).abs() < 1e-6, "{lit}");
            assert!((dark / lit - ambient / (ambient + intensity * cos)).abs() < 1e-5);
        }
        assert_eq!(traced.primitive_at(u as u32, v as u32), Some(0));
        // Without cast shadows the same pixel is lit.
        scene.lighting.cast_shadows = false;
        let unshadowed = trace(&scene, &sensor).unwrap();
        assert!(
            (unshadowed.radiance[v * traced.width + u][0] as f64 - albedo[0] * (ambient + intensity * cos)).abs()
                < 1e-6
        );
    }

    #[test]
    fn dim_light_gives_more_relative_colour_noise() {
        let relative_noise = |preset: crate::LightingPreset| {
            let mut sensor = SensorConfig::default();
            sensor.color.blur_sigma_px = 0.0;
            sensor.color.exposure_gain = preset.exposure_gain();
            let mut scene = Scene::new(Scene::level_camera_pose(1.0));
            scene.lighting = preset.lighting();
            scene.add(Shape::plane(Point3::new(1.5, 0.0, 0.0), -Vector3::x()).unwrap(), Material::matte([0.5; 3]));
            let frame = render(&scene, &sensor, 3, 0).unwrap();
            let patch: Vec<f64> = (200..280)
                .flat_map(|v| (280..360).map(move |u| (u, v)))
                .map(|(u, v)| frame.color.get(u, v)[1] as f64)
                .collect();
            let mean = patch.iter().sum::<f64>() / patch.len() as f64;
            let std = (patch.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / patch.len() as f64).sqrt();
            (mean, std / mean)
        };
        let (room_mean, room) = relative_noise(crate::LightingPreset::Room);
        let (dim_mean, dim) = relative_noise(crate::LightingPreset::Dim);
        // The gain keeps the dim image visible, but its noise is 2.5 times the room's in levels.
        assert!(dim_mean > 0.4 * room_mean, "{dim_mean} vs {room_mean}");
        assert!(dim > 2.0 * room, "relative noise {dim} vs {room}");
    }

    #[test]
    fn same_seed_gives_identical_bytes_serial_or_parallel() {
        let mut scene = wall_scene(1.6);
        scene.add(
            Shape::pipe(Point3::new(0.05, 0.0, 0.9), Vector3::new(1.0, 0.1, 0.2), 0.026, 0.8).unwrap(),
            Material::pvc([0.5; 3]),
        );
        let sensor = SensorConfig::default();
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| render(&scene, &sensor, 77, 3).unwrap())
        };
        let (serial, parallel) = (run(1), run(2));
        assert_eq!(serial, parallel);
        // Cast shadows and failed depth too.
        let mut shadowed = scene.clone();
        shadowed.lighting = crate::LightingPreset::Side.lighting();
        let failed = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| trace(&shadowed, &sensor).unwrap().sense_failed_depth(77, 3))
        };
        assert_eq!(failed(1), failed(2));
        let dir = tempfile::tempdir().unwrap();
        let bytes = |f: &Frame, name: &str| {
            let path = dir.path().join(name);
            f.depth.write_png(&path).unwrap();
            std::fs::read(&path).unwrap()
        };
        assert_eq!(bytes(&serial, "a.png"), bytes(&render(&scene, &sensor, 77, 3).unwrap(), "b.png"));
        let other = render(&scene, &sensor, 78, 3).unwrap();
        assert_ne!(other.depth, serial.depth);
        assert_ne!(other.color, serial.color);
    }
}
