//! The map between the planner's frame and the world.
//!
//! The planner works in the seed's frame: the initial CoM ground projection at (length/2, 0), feet
//! as ground points (z = 0 standing). The trial's stance puts the CoM over the world origin and the
//! foot sphere centres at z = r (foot radius). One map, used both ways:
//! `world = planner − (length/2, 0, 0)` for the CoM and ZMP, and `world = planner − (length/2, 0, −r)`
//! for the feet (a ground point lifted by r is the sphere centre). Velocities are the same in both.

/// Map from the planner's frame to the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameMap {
    /// Planner x of the world origin: length/2, m.
    pub x0: f64,
    /// Foot sphere radius, m.
    pub foot_radius: f64,
}

impl FrameMap {
    /// CoM or ZMP point: `world = planner − (x0, 0, 0)`, m.
    pub fn point(&self, p: [f64; 3]) -> [f64; 3] {
        [p[0] - self.x0, p[1], p[2]]
    }
    /// Foot ground point to sphere centre: `world = planner − (x0, 0, −r)`, m.
    pub fn foot(&self, p: [f64; 3]) -> [f64; 3] {
        [p[0] - self.x0, p[1], p[2] + self.foot_radius]
    }
    /// World CoM to the planner's frame: `planner = world + (x0, 0, 0)`, m.
    pub fn to_planner(&self, p: [f64; 3]) -> [f64; 3] {
        [p[0] + self.x0, p[1], p[2]]
    }
}

#[cfg(test)]
mod tests {
    use super::FrameMap;

    #[test]
    fn the_planners_initial_com_lands_over_the_origin_and_feet_at_sphere_centres() {
        let m = FrameMap { x0: 0.44, foot_radius: 0.031 };
        assert_eq!(m.point([0.44, 0.0, 0.5]), [0.0, 0.0, 0.5]);
        assert_eq!(m.foot([0.88, 0.259, 0.0]), [0.44, 0.259, 0.031]);
        let p = [0.1, -0.2, 0.3];
        let back = m.point(m.to_planner(p));
        assert!(p.iter().zip(back).all(|(a, b)| (a - b).abs() < 1e-15));
    }
}
