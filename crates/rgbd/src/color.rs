use std::path::Path;

use image::{DynamicImage, RgbImage};

use crate::depth::{decode_png, describe};
use crate::RgbdError;

/// An 8-bit RGB image, row-major, 3 bytes a pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct ColorImage {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// `width * height * 3` bytes: R, G, B of each pixel, row after row.
    pub data: Vec<u8>,
}

impl ColorImage {
    /// A black image.
    pub fn new(width: u32, height: u32) -> Self {
        ColorImage { width, height, data: vec![0; (width * height * 3) as usize] }
    }

    /// The RGB value at column `u`, row `v`. Panics outside the image.
    #[inline]
    pub fn get(&self, u: u32, v: u32) -> [u8; 3] {
        let i = ((v * self.width + u) * 3) as usize;
        [self.data[i], self.data[i + 1], self.data[i + 2]]
    }

    /// Sets the RGB value at column `u`, row `v`.
    #[inline]
    pub fn set(&mut self, u: u32, v: u32, rgb: [u8; 3]) {
        let i = ((v * self.width + u) * 3) as usize;
        self.data[i..i + 3].copy_from_slice(&rgb);
    }

    /// Reads an 8-bit RGB, RGBA or grey PNG (alpha dropped, grey expanded).
    pub fn read_png(path: &Path) -> Result<Self, RgbdError> {
        let image = decode_png(path)?;
        let rgb = match image {
            DynamicImage::ImageRgb8(buffer) => buffer,
            DynamicImage::ImageRgba8(_) | DynamicImage::ImageLuma8(_) | DynamicImage::ImageLumaA8(_) => image.to_rgb8(),
            other => return Err(RgbdError::ColorNot8Bit { path: path.to_path_buf(), found: describe(&other) }),
        };
        let (width, height) = rgb.dimensions();
        Ok(ColorImage { width, height, data: rgb.into_raw() })
    }

    /// Writes an 8-bit RGB PNG.
    pub fn write_png(&self, path: &Path) -> Result<(), RgbdError> {
        let buffer = RgbImage::from_raw(self.width, self.height, self.data.clone()).expect("size matches");
        buffer.save(path).map_err(|e| RgbdError::Image { path: path.to_path_buf(), message: e.to_string() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.png");
        let mut c = ColorImage::new(5, 4);
        c.set(4, 3, [10, 200, 30]);
        c.write_png(&path).unwrap();
        let back = ColorImage::read_png(&path).unwrap();
        assert_eq!(back, c);
        assert_eq!(back.get(4, 3), [10, 200, 30]);
    }

    #[test]
    fn refuses_a_16_bit_colour_png() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c16.png");
        image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::new(2, 2).save(&path).unwrap();
        let err = ColorImage::read_png(&path).unwrap_err().to_string();
        assert!(err.contains("c16.png") && err.contains("16-bit"), "{err}");
    }
}
