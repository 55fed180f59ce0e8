//! What the engine computes beyond the motion, on the steps an observer asks for it (after
//! HOOMD-blue's data flags): a step whose [`Needs`] are empty evaluates forces and nothing else.

/// Engine data an observer needs on the steps it samples, as flags the engine combines each
/// step ([`Needs::union`]). Set with [`crate::engine::Simulation::set_needs`]; the data of the
/// step just taken is read with [`crate::engine::Simulation::wall_forces`],
/// [`crate::engine::Simulation::wall_contacts`] and [`crate::engine::Simulation::max_overlap`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct Needs(u32);

impl Needs {
    /// Nothing beyond the motion.
    pub const NONE: Needs = Needs(0);
    /// Per wall, the totals of the normal and tangential forces on the grains (N) and the number
    /// of grains touching it.
    pub const WALL_FORCES: Needs = Needs(1);
    /// Per wall, every grain-wall contact of the step: forces, overlap and the Coulomb state of
    /// the tangential law (whether the cap `|F_t| = mu |F_n|` was active).
    pub const WALL_CONTACTS: Needs = Needs(2);
    /// The largest overlap over the smaller radius, grain-grain and grain-wall.
    pub const MAX_OVERLAP: Needs = Needs(4);

    /// Both sets of flags.
    pub const fn union(self, other: Needs) -> Needs {
        Needs(self.0 | other.0)
    }

    /// Whether every flag of `other` is set.
    pub const fn contains(self, other: Needs) -> bool {
        self.0 & other.0 == other.0
    }

    /// Whether no flag is set.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// Whether any of the per-step records (wall forces, contacts, overlap) is asked for: the
    /// engine fills all three on such a step (they come out of the same loops).
    pub const fn records(self) -> bool {
        self.0 != 0
    }
}

impl std::ops::BitOr for Needs {
    type Output = Needs;
    fn bitor(self, rhs: Needs) -> Needs {
        self.union(rhs)
    }
}

impl std::ops::BitOrAssign for Needs {
    fn bitor_assign(&mut self, rhs: Needs) {
        *self = self.union(rhs);
    }
}
