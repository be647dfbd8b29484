//! Colour: materials, lights, Lambertian shading with a soft specular sheen, and the colour
//! sensor (blur, encoding gamma, noise).

use nalgebra::{Isometry3, Point3, Unit, Vector3};
use rayon::prelude::*;
use rung_rgbd::ColorImage;

use crate::config::ColorConfig;
use crate::filter::{gaussian_kernel, Blur, BAND_ROWS};
use crate::seed::{row_rng, Normals, Stream};

/// How a surface reflects light: diffuse albedo (linear RGB in [0, 1]) and a Blinn-Phong sheen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Diffuse reflectance per colour channel (linear RGB, 0 to 1).
    pub albedo: [f64; 3],
    /// Specular reflectance (0 = matte).
    pub specular: f64,
    /// Blinn-Phong exponent.
    pub shininess: f64,
}

impl Material {
    /// A matte surface of the given albedo.
    pub const fn matte(albedo: [f64; 3]) -> Self {
        Material { albedo, specular: 0.0, shininess: 1.0 }
    }

    /// PVC pipe: a diffuse colour with a soft sheen.
    pub const fn pvc(albedo: [f64; 3]) -> Self {
        Material { albedo, specular: 0.12, shininess: 24.0 }
    }

    /// Polished metal: a dark diffuse `albedo` and a narrow mirror lobe. Half the light goes
    /// into the lobe; at its peak that is (n + 8) / 8 times what a white matte surface returns
    /// (the normalised Blinn-Phong lobe of exponent n = 60), 4.25 times.
    ///
    /// ```
    /// use nalgebra::{Point3, Vector3};
    /// use rung_sim::{Light, Lighting, Material};
    /// let light = Lighting { ambient: 0.0, lights: vec![Light::Point { position: Point3::origin(), intensity: 1.0 }], cast_shadows: false };
    /// let (p, n) = (Point3::new(0.0, 0.0, 1.0), -Vector3::z());
    /// let metal = Material::polished_metal([0.05; 3]);
    /// // Facing the light and the eye: far brighter than white; turned 30 deg: the diffuse part.
    /// assert!(light.shade(&metal, &p, &n, &Point3::origin())[0] > 4.0);
    /// let turned = Vector3::new(30f64.to_radians().sin(), 0.0, -30f64.to_radians().cos());
    /// assert!(light.shade(&metal, &p, &turned, &Point3::origin())[0] < 0.1);
    /// ```
    pub const fn polished_metal(albedo: [f64; 3]) -> Self {
        Material { albedo, specular: 0.5 * (60.0 + 8.0) / 8.0, shininess: 60.0 }
    }
}

/// A light source (white light; intensity 1 lights a surface facing it to its albedo).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Light {
    /// A distant light; `towards_light` points from the scene to the light.
    Directional {
        /// Unit direction from the scene toward the light.
        towards_light: Unit<Vector3<f64>>,
        /// The light's intensity.
        intensity: f64,
    },
    /// A point light whose `intensity` is the one at 1 m (falls off with the distance squared).
    Point {
        /// Where the light is.
        position: Point3<f64>,
        /// The light's intensity at 1 m.
        intensity: f64,
    },
}

impl Light {
    fn transformed(&self, iso: &Isometry3<f64>) -> Light {
        match *self {
            Light::Directional { towards_light, intensity } => {
                Light::Directional { towards_light: Unit::new_normalize(iso * towards_light.into_inner()), intensity }
            }
            Light::Point { position, intensity } => Light::Point { position: iso * position, intensity },
        }
    }
}

/// Ambient light plus light sources. With `cast_shadows`, a light reaches a point only when no
/// primitive lies between them (shadow rays in the colour image); the depth's occlusion shadows
/// come from the projector either way (see the depth model).
#[derive(Debug, Clone, PartialEq)]
pub struct Lighting {
    /// Light reaching every surface from everywhere (a surface shows `ambient * albedo` in
    /// shadow).
    pub ambient: f64,
    /// The light sources.
    pub lights: Vec<Light>,
    /// Whether primitives shadow each other in the colour image.
    pub cast_shadows: bool,
}

