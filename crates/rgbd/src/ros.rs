//! From ROS 2 messages to the stack's images and camera: `sensor_msgs/Image` (16UC1 millimetres
//! or 32FC1 metres as depth, rgb8 or bgr8 as colour) and `sensor_msgs/CameraInfo`.

use rung_msgs::sensor_msgs::{CameraInfo, Image};

use crate::camera::check_distortion_model;
use crate::{CameraModel, ColorImage, DepthImage, RgbdError};

fn image_error(image: &Image, message: String) -> RgbdError {
    RgbdError::Invalid {
        what: format!("sensor_msgs/Image ({}x{} {:?})", image.width, image.height, image.encoding),
        message,
    }
}

/// The image's rows, `width * bytes_per_pixel` bytes each, after checking `step` and the data size.
fn rows(image: &Image, bytes_per_pixel: usize) -> Result<impl Iterator<Item = &[u8]>, RgbdError> {
    let row = image.width as usize * bytes_per_pixel;
    let step = image.step as usize;
    if step < row {
        return Err(image_error(
            image,
            format!("step {step} is shorter than a row ({} px x {bytes_per_pixel} bytes = {row})", image.width),
        ));
    }
    let expected = step * image.height as usize;
    if image.data.len() != expected {
        return Err(image_error(
            image,
            format!("data holds {} bytes but height x step is {expected}", image.data.len()),
        ));
    }
    Ok(image.data.chunks_exact(step.max(1)).take(image.height as usize).map(move |r| &r[..row]))
}

fn little_endian(image: &Image) -> Result<(), RgbdError> {
    if image.is_bigendian != 0 {
        return Err(image_error(image, "is_bigendian is set; only little-endian depth is supported".into()));
    }
    Ok(())
}

impl DepthImage {
    /// A depth image from a `sensor_msgs/Image` in `16UC1` (millimetres, as RealSense and OpenNI
    /// publish) or `32FC1` (metres); any other encoding, a short `step`, a data size other than
    /// `height * step`, or big-endian data is refused.
    ///
    /// ```
    /// use rung_msgs::sensor_msgs::Image;
    /// let msg = Image { width: 2, height: 1, encoding: "16UC1".into(), step: 4, data: vec![0, 0, 0xdc, 0x05], ..Default::default() };
    /// let depth = rung_rgbd::DepthImage::from_msg(&msg).unwrap();
    /// assert_eq!((depth.get(0, 0), depth.get(1, 0)), (0.0, 1.5));
    /// ```
    pub fn from_msg(image: &Image) -> Result<Self, RgbdError> {
        let (w, h) = (image.width, image.height);
        match image.encoding.as_str() {
            "16UC1" => {
                little_endian(image)?;
                let mm: Vec<u16> =
                    rows(image, 2)?.flat_map(|r| r.chunks_exact(2).map(|b| u16::from_le_bytes([b[0], b[1]]))).collect();
                DepthImage::from_millimetres(w, h, &mm)
            }
            "32FC1" => {
                little_endian(image)?;
                let m: Vec<f32> = rows(image, 4)?
                    .flat_map(|r| r.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])))
                    .collect();
                DepthImage::from_metres(w, h, &m)
            }
            other => Err(image_error(
                image,
                format!("encoding {other:?} is not depth; depth must be 16UC1 (millimetres) or 32FC1 (metres)"),
            )),
        }
    }
}

impl ColorImage {
    /// A colour image from a `sensor_msgs/Image` in `rgb8` or `bgr8`; any other encoding, a short
    /// `step` or a data size other than `height * step` is refused.
    ///
    /// ```
    /// use rung_msgs::sensor_msgs::Image;
    /// let msg = Image { width: 1, height: 1, encoding: "bgr8".into(), step: 3, data: vec![1, 2, 3], ..Default::default() };
    /// assert_eq!(rung_rgbd::ColorImage::from_msg(&msg).unwrap().get(0, 0), [3, 2, 1]);
    /// ```
    pub fn from_msg(image: &Image) -> Result<Self, RgbdError> {
        let swap = match image.encoding.as_str() {
            "rgb8" => false,
            "bgr8" => true,
            other => {
                return Err(image_error(
                    image,
                    format!("encoding {other:?} is not colour; colour must be rgb8 or bgr8"),
                ))
            }
        };
        // Checked before anything is allocated: the size fields may not match the data.
        let rows = rows(image, 3)?;
        let mut data = Vec::with_capacity(image.width as usize * image.height as usize * 3);
        for row in rows {
            if swap {
                data.extend(row.chunks_exact(3).flat_map(|p| [p[2], p[1], p[0]]));
            } else {
                data.extend_from_slice(row);
            }
        }
        Ok(ColorImage { width: image.width, height: image.height, data })
    }
}

