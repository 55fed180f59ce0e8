//! The catalogue of time-series columns a scene can ask for in `output.observables`: one
//! entry per column with its name, unit and meaning. [`crate::observe`] computes them and says
//! what engine data each one needs; validation refuses any other name.

/// A time-series column of `timeseries.csv`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Column {
    /// Centre of mass x, unwrapped across periodic boundaries, m.
    XCm,
    /// Centre of mass y, unwrapped, m.
    YCm,
    /// Centre of mass z, unwrapped, m.
    ZCm,
    /// Centre-of-mass velocity x, m/s.
    VxCm,
    /// Centre-of-mass velocity y, m/s.
    VyCm,
    /// Centre-of-mass velocity z, m/s.
    VzCm,
    /// Translational kinetic energy, J.
    KineticEnergy,
    /// Rotational kinetic energy, J.
    RotationalEnergy,
    /// Largest overlap over the smaller radius.
    MaxOverlap,
    /// Coordination number of the contact network (paper Fig. 3).
    Coordination,
    /// Total normal force of the bottom plate on the grains, N.
    PlateNormalForce,
    /// Total x tangential force of the bottom plate on the grains, N.
    PlateTangentialForceX,
    /// Sum of `v_x` over the grains touching the bottom plate, m/s.
    BottomVx,
}

impl Column {
    /// Every column, in the order of the documentation.
    pub const ALL: [Column; 13] = [
        Column::XCm,
        Column::YCm,
        Column::ZCm,
        Column::VxCm,
        Column::VyCm,
        Column::VzCm,
        Column::KineticEnergy,
        Column::RotationalEnergy,
        Column::MaxOverlap,
        Column::Coordination,
        Column::PlateNormalForce,
        Column::PlateTangentialForceX,
        Column::BottomVx,
    ];

    /// `(name, unit, meaning)` of the column.
    pub const fn doc(self) -> (&'static str, &'static str, &'static str) {
        match self {
            Column::XCm => (
                "x_cm",
                "m",
                "centre of mass x, unwrapped across periodic boundaries",
            ),
            Column::YCm => ("y_cm", "m", "centre of mass y, unwrapped"),
            Column::ZCm => ("z_cm", "m", "centre of mass z, unwrapped"),
            Column::VxCm => (
                "vx_cm",
                "m/s",
                "centre-of-mass velocity x (sum m v / sum m)",
            ),
            Column::VyCm => ("vy_cm", "m/s", "centre-of-mass velocity y"),
            Column::VzCm => ("vz_cm", "m/s", "centre-of-mass velocity z"),
            Column::KineticEnergy => (
                "kinetic_energy",
                "J",
                "translational kinetic energy sum m v^2 / 2",
            ),
            Column::RotationalEnergy => (
                "rotational_energy",
                "J",
                "rotational kinetic energy sum 0.4 m R^2 w^2 / 2",
            ),
            Column::MaxOverlap => (
                "max_overlap",
                "1",
                "largest overlap over the smaller radius, grain-grain and grain-wall",
            ),
            Column::Coordination => (
                "coordination",
                "1",
                "Z = N^-1 sum_ij Theta(R_i + R_j + delta - r_ij), delta = 0.1 R_min (paper Fig. 3)",
            ),
            Column::PlateNormalForce => (
                "plate_normal_force",
                "N",
                "total normal force of the bottom plate on the grains, along its normal",
            ),
            Column::PlateTangentialForceX => (
                "plate_tangential_force_x",
                "N",
                "total x tangential force of the bottom plate on the grains",
            ),
            Column::BottomVx => (
                "bottom_vx",
                "m/s",
                "sum of v_x over the grains touching the bottom plate",
            ),
        }
    }

    /// The column's name in scene files and CSV headers.
    pub const fn name(self) -> &'static str {
        self.doc().0
    }

    /// The column of a name, if any.
    pub fn from_name(name: &str) -> Option<Column> {
        Column::ALL.into_iter().find(|c| c.name() == name)
    }

    /// Every name, comma-separated, for error messages.
    pub fn names() -> String {
        Column::ALL.map(Column::name).join(", ")
    }
}
