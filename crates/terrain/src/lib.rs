//! The ground of a quadgait trial: the `[terrain]` schema ([`Terrain`]), the static boxes DART
//! builds it from ([`Ground::boxes`]) and its height field ([`Ground::height_at`]), which the
//! planner (known terrain), the fall check and the replay read. One description, three readers:
//! the boxes and the heights are computed from the same numbers, and a test checks they agree.
//!
//! Layouts (world frame, m; the robot starts at the origin facing +x):
//! - `flat`: the plane z = 0.
//! - `slope`: the plane `z = tan(slope) (x cos ψ + y sin ψ)` (ψ = `slope_heading_deg`, the
//!   direction that climbs) through the origin, a slab [`SLOPE_REACH`] m long each way and
//!   [`SLOPE_HALF_WIDTH`] m to each side; below it the ground plane.
//! - `steps`: step `i` (1..=`step_count`) rises to `i step_height` at `x = step_start + (i - 1)
//!   step_depth`; the last tread runs on to [`STEPS_END`]; [`STEPS_HALF_WIDTH`] m to each side.
//! - `blocks`: square cells of `block_size` over [`BLOCKS_X`] × [`BLOCKS_Y`], each a box whose top
//!   is uniform in ±`block_height` (from `seed`), except the start area [`START_AREA`] (flat at
//!   z = 0, where the robot stands up); the ground plane lies at -`block_height`.

use serde::{Deserialize, Serialize};

/// What the ground is made of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum TerrainKind {
    /// The plane z = 0.
    #[default]
    Flat,
    /// A plane through the origin climbing `slope_deg` towards `slope_heading_deg`.
    Slope,
    /// `step_count` steps up along +x.
    Steps,
    /// Square blocks of random height in a grid around the path.
    Blocks,
}

impl TerrainKind {
    /// The name as written in a scenario.
    pub fn name(self) -> &'static str {
        match self {
            TerrainKind::Flat => "flat",
            TerrainKind::Slope => "slope",
            TerrainKind::Steps => "steps",
            TerrainKind::Blocks => "blocks",
        }
    }
}

/// `[terrain]`: the ground, built in DART from static boxes.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Terrain {
    pub kind: TerrainKind,
    /// `slope`: inclination, degrees (0).
    pub slope_deg: f64,
    /// `slope`: the direction that climbs, degrees from +x (world), counter-clockwise (0).
    pub slope_heading_deg: f64,
    /// `steps`: rise of each step, m (0.05).
    pub step_height: f64,
    /// `steps`: tread depth along x, m (0.4).
    pub step_depth: f64,
    /// `steps`: x where the first step rises, m (0.5).
    pub step_start: f64,
    /// `steps`: how many steps (1); the last tread runs on.
    pub step_count: u32,
    /// `blocks`: side of each square block, m (0.2).
    pub block_size: f64,
    /// `blocks`: the tops are uniform in ± this, m (0.02).
    pub block_height: f64,
    /// `blocks`: random seed of the heights (0).
    pub seed: u64,
    /// Whether the planner knows the ground (default true): footholds and swing apexes are lifted to
    /// the ground's height and the CoM is kept `robot.com_height` over the support. False: the
    /// plan is the flat-ground one; a swing foot that meets the ground early stops there
    /// (`control.early_touchdown`).
    pub known: bool,
    /// With `known`: how far a planned foothold may move to stand clear of an edge (a step's or a
    /// block's), m (0.07; 0 leaves footholds where the plan put them). A foot across an edge rests
    /// on its corner, lower than the higher side and ready to roll off; the nearest spot whose
    /// footprint plus `edge_margin` is on one face is taken instead ([`Ground::clear_of_edges`]).
    /// Default 0.07: just over the farthest a point of a 0.2 m block lies from the block's central
    /// square clear of its edges (0.045 m along each axis).
    pub foothold_shift: f64,
    /// With `known`: clearance kept between a foot's footprint and an edge, m (0.01).
    pub edge_margin: f64,
    /// With `known`: how much of the ground's inclination under the feet the base follows, in
    /// [0, 1] (1: parallel to the plane of the feet; 0: level). Default 1: on a 10 deg slope a level
    /// base leaves the downhill legs out of reach.
    pub base_follow: f64,
}

