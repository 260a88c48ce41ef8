//! Software rasteriser: orthographic camera, z-buffer, flat Lambert shading, projected shadows.

use crate::font;
use crate::geom::{add, box_mesh, cross, dot, normalize, scale, shape_mesh, sub, Vec3, Xf};
use crate::terrain::Surface;
use crate::{
    heading_marks, invalid, square_corners, ReplayData, VizError, COMMAND_PATH_COLOUR, LEG_COLOURS, TERRAIN_COLOUR,
};
use std::path::Path;

/// An RGB8 image, row-major, top row first.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Width (px).
    pub width: usize,
    /// Height (px).
    pub height: usize,
    /// `3 * width * height` bytes, RGB.
    pub data: Vec<u8>,
}

impl Image {
    /// A `width` x `height` image filled with `rgb`.
    pub fn new(width: usize, height: usize, rgb: [u8; 3]) -> Self {
        let mut data = Vec::with_capacity(3 * width * height);
        for _ in 0..width * height {
            data.extend_from_slice(&rgb);
        }
        Image { width, height, data }
    }
    /// Pixel at (x, y); `None` outside.
    pub fn get(&self, x: usize, y: usize) -> Option<[u8; 3]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = 3 * (y * self.width + x);
        Some([self.data[i], self.data[i + 1], self.data[i + 2]])
    }
    fn set(&mut self, x: usize, y: usize, c: [u8; 3]) {
        if x < self.width && y < self.height {
            let i = 3 * (y * self.width + x);
            self.data[i..i + 3].copy_from_slice(&c);
        }
    }
    fn blit(&mut self, src: &Image, x0: usize, y0: usize) {
        for y in 0..src.height {
            for x in 0..src.width {
                if let Some(c) = src.get(x, y) {
                    self.set(x0 + x, y0 + y, c);
                }
            }
        }
    }
    /// Writes the image as an 8-bit RGB PNG.
    pub fn write_png(&self, path: &Path) -> Result<(), VizError> {
        let ps = path.display().to_string();
        let file = std::fs::File::create(path).map_err(|e| VizError::Io { path: ps.clone(), source: e })?;
        let w = std::io::BufWriter::new(file);
        let (wu, hu) = (
            u32::try_from(self.width).map_err(|_| invalid("image too wide"))?,
            u32::try_from(self.height).map_err(|_| invalid("image too tall"))?,
        );
        let mut enc = png::Encoder::new(w, wu, hu);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let png_err = |e: png::EncodingError| VizError::Png { path: ps.clone(), message: e.to_string() };
        let mut writer = enc.write_header().map_err(png_err)?;
        writer.write_image_data(&self.data).map_err(png_err)?;
        writer.finish().map_err(png_err)
    }

    /// Reads an 8-bit RGB, RGBA, grey or grey-alpha PNG (alpha dropped, grey spread to RGB), e.g. to check
    /// a written plot or snapshot.
    pub fn read_png(path: &Path) -> Result<Image, VizError> {
        let ps = path.display().to_string();
        let file = std::fs::File::open(path).map_err(|e| VizError::Io { path: ps.clone(), source: e })?;
        let png_err = |e: png::DecodingError| VizError::Png { path: ps.clone(), message: e.to_string() };
        let mut reader = png::Decoder::new(std::io::BufReader::new(file)).read_info().map_err(png_err)?;
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).map_err(png_err)?;
        if info.bit_depth != png::BitDepth::Eight {
            return Err(VizError::Png { path: ps, message: format!("{:?} bit depth, 8 expected", info.bit_depth) });
        }
        let ch = match info.color_type {
            png::ColorType::Rgb => 3,
            png::ColorType::Rgba => 4,
            png::ColorType::Grayscale => 1,
            png::ColorType::GrayscaleAlpha => 2,
            other => return Err(VizError::Png { path: ps, message: format!("colour type {other:?} not supported") }),
        };
        let (w, h) = (info.width as usize, info.height as usize);
        let mut data = Vec::with_capacity(3 * w * h);
        for y in 0..h {
            let row = buf
                .get(y * info.line_size..y * info.line_size + ch * w)
                .ok_or_else(|| VizError::Png { path: ps.clone(), message: "short image data".into() })?;
            for px in row.chunks_exact(ch) {
                if ch < 3 {
                    data.extend_from_slice(&[px[0]; 3]);
                } else {
                    data.extend_from_slice(&px[..3]);
                }
            }
        }
        Ok(Image { width: w, height: h, data })
    }

    /// Variance of the luminance `(r + g + b) / 3` over the whole image (0 for a blank one).
    pub fn luma_variance(&self) -> f64 {
        let n = (self.width * self.height).max(1) as f64;
        let luma: Vec<f64> =
            self.data.chunks_exact(3).map(|c| (f64::from(c[0]) + f64::from(c[1]) + f64::from(c[2])) / 3.0).collect();
        let mean = luma.iter().sum::<f64>() / n;
        luma.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n
    }
}

