use std::path::Path;

use image::{DynamicImage, ImageBuffer, Luma};

use crate::RgbdError;

/// A depth image in metres along the optical axis; `0.0` means no reading.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthImage {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// Row-major depths in metres.
    pub data: Vec<f32>,
}

impl DepthImage {
    /// An image with no readings.
    pub fn new(width: u32, height: u32) -> Self {
        DepthImage { width, height, data: vec![0.0; (width * height) as usize] }
    }

    /// From a 16UC1 buffer in millimetres (`0` = no reading), as OpenNI and RealSense publish.
    ///
    /// ```
    /// let d = rung_rgbd::DepthImage::from_millimetres(2, 1, &[0, 1500]).unwrap();
    /// assert_eq!((d.get(0, 0), d.get(1, 0)), (0.0, 1.5));
    /// ```
    pub fn from_millimetres(width: u32, height: u32, mm: &[u16]) -> Result<Self, RgbdError> {
        check_len(width, height, mm.len())?;
        Ok(DepthImage { width, height, data: mm.iter().map(|&d| d as f32 / 1000.0).collect() })
    }

    /// From a 32FC1 buffer in metres; NaN, infinite and non-positive values are no reading.
    pub fn from_metres(width: u32, height: u32, metres: &[f32]) -> Result<Self, RgbdError> {
        check_len(width, height, metres.len())?;
        let data = metres.iter().map(|&d| if d.is_finite() && d > 0.0 { d } else { 0.0 }).collect();
        Ok(DepthImage { width, height, data })
    }

    /// The depths as 16UC1 millimetres, rounded, saturating at 65.535 m.
    pub fn to_millimetres(&self) -> Vec<u16> {
        self.data.iter().map(|&d| (d as f64 * 1e3).round().clamp(0.0, 65535.0) as u16).collect()
    }

    /// Depth at pixel column `u`, row `v` in metres (`0.0`: no reading). Panics outside the image.
    #[inline]
    pub fn get(&self, u: u32, v: u32) -> f32 {
        self.data[(v * self.width + u) as usize]
    }

    /// Sets the depth at pixel column `u`, row `v`.
    #[inline]
    pub fn set(&mut self, u: u32, v: u32, metres: f32) {
        self.data[(v * self.width + u) as usize] = metres;
    }

    /// How many pixels hold a reading.
    pub fn valid_count(&self) -> usize {
        self.data.iter().filter(|&&d| d > 0.0).count()
    }

    /// Reads a 16-bit single-channel PNG in millimetres; any other PNG is refused.
    pub fn read_png(path: &Path) -> Result<Self, RgbdError> {
        let image = decode_png(path)?;
        match image {
            DynamicImage::ImageLuma16(buffer) => {
                let (w, h) = buffer.dimensions();
                DepthImage::from_millimetres(w, h, buffer.as_raw())
            }
            other => Err(RgbdError::DepthNot16Bit { path: path.to_path_buf(), found: describe(&other) }),
        }
    }

    /// Writes a 16-bit single-channel PNG in millimetres.
    pub fn write_png(&self, path: &Path) -> Result<(), RgbdError> {
        let buffer: ImageBuffer<Luma<u16>, Vec<u16>> =
            ImageBuffer::from_raw(self.width, self.height, self.to_millimetres()).expect("size matches");
        buffer.save(path).map_err(|e| RgbdError::Image { path: path.to_path_buf(), message: e.to_string() })
    }
}

fn check_len(width: u32, height: u32, len: usize) -> Result<(), RgbdError> {
    if len == (width as usize) * (height as usize) {
        Ok(())
    } else {
        Err(RgbdError::Invalid {
            what: "depth buffer".into(),
            message: format!("holds {len} values but a {width}x{height} image needs {}", width * height),
        })
    }
}

pub(crate) fn decode_png(path: &Path) -> Result<DynamicImage, RgbdError> {
    let reader = image::ImageReader::open(path).map_err(|e| RgbdError::io(path, e))?;
    reader
        .with_guessed_format()
        .map_err(|e| RgbdError::io(path, e))?
        .decode()
        .map_err(|e| RgbdError::Image { path: path.to_path_buf(), message: e.to_string() })
}

pub(crate) fn describe(image: &DynamicImage) -> String {
    let color = image.color();
    format!("{}-channel {}-bit", color.channel_count(), color.bits_per_pixel() / color.channel_count() as u16)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_round_trip_keeps_millimetres() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("d.png");
        let d = DepthImage::from_millimetres(3, 2, &[0, 800, 801, 1500, 65535, 7]).unwrap();
        d.write_png(&path).unwrap();
        let back = DepthImage::read_png(&path).unwrap();
        assert_eq!(back.to_millimetres(), vec![0, 800, 801, 1500, 65535, 7]);
        assert_eq!(back.valid_count(), 5);
    }

    #[test]
    fn metres_buffer_maps_invalid_to_zero() {
        let d = DepthImage::from_metres(4, 1, &[f32::NAN, -1.0, f32::INFINITY, 1.25]).unwrap();
        assert_eq!(d.data, vec![0.0, 0.0, 0.0, 1.25]);
        assert!(DepthImage::from_metres(2, 2, &[1.0]).unwrap_err().to_string().contains("2x2"));
    }

    #[test]
    fn refuses_an_8_bit_depth_png() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("d8.png");
        image::GrayImage::new(4, 4).save(&path).unwrap();
        let err = DepthImage::read_png(&path).unwrap_err().to_string();
        assert!(err.contains("d8.png") && err.contains("1-channel 8-bit") && err.contains("16-bit"), "{err}");
    }

    #[test]
    fn missing_and_corrupt_files_name_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("nope.png");
        assert!(DepthImage::read_png(&missing).unwrap_err().to_string().contains("nope.png"));
        let corrupt = dir.path().join("bad.png");
        std::fs::write(&corrupt, b"\x89PNG\r\n\x1a\nnot really").unwrap();
        assert!(DepthImage::read_png(&corrupt).unwrap_err().to_string().contains("bad.png"));
    }
}
