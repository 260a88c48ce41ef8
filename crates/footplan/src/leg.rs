//! Legs, their numbering, and which legs each gait moves at each step.

/// One leg of the quadruped, in ANYmal's naming (L/R = left/right, F/H = front/hind).
///
/// The index order is LF, LH, RF, RH (0..3). The seed report numbers the feet differently
/// (its Figure 2/4): 1 = back-left (LH), 2 = back-right (RH), 3 = front-right (RF),
/// 4 = front-left (LF); see [`Leg::seed_number`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Leg {
    /// Left front (seed's foot 4).
    LF,
    /// Left hind (seed's foot 1).
    LH,
    /// Right front (seed's foot 3).
    RF,
    /// Right hind (seed's foot 2).
    RH,
}

impl Leg {
    /// All legs in index order.
    pub const ALL: [Leg; 4] = [Leg::LF, Leg::LH, Leg::RF, Leg::RH];

    /// Index 0..3 in the order LF, LH, RF, RH (the index into every `[_; 4]` of this crate).
    pub fn index(self) -> usize {
        match self {
            Leg::LF => 0,
            Leg::LH => 1,
            Leg::RF => 2,
            Leg::RH => 3,
        }
    }

    /// ANYmal name: "LF", "LH", "RF", "RH".
    pub fn name(self) -> &'static str {
        match self {
            Leg::LF => "LF",
            Leg::LH => "LH",
            Leg::RF => "RF",
            Leg::RH => "RH",
        }
    }

    /// The seed report's foot number: 1 = LH, 2 = RH, 3 = RF, 4 = LF.
    pub fn seed_number(self) -> u8 {
        match self {
            Leg::LH => 1,
            Leg::RH => 2,
            Leg::RF => 3,
            Leg::LF => 4,
        }
    }

    /// Inverse of [`Leg::seed_number`]; `None` outside 1..=4.
    pub fn from_seed_number(n: u8) -> Option<Leg> {
        match n {
            1 => Some(Leg::LH),
            2 => Some(Leg::RH),
            3 => Some(Leg::RF),
            4 => Some(Leg::LF),
            _ => None,
        }
    }

    /// True for LF and LH (the +y side).
    pub fn is_left(self) -> bool {
        matches!(self, Leg::LF | Leg::LH)
    }

    /// True for LF and RF (the +x end).
    pub fn is_front(self) -> bool {
        matches!(self, Leg::LF | Leg::RF)
    }

    /// The leg on the same diagonal (LH <-> RF, RH <-> LF).
    pub fn diagonal_partner(self) -> Leg {
        match self {
            Leg::LH => Leg::RF,
            Leg::RF => Leg::LH,
            Leg::RH => Leg::LF,
            Leg::LF => Leg::RH,
        }
    }
}

/// The two gaits of the seed report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GaitKind {
    /// Diagonal pairs swing together: {LH, RF} (seed's 1 and 3) first, then {RH, LF}.
    Trot,
    /// One foot swings at a time, in the seed's order 1-3-4-2 = LH, RF, LF, RH.
    Walk,
}

/// Trot pairs in swing order: {LH, RF} then {RH, LF}.
pub const TROT_PAIRS: [[Leg; 2]; 2] = [[Leg::LH, Leg::RF], [Leg::RH, Leg::LF]];

/// Walk swing order (seed 1-3-4-2).
pub const WALK_ORDER: [Leg; 4] = [Leg::LH, Leg::RF, Leg::LF, Leg::RH];

/// [`WALK_ORDER`] mirrored left to right (each leg replaced by its twin on the other side): RH,
/// LF, RF, LH. The seed's order is chiral (its mirror image is none of its cyclic shifts, while
/// its front-to-back image is), so a walk to the left and the same walk to the right are not
/// mirror images of each other; this order makes them so.
pub const WALK_ORDER_MIRRORED: [Leg; 4] = [Leg::RH, Leg::LF, Leg::RF, Leg::LH];

/// Which of the two mirror-image walk orders a walk steps in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum WalkOrder {
    /// [`WALK_ORDER`], the seed's: LH, RF, LF, RH.
    #[default]
    Seed,
    /// [`WALK_ORDER_MIRRORED`]: RH, LF, RF, LH.
    Mirrored,
}