/// Orthographic camera looking at `target` from direction (azimuth, elevation).
///
/// Screen mapping: `u = W/2 + s * (p - target).right`, `v = H/2 - s * (p - target).up`,
/// depth `= (p - target).forward`, with `forward = -(cos el cos az, cos el sin az, sin el)`,
/// `right = forward x z / |.|`, `up = right x forward`; `s` in px/m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Point at the image centre (m).
    pub target: Vec3,
    /// Azimuth of the eye about world z, from +x (rad).
    pub azimuth: f64,
    /// Elevation of the eye above the ground plane (rad), in (0, pi/2).
    pub elevation: f64,
    /// Pixels per metre.
    pub px_per_m: f64,
}

impl Camera {
    fn basis(&self) -> (Vec3, Vec3, Vec3) {
        let (se, ce) = self.elevation.sin_cos();
        let (sa, ca) = self.azimuth.sin_cos();
        let fwd = [-ce * ca, -ce * sa, -se];
        let right = normalize(cross(fwd, [0.0, 0.0, 1.0]));
        let up = cross(right, fwd);
        (fwd, right, up)
    }

    /// The camera (default view direction: eye at azimuth -65 deg, elevation 28 deg) that fits, with a
    /// 6 % margin, into a `width` x `height` image: the corners of every collision primitive's local box
    /// at its logged pose over the run (at most ~500 frames sampled evenly, last one included), every
    /// link origin, the CoM path and the footholds (on the ground; the terrain boxes themselves are not
    /// fitted: they may reach far beyond the run).
    pub fn fit(data: &ReplayData, width: usize, height: usize) -> Camera {
        let surface = Surface::new(data.ground_z, &data.terrain);
        let mut pts: Vec<Vec3> = Vec::new();
        let n = data.frames.len();
        let stride = n.div_ceil(500).max(1);
        let picks = (0..n).step_by(stride).chain(n.checked_sub(1));
        for fi in picks {
            let f = &data.frames[fi];
            for (link, pose) in data.robot.links.iter().zip(&f.poses) {
                let xf = Xf::from_pose(pose);
                pts.push(xf.t);
                for c in &link.collisions {
                    let h = match c.shape {
                        crate::Shape::Box { size } => scale(size, 0.5),
                        crate::Shape::Cylinder { radius, length } => [radius, radius, 0.5 * length],
                        crate::Shape::Sphere { radius } => [radius; 3],
                    };
                    let x = xf.compose(&Xf::from_origin(c.xyz, c.rpy));
                    for i in 0..8 {
                        let sgn = |b: usize| if i & b == 0 { -1.0 } else { 1.0 };
                        pts.push(x.apply([sgn(1) * h[0], sgn(2) * h[1], sgn(4) * h[2]]));
                    }
                }
            }
        }
        pts.extend(data.frames.iter().map(|f| f.com));
        pts.extend(data.footholds.iter().map(|fh| [fh.xy[0], fh.xy[1], surface.height(fh.xy[0], fh.xy[1])]));
        pts.retain(|p| p.iter().all(|v| v.is_finite()));
        if pts.is_empty() {
            pts = vec![[-0.5, -0.5, 0.0], [0.5, 0.5, 0.5]];
        }
        let mut cam = Camera {
            target: [0.0; 3],
            azimuth: (-65.0f64).to_radians(),
            elevation: 28.0f64.to_radians(),
            px_per_m: 1.0,
        };
        let (_, right, up) = cam.basis();
        let (mut r0, mut r1, mut u0, mut u1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        let mut mean = [0.0; 3];
        for p in &pts {
            let (r, u) = (dot(*p, right), dot(*p, up));
            (r0, r1, u0, u1) = (r0.min(r), r1.max(r), u0.min(u), u1.max(u));
            mean = add(mean, scale(*p, 1.0 / pts.len() as f64));
        }
        // target: the point near the cloud's mean whose projection is the middle of the screen extents
        let c = add(
            mean,
            add(scale(right, 0.5 * (r0 + r1) - dot(mean, right)), scale(up, 0.5 * (u0 + u1) - dot(mean, up))),
        );
        let (ex, ey) = ((r1 - r0).max(0.05), (u1 - u0).max(0.05));
        cam.target = c;
        cam.px_per_m = 0.94 * (width as f64 / ex).min(height as f64 / ey);
        cam
    }
}

struct Canvas {
    img: Image,
    depth: Vec<f64>,
    shadowed: Vec<bool>,
    fwd: Vec3,
    right: Vec3,
    up: Vec3,
    cam: Camera,
    light: Vec3,
}

impl Canvas {
    fn new(cam: &Camera, width: usize, height: usize) -> Canvas {
        let (fwd, right, up) = cam.basis();
        Canvas {
            img: Image::new(width, height, BACKGROUND),
            depth: vec![f64::INFINITY; width * height],
            shadowed: vec![false; width * height],
            fwd,
            right,
            up,
            cam: *cam,
            light: normalize([0.35, 0.25, 1.0]),
        }
    }

