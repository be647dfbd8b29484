//! The images the page shows, as JPEG: the colour image, and the depth colour-mapped (near red,
//! far blue, no reading black).

use image::codecs::jpeg::JpegEncoder;
use image::ExtendedColorType;
use rung_rgbd::{ColorImage, DepthImage};

use crate::WebError;

/// The depth drawn red at this range and nearer (m).
const NEAR_M: f32 = 0.4;
/// The depth drawn blue at this range and farther (m).
const FAR_M: f32 = 3.0;

/// `rgb` (`width * height * 3` bytes) as a JPEG of `quality` (1-100).
pub fn encode_jpeg(rgb: &[u8], width: u32, height: u32, quality: u8, what: &'static str) -> Result<Vec<u8>, WebError> {
    let mut out = Vec::with_capacity(rgb.len() / 8);
    JpegEncoder::new_with_quality(&mut out, quality)
        .encode(rgb, width, height, ExtendedColorType::Rgb8)
        .map_err(|e| WebError::Encode { what, message: e.to_string() })?;
    Ok(out)
}

/// The colour of a depth: red at [`NEAR_M`] through yellow, green and cyan to blue at
/// [`FAR_M`]; black for no reading.
fn depth_colour(z: f32) -> [u8; 3] {
    if !(z.is_finite() && z > 0.0) {
        return [0, 0, 0];
    }
    let s = ((z - NEAR_M) / (FAR_M - NEAR_M)).clamp(0.0, 1.0) * 4.0;
    let f = s.fract();
    let up = (255.0 * f) as u8;
    let down = 255 - up;
    match s as u32 {
        0 => [255, up, 0],
        1 => [down, 255, 0],
        2 => [0, 255, up],
        3 => [0, down, 255],
        _ => [0, 0, 255],
    }
}

/// The depth image as RGB bytes, colour-mapped.
///
/// ```
/// let mut depth = rung_rgbd::DepthImage::new(3, 1);
/// depth.data = vec![0.0, 0.4, 3.0];
/// assert_eq!(rung_web::depth_colour_map(&depth), [0, 0, 0, 255, 0, 0, 0, 0, 255]);
/// ```
pub fn depth_colour_map(depth: &DepthImage) -> Vec<u8> {
    depth.data.iter().flat_map(|&z| depth_colour(z)).collect()
}

/// The colour image as a JPEG.
pub(crate) fn colour_jpeg(color: &ColorImage, quality: u8) -> Result<Vec<u8>, WebError> {
    encode_jpeg(&color.data, color.width, color.height, quality, "colour")
}

/// The depth image, colour-mapped, as a JPEG.
pub(crate) fn depth_jpeg(depth: &DepthImage, quality: u8) -> Result<Vec<u8>, WebError> {
    encode_jpeg(&depth_colour_map(depth), depth.width, depth.height, quality, "depth")
}
