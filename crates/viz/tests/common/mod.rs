//! Helpers shared by the integration tests: temp folders, PNG decoding, pixel statistics.
#![allow(dead_code)]

use std::path::PathBuf;

/// A fresh folder under the system temp dir, unique per process and name; removed when dropped unless
/// the test is failing (then it is kept for a look).
pub struct TmpDir(PathBuf);

impl std::ops::Deref for TmpDir {
    type Target = PathBuf;
    fn deref(&self) -> &PathBuf {
        &self.0
    }
}

impl Drop for TmpDir {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

pub fn tmp_dir(name: &str) -> TmpDir {
    let d = std::env::temp_dir().join(format!("quadgait-viz-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("create temp dir");
    TmpDir(d)
}

/// A decoded PNG as RGB8.
pub struct Rgb {
    pub width: usize,
    pub height: usize,
    pub data: Vec<u8>,
}

impl Rgb {
    pub fn px(&self, x: usize, y: usize) -> [u8; 3] {
        let i = 3 * (y * self.width + x);
        [self.data[i], self.data[i + 1], self.data[i + 2]]
    }
}

/// Reads an 8-bit RGB or RGBA PNG (alpha dropped).
pub fn read_png(path: &std::path::Path) -> Rgb {
    let f = std::fs::File::open(path).unwrap_or_else(|e| panic!("open {}: {e}", path.display()));
    let dec = png::Decoder::new(std::io::BufReader::new(f));
    let mut reader = dec.read_info().expect("png header");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("png frame");
    assert_eq!(info.bit_depth, png::BitDepth::Eight, "8-bit PNG expected");
    let ch = match info.color_type {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        other => panic!("unexpected colour type {other:?}"),
    };
    let (w, h) = (info.width as usize, info.height as usize);
    let mut data = Vec::with_capacity(3 * w * h);
    for y in 0..h {
        let row = &buf[y * info.line_size..y * info.line_size + ch * w];
        for x in 0..w {
            data.extend_from_slice(&row[ch * x..ch * x + 3]);
        }
    }
    Rgb { width: w, height: h, data }
}

/// Variance of the luminance `(r + g + b) / 3` over the rectangle [x0, x1) x [y0, y1).
pub fn luma_variance(img: &Rgb, x0: usize, y0: usize, x1: usize, y1: usize) -> f64 {
    let mut vals = Vec::new();
    for y in y0..y1.min(img.height) {
        for x in x0..x1.min(img.width) {
            let p = img.px(x, y);
            vals.push((f64::from(p[0]) + f64::from(p[1]) + f64::from(p[2])) / 3.0);
        }
    }
    let n = vals.len().max(1) as f64;
    let mean = vals.iter().sum::<f64>() / n;
    vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n
}

/// Number of distinct colours over the image.
pub fn distinct_colours(img: &Rgb) -> usize {
    let mut set = std::collections::HashSet::new();
    for c in img.data.chunks(3) {
        set.insert([c[0], c[1], c[2]]);
    }
    set.len()
}