    fn project(&self, p: Vec3) -> (f64, f64, f64) {
        let d = sub(p, self.cam.target);
        (
            0.5 * self.img.width as f64 + self.cam.px_per_m * dot(d, self.right),
            0.5 * self.img.height as f64 - self.cam.px_per_m * dot(d, self.up),
            dot(d, self.fwd),
        )
    }

    /// Lambert with ambient, two-sided: `c * (0.35 + 0.65 max(0, n.l))`, n turned to face the eye.
    fn shade(&self, tri: &[Vec3; 3], c: [u8; 3]) -> [u8; 3] {
        let mut n = normalize(cross(sub(tri[1], tri[0]), sub(tri[2], tri[0])));
        if dot(n, self.fwd) > 0.0 {
            n = scale(n, -1.0);
        }
        let k = 0.35 + 0.65 * dot(n, self.light).max(0.0);
        c.map(|x| (f64::from(x) * k).round().clamp(0.0, 255.0) as u8)
    }

    /// Fills a triangle; `mode` 0: colour + depth write, 1: shadow (darken once, no depth write).
    fn fill(&mut self, tri: &[Vec3; 3], c: [u8; 3], shadow: bool) {
        let p: Vec<(f64, f64, f64)> = tri.iter().map(|v| self.project(*v)).collect();
        let area = (p[1].0 - p[0].0) * (p[2].1 - p[0].1) - (p[2].0 - p[0].0) * (p[1].1 - p[0].1);
        if area.is_nan() || area.abs() <= 1e-12 {
            return;
        }
        let (w, h) = (self.img.width as f64, self.img.height as f64);
        let x0 = p.iter().map(|q| q.0).fold(f64::INFINITY, f64::min).floor().max(0.0);
        let x1 = p.iter().map(|q| q.0).fold(f64::NEG_INFINITY, f64::max).ceil().min(w - 1.0);
        let y0 = p.iter().map(|q| q.1).fold(f64::INFINITY, f64::min).floor().max(0.0);
        let y1 = p.iter().map(|q| q.1).fold(f64::NEG_INFINITY, f64::max).ceil().min(h - 1.0);
        if x0 > x1 || y0 > y1 {
            return;
        }
        let colour = if shadow { c } else { self.shade(tri, c) };
        for y in (y0 as usize)..=(y1 as usize) {
            let py = y as f64 + 0.5;
            // The pixels the edge test below can accept lie between the row's crossings of the
            // triangle's edges (a pixel of margin for rounding); the test itself decides.
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for (a, b) in [(p[0], p[1]), (p[1], p[2]), (p[2], p[0])] {
                if a.1 != b.1 && (a.1.min(b.1)..=a.1.max(b.1)).contains(&py) {
                    let x = a.0 + (py - a.1) * (b.0 - a.0) / (b.1 - a.1);
                    (lo, hi) = (lo.min(x), hi.max(x));
                }
            }
            let (xa, xb) = if lo <= hi { ((lo - 1.0).floor().max(x0), (hi + 1.0).ceil().min(x1)) } else { (x0, x1) };
            if xa > xb {
                continue;
            }
            for x in (xa as usize)..=(xb as usize) {
                let px = x as f64 + 0.5;
                // barycentric weights from edge functions
                let w0 = ((p[1].0 - px) * (p[2].1 - py) - (p[2].0 - px) * (p[1].1 - py)) / area;
                let w1 = ((p[2].0 - px) * (p[0].1 - py) - (p[0].0 - px) * (p[2].1 - py)) / area;
                let w2 = 1.0 - w0 - w1;
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                let z = w0 * p[0].2 + w1 * p[1].2 + w2 * p[2].2;
                let i = y * self.img.width + x;
                if z >= self.depth[i] {
                    continue;
                }
                if shadow {
                    if !self.shadowed[i] {
                        self.shadowed[i] = true;
                        let cur = self.img.get(x, y).unwrap_or([0; 3]);
                        self.img.set(x, y, cur.map(|v| (u16::from(v) * 3 / 5) as u8));
                    }
                } else {
                    self.depth[i] = z;
                    self.img.set(x, y, colour);
                }
            }
        }
    }

