//! The DEM claims of the paper: one registry of claims ([`CLAIMS`]), the runs they need
//! ([`run`]), the harness that sweeps and reports them ([`harness`]), the shared decision cores
//! ([`rules`]) and one module per claim.
//!
//! * [`CLAIMS`]: every claim once, with its binary, runs directory, the paper's statement, figure
//!   and setting; `report.rs`'s claims table, the crate map's table in `lib.rs`, the binaries'
//!   `--help` ([`Claim::about`], [`Claim::long_about`]) and the README are generated or tested
//!   from it (`tests/registry.rs`).
//! * [`run`]: one sweep member ([`run::DemRun`]), what it measures ([`run::Probes`]) and
//!   leaves behind ([`run::RunResult`]), and how runs combine ([`run::Point`]).
//! * [`harness`]: the configuration, the sweep driver (generic over
//!   [`crate::study::sweep::Member`]) and the summary writer shared by the DEM claim binaries.
//! * [`rules`]: significance, Wilson intervals, persistence, co-variation and intact gating.
//! * [`ordered`] decides `claim_symmetry` and `claim_mirror`, [`fluid`] `claim_fluidization`;
//!   their decision rules are plain functions of points, tested on synthetic inputs.
//!   [`sliding`] decides `claim_sliding` on its own runs (the plate recorded densely), with
//!   rules on per-run results; [`layouts`] is the layout exploration (`explore_layouts`).

pub mod contacts;
pub mod cubic;
pub mod cylinder;
pub mod fluid;
pub mod harness;
pub mod layouts;
pub mod mirror_pairs;
pub mod ordered;
pub mod robustness;
pub mod rotations;
pub mod rules;
pub mod run;
pub mod scaling;
pub mod sliding;

/// One claim of the suite: where the paper makes it, the binary that tests it and the words
/// every table and `--help` uses. Each text is defined here once.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Claim {
    /// The experiment binary, also the report directory `report/<binary>/`.
    pub binary: &'static str,
    /// The directories of its runs under `--runs-dir` (shared with the claims that run the same
    /// members); empty when it keeps none.
    pub runs_dirs: &'static [&'static str],
    /// Where in the paper.
    pub source: &'static str,
    /// The claim in one line (the report's claims table, the crate map, `--help`).
    pub title: &'static str,
    /// The paper's statement, in the paper's words where it has them (every summary and README
    /// of the claim).
    pub statement: &'static str,
    /// The setting the paper states it in (packing, geometry, Gamma).
    pub setting: &'static str,
    /// Whether it runs on the ordered layouts (then its result depends on the reading).
    pub ordered: bool,
    /// Whether it is a statement of the paper (`false`: a study over the claims).
    pub paper: bool,
    /// Whether `claim_robustness` re-decides its checks (its README then links there).
    pub robustness_rows: bool,
    /// The module of its decision rules, from the crate root.
    pub rules: &'static str,
    /// The test file of its rules and its tiny real run.
    pub test: &'static str,
    /// The files it writes into its report directory.
    pub outputs: &'static [&'static str],
}

impl Claim {
    /// `--help`'s one line: `Paper <source>: <title>`.
    pub fn about(&self) -> String {
        format!("Paper {}: {}", self.source, self.title)
    }

    /// `--help`'s long text: the statement and the setting, then `body` (the claim's rules and
    /// sizes, written by its module from its constants), then what it writes where.
    pub fn long_about(&self, body: &str) -> String {
        format!(
            "Paper {}: {}.\n\nThe paper's setting: {}.\n\n{}\n\nWrites {} into {}/{b}/ (the quick default, not tracked by \
             git, so it never overwrites the committed full-size results) or {}/{b}/ (--full); --report DIR writes \
             DIR/{b}/.",
            self.source,
            self.statement,
            self.setting,
            body.trim_end(),
            self.outputs.join(", "),
            harness::QUICK_REPORT_ROOT,
            harness::REPORT_ROOT,
            b = self.binary
        )
    }

    /// The directory of its own runs under `--runs-dir` (the first of [`Claim::runs_dirs`]).
    pub fn runs_dir(&self) -> &'static str {
        self.runs_dirs.first().copied().unwrap_or_default()
    }

    /// The figures among [`Claim::outputs`].
    pub fn figures(&self) -> Vec<&'static str> {
        self.outputs
            .iter()
            .copied()
            .filter(|f| f.ends_with(".png"))
            .collect()
    }
}

/// The claim whose binary is `binary`.
pub fn claim(binary: &str) -> Option<&'static Claim> {
    CLAIMS.iter().copied().find(|c| c.binary == binary)
}