impl Default for Terrain {
    fn default() -> Self {
        Terrain {
            kind: TerrainKind::Flat,
            slope_deg: 0.0,
            slope_heading_deg: 0.0,
            step_height: 0.05,
            step_depth: 0.4,
            step_start: 0.5,
            step_count: 1,
            block_size: 0.2,
            block_height: 0.02,
            seed: 0,
            known: true,
            foothold_shift: 0.07,
            edge_margin: 0.01,
            base_follow: 1.0,
        }
    }
}

/// Half length of the slope's slab along its climbing direction, m.
pub const SLOPE_REACH: f64 = 15.0;
/// Half width of the slope's slab, m.
pub const SLOPE_HALF_WIDTH: f64 = 10.0;
/// Where the last tread of `steps` ends, m (x).
pub const STEPS_END: f64 = 30.0;
/// Half width of the steps, m.
pub const STEPS_HALF_WIDTH: f64 = 5.0;
/// x range of the blocks' grid, m.
pub const BLOCKS_X: (f64, f64) = (-1.2, 6.0);
/// y range of the blocks' grid, m.
pub const BLOCKS_Y: (f64, f64) = (-1.0, 1.0);
/// The flat start area of `blocks`: |x| and |y| below these, m (the robot's initial stance).
pub const START_AREA: (f64, f64) = (0.7, 0.45);
/// How far a box reaches below the ground it stands on, m (so no gap opens at its foot). Not more:
/// with 0.5 m, ODE held a foot at z = 0 on a block 1.8 cm higher (`feet_rest_on_the_blocks_tops`).
const SUNK: f64 = 0.1;

/// One static box: centre (m, world), half extents along its own axes (m), rotation box -> world
/// (row-major).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Block {
    pub center: [f64; 3],
    pub half_extents: [f64; 3],
    pub rotation: [[f64; 3]; 3],
}

const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

impl Block {
    /// A box aligned with the world axes: centre (m, world) and half extents (m).
    pub fn axis_aligned(center: [f64; 3], half_extents: [f64; 3]) -> Block {
        Block { center, half_extents, rotation: IDENTITY }
    }
}

/// The seeded random stream of the project (terrain heights, sensor noise): SplitMix64.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    pub fn new(seed: u64) -> SplitMix64 {
        SplitMix64(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1].
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }
}

/// Base (roll, pitch) parallel to the plane of the feet, rad, from the ground heights under the
/// feet `h` (m, LEGS order: LF, LH, RF, RH) of a stance `length` long and `2 half_width` wide (m):
/// with the front and hind pairs' mean heights `h_F`, `h_H` and the left and right ones' `h_L`,
/// `h_R`, `pitch = -atan((h_F - h_H) / length)` (nose up on a climb) and
/// `roll = atan((h_L - h_R) / (2 half_width))`, both times `follow` (in [0, 1]; 0: level). The
/// stance and the planner's attitude reference both read it.
pub fn feet_plane_attitude(h: [f64; 4], length: f64, half_width: f64, follow: f64) -> [f64; 2] {
    let (lf, lh, rf, rh) = (h[0], h[1], h[2], h[3]);
    let pitch = -((0.5 * (lf + rf) - 0.5 * (lh + rh)) / length).atan();
    let roll = ((0.5 * (lf + lh) - 0.5 * (rf + rh)) / (2.0 * half_width)).atan();
    [follow * roll, follow * pitch]
}

/// `n` points evenly around the circle of `radius` (m) about (x, y), the first at +x.
fn circle(x: f64, y: f64, radius: f64, n: usize) -> impl Iterator<Item = (f64, f64)> {
    (0..n).map(move |k| {
        let (s, c) = (k as f64 * (2.0 * std::f64::consts::PI / n as f64)).sin_cos();
        (x + radius * c, y + radius * s)
    })
}

/// The ground of a trial.
#[derive(Debug, Clone, PartialEq)]
pub struct Ground {
    spec: Terrain,
    /// Top of the ground plane, m.
    plane_z: f64,
    /// `blocks`: the grid's cell tops, row-major over x then y, m.
    cells: Vec<f64>,
    /// `blocks`: cells along x and y.
    grid: (usize, usize),
}