impl Default for Lighting {
    /// A room: ambient light plus a light from above, behind and left of a camera looking along
    /// world +x with z up; no cast shadows (the [`LightingPreset`]s cast them).
    fn default() -> Self {
        Lighting {
            ambient: 0.35,
            lights: vec![Light::Directional {
                towards_light: Unit::new_normalize(Vector3::new(-0.6, 0.4, 0.7)),
                intensity: 0.7,
            }],
            cast_shadows: false,
        }
    }
}

impl Lighting {
    /// The lighting expressed in another frame (`iso` maps the current frame to the new one).
    pub fn transformed(&self, iso: &Isometry3<f64>) -> Lighting {
        Lighting {
            ambient: self.ambient,
            lights: self.lights.iter().map(|l| l.transformed(iso)).collect(),
            cast_shadows: self.cast_shadows,
        }
    }

    /// Linear radiance of `material` at `point` with unit `normal`, seen from `eye`.
    ///
    /// ```
    /// use nalgebra::{Point3, Unit, Vector3};
    /// use rung_sim::{Light, Lighting, Material};
    /// let lighting = Lighting { ambient: 0.2, lights: vec![Light::Directional { towards_light: Unit::new_normalize(Vector3::new(0.0, 0.0, -1.0)), intensity: 0.5 }], cast_shadows: false };
    /// let c = lighting.shade(&Material::matte([0.5, 0.5, 0.5]), &Point3::new(0.0, 0.0, 2.0), &Vector3::new(0.0, 0.0, -1.0), &Point3::origin());
    /// assert!((c[0] - 0.5 * (0.2 + 0.5)).abs() < 1e-12);
    /// ```
    pub fn shade(
        &self,
        material: &Material,
        point: &Point3<f64>,
        normal: &Vector3<f64>,
        eye: &Point3<f64>,
    ) -> [f64; 3] {
        self.shade_visible(material, point, normal, eye, |_| true)
    }

    /// [`Lighting::shade`] where only the lights for which `reaches(light)` holds light the point
    /// (the others are shadowed); ambient light always does.
    ///
    /// ```
    /// use nalgebra::{Point3, Vector3};
    /// use rung_sim::{Lighting, Material};
    /// let (lighting, m) = (Lighting::default(), Material::matte([0.5; 3]));
    /// let (p, n) = (Point3::new(2.0, 0.0, 0.0), -Vector3::x());
    /// let shadowed = lighting.shade_visible(&m, &p, &n, &Point3::origin(), |_| false);
    /// assert!((shadowed[0] - 0.5 * lighting.ambient).abs() < 1e-12);
    /// ```
    pub fn shade_visible(
        &self,
        material: &Material,
        point: &Point3<f64>,
        normal: &Vector3<f64>,
        eye: &Point3<f64>,
        mut reaches: impl FnMut(&Light) -> bool,
    ) -> [f64; 3] {
        let to_eye = eye - point;
        let n = if normal.dot(&to_eye) < 0.0 { -normal } else { *normal };
        let (mut diffuse, mut specular) = (self.ambient, 0.0);
        for light in &self.lights {
            let (l, intensity) = match *light {
                Light::Directional { towards_light, intensity } => (towards_light.into_inner(), intensity),
                Light::Point { position, intensity } => {
                    let to = position - point;
                    let d2 = to.norm_squared().max(1e-6);
                    (to / d2.sqrt(), intensity / d2)
                }
            };
            let cos = n.dot(&l);
            if cos <= 0.0 || !reaches(light) {
                continue;
            }
            diffuse += intensity * cos;
            if material.specular > 0.0 {
                let h = (l + to_eye.normalize()).normalize();
                let c = n.dot(&h);
                // Below exp(-16 / shininess) the sheen is under 1e-7: skip the power.
                if c > 0.0 && c * material.shininess > material.shininess - 16.0 {
                    specular += intensity * power(c, material.shininess);
                }
            }
        }
        material.albedo.map(|a| a * diffuse + material.specular * specular)
    }
}