impl WalkOrder {
    /// The leg that swings in step `k` (0-based) of a walk in this order.
    pub fn moving_legs(self, k: usize) -> &'static [Leg] {
        let order = match self {
            WalkOrder::Seed => &WALK_ORDER,
            WalkOrder::Mirrored => &WALK_ORDER_MIRRORED,
        };
        std::slice::from_ref(&order[k % 4])
    }
}

impl GaitKind {
    /// Legs that swing during step `k` (0-based): trot alternates [`TROT_PAIRS`],
    /// walk cycles through [`WALK_ORDER`].
    pub fn moving_legs(self, k: usize) -> &'static [Leg] {
        match self {
            GaitKind::Trot => &TROT_PAIRS[k % 2],
            GaitKind::Walk => WalkOrder::Seed.moving_legs(k),
        }
    }

    /// Number of legs in the air during a swing: 2 for trot, 1 for walk.
    pub fn legs_per_step(self) -> usize {
        match self {
            GaitKind::Trot => 2,
            GaitKind::Walk => 1,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_names_and_seed_numbers_are_consistent() {
        for (i, leg) in Leg::ALL.iter().enumerate() {
            assert_eq!(leg.index(), i);
            assert_eq!(Leg::from_seed_number(leg.seed_number()), Some(*leg));
            assert_eq!(leg.diagonal_partner().diagonal_partner(), *leg);
            // a diagonal joins opposite sides and opposite ends
            assert_ne!(leg.is_left(), leg.diagonal_partner().is_left());
            assert_ne!(leg.is_front(), leg.diagonal_partner().is_front());
        }
        let names: Vec<&str> = Leg::ALL.iter().map(|l| l.name()).collect();
        assert_eq!(names, ["LF", "LH", "RF", "RH"]);
        assert_eq!(Leg::from_seed_number(0), None);
        assert_eq!(Leg::from_seed_number(5), None);
    }

    /// The mirrored order is the seed's with every leg on the other side, and not one of the seed
    /// order's cyclic shifts (so it is another walk, not the same one started elsewhere); the
    /// front-to-back image of the seed's order is one of its shifts.
    #[test]
    fn the_mirrored_walk_order_is_the_seeds_mirror_image_and_not_a_shift_of_it() {
        let mirror = |l: Leg| match l {
            Leg::LF => Leg::RF,
            Leg::RF => Leg::LF,
            Leg::LH => Leg::RH,
            Leg::RH => Leg::LH,
        };
        let flip = |l: Leg| match l {
            Leg::LF => Leg::LH,
            Leg::LH => Leg::LF,
            Leg::RF => Leg::RH,
            Leg::RH => Leg::RF,
        };
        assert_eq!(WALK_ORDER.map(mirror), WALK_ORDER_MIRRORED);
        let shifts: Vec<[Leg; 4]> = (0..4).map(|s| std::array::from_fn(|k| WALK_ORDER[(k + s) % 4])).collect();
        assert!(!shifts.contains(&WALK_ORDER_MIRRORED));
        assert!(shifts.contains(&WALK_ORDER.map(flip)));
        for k in 0..8 {
            assert_eq!(WalkOrder::Seed.moving_legs(k), GaitKind::Walk.moving_legs(k));
            assert_eq!(WalkOrder::Mirrored.moving_legs(k), [mirror(GaitKind::Walk.moving_legs(k)[0])]);
        }
    }

    #[test]
    fn walk_order_is_seed_1_3_4_2() {
        let seq: Vec<u8> = (0..8).map(|k| GaitKind::Walk.moving_legs(k)[0].seed_number()).collect();
        assert_eq!(seq, [1, 3, 4, 2, 1, 3, 4, 2]);
    }

    #[test]
    fn trot_moves_seed_1_and_3_first() {
        let first: Vec<u8> = GaitKind::Trot.moving_legs(0).iter().map(|l| l.seed_number()).collect();
        let second: Vec<u8> = GaitKind::Trot.moving_legs(1).iter().map(|l| l.seed_number()).collect();
        assert_eq!(first, [1, 3]);
        assert_eq!(second, [2, 4]);
        assert_eq!(GaitKind::Trot.moving_legs(2), GaitKind::Trot.moving_legs(0));
    }
}