impl Ground {
    /// The ground `spec` describes (the spec is assumed valid: finite values, positive sizes).
    pub fn new(spec: &Terrain) -> Ground {
        let mut g = Ground { spec: *spec, plane_z: 0.0, cells: Vec::new(), grid: (0, 0) };
        match spec.kind {
            TerrainKind::Flat | TerrainKind::Steps => {}
            TerrainKind::Slope => {
                g.plane_z = -spec.slope_deg.to_radians().tan() * SLOPE_REACH - 1.0;
            }
            TerrainKind::Blocks => {
                let b = spec.block_size;
                let nx = ((BLOCKS_X.1 - BLOCKS_X.0) / b).ceil() as usize;
                let ny = ((BLOCKS_Y.1 - BLOCKS_Y.0) / b).ceil() as usize;
                let mut rng = SplitMix64::new(spec.seed);
                g.grid = (nx, ny);
                g.plane_z = -spec.block_height;
                for i in 0..nx {
                    for j in 0..ny {
                        let draw = (2.0 * rng.uniform() - 1.0) * spec.block_height;
                        let (cx, cy) = (BLOCKS_X.0 + (i as f64 + 0.5) * b, BLOCKS_Y.0 + (j as f64 + 0.5) * b);
                        // A cell touching the start area is flat.
                        let start = (cx.abs() - 0.5 * b) < START_AREA.0 && (cy.abs() - 0.5 * b) < START_AREA.1;
                        g.cells.push(if start { 0.0 } else { draw });
                    }
                }
            }
        }
        g
    }

    /// The flat plane z = 0.
    pub fn flat() -> Ground {
        Ground::new(&Terrain::default())
    }

    /// The description it was built from.
    pub fn spec(&self) -> &Terrain {
        &self.spec
    }

    /// Whether it is the plane z = 0.
    pub fn is_flat(&self) -> bool {
        self.spec.kind == TerrainKind::Flat
    }

    /// Top of the ground plane under the boxes, m.
    pub fn plane_z(&self) -> f64 {
        self.plane_z
    }

    /// Ground height at (x, y), m, world.
    pub fn height_at(&self, x: f64, y: f64) -> f64 {
        let s = &self.spec;
        match s.kind {
            TerrainKind::Flat => 0.0,
            TerrainKind::Slope => {
                let (sn, cs) = s.slope_heading_deg.to_radians().sin_cos();
                let (u, w) = (x * cs + y * sn, -x * sn + y * cs);
                let a = s.slope_deg.to_radians();
                if u.abs() <= SLOPE_REACH * 1.0 && w.abs() <= SLOPE_HALF_WIDTH {
                    a.tan() * u
                } else {
                    self.plane_z
                }
            }
            TerrainKind::Steps => {
                if y.abs() > STEPS_HALF_WIDTH || x > STEPS_END {
                    return 0.0;
                }
                let risen = (0..s.step_count).filter(|&i| x >= s.step_start + i as f64 * s.step_depth).count();
                risen as f64 * s.step_height
            }
            TerrainKind::Blocks => {
                let b = s.block_size;
                let (fi, fj) = ((x - BLOCKS_X.0) / b, (y - BLOCKS_Y.0) / b);
                if fi < 0.0 || fj < 0.0 || fi as usize >= self.grid.0 || fj as usize >= self.grid.1 {
                    return self.plane_z;
                }
                self.cells[fi as usize * self.grid.1 + fj as usize]
            }
        }
    }

    /// The ground a foot of footprint `radius` (m) stands on at (x, y), m: where a sphere of that
    /// radius centred over (x, y) has its lowest point when it rests on the ground. On steps and
    /// blocks, the highest of the point's height and 8 points' on the footprint's circle (a foot
    /// at a block's edge rests on the higher block); on the slope of inclination `a`, the plane's
    /// height plus `radius (1 / cos a - 1)` (the sphere touches uphill of its centre, which
    /// stands `radius / cos a` over the plane; the circle's highest point would put it
    /// `radius tan a` too high, a foot that lands late at every step).
    pub fn footprint_height(&self, x: f64, y: f64, radius: f64) -> f64 {
        let mut h = self.height_at(x, y);
        if self.spec.kind == TerrainKind::Slope {
            return h + radius * (1.0 / self.spec.slope_deg.to_radians().cos() - 1.0);
        }
        if radius > 0.0 && !self.is_flat() {
            for (px, py) in circle(x, y, radius, 8) {
                h = h.max(self.height_at(px, py));
            }
        }
        h
    }

