//! The screen's variants: the paper's table, and one change at a time of a choice the paper
//! leaves open or states doubtfully. The list is fixed here before any run of the screen, each
//! entry with its reason ([`Variant::justification`]); every variant's map is run and shown,
//! whatever it gives. No entry was added, removed or moved after looking at a map.
//!
//! A variant acts on a family's scene by a pure function ([`Variant::apply`]) before the member
//! is made, so the member's key (the hash of its scene) is the variant's own and results of
//! different variants never mix; [`Variant::families`] says which families it changes (the
//! others keep the paper's runs and are not run again).

use crate::scene::{ParticlesSpec, Scene};

/// Grain-grain `gamma_n` (1/(s m)) giving a restitution of 0.95 in the calibration impact,
/// by the rule of [`super::restitution::calibrate`] (checked by `tests/regimes.rs`).
pub const GAMMA_N_E095: f64 = 4.92e6;
/// The same for a restitution of 0.9.
pub const GAMMA_N_E090: f64 = 1.01e7;
/// The same for a restitution of 0.7.
pub const GAMMA_N_E070: f64 = 3.45e7;

/// What a variant changes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Change {
    /// Nothing: the supplement's table.
    Paper,
    /// Grain-grain `gamma_n` replaced (the restitution it gives, the value).
    GrainGammaN { restitution: f64, gamma_n: f64 },
    /// Grain-grain `gamma_t` times the factor.
    GrainGammaT(f64),
    /// Grain-grain friction coefficient.
    GrainMu(f64),
    /// Grain-plate friction coefficient (both plates; the side walls stay frictionless).
    PlateMu(f64),
    /// Grain-plate `gamma_n` and `gamma_t` times the factor.
    PlateDamping(f64),
    /// The lid's law without tangential interaction (normal law of the plates).
    FrictionlessLid,
    /// No lid (the box raised to [`NO_LID_HEIGHT`]).
    NoLid,
    /// The side walls' gap `2 R_max` times the factor.
    SideGap(f64),
    /// The lattices' initial velocity spread times the factor.
    VelocitySpread(f64),
    /// The paper's `Gamma` read with the peak-to-peak amplitude: `Gamma = 2 A omega^2 / g`, so
    /// the amplitude at a nominal `Gamma` is half the paper's (the map's axis is nominal).
    PeakToPeak,
    /// Every modulus times the factor with the restitution kept
    /// ([`crate::study::accuracy::stiffen`]), at `dt = 0.2 t_ray` of the stiffer grains.
    Stiffer(f64),
}

/// Which families a variant changes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Families {
    All,
    Random,
    Ordered,
}

/// One entry of the screen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variant {
    /// Short name (file-name safe), e.g. `e0.9`.
    pub name: &'static str,
    /// The choice it changes (one panel of the boundary-shift figure).
    pub group: &'static str,
    /// Its value on the group's axis (the paper's value for [`Change::Paper`] is each group's
    /// own reference, [`Variant::paper_factor`]).
    pub factor: f64,
    pub change: Change,
    pub families: Families,
    /// Why it is on the list.
    pub justification: &'static str,
}

/// Height of the box without a lid, m: far above the highest flight (a grain leaving the
/// plate at twice the plate's peak speed at `Gamma = 45`, 1.4 m/s, rises 0.1 m).
pub const NO_LID_HEIGHT: f64 = 1.0;

/// The groups of the screen in figure order, with the paper's value on each group's axis and
/// the axis's name.
pub const GROUPS: [(&str, f64, &str); 11] = [
    (
        "restitution",
        0.9997,
        "grain-grain restitution e (calibration impact)",
    ),
    ("gamma_t", 1.0, "grain-grain gamma_t / table's"),
    ("mu_grain", 0.5, "grain-grain mu"),
    ("mu_plate", 0.5, "grain-plate mu"),
    (
        "plate_damping",
        1.0,
        "grain-plate gamma_n, gamma_t / table's",
    ),
    ("lid", 2.0, "lid: 0 none, 1 frictionless, 2 table's"),
    ("side_gap", 1.0, "side-wall gap / 2 R_max"),
    ("velocity_spread", 1.0, "lattice velocity spread / scene's"),
    (
        "gamma_convention",
        1.0,
        "amplitude / paper's (0.5: peak-to-peak)",
    ),
    ("stiffness", 1.0, "moduli / table's (restitution kept)"),
    ("paper", 1.0, "the supplement's table"),
];