/// The lighting of a simulated room, `rung simulate --lighting NAME`: ambient level, one
/// directional light, and the colour camera's exposure (auto-exposure raises the gain in a dim
/// room, which amplifies the sensor noise with it). Directions are in the world frame (z up,
/// the protocol's camera looks along +x, so +y is the camera's left).
///
/// | preset | ambient | light (toward it) | intensity | exposure gain | shadows |
/// | --- | --- | --- | --- | --- | --- |
/// | room (default) | 0.35 | (-0.6, 0.4, 0.7): above, behind-left of the camera | 0.7 | 1.0 | yes |
/// | bright | 0.55 | (-0.3, 0.2, 0.93): overhead | 1.0 | 0.8 | yes |
/// | dim | 0.08 | (-0.6, 0.4, 0.7) | 0.22 | 2.5 | yes |
/// | side | 0.12 | (-0.35, 0.9, 0.25): low, from the camera's left | 0.9 | 1.0 | yes |
///
/// ```
/// use rung_sim::LightingPreset;
/// let dim: LightingPreset = "dim".parse().unwrap();
/// assert!(dim.lighting().ambient < LightingPreset::Room.lighting().ambient);
/// assert!(dim.exposure_gain() > 1.0);
/// assert!("dark".parse::<LightingPreset>().is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LightingPreset {
    /// Today's default lighting ([`Lighting::default`]), with cast shadows.
    #[default]
    Room,
    /// Brighter ambient and an overhead light.
    Bright,
    /// A dim room: the camera raises its gain, and its noise with it.
    Dim,
    /// A low light from the camera's left: long shadows, a dark side to each rung.
    Side,
}

impl LightingPreset {
    /// Every preset, in the order of the table above.
    pub const ALL: [LightingPreset; 4] =
        [LightingPreset::Room, LightingPreset::Bright, LightingPreset::Dim, LightingPreset::Side];

    /// The preset's name on the command line (`--lighting`).
    pub fn name(self) -> &'static str {
        match self {
            LightingPreset::Room => "room",
            LightingPreset::Bright => "bright",
            LightingPreset::Dim => "dim",
            LightingPreset::Side => "side",
        }
    }

    /// The preset's lights (world frame), casting shadows.
    pub fn lighting(self) -> Lighting {
        let (ambient, towards, intensity) = match self {
            LightingPreset::Room => (0.35, Vector3::new(-0.6, 0.4, 0.7), 0.7),
            LightingPreset::Bright => (0.55, Vector3::new(-0.3, 0.2, 0.93), 1.0),
            LightingPreset::Dim => (0.08, Vector3::new(-0.6, 0.4, 0.7), 0.22),
            LightingPreset::Side => (0.12, Vector3::new(-0.35, 0.9, 0.25), 0.9),
        };
        Lighting {
            ambient,
            lights: vec![Light::Directional { towards_light: Unit::new_normalize(towards), intensity }],
            cast_shadows: true,
        }
    }

    /// The colour camera's exposure gain in this lighting (see [`ColorConfig::exposure_gain`]).
    pub fn exposure_gain(self) -> f64 {
        match self {
            LightingPreset::Room | LightingPreset::Side => 1.0,
            LightingPreset::Bright => 0.8,
            LightingPreset::Dim => 2.5,
        }
    }
}

impl std::str::FromStr for LightingPreset {
    type Err = crate::SimError;

    fn from_str(s: &str) -> Result<Self, crate::SimError> {
        LightingPreset::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| crate::SimError::UnknownLighting { name: s.to_string() })
    }
}