/// The crate map's claims table (`lib.rs`): one row per claim of [`CLAIMS`] (`tests/registry.rs`
/// checks that `lib.rs` holds it as generated).
pub fn crate_map_table() -> String {
    let mut md = String::from(
        "| claim (paper) | binary | decision rules | test | figures |\n|---|---|---|---|---|\n",
    );
    for c in CLAIMS {
        let figures: Vec<String> = c
            .figures()
            .iter()
            .map(|f| format!("`report/{}/{f}`", c.binary))
            .collect();
        md.push_str(&format!(
            "| {} ({}) | `{}` | [`{}`] | `{}` | {} |\n",
            c.title,
            c.source,
            c.binary,
            c.rules,
            c.test,
            figures.join(", ")
        ));
    }
    md
}

/// `claim_fluidization` (Fig. 2a-b).
pub const FLUIDIZATION: Claim = Claim {
    binary: "claim_fluidization",
    runs_dirs: &["random"],
    source: "Fig. 2a-b",
    title: "random packings: coherent drift at low Gamma, variance set by the driving, no drift once fluidized",
    statement: "At low Gamma all the system moves coherently with the center of mass; sigma^2(Vx_cm) \
                        is determined by the driving while <Vx_cm> depends on the packing; once the system \
                        fluidizes (Gamma > 10) <Vx_cm> vanishes",
    setting: "random quasi-2D packings (60 grains of radii 1.5/2/2.5 mm, poured, x period 32 mm), f = 100 Hz, Gamma 0.5-16; fluidized for Gamma > 10",
    ordered: false,
    paper: true,
    robustness_rows: true,
    rules: "study::claims::fluid",
    test: "tests/claims_dem.rs",
    outputs: &["summary.json", "points.csv", "runs.csv", "grains.csv", "fig2a.png", "fig2b.png", "fig3_force_velocity.png", "fig3_bottom_profile.png", "bottom_grains.csv", "README.md"],
};

/// `claim_symmetry` (Fig. 2c).
pub const SYMMETRY: Claim = Claim {
    binary: "claim_symmetry",
    runs_dirs: &["ordered"],
    source: "Fig. 2c",
    title: "FC and SD never drift, every asymmetric layout does; the drift vanishes near Gamma 3",
    statement: "Net drifts are never observed in the FC and SD cases, whereas for all asymmetric \
                        configurations they are; <Vx_cm> vanishes for Gamma ~ 3",
    setting: "the six ordered quasi-2D layouts (hexagonal, R = 2 mm) of the configured reading, f = 100 Hz, Gamma 0.6-3",
    ordered: true,
    paper: true,
    robustness_rows: true,
    rules: "study::claims::ordered",
    test: "tests/claims_dem.rs",
    outputs: &["summary.json", "points.csv", "runs.csv", "fig2c.png", "fig2d.png", "fig2c_whole.png", "fig2d_whole.png", "fig3_force_velocity.png", "fig3_bottom_profile.png", "bottom_grains.csv", "README.md"],
};

/// `claim_mirror` (Fig. 2c-d).
pub const MIRROR: Claim = Claim {
    binary: "claim_mirror",
    runs_dirs: &["ordered"],
    source: "Fig. 2c-d",
    title: "the z-mirror reverses the drift; the x-reflection changes its magnitude; sign changes in 0.8 <= Gamma <= 1.05",
    statement: "when the defect configuration is mirrored with respect to the z-axis, e.g. BL -> BR \
                        or TR -> TL, at a given Gamma <Vx_cm> changes its sign remaining with comparable \
                        magnitude; a reflection with respect to x changes the magnitude, the sign only for \
                        a few Gamma; at fixed layout the sign changes several times in 0.8 <= Gamma <= 1.05",
    setting: "the ordered mirror pairs BL/BR and TL/TR and the x-reflections BL/TL, BR/TR of the configured reading, f = 100 Hz, Gamma 0.6-3 (the sign changes in 0.8-1.05)",
    ordered: true,
    paper: true,
    robustness_rows: true,
    rules: "study::claims::ordered",
    test: "tests/claims_dem.rs",
    outputs: &["summary.json", "points.csv", "runs.csv", "fig2c.png", "fig2d.png", "fig2c_whole.png", "fig2d_whole.png", "fig3_force_velocity.png", "fig3_bottom_profile.png", "bottom_grains.csv", "mirror_divergence.png", "README.md"],
};