/// The screen, in report order (module doc).
pub fn variants() -> Vec<Variant> {
    use Change::*;
    use Families::*;
    let v = |name, group, factor, change, families, justification| Variant {
        name,
        group,
        factor,
        change,
        families,
        justification,
    };
    vec![
        v("paper", "paper", 1.0, Paper, All,
          "the supplement's table as stated: the reference every other map is compared with"),
        v("e0.95", "restitution", 0.95, GrainGammaN { restitution: 0.95, gamma_n: GAMMA_N_E095 }, All,
          "the table's gamma_n^ss = 3.1e4 /(s m) gives a grain-grain restitution of 0.9997 (nearly elastic), while steel balls at cm/s-m/s impact speeds restitute about 0.9-0.95; the paper fixed its gammas a posteriori and states no restitution: e = 0.95 is the elastic end of steel"),
        v("e0.9", "restitution", 0.9, GrainGammaN { restitution: 0.9, gamma_n: GAMMA_N_E090 }, All,
          "the same question at the usual steel value, e = 0.9"),
        v("e0.7", "restitution", 0.7, GrainGammaN { restitution: 0.7, gamma_n: GAMMA_N_E070 }, All,
          "a strongly dissipative grain (e = 0.7, below steel): the direction in which fluidization needs more driving, so that the map's response to dissipation is seen beyond the steel range"),
        v("gamma_t_x0.1", "gamma_t", 0.1, GrainGammaT(0.1), All,
          "the paper says gamma_t cannot be fixed from the material; a decade below the table's 9.3e3 /(s m)"),
        v("gamma_t_x10", "gamma_t", 10.0, GrainGammaT(10.0), All,
          "a decade above the table's gamma_t (LAMMPS's own default, gamma_t = gamma_n / 2, lies inside this decade)"),
        v("mu_grain_0.3", "mu_grain", 0.3, GrainMu(0.3), All,
          "the table's mu = 0.5 for steel on steel; dry steel measures 0.3-0.8 depending on surface and lubrication: the low end"),
        v("mu_grain_0.8", "mu_grain", 0.8, GrainMu(0.8), All,
          "the high end of dry steel on steel"),
        v("mu_plate_0.3", "mu_plate", 0.3, PlateMu(0.3), All,
          "the paper explains the drift by the friction the plate transmits (its mu = 0.5 for steel on PMMA): a lower plate friction, side walls unchanged"),
        v("mu_plate_0.8", "mu_plate", 0.8, PlateMu(0.8), All,
          "a higher plate friction"),
        v("plate_damping_x0.1", "plate_damping", 0.1, PlateDamping(0.1), All,
          "the plate's gamma_n = 1.2e7 and gamma_t = 1e5 /(s m) were fixed a posteriori like the grains' and make the grain-plate impact strongly inelastic (e = 0.69 at 0.1 m/s): a decade less damping"),
        v("plate_damping_x10", "plate_damping", 10.0, PlateDamping(10.0), All,
          "a decade more plate damping"),
        v("lid_frictionless", "lid", 1.0, FrictionlessLid, All,
          "the paper draws a box 10 x 2 max R high but says nothing of the lid's law; we give it the plates' (frictional): a frictionless lid, as the side walls are"),
        v("no_lid", "lid", 0.0, NoLid, All,
          "no lid at all (the box height may only bound the domain): at high Gamma the lid confines the packing, so a regime that depends on it shows here"),
        v("side_gap_-1e-3", "side_gap", 1.0 - 1e-3, SideGap(1.0 - 1e-3), Ordered,
          "the side walls sit exactly 2 max R apart, so the largest grains touch both at once; a gap 0.1 % narrower squeezes them slightly. Ordered layouts only: the random packing cannot be poured into a gap narrower than its largest grain (the pour inserts grains without overlap; its first run stopped the screen with 'could not insert grain 6 of radius 0.0025 m'), a limit of the builder found when the screen first ran, not chosen from any outcome"),
        v("side_gap_+1e-3", "side_gap", 1.0 + 1e-3, SideGap(1.0 + 1e-3), All,
          "a gap 0.1 % wider frees them"),
        v("velocity_x0", "velocity_spread", 0.0, VelocitySpread(0.0), Ordered,
          "the lattices start with Gaussian velocities of 0.01 m/s (the paper: 'small enough to keep the crystal stable', no value): at rest"),
        v("velocity_x5", "velocity_spread", 5.0, VelocitySpread(5.0), Ordered,
          "five times the scenes' spread (0.05 m/s, about a third of sqrt(g R))"),
        v("peak_to_peak", "gamma_convention", 0.5, PeakToPeak, All,
          "the one convention slip a reader could make: Gamma computed with the peak-to-peak amplitude 2 A, which halves the amplitude at a nominal Gamma; on the nominal axis its boundaries are the paper's map doubled, except where the grid runs out"),
        v("stiff_x10", "stiffness", 10.0, Stiffer(10.0), Random,
          "the softened moduli (210 MPa for steel) are claim_fluidization's first suspect for the missing fluidization, and the overlap guard can stop soft grains squeezed by the lid at high Gamma: moduli x10 with the restitution kept, random packings (the ordered layouts' survival under stiffness is claim_robustness's)"),
    ]
}

