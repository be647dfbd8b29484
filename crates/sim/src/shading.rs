//! Colour: materials, lights, Lambertian shading with a soft specular sheen, and the colour
//! sensor (blur, encoding gamma, noise).

use nalgebra::{Isometry3, Point3, Unit, Vector3};
use rand::Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;
use rung_rgbd::ColorImage;

use crate::config::ColorConfig;
use crate::filter::{gaussian_kernel, Blur};
use crate::seed::{row_rng, Stream};

/// How a surface reflects light: diffuse albedo (linear RGB in [0, 1]) and a Blinn-Phong sheen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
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
}

/// A light source (white light; intensity 1 lights a surface facing it to its albedo).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Light {
    /// A distant light; `towards_light` points from the scene to the light.
    Directional { towards_light: Unit<Vector3<f64>>, intensity: f64 },
    /// A point light whose `intensity` is the one at 1 m (falls off with the distance squared).
    Point { position: Point3<f64>, intensity: f64 },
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

/// Ambient light plus light sources. Colour shading casts no shadows (the depth's occlusion
/// shadows come from the projector, see the depth model).
#[derive(Debug, Clone, PartialEq)]
pub struct Lighting {
    pub ambient: f64,
    pub lights: Vec<Light>,
}

impl Default for Lighting {
    /// A room: ambient light plus a light from above, behind and left of a camera looking along
    /// world +x with z up.
    fn default() -> Self {
        Lighting {
            ambient: 0.35,
            lights: vec![Light::Directional {
                towards_light: Unit::new_normalize(Vector3::new(-0.6, 0.4, 0.7)),
                intensity: 0.7,
            }],
        }
    }
}

impl Lighting {
    /// The lighting expressed in another frame (`iso` maps the current frame to the new one).
    pub fn transformed(&self, iso: &Isometry3<f64>) -> Lighting {
        Lighting { ambient: self.ambient, lights: self.lights.iter().map(|l| l.transformed(iso)).collect() }
    }

    /// Linear radiance of `material` at `point` with unit `normal`, seen from `eye`.
    ///
    /// ```
    /// use nalgebra::{Point3, Unit, Vector3};
    /// use rung_sim::{Light, Lighting, Material};
    /// let lighting = Lighting { ambient: 0.2, lights: vec![Light::Directional { towards_light: Unit::new_normalize(Vector3::new(0.0, 0.0, -1.0)), intensity: 0.5 }] };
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
        let view = (eye - point).normalize();
        let n = if normal.dot(&view) < 0.0 { -normal } else { *normal };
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
            if cos <= 0.0 {
                continue;
            }
            diffuse += intensity * cos;
            if material.specular > 0.0 {
                let h = (l + view).normalize();
                let c = n.dot(&h);
                // Below exp(-16 / shininess) the sheen is under 1e-7: skip the power.
                if c > 0.0 && c * material.shininess > material.shininess - 16.0 {
                    specular += intensity * c.powf(material.shininess);
                }
            }
        }
        material.albedo.map(|a| a * diffuse + material.specular * specular)
    }
}

/// The colour sensor: blurs the linear radiance image, encodes it with the gamma and adds noise.
pub(crate) fn sense_color(
    radiance: &[[f32; 3]],
    width: usize,
    height: usize,
    config: &ColorConfig,
    seed: u64,
    frame: u64,
) -> ColorImage {
    let blurred = if config.blur_sigma_px > 0.0 {
        let blur = Blur::new(gaussian_kernel(config.blur_sigma_px));
        blur.apply_rgb(radiance, width, height)
    } else {
        radiance.to_vec()
    };
    let encode = GammaTable::new(config.gamma);
    let noise = config.noise_std_levels as f32;
    let mut data = vec![0u8; width * height * 3];
    data.par_chunks_mut(width * 3).enumerate().for_each(|(v, row)| {
        let mut rng = row_rng(seed, frame, Stream::ColorNoise, v as u64);
        for (u, out) in row.chunks_exact_mut(3).enumerate() {
            let rgb = blurred[v * width + u];
            for c in 0..3 {
                let n: f32 = if noise > 0.0 { rng.sample::<f32, _>(StandardNormal) * noise } else { 0.0 };
                out[c] = (encode.levels(rgb[c]) + n + 0.5).clamp(0.0, 255.0) as u8;
            }
        }
    });
    ColorImage { width: width as u32, height: height as u32, data }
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
    fn gamma_table_matches_the_power_law() {
        let table = GammaTable::new(2.2);
        for x in [0.0f32, 0.001, 0.01, 0.2, 0.5, 0.93, 1.0, 1.7] {
            let exact = 255.0 * x.clamp(0.0, 1.0).powf(1.0 / 2.2);
            assert!((table.levels(x) - exact).abs() < 0.05, "{x}: {} vs {exact}", table.levels(x));
        }
    }
}