/// `claim_sliding` (Fig. 3e-h, 4a-c).
pub const SLIDING: Claim = Claim {
    binary: "claim_sliding",
    runs_dirs: &["sliding"],
    source: "Fig. 3e-h, 4a-c",
    title: "the drift happens while the bottom layer slides (F_c ~ 0); stick-slip of the two lowest layers; drift towards lower plate friction",
    statement: "the main contribution to the irreversible motion occurs when F_c = mu|F^N| - |F^T_x| ~ 0 \
                (the bottom grains slide on the plate); the difference Delta X of the two lowest layers' mean x \
                shows stick-slip, growing while the bottom layer slides and dropping when sliding ceases; the \
                plate's friction depends on the sign of the bottom grains' velocity, the drift occurs towards \
                lower friction and the asymmetry is inverted under z-reflection (Fig. 3f-h, 4a-c)",
    setting: "BL at Gamma 1.25 (Fig. 4a-c); ordered packings with defects and random packings at Gamma 0.7 (Fig. 3f-h); f = 100 Hz",
    ordered: true,
    paper: true,
    robustness_rows: false,
    rules: "study::claims::sliding",
    test: "tests/sliding.rs",
    outputs: &["summary.json", "runs.csv", "fig4a_fc.png", "fig4a_per_grain.png", "fig4b_displacements.png", "fig4c_stick_slip.png", "fig4c_aligned.png", "fig3fh_force_velocity.png", "README.md"],
};

/// `claim_scaling` (Fig. 4d-e, SM size figure).
pub const SCALING: Claim = Claim {
    binary: "claim_scaling",
    runs_dirs: &["scaling"],
    source: "Fig. 4d-e, SM size figure",
    title: "random drift ~ N^-1/2, D ~ 1/N above Gamma 1, D/<V>^2 flat; ordered rows with c = 1/N weaken, finite c levels off, stacks suppress",
    statement: "Random packings scaled horizontally: a reduction of the drift as 1/sqrt(N); for \
    Gamma > 1 the diffusivity of the fast fluctuations follows D ~ 1/N and D/<Vx_cm>^2 is independent of N. Ordered \
    packings: along x, c = 1/N weakens the drift while finite c keeps a non-zero asymptotic <Vx_cm>; along z the \
    drift is suppressed for large N",
    setting: "random packings of N modules of 60 grains (N x 32 mm period), f = 100 Hz, Gamma 0.7, 1.5, 3; ordered BL modules along x and z (the paper gives no Gamma for Fig. 4d)",
    ordered: true,
    paper: true,
    robustness_rows: false,
    rules: "study::claims::scaling",
    test: "tests/scaling.rs",
    outputs: &["summary.json", "README.md", "points.csv", "runs.csv", "run_fits.csv", "ordered_points.csv", "ordered_runs.csv", "fig4e.png", "sm_psd.png", "fig4d.png"],
};

/// `claim_ratchet` (SM Fig. 4).
pub const RATCHET: Claim = Claim {
    binary: "claim_ratchet",
    runs_dirs: &[],
    source: "SM Fig. 4",
    title: "the stick-slip ratchet model: threshold, symmetry and sign changes of the drift",
    statement: crate::ratchet::report::STATEMENT,
    setting: "the supplement's ratchet model with its Fig. 4 caption parameters",
    ordered: false,
    paper: true,
    robustness_rows: false,
    rules: "ratchet::claims",
    test: "tests/ratchet_claims.rs",
    outputs: &[
        "summary.json",
        "drift.csv",
        "points.csv",
        "*.png",
        "README.md",
    ],
};

/// `claim_contacts` (Fig. 3a-b).
pub const CONTACTS: Claim = Claim {
    binary: "claim_contacts",
    runs_dirs: &["contacts"],
    source: "Fig. 3a-b",
    title: "the drift changes together with the coordination number Z(t) of the contact network (changes < 1 %): the collective motion is sensitive to small deformations of the network",
    statement: "in random packings the coordination number Z(t) of the contact network and V_x^CM(t), smoothed \
                        with a running average, often change together; such changes of Z can be smaller than 1 % (Fig. 3a-b)",
    setting: "random quasi-2D packings of Fig. 2a, f = 100 Hz (the paper does not give their Gamma)",
    ordered: false,
    paper: true,
    robustness_rows: false,
    rules: "study::claims::contacts",
    test: "tests/contacts.rs",
    outputs: &["summary.json", "runs.csv", "fig3ab.png", "README.md"],
};