impl CameraModel {
    /// The camera of a `sensor_msgs/CameraInfo` (`k` gives the intrinsics, `d` the distortion,
    /// `r` and `p` are kept); named after `header.frame_id`. Binning and a region of interest
    /// smaller than the image are refused, as are unsupported distortion models.
    ///
    /// ```
    /// use rung_msgs::sensor_msgs::CameraInfo;
    /// let info = CameraInfo {
    ///     width: 640, height: 480, distortion_model: "plumb_bob".into(), d: vec![0.0; 5],
    ///     k: [570.3, 0.0, 319.5, 0.0, 570.3, 239.5, 0.0, 0.0, 1.0],
    ///     ..Default::default()
    /// };
    /// let camera = rung_rgbd::CameraModel::from_camera_info(&info).unwrap();
    /// assert_eq!((camera.fx, camera.cy), (570.3, 239.5));
    /// ```
    pub fn from_camera_info(info: &CameraInfo) -> Result<Self, RgbdError> {
        let bad = |message: String| RgbdError::Invalid {
            what: format!("sensor_msgs/CameraInfo of {:?}", info.header.frame_id),
            message,
        };
        if info.width == 0 || info.height == 0 {
            return Err(bad(format!("image size {}x{} is empty; is the camera calibrated?", info.width, info.height)));
        }
        let k = &info.k;
        if k.iter().chain(&info.d).chain(&info.r).chain(&info.p).any(|x| !x.is_finite()) {
            return Err(bad("k, d, r or p holds a value that is not a finite number".into()));
        }
        let (fx, fy, cx, cy) = (k[0], k[4], k[2], k[5]);
        if fx <= 0.0 || fy <= 0.0 {
            return Err(bad(format!("k's focal lengths must be positive, found fx={fx} fy={fy}")));
        }
        check_distortion_model(&info.distortion_model).map_err(bad)?;
        if info.binning_x > 1 || info.binning_y > 1 {
            return Err(bad(format!(
                "binning {}x{} is not supported; publish full-resolution images",
                info.binning_x, info.binning_y
            )));
        }
        let roi = &info.roi;
        let full = (roi.width == 0 && roi.height == 0) || (roi.width, roi.height) == (info.width, info.height);
        if !full || roi.x_offset != 0 || roi.y_offset != 0 {
            return Err(bad(format!(
                "region of interest {}x{} at ({}, {}) is not supported; publish the full image",
                roi.width, roi.height, roi.x_offset, roi.y_offset
            )));
        }
        let mut camera = CameraModel::pinhole(info.width, info.height, fx, fy, cx, cy);
        if !info.header.frame_id.is_empty() {
            camera.name = info.header.frame_id.clone();
        }
        if !info.distortion_model.is_empty() {
            camera.distortion_model = info.distortion_model.clone();
        }
        if !info.d.is_empty() {
            camera.distortion = info.d.clone();
        }
        if info.r.iter().any(|&x| x != 0.0) {
            camera.rectification = info.r;
        }
        if info.p.iter().any(|&x| x != 0.0) {
            camera.projection = info.p;
        }
        Ok(camera)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn depth16(width: u32, height: u32, mm: &[u16]) -> Image {
        Image {
            width,
            height,
            encoding: "16UC1".into(),
            step: width * 2,
            data: mm.iter().flat_map(|d| d.to_le_bytes()).collect(),
            ..Default::default()
        }
    }

    #[test]
    fn depth_16uc1_is_millimetres_and_32fc1_metres() {
        let d = DepthImage::from_msg(&depth16(3, 2, &[0, 800, 801, 1500, 65535, 7])).unwrap();
        assert_eq!(d.to_millimetres(), vec![0, 800, 801, 1500, 65535, 7]);
        assert_eq!((d.width, d.height, d.get(0, 1)), (3, 2, 1.5));
        let metres = [1.25f32, f32::NAN, 0.0, 2.5];
        let msg = Image {
            width: 2,
            height: 2,
            encoding: "32FC1".into(),
            step: 8,
            data: metres.iter().flat_map(|d| d.to_le_bytes()).collect(),
            ..Default::default()
        };
        assert_eq!(DepthImage::from_msg(&msg).unwrap().data, vec![1.25, 0.0, 0.0, 2.5]);
    }

    #[test]
    fn padded_rows_are_skipped() {
        let mut msg = depth16(1, 2, &[]);
        msg.step = 4;
        msg.data = vec![0xe8, 0x03, 9, 9, 0xd0, 0x07, 9, 9];
        assert_eq!(DepthImage::from_msg(&msg).unwrap().data, vec![1.0, 2.0]);
        let color = Image {
            width: 1,
            height: 2,
            encoding: "rgb8".into(),
            step: 4,
            data: vec![1, 2, 3, 0, 4, 5, 6, 0],
            ..Default::default()
        };
        assert_eq!(ColorImage::from_msg(&color).unwrap().data, vec![1, 2, 3, 4, 5, 6]);
    }

    #[test]
    fn colour_rgb8_and_bgr8() {
        let mut msg = Image {
            width: 2,
            height: 1,
            encoding: "rgb8".into(),
            step: 6,
            data: vec![1, 2, 3, 4, 5, 6],
            ..Default::default()
        };
        assert_eq!(ColorImage::from_msg(&msg).unwrap().get(1, 0), [4, 5, 6]);
        msg.encoding = "bgr8".into();
        let c = ColorImage::from_msg(&msg).unwrap();
        assert_eq!((c.get(0, 0), c.get(1, 0)), ([3, 2, 1], [6, 5, 4]));
    }

    fn assert_refused(result: Result<impl std::fmt::Debug, RgbdError>, needles: &[&str]) {
        let e = result.unwrap_err().to_string();
        assert!(!e.contains('\n') && needles.iter().all(|n| e.contains(n)), "{e}");
    }

    #[test]
    fn bad_images_are_refused_in_one_line() {
        let good = depth16(3, 2, &[1; 6]);
        assert_refused(
            DepthImage::from_msg(&Image { encoding: "mono8".into(), ..good.clone() }),
            &["\"mono8\"", "16UC1 (millimetres) or 32FC1"],
        );
        assert_refused(DepthImage::from_msg(&Image { encoding: "rgb8".into(), ..good.clone() }), &["is not depth"]);
        assert_refused(ColorImage::from_msg(&good), &["\"16UC1\" is not colour", "rgb8 or bgr8"]);
        assert_refused(
            DepthImage::from_msg(&Image { step: 5, ..good.clone() }),
            &["3x2", "step 5 is shorter than a row", "= 6"],
        );
        assert_refused(
            DepthImage::from_msg(&Image { data: vec![0; 11], ..good.clone() }),
            &["holds 11 bytes", "is 12"],
        );
        assert_refused(
            DepthImage::from_msg(&Image { is_bigendian: 1, ..good.clone() }),
            &["is_bigendian", "little-endian"],
        );
        let color =
            Image { width: 2, height: 2, encoding: "bgr8".into(), step: 6, data: vec![0; 13], ..Default::default() };
        assert_refused(ColorImage::from_msg(&color), &["holds 13 bytes", "is 12"]);
    }

    fn info() -> CameraInfo {
        let mut info = CameraInfo {
            width: 640,
            height: 480,
            distortion_model: "plumb_bob".into(),
            d: vec![0.01, -0.02, 0.0, 0.0, 0.003],
            k: [570.3, 0.0, 319.5, 0.0, 571.0, 239.5, 0.0, 0.0, 1.0],
            r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            p: [570.3, 0.0, 319.5, 0.0, 0.0, 571.0, 239.5, 0.0, 0.0, 0.0, 1.0, 0.0],
            ..Default::default()
        };
        info.header.frame_id = "camera_color_optical_frame".into();
        info
    }

    #[test]
    fn camera_info_gives_the_camera() {
        let c = CameraModel::from_camera_info(&info()).unwrap();
        assert_eq!((c.width, c.height, c.fx, c.fy, c.cx, c.cy), (640, 480, 570.3, 571.0, 319.5, 239.5));
        assert_eq!(c.distortion, vec![0.01, -0.02, 0.0, 0.0, 0.003]);
        assert_eq!(c.name, "camera_color_optical_frame");
        assert_eq!(c.projection[5], 571.0);
        // A point projects as through the YAML route.
        let p = c.back_project(100.0, 50.0, 1.2);
        let (u, v) = c.project(&p).unwrap();
        assert!((u - 100.0).abs() < 1e-6 && (v - 50.0).abs() < 1e-6);
        // Zero r and p (an uncalibrated driver) fall back to identity and k.
        let c = CameraModel::from_camera_info(&CameraInfo { r: [0.0; 9], p: [0.0; 12], ..info() }).unwrap();
        assert_eq!((c.rectification[4], c.projection[0]), (1.0, 570.3));
    }

    #[test]
    fn bad_camera_info_is_refused_in_one_line() {
        let mut k = info().k;
        k[4] = 0.0;
        assert_refused(
            CameraModel::from_camera_info(&CameraInfo { k, ..info() }),
            &["camera_color_optical_frame", "fy=0"],
        );
        assert_refused(CameraModel::from_camera_info(&CameraInfo { width: 0, ..info() }), &["0x480"]);
        assert_refused(
            CameraModel::from_camera_info(&CameraInfo { distortion_model: "equidistant".into(), ..info() }),
            &["\"equidistant\" is not supported"],
        );
        assert_refused(CameraModel::from_camera_info(&CameraInfo { binning_x: 2, ..info() }), &["binning 2x0"]);
        let mut roi = info().roi;
        roi.width = 100;
        roi.height = 100;
        assert_refused(CameraModel::from_camera_info(&CameraInfo { roi, ..info() }), &["region of interest 100x100"]);
        assert_refused(CameraModel::from_camera_info(&CameraInfo { d: vec![f64::NAN], ..info() }), &["finite"]);
    }
}