    /// Whether the disc of `radius` (m) around (x, y) lies on one face of the ground: always on the
    /// plane and the slope; for steps and blocks, the centre's height at 16 points of the circle
    /// (an edge that crosses the disc crosses its circle, and between two of the points it cuts
    /// off less than 2 % of the radius).
    pub fn on_one_face(&self, x: f64, y: f64, radius: f64) -> bool {
        if !matches!(self.spec.kind, TerrainKind::Steps | TerrainKind::Blocks) {
            return true;
        }
        let h = self.height_at(x, y);
        circle(x, y, radius, 16).all(|(px, py)| self.height_at(px, py) == h)
    }

    /// The spot nearest (x, y), within `max_shift` (m), where a footprint of `radius` (m) stands
    /// on one face ([`Ground::on_one_face`]); (x, y) itself when it does, or when no spot within
    /// reach does. Searched on rings 5 mm apart, 24 directions each, nearest ring first, the
    /// first direction (from +x, counter-clockwise) on the ring winning a tie.
    pub fn clear_of_edges(&self, x: f64, y: f64, radius: f64, max_shift: f64) -> [f64; 2] {
        if self.on_one_face(x, y, radius) {
            return [x, y];
        }
        let rings = (max_shift / 0.005).floor() as usize;
        for ring in 1..=rings {
            let d = ring as f64 * 0.005;
            for k in 0..24 {
                let (s, c) = (k as f64 * std::f64::consts::PI / 12.0).sin_cos();
                let (px, py) = (x + d * c, y + d * s);
                if self.on_one_face(px, py, radius) {
                    return [px, py];
                }
            }
        }
        [x, y]
    }