impl Variant {
    /// The paper's value on this variant's group axis.
    pub fn paper_factor(&self) -> f64 {
        GROUPS
            .iter()
            .find(|g| g.0 == self.group)
            .map_or(f64::NAN, |g| g.1)
    }

    /// Whether the variant changes a family of the given kind.
    pub fn changes(&self, random: bool) -> bool {
        match self.families {
            Families::All => true,
            Families::Random => random,
            Families::Ordered => !random,
        }
    }

    /// The true `Gamma` of a run at the map's (nominal) `gamma`.
    pub fn true_gamma(&self, gamma: f64) -> f64 {
        match self.change {
            Change::PeakToPeak => gamma / 2.0,
            _ => gamma,
        }
    }

    /// Apply the change to a family's scene (one of the quasi-2D scenes: a `grain_grain` and a
    /// `plate` law, a lid facing `-z`, side walls facing `+y` / `-y`). Errors name the missing
    /// part.
    pub fn apply(&self, scene: &mut Scene) -> Result<(), String> {
        let name = self.name;
        match self.change {
            Change::Paper | Change::PeakToPeak => {}
            Change::GrainGammaN { gamma_n, .. } => {
                law(scene, "grain_grain", name)?.gamma_n = gamma_n;
            }
            Change::GrainGammaT(f) => {
                law(scene, "grain_grain", name)?.gamma_t *= f;
            }
            Change::GrainMu(mu) => {
                law(scene, "grain_grain", name)?.mu = mu;
            }
            Change::PlateMu(mu) => {
                law(scene, "plate", name)?.mu = mu;
            }
            Change::PlateDamping(f) => {
                let c = law(scene, "plate", name)?;
                c.gamma_n *= f;
                c.gamma_t *= f;
            }
            Change::FrictionlessLid => {
                let plate = *law(scene, "plate", name)?;
                scene.contacts.insert(
                    "lid".into(),
                    crate::model::contact::Coeffs {
                        kt: 0.0,
                        gamma_t: 0.0,
                        mu: 0.0,
                        ..plate
                    },
                );
                let lid = lid_index(scene, name)?;
                scene.walls[lid].contact = "lid".into();
            }
            Change::NoLid => {
                let lid = lid_index(scene, name)?;
                scene.walls.remove(lid);
                scene.domain.hi[2] = scene.domain.hi[2].max(NO_LID_HEIGHT);
            }
            Change::SideGap(f) => {
                let rmax = max_radius(scene)
                    .ok_or_else(|| format!("variant {name}: no radius in the particle spec"))?;
                let back = scene
                    .walls
                    .iter()
                    .position(|w| w.normal == "-y")
                    .ok_or_else(|| format!("variant {name}: the scene has no wall facing -y"))?;
                let front = scene
                    .walls
                    .iter()
                    .position(|w| w.normal == "+y")
                    .ok_or_else(|| format!("variant {name}: the scene has no wall facing +y"))?;
                let y = scene.walls[front].position + 2.0 * rmax * f;
                // to the picometre, as a scene file would write it
                let y = (y * 1e12).round() / 1e12;
                scene.walls[back].position = y;
                scene.domain.hi[1] = y;
            }
            Change::VelocitySpread(f) => match &mut scene.particles {
                ParticlesSpec::Hexagonal(h) => h.velocity_std *= f,
                _ => {
                    return Err(format!(
                        "variant {name}: the velocity spread belongs to a lattice (hexagonal) scene"
                    ))
                }
            },
            Change::Stiffer(f) => {
                crate::study::accuracy::stiffen(scene, f);
                scene.run.dt /= f.sqrt();
            }
        }
        Ok(())
    }
}

/// The contact law `key` of the scene, or an error naming it.
fn law<'a>(
    scene: &'a mut Scene,
    key: &str,
    name: &str,
) -> Result<&'a mut crate::model::contact::Coeffs, String> {
    scene
        .contacts
        .get_mut(key)
        .ok_or_else(|| format!("variant {name}: the scene has no [contacts.{key}]"))
}

/// The lid of a quasi-2D scene: its wall facing `-z`.
fn lid_index(scene: &Scene, name: &str) -> Result<usize, String> {
    scene
        .walls
        .iter()
        .position(|w| w.normal == "-z")
        .ok_or_else(|| format!("variant {name}: the scene has no lid (a wall facing -z)"))
}

/// The largest grain radius a particle spec names, m.
fn max_radius(scene: &Scene) -> Option<f64> {
    match &scene.particles {
        ParticlesSpec::Poured(p) => p.species.iter().map(|s| s.radius).reduce(f64::max),
        ParticlesSpec::Hexagonal(h) => Some(h.radius),
        ParticlesSpec::List(l) => l.grains.iter().map(|g| g.radius).reduce(f64::max),
        _ => None,
    }
}

/// The variant of a name.
pub fn by_name(name: &str) -> Option<Variant> {
    variants().into_iter().find(|v| v.name == name)
}
