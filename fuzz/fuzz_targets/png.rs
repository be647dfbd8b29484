//! Depth and colour PNGs as the dataset and the CLI read them: the same bytes through
//! `DepthImage::read_png` (16-bit grey millimetres) and `ColorImage::read_png` (8-bit).
#![no_main]

use libfuzzer_sys::fuzz_target;
use rung_fuzz::{one_line, write};
use rung_rgbd::{ColorImage, DepthImage};

fuzz_target!(|data: &[u8]| {
    let path = write("frame.png", data);
    let depth = DepthImage::read_png(&path);
    if let Ok(d) = &depth {
        assert_eq!(d.data.len(), d.width as usize * d.height as usize);
        let _ = d.valid_count();
        let _ = d.to_millimetres();
    }
    one_line(depth);
    let color = ColorImage::read_png(&path);
    if let Ok(c) = &color {
        assert_eq!(c.data.len(), c.width as usize * c.height as usize * 3);
    }
    one_line(color);
});