    /// The static boxes that make it in DART (on top of the ground plane at [`Ground::plane_z`]).
    pub fn boxes(&self) -> Vec<Block> {
        let s = &self.spec;
        match s.kind {
            TerrainKind::Flat => Vec::new(),
            TerrainKind::Slope => {
                let a = s.slope_deg.to_radians();
                let psi = s.slope_heading_deg.to_radians();
                let (sa, ca) = a.sin_cos();
                let (sp, cp) = psi.sin_cos();
                // R = Rz(psi) Ry(-a): the box's +x climbs at `a` towards psi.
                let rz = [[cp, -sp, 0.0], [sp, cp, 0.0], [0.0, 0.0, 1.0]];
                let ry = [[ca, 0.0, -sa], [0.0, 1.0, 0.0], [sa, 0.0, ca]];
                let r: [[f64; 3]; 3] =
                    std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| rz[i][k] * ry[k][j]).sum()));
                let half = [SLOPE_REACH / ca, SLOPE_HALF_WIDTH, 0.5 * SUNK];
                // The top face's centre at the origin: the centre half a thickness below, along the box's z.
                let center = [-r[0][2] * half[2], -r[1][2] * half[2], -r[2][2] * half[2]];
                vec![Block { center, half_extents: half, rotation: r }]
            }
            TerrainKind::Steps => (0..s.step_count)
                .map(|i| {
                    let x0 = s.step_start + i as f64 * s.step_depth;
                    let top = (i + 1) as f64 * s.step_height;
                    let bottom = -SUNK;
                    Block {
                        center: [0.5 * (x0 + STEPS_END), 0.0, 0.5 * (top + bottom)],
                        half_extents: [0.5 * (STEPS_END - x0), STEPS_HALF_WIDTH, 0.5 * (top - bottom)],
                        rotation: IDENTITY,
                    }
                })
                .collect(),
            TerrainKind::Blocks => {
                let b = s.block_size;
                let bottom = self.plane_z - SUNK;
                let mut out = Vec::with_capacity(self.cells.len());
                for i in 0..self.grid.0 {
                    for j in 0..self.grid.1 {
                        let top = self.cells[i * self.grid.1 + j];
                        let (cx, cy) = (BLOCKS_X.0 + (i as f64 + 0.5) * b, BLOCKS_Y.0 + (j as f64 + 0.5) * b);
                        out.push(Block {
                            center: [cx, cy, 0.5 * (top + bottom)],
                            half_extents: [0.5 * b, 0.5 * b, 0.5 * (top - bottom)],
                            rotation: IDENTITY,
                        });
                    }
                }
                out
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Height of the highest box top (or the plane) straight above/below (x, y), by ray casting
    /// the boxes: the independent check of `height_at`.
    fn cast(g: &Ground, x: f64, y: f64) -> f64 {
        let mut best = g.plane_z();
        for b in g.boxes() {
            let r = b.rotation;
            // Box frame point p = Rᵀ (q - c) with q = (x, y, z): linear in z; the top face z_b = h.
            let d = [x - b.center[0], y - b.center[1], -b.center[2]];
            let p0: [f64; 3] = std::array::from_fn(|k| (0..3).map(|i| r[i][k] * d[i]).sum());
            let dz: [f64; 3] = std::array::from_fn(|k| r[2][k]);
            // Top face: p0 + z dz has box-z = +half.
            let z = (b.half_extents[2] - p0[2]) / dz[2];
            let p: [f64; 3] = std::array::from_fn(|k| p0[k] + z * dz[k]);
            if p[0].abs() <= b.half_extents[0] + 1e-9 && p[1].abs() <= b.half_extents[1] + 1e-9 {
                best = best.max(z);
            }
        }
        best
    }

    fn spec(kind: TerrainKind) -> Terrain {
        Terrain { kind, ..Terrain::default() }
    }

    /// The height field is the boxes' top, at random points of each layout.
    #[test]
    fn heights_are_the_tops_of_the_boxes() {
        let layouts = [
            spec(TerrainKind::Flat),
            Terrain { slope_deg: 10.0, slope_heading_deg: 30.0, ..spec(TerrainKind::Slope) },
            Terrain { slope_deg: 10.0, slope_heading_deg: 180.0, ..spec(TerrainKind::Slope) },
            Terrain { step_count: 3, ..spec(TerrainKind::Steps) },
            Terrain { block_height: 0.03, seed: 5, ..spec(TerrainKind::Blocks) },
        ];
        let mut rng = SplitMix64::new(1);
        for t in layouts {
            let g = Ground::new(&t);
            for _ in 0..500 {
                let (x, y) = (-1.0 + 7.0 * rng.uniform(), -0.9 + 1.8 * rng.uniform());
                let (h, c) = (g.height_at(x, y), cast(&g, x, y));
                assert!((h - c).abs() < 1e-9, "{:?} at ({x}, {y}): field {h}, boxes {c}", t.kind);
            }
        }
    }

    /// A 10 deg slope climbing along +x rises tan(10 deg) per metre; along 180 deg it falls.
    #[test]
    fn a_slope_climbs_towards_its_heading() {
        let up = Ground::new(&Terrain { slope_deg: 10.0, ..spec(TerrainKind::Slope) });
        assert!((up.height_at(1.0, 0.3) - 10f64.to_radians().tan()).abs() < 1e-12);
        let down = Ground::new(&Terrain { slope_deg: 10.0, slope_heading_deg: 180.0, ..spec(TerrainKind::Slope) });
        assert!((down.height_at(1.0, 0.0) + 10f64.to_radians().tan()).abs() < 1e-12);
        assert_eq!(up.height_at(0.0, 0.0), 0.0);
    }

    /// A climb of 0.1 m over the 0.88 m stance pitches the nose up by atan(0.1 / 0.88); a left side
    /// 0.05 m higher rolls it by atan(0.05 / 0.518); `follow` scales both.
    #[test]
    fn the_feet_plane_tilts_the_base() {
        let [roll, pitch] = feet_plane_attitude([0.1, 0.0, 0.1, 0.0], 0.88, 0.259, 1.0);
        assert!((pitch + (0.1f64 / 0.88).atan()).abs() < 1e-15 && roll == 0.0);
        let [roll, pitch] = feet_plane_attitude([0.05, 0.05, 0.0, 0.0], 0.88, 0.259, 0.5);
        assert!((roll - 0.5 * (0.05f64 / 0.518).atan()).abs() < 1e-15 && pitch == 0.0);
    }

    /// A footprint across a block's edge moves to the nearest spot on one block, within reach;
    /// one already on a face, on a slope or out of reach stays.
    #[test]
    fn footholds_move_clear_of_edges() {
        let g = Ground::new(&Terrain { block_height: 0.02, seed: 3, ..spec(TerrainKind::Blocks) });
        // The cell edge x = 1.0 (cells are 0.2 m from -1.2), y well inside a cell's row.
        let (x, y) = (1.0 - 0.01, 0.5);
        assert_ne!(g.height_at(1.0 - 0.001, y), g.height_at(1.0 + 0.001, y), "seed 3 has a rise at x = 1");
        assert!(!g.on_one_face(x, y, 0.045));
        let [cx, cy] = g.clear_of_edges(x, y, 0.045, 0.07);
        assert!(g.on_one_face(cx, cy, 0.045), "({cx}, {cy})");
        let moved = ((cx - x).powi(2) + (cy - y).powi(2)).sqrt();
        // 3.5 cm back from the edge is the least move; the search's rings are 5 mm apart.
        assert!((0.035..0.045).contains(&moved), "moved {moved}");
        assert_eq!(g.clear_of_edges(cx, cy, 0.045, 0.07), [cx, cy]);
        assert_eq!(g.clear_of_edges(x, y, 0.045, 0.02), [x, y], "out of reach: unchanged");
        let slope = Ground::new(&Terrain { slope_deg: 10.0, ..spec(TerrainKind::Slope) });
        assert!(slope.on_one_face(0.3, 0.2, 0.045));
        let steps = Ground::new(&spec(TerrainKind::Steps));
        // On the step's edge: 4.5 cm either way, the first direction (+x, onto the tread) wins.
        let [sx, sy] = steps.clear_of_edges(0.5, 0.0, 0.045, 0.07);
        assert!((sx - 0.545).abs() < 1e-12 && sy == 0.0, "({sx}, {sy})");
    }

    /// A foot sphere placed at the slope's footprint height touches the plane: its centre is one
    /// radius from it (the regression of feet planned 6 mm over a 10 deg slope, late at every step).
    #[test]
    fn a_foot_on_the_slope_touches_it() {
        for (deg, heading) in [(10.0f64, 0.0f64), (10.0, 180.0), (15.0, 30.0)] {
            let g = Ground::new(&Terrain { slope_deg: deg, slope_heading_deg: heading, ..spec(TerrainKind::Slope) });
            let r = 0.031;
            let (x, y) = (0.7, -0.2);
            let zc = g.footprint_height(x, y, r) + r;
            // Plane: n . p = 0 with the unit normal n = (-sin a cos psi, -sin a sin psi, cos a).
            let (a, psi) = (deg.to_radians(), heading.to_radians());
            let n = [-a.sin() * psi.cos(), -a.sin() * psi.sin(), a.cos()];
            let dist = n[0] * x + n[1] * y + n[2] * zc;
            assert!((dist - r).abs() < 1e-12, "{deg} deg towards {heading}: centre {dist} m from the plane");
        }
    }

    /// Steps rise at their edges and hold on the treads.
    #[test]
    fn steps_rise_at_their_edges() {
        let g = Ground::new(&Terrain { step_count: 2, step_height: 0.05, step_start: 0.5, ..spec(TerrainKind::Steps) });
        assert_eq!(g.height_at(0.49, 0.0), 0.0);
        assert_eq!(g.height_at(0.51, 0.0), 0.05);
        assert_eq!(g.height_at(0.91, 0.0), 0.10);
        assert_eq!(g.height_at(5.0, 0.0), 0.10);
    }

    /// Blocks stay within ± block_height, the start area is flat, and the seed decides.
    #[test]
    fn blocks_are_bounded_and_seeded() {
        let t = Terrain { block_height: 0.02, seed: 9, ..spec(TerrainKind::Blocks) };
        let g = Ground::new(&t);
        assert!(g.cells.iter().all(|h| h.abs() <= 0.02));
        assert!(g.cells.iter().filter(|h| h.abs() > 0.01).count() > g.cells.len() / 4);
        for (x, y) in [(0.0, 0.0), (0.44, 0.259), (-0.44, -0.259), (0.6, 0.35)] {
            assert_eq!(g.height_at(x, y), 0.0, "start area at ({x}, {y})");
        }
        assert_eq!(Ground::new(&t), g);
        assert_ne!(Ground::new(&Terrain { seed: 10, ..t }).cells, g.cells);
    }
}