/// `claim_rotations` (SM theta panels).
pub const ROTATIONS: Claim = Claim {
    binary: "claim_rotations",
    runs_dirs: &["rotations"],
    source: "SM theta panels",
    title: "persistent single-grain rotations in every setup, beside the collective drift; none evident in FC; in SD only in the single-grain dynamics; TL/TR distributions roughly specular",
    statement: "persistent single-grain rotations theta_y(t) = integral omega_y dt: in random packings with hard x \
                        walls (no drift) and with periodic x (with the drift); none evident in FC; TR and TL roughly \
                        specular; SD persistent in single grains without a net drift; the bottom grains of TR/TL roll in \
                        the drift's sense, only partly purely; at Gamma 1.25 they turn both ways; with hard x walls \
                        they are not persistent while the upper layers are (supplement, theta and bottom-layer panels)",
    setting: "random packings with hard x walls (Gamma 0.85) and periodic (Gamma 0.7); FC, SD, TR, TL at Gamma 0.7; TR/TL at 1.25 and with hard x walls; f = 100 Hz",
    ordered: true,
    paper: true,
    robustness_rows: false,
    rules: "study::claims::rotations",
    test: "tests/rotations.rs",
    outputs: &["summary.json", "runs.csv", "theta_panels.png", "theta_bottom_tr_tl.png", "theta_bottom_c_d.png", "rolling_ratio.png", "rates.png", "README.md"],
};

/// `claim_cubic` (Fig. 1h, 3c, SM cubic panels).
pub const CUBIC: Claim = Claim {
    binary: "claim_cubic",
    runs_dirs: &["cubic"],
    source: "Fig. 1h, 3c, SM cubic panels",
    title: "collective drifts in the 3D cubic cell, with the same correlation between V_xy^CM and Z(t)",
    statement: "the 3D cubic cell (2600 grains, x and y periodic, f = 200 Hz, Gamma 10.5) drifts collectively in \
                        the xy plane, its single grains rotate persistently about x and y, and |V_xy^CM| and its \
                        orientation theta_xy^CM change together with Z(t) (Fig. 1h, 3c, supplement)",
    setting: "the 3D cubic cell (98 x 98 mm^2, x and y periodic, 2600 grains of R = 2 mm), f = 200 Hz, Gamma 10.5 (the supplement's trajectories)",
    ordered: false,
    paper: true,
    robustness_rows: false,
    rules: "study::claims::cubic",
    test: "tests/cubic.rs",
    outputs: &["summary.json", "runs.csv", "theta_xy.png", "fig3c.png", "README.md"],
};

/// `claim_robustness` (all DEM claims (issue 13)).
pub const ROBUSTNESS: Claim = Claim {
    binary: "claim_robustness",
    runs_dirs: &["random", "ordered"],
    source: "all DEM claims (issue 13)",
    title: "key verdicts of claim_fluidization, claim_symmetry and claim_mirror kept under the choices the paper does not fix (stiffness x10/x100, dt/2, preparation, settle, window, reading); the ratchet's noise sensitivity beside",
    statement: "Each DEM claim's key checks keep their verdict under the choices the paper does not fix: \
                    stiffness (x10, x100, restitution kept), dt / 2, the preparation of the packing, the settle \
                    time, the measured window and the reading of the ordered layouts",
    setting: "the claims' own settings, under the choices the paper does not fix",
    ordered: true,
    paper: false,
    robustness_rows: false,
    rules: "study::robustness",
    test: "tests/claims_dem.rs",
    outputs: &["summary.json", "table.csv", "robustness.png", "README.md", "ratchet_noise.md", "ratchet_noise.json", "ratchet_noise.csv", "ratchet_noise.png"],
};

/// `claim_cylinder` (Fig. 1i, 3d, SM cylinder panels).
pub const CYLINDER: Claim = Claim {
    binary: "claim_cylinder",
    runs_dirs: &["cylinder"],
    source: "Fig. 1i, 3d, SM cylinder panels",
    title: "in the 3D cone-base cylinder the collective motion is a rotation about the axis (Omega_c), correlated with Z(t)",
    statement: "in the 3D cylindrical cell with a conical base (2600 grains, f = 200 Hz) the collective motion is a \
                        rotation about the axis (Omega_c), which changes together with Z(t), and single grains rotate \
                        persistently about z (Fig. 1i, 3d, supplement)",
    setting: "the 3D cylinder with a conical base (2600 grains; dimensions assumed, report/cylinder/ASSUMPTIONS.md), f = 200 Hz, Gamma 19.5 and 39.8",
    ordered: false,
    paper: true,
    robustness_rows: false,
    rules: "study::claims::cylinder",
    test: "tests/cylinder.rs",
    outputs: &["summary.json", "runs.csv", "fig3d.png", "theta_z.png", "README.md"],
};

/// Every claim, in the order of the report's claims table.
pub const CLAIMS: [&Claim; 11] = [
    &FLUIDIZATION,
    &SYMMETRY,
    &MIRROR,
    &SLIDING,
    &SCALING,
    &RATCHET,
    &CONTACTS,
    &ROTATIONS,
    &CUBIC,
    &ROBUSTNESS,
    &CYLINDER,
];