impl std::fmt::Display for LightingPreset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The colour sensor: blurs the linear radiance image, applies the exposure gain, encodes it with
/// the gamma and adds noise (amplified by the gain).
pub(crate) fn sense_color(
    radiance: &[[f32; 3]],
    width: usize,
    height: usize,
    config: &ColorConfig,
    seed: u64,
    frame: u64,
) -> ColorImage {
    let blur = (config.blur_sigma_px > 0.0).then(|| Blur::new(gaussian_kernel(config.blur_sigma_px)));
    let encode = GammaTable::new(config.gamma);
    let noise = (config.noise_std_levels * config.exposure_gain) as f32;
    let gain = config.exposure_gain as f32;
    let mut data = vec![0u8; width * height * 3];
    data.par_chunks_mut(width * 3 * BAND_ROWS).enumerate().for_each(|(b, band)| {
        let y0 = b * BAND_ROWS;
        let rows = band.len() / (3 * width);
        let blurred = match &blur {
            Some(blur) => {
                let mut out = vec![[0f32; 3]; width * rows];
                blur.apply_rgb_rows(radiance, width, height, y0, &mut out);
                out
            }
            None => radiance[y0 * width..(y0 + rows) * width].to_vec(),
        };
        for (k, (row, rgb_row)) in band.chunks_exact_mut(3 * width).zip(blurred.chunks_exact(width)).enumerate() {
            let mut normals = Normals::new(row_rng(seed, frame, Stream::ColorNoise, (y0 + k) as u64));
            for (out, rgb) in row.chunks_exact_mut(3).zip(rgb_row) {
                for c in 0..3 {
                    let n: f32 = if noise > 0.0 { normals.next() * noise } else { 0.0 };
                    out[c] = (encode.levels(rgb[c] * gain) + n + 0.5).clamp(0.0, 255.0) as u8;
                }
            }
        }
    });
    ColorImage { width: width as u32, height: height as u32, data }
}

/// `x^k`: by multiplication when `k` is a whole number, as the usual exponents are (a sheen's
/// shininess, a return's steepness: drawn per pixel, where `powf` is an order slower).
pub(crate) fn power(x: f64, k: f64) -> f64 {
    if k.fract() == 0.0 && k.abs() <= 64.0 {
        x.powi(k as i32)
    } else {
        x.powf(k)
    }
}

/// `255 * x^(1/gamma)` for `x` in [0, 1], tabulated and linearly interpolated.
struct GammaTable {
    table: Vec<f32>,
}

impl GammaTable {
    const SIZE: usize = 16384;

    fn new(gamma: f64) -> Self {
        let table =
            (0..=Self::SIZE).map(|i| (255.0 * (i as f64 / Self::SIZE as f64).powf(1.0 / gamma)) as f32).collect();
        GammaTable { table }
    }

    fn levels(&self, x: f32) -> f32 {
        let s = x.clamp(0.0, 1.0) * Self::SIZE as f32;
        let i = (s as usize).min(Self::SIZE - 1);
        let f = s - i as f32;
        self.table[i] + f * (self.table[i + 1] - self.table[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn power_agrees_with_powf_for_whole_and_fractional_exponents() {
        for x in [1e-6, 0.021, 0.5, 1.0, 3.7, 250.0] {
            for k in [0.0, 1.0, 2.0, 9.0, -3.0, 2.5, 9.3] {
                let (fast, exact) = (power(x, k), f64::powf(x, k));
                assert!((fast - exact).abs() <= 1e-12 * exact.abs(), "{x}^{k}: {fast} vs {exact}");
            }
        }
    }

    #[test]
    fn gamma_table_matches_the_power_law() {
        let table = GammaTable::new(2.2);
        for x in [0.0f32, 0.001, 0.01, 0.2, 0.5, 0.93, 1.0, 1.7] {
            let exact = 255.0 * x.clamp(0.0, 1.0).powf(1.0 / 2.2);
            assert!((table.levels(x) - exact).abs() < 0.05, "{x}: {} vs {exact}", table.levels(x));
        }
    }
}