    /// A depth-tested line of `thick` px squares between two world points.
    fn line(&mut self, a: Vec3, b: Vec3, c: [u8; 3], thick: usize) {
        let (pa, pb) = (self.project(a), self.project(b));
        let n = ((pb.0 - pa.0).abs().max((pb.1 - pa.1).abs()).ceil() as usize).clamp(1, 100_000);
        for k in 0..=n {
            let s = k as f64 / n as f64;
            let (x, y, z) = (pa.0 + s * (pb.0 - pa.0), pa.1 + s * (pb.1 - pa.1), pa.2 + s * (pb.2 - pa.2));
            for dy in 0..thick {
                for dx in 0..thick {
                    let (xi, yi) = (x.floor() + dx as f64, y.floor() + dy as f64);
                    if xi < 0.0 || yi < 0.0 || xi >= self.img.width as f64 || yi >= self.img.height as f64 {
                        continue;
                    }
                    let i = yi as usize * self.img.width + xi as usize;
                    if z - 1e-3 < self.depth[i] {
                        self.img.set(xi as usize, yi as usize, c);
                    }
                }
            }
        }
    }
}

/// Colour of a link: the leg colour for names starting with a [`crate::LEG_NAMES`] prefix, a slate grey otherwise.
pub(crate) fn link_colour(name: &str) -> [u8; 3] {
    let up = name.to_ascii_uppercase();
    for (i, p) in crate::LEG_NAMES.iter().enumerate() {
        if up.starts_with(p) {
            let c = LEG_COLOURS[i];
            // lighten toward white by a third so the legs read well under shading
            return c.map(|v| (u16::from(v) + (255 - u16::from(v)) / 3) as u8);
        }
    }
    [150, 160, 175]
}

const BACKGROUND: [u8; 3] = [235, 240, 248];
const MAX_SIDE: usize = 16384;

/// Renders frame `index` of `data` through `cam` into a `width` x `height` image: checkered ground plane
/// at [`ReplayData::ground_z`], the terrain boxes (shaded [`TERRAIN_COLOUR`]), footholds (turned by their
/// yaw), robot shadow, the commanded path (teal, whole, with heading marks), CoM path (magenta, up to this
/// frame), ZMP path (black), robot links, the time `t = ... s` and `FELL` once `t >= fell_at`. Footholds,
/// shadow, commanded path and ZMP path lie on the ground's top surface (the highest box or the plane).
pub fn render_frame(
    data: &ReplayData,
    index: usize,
    cam: &Camera,
    width: usize,
    height: usize,
) -> Result<Image, VizError> {
    data.validate()?;
    if width < 8 || height < 8 || width > MAX_SIDE || height > MAX_SIDE {
        return Err(invalid(format!("image size {width}x{height} outside 8..={MAX_SIDE}")));
    }
    if !(crate::positive(cam.px_per_m) && cam.target.iter().all(|x| x.is_finite())) {
        return Err(invalid("camera not finite"));
    }
    let frame = data.frames.get(index).ok_or_else(|| invalid(format!("frame {index} of {}", data.frames.len())))?;
    let mut cv = Canvas::new(cam, width, height);
    let surface = Surface::new(data.ground_z, &data.terrain);
    // A point of the ground's top surface, `dz` m above it.
    let on_ground = |x: f64, y: f64, dz: f64| [x, y, surface.height(x, y) + dz];

    // Ground: checkered tiles covering what the camera sees of the plane z = ground_z, clipped to a sane
    // count (centred as for the plane z = 0, moved along the view by the plane's height).
    let gz = data.ground_z;
    let half_w = 0.5 * width as f64 / cam.px_per_m;
    let half_h = 0.5 * height as f64 / cam.px_per_m / cam.elevation.sin().max(0.2);
    let reach = half_w.max(half_h) * 1.5;
    let tile = (2.0 * reach / 60.0).max(0.25);
    let along = gz / cv.fwd[2];
    let (cx, cy) = (cam.target[0] + along * cv.fwd[0], cam.target[1] + along * cv.fwd[1]);
    let n = (reach / tile).ceil() as i64;
    let (i0, j0) = ((cx / tile).floor() as i64, (cy / tile).floor() as i64);
    for i in (i0 - n)..=(i0 + n) {
        for j in (j0 - n)..=(j0 + n) {
            let (x, y) = (i as f64 * tile, j as f64 * tile);
            let c = if (i + j).rem_euclid(2) == 0 { [200, 204, 196] } else { [186, 190, 182] };
            let q = [[x, y, gz], [x + tile, y, gz], [x + tile, y + tile, gz], [x, y + tile, gz]];
            cv.fill(&[q[0], q[1], q[2]], c, false);
            cv.fill(&[q[0], q[2], q[3]], c, false);
        }
    }
    // Terrain: static shaded boxes on the plane.
    for b in &data.terrain {
        let x = Xf { r: b.rotation, t: b.center };
        for t in box_mesh(b.half_extents) {
            cv.fill(&t.map(|v| x.apply(v)), TERRAIN_COLOUR, false);
        }
    }
    // Footholds, slightly above the ground, turned by their yaw (at yaw 0 the corners are exactly
    // centre +- side/2).
    for fh in &data.footholds {
        let q = square_corners(fh.xy, fh.side.max(0.004), fh.yaw).map(|p| on_ground(p[0], p[1], 0.003));
        let c = LEG_COLOURS[fh.leg.min(3)];
        cv.fill(&[q[0], q[1], q[2]], c, false);
        cv.fill(&[q[0], q[2], q[3]], c, false);
    }
    // World triangles of the robot at this frame.
    let mut tris: Vec<([Vec3; 3], [u8; 3])> = Vec::new();
    for (link, pose) in data.robot.links.iter().zip(&frame.poses) {
        let xf = Xf::from_pose(pose);
        let colour = link_colour(&link.name);
        for col in &link.collisions {
            let x = xf.compose(&Xf::from_origin(col.xyz, col.rpy));
            for t in shape_mesh(&col.shape) {
                tris.push((t.map(|v| x.apply(v)), colour));
            }
        }
    }
    // Shadow: project along the light onto the ground 0.005 m above its surface (points below stay where
    // they are): onto the height under the point, then once more onto the height where that lands.
    let l = cv.light;
    let shade_at = |p: Vec3, g: f64| {
        let k = (p[2] - g).max(0.0) / l[2];
        [p[0] - k * l[0], p[1] - k * l[1], g]
    };
    for (t, _) in &tris {
        let s = t.map(|p| {
            let q = shade_at(p, surface.height(p[0], p[1]) + 0.005);
            shade_at(p, surface.height(q[0], q[1]) + 0.005)
        });
        cv.fill(&s, [0; 3], true);
    }
    // Commanded path on the ground (all of it: it has no times) with its heading marks, under the ZMP.
    for w in data.command_path.windows(2) {
        cv.line(on_ground(w[0][0], w[0][1], 0.006), on_ground(w[1][0], w[1][1], 0.006), COMMAND_PATH_COLOUR, 1);
    }
    for [l, tip, r] in heading_marks(&data.command_path) {
        for w in [l, r] {
            cv.line(on_ground(w[0], w[1], 0.006), on_ground(tip[0], tip[1], 0.006), COMMAND_PATH_COLOUR, 1);
        }
    }
    // ZMP path on the ground, CoM path in space, up to this frame.
    let upto = &data.frames[..=index];
    for w in upto.windows(2) {
        if let (Some(a), Some(b)) = (w[0].zmp, w[1].zmp) {
            cv.line(on_ground(a[0], a[1], 0.006), on_ground(b[0], b[1], 0.006), [20, 20, 20], 2);
        }
    }
    for (t, c) in &tris {
        cv.fill(t, *c, false);
    }
    for w in upto.windows(2) {
        cv.line(w[0].com, w[1].com, [200, 0, 200], 2);
    }
    // Labels.
    let s = (height / 120).clamp(1, 4);
    let label = format!("t = {:.2} s", frame.t);
    let mut img = cv.img;
    font::draw_text(&label, 4 * s, 4 * s, s, |x, y| img.set(x, y, [10, 10, 10]));
    if data.fell_at.is_some_and(|tf| frame.t >= tf) {
        let x = (4 * s + font::text_width(&label, s) + 6 * s).min(width);
        font::draw_text("FELL", x, 4 * s, s, |x, y| img.set(x, y, [210, 0, 0]));
    }
    Ok(img)
}

/// Renders `cols * rows` frames evenly spread over the trial (first and last included) into one PNG of
/// `width` x `height` px (tiles of `width / cols` x `height / rows`, left to right, then top to bottom),
/// all through one [`Camera::fit`] camera so the whole path stays in view.
pub fn render_snapshots(
    path: impl AsRef<Path>,
    data: &ReplayData,
    cols: usize,
    rows: usize,
    width: usize,
    height: usize,
) -> Result<(), VizError> {
    let img = snapshot_image(data, cols, rows, width, height)?;
    img.write_png(path.as_ref())
}

/// The image [`render_snapshots`] writes.
pub fn snapshot_image(
    data: &ReplayData,
    cols: usize,
    rows: usize,
    width: usize,
    height: usize,
) -> Result<Image, VizError> {
    data.validate()?;
    if cols == 0 || rows == 0 || cols > 16 || rows > 16 {
        return Err(invalid(format!("grid {cols}x{rows} outside 1..=16")));
    }
    if width > MAX_SIDE || height > MAX_SIDE {
        return Err(invalid(format!("image size {width}x{height} above {MAX_SIDE}")));
    }
    let (tw, th) = (width / cols, height / rows);
    if tw < 16 || th < 16 {
        return Err(invalid(format!("tiles of {tw}x{th} px are too small")));
    }
    let cam = Camera::fit(data, tw - 2, th - 2);
    let k = cols * rows;
    let n = data.frames.len();
    let mut out = Image::new(width, height, [90, 90, 90]);
    for s in 0..k {
        let idx = if k == 1 { n - 1 } else { s * (n - 1) / (k - 1) };
        let tile = render_frame(data, idx, &cam, tw - 2, th - 2)?;
        out.blit(&tile, (s % cols) * tw + 1, (s / cols) * th + 1);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn read_png_gives_back_what_write_png_wrote() {
        let mut img = Image::new(7, 5, [10, 20, 30]);
        let i = 3 * (2 * 7 + 3);
        img.data[i..i + 3].copy_from_slice(&[200, 100, 50]);
        let p = std::env::temp_dir().join(format!("quadgait-viz-readback-{}.png", std::process::id()));
        img.write_png(&p).expect("write");
        let back = Image::read_png(&p).expect("read");
        let _ = std::fs::remove_file(&p);
        assert_eq!((back.width, back.height), (7, 5));
        assert_eq!(back.data, img.data);
        // one pixel of luma 350/3 among 34 of luma 20: variance = p (1 - p) d^2 with p = 1/35
        let d = 350.0 / 3.0 - 20.0;
        let expect = (1.0 / 35.0) * (34.0 / 35.0) * d * d;
        assert!((back.luma_variance() - expect).abs() < 1e-9, "{} vs {expect}", back.luma_variance());
        assert_eq!(Image::new(4, 4, [9, 9, 9]).luma_variance(), 0.0);
        assert!(Image::read_png(Path::new("/nonexistent/x.png")).is_err());
    }

    #[test]
    fn leg_order_was_lf_rf_lh_rh_not_quadgaits_lf_lh_rf_rh() {
        // quadgait's leg 1 is LH (left hind), green; leg 2 is RF (right front), blue
        assert_eq!(crate::LEG_NAMES, ["LF", "LH", "RF", "RH"]);
        assert_eq!(LEG_COLOURS[1], [44, 160, 44]);
        assert_eq!(LEG_COLOURS[2], [31, 119, 180]);
        // a link named after leg i takes leg i's colour, lightened by a third toward white
        let lighten = |c: [u8; 3]| c.map(|v| v + (255 - v) / 3);
        assert_eq!(link_colour("LH_SHANK"), lighten([44, 160, 44]));
        assert_eq!(link_colour("RF_THIGH"), lighten([31, 119, 180]));
        assert_eq!(link_colour("base"), [150, 160, 175]);
    }

    fn top_view() -> Camera {
        // looking straight down is outside (0, pi/2); 80 deg is close enough: screen up ~ world +y
        Camera {
            target: [0.0; 3],
            azimuth: -std::f64::consts::FRAC_PI_2,
            elevation: 80f64.to_radians(),
            px_per_m: 100.0,
        }
    }

    fn square(z: f64, h: f64) -> [[Vec3; 3]; 2] {
        let q = [[-h, -h, z], [h, -h, z], [h, h, z], [-h, h, z]];
        [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]
    }

    #[test]
    fn z_buffer_keeps_the_nearer_surface_whatever_the_draw_order() {
        let (red, blue) = ([200, 0, 0], [0, 0, 200]);
        for near_first in [true, false] {
            let mut cv = Canvas::new(&top_view(), 64, 64);
            let (near, far) = (square(0.2, 0.1), square(0.0, 0.2));
            let order: Vec<(&[[Vec3; 3]; 2], [u8; 3])> =
                if near_first { vec![(&near, red), (&far, blue)] } else { vec![(&far, blue), (&near, red)] };
            for (sq, c) in order {
                for t in sq {
                    cv.fill(t, c, false);
                }
            }
            // centre pixel: the nearer (higher) red square; its shading keeps blue at 0
            let p = cv.img.get(32, 32).expect("inside");
            assert!(p[0] > 0 && p[2] == 0, "near_first={near_first}: centre {p:?}");
            // 15 px off centre (0.15 m): only the larger, farther blue square
            let q = cv.img.get(32 + 15, 32).expect("inside");
            assert!(q[2] > 0 && q[0] == 0, "near_first={near_first}: edge {q:?}");
        }
    }

    /// Whether `c` is [`TERRAIN_COLOUR`] scaled by some k in [0.2, 1] (shaded, maybe shadowed), to 3 levels.
    fn terrain_coloured(c: [u8; 3]) -> bool {
        let k = f64::from(c[0]) / f64::from(TERRAIN_COLOUR[0]);
        (0.2..=1.01).contains(&k) && (1..3).all(|i| (f64::from(c[i]) - k * f64::from(TERRAIN_COLOUR[i])).abs() <= 3.0)
    }

    #[test]
    fn snapshots_draw_a_terrain_box_in_its_colour_with_the_footholds_on_top_and_a_flat_scene_none() {
        let flat = crate::demo::trial(1.0, 0.01, false, false);
        let foothold = crate::Foothold { leg: 0, xy: [0.42, 0.6], side: 0.04, t_touchdown: None, yaw: 0.0 };
        let mut flat_feet = flat.clone();
        flat_feet.footholds.push(foothold.clone());
        // beside the path on the left (the robot stays within |y| < 0.25, its shadow falls to -x, -y):
        // top at z = 0.1 over x 0.15 .. 0.45, y 0.5 .. 0.7, sunk 0.5 m; a foothold on its top
        let one = crate::TerrainBox::axis_aligned([0.3, 0.6, -0.2], [0.15, 0.1, 0.3]);
        let d = ReplayData { terrain: vec![one], ..flat_feet.clone() };
        let cam = Camera { target: [0.3, 0.35, 0.0], ..top_view() };
        let (w, h) = (200, 200);
        let last = d.frames.len() - 1;
        let img = render_frame(&d, last, &cam, w, h).expect("render");
        let cv = Canvas::new(&cam, w, h);
        let px = |p: Vec3| {
            let (x, y, _) = cv.project(p);
            img.get(x as usize, y as usize).expect("inside")
        };
        // the box's top face, shaded as a face looking up (n = +z)
        let k = 0.35 + 0.65 * cv.light[2];
        let top = TERRAIN_COLOUR.map(|v| (f64::from(v) * k).round() as u8);
        for p in [[0.3, 0.6, 0.1], [0.2, 0.55, 0.1], [0.36, 0.66, 0.1]] {
            assert_eq!(px(p), top, "box top at {p:?}");
        }
        let covered = img.data.chunks(3).filter(|c| terrain_coloured([c[0], c[1], c[2]])).count();
        // the top is 0.3 x 0.2 m at 100 px/m, 600 px, less the foothold; a side face may show too
        assert!((500..2000).contains(&covered), "{covered} terrain px");
        // the foothold lies on the box's top, not under it: the leg's colour, shaded like the top
        let red = LEG_COLOURS[0].map(|v| (f64::from(v) * k).round() as u8);
        assert_eq!(px([0.42, 0.6, 0.103]), red);
        // off the box: the ground plane as before
        let plain = render_frame(&flat_feet, last, &cam, w, h).expect("render");
        let (gx, gy, _) = cv.project([0.3, 0.9, 0.0]);
        assert_eq!(img.get(gx as usize, gy as usize), plain.get(gx as usize, gy as usize));

        // a flat scene: no pixel of the terrain's colour, in a frame or in the snapshot grid
        for scene in [&flat, &flat_feet] {
            let img = render_frame(scene, last, &cam, w, h).expect("render");
            let n = img.data.chunks(3).filter(|c| terrain_coloured([c[0], c[1], c[2]])).count();
            assert_eq!(n, 0, "flat scene: {n} terrain px");
        }
        let tiles = snapshot_image(&flat, 3, 2, 600, 400).expect("snapshots");
        assert_eq!(tiles.data.chunks(3).filter(|c| terrain_coloured([c[0], c[1], c[2]])).count(), 0);
        let with = snapshot_image(&d, 3, 2, 600, 400).expect("snapshots");
        assert!(with.data.chunks(3).filter(|c| terrain_coloured([c[0], c[1], c[2]])).count() > 100);
    }

    #[test]
    fn the_ground_plane_is_drawn_at_its_height() {
        // the plane 0.3 m down, seen at 28 deg: its checker pattern moves up the screen by 0.3 m cos(28 deg)
        // and the robot's shadow with it
        let d = crate::demo::trial(0.5, 0.01, false, false);
        let low = ReplayData { ground_z: -0.3, ..d.clone() };
        let cam = Camera { target: [0.0, 0.0, 0.0], azimuth: -1.1, elevation: 28f64.to_radians(), px_per_m: 100.0 };
        let (a, b) = (render_frame(&d, 0, &cam, 300, 300).expect("render"), render_frame(&low, 0, &cam, 300, 300));
        let b = b.expect("render");
        let differ = (0..300 * 300).filter(|i| a.get(i % 300, i / 300) != b.get(i % 300, i / 300)).count();
        assert!(differ > 5000, "only {differ} px differ with the plane 0.3 m lower");
        // the lowered plane still covers the view: every pixel is ground, robot or trace (no background)
        assert!(b.data.chunks(3).all(|c| c != BACKGROUND), "background showing through the lowered plane");
    }

    #[test]
    fn lambert_shading_follows_the_light() {
        let cv = Canvas::new(&top_view(), 8, 8);
        // a face turned to the light is brighter than one at grazing angle; both within [0.35, 1] of the colour
        let lit = cv.shade(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], [200, 200, 200]);
        let graze = cv.shade(&[[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [200, 200, 200]);
        // n = +z: k = 0.35 + 0.65 * l_z with l = (0.35, 0.25, 1)/|.|
        let l = normalize([0.35, 0.25, 1.0]);
        let k = 0.35 + 0.65 * l[2];
        assert_eq!(lit[0], (200.0 * k).round() as u8);
        assert!(graze[0] < lit[0] && graze[0] >= 70, "{graze:?} vs {lit:?}");
    }
}
