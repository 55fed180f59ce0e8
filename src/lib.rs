//! granular-drift: reproduction of Plati & Puglisi, *Collective drifts in vibrated granular
//! packings: the interplay of friction and structure*.
//!
//! # Map of the crate
//!
//! The modules form layers; a module imports only from the layers below it and never from a
//! sibling of its own layer (`tests/architecture.rs` fails on any other import):
//!
//! | layer | module | what it holds |
//! |---|---|---|
//! | 0 | [`util`] | durable atomic files, sealed (checksummed) files, claim locks, statistics, spectra, plotting, error types |
//! | 1 | [`verdict`] | verdicts, checks, `summary.json` and the claims' shared README writer (the DEM claims and the ratchet alike) |
//! | 2 | [`model`], [`ratchet`] | the DEM's physics (particle state, contact laws, walls, neighbour list, lattice geometry); the stick-slip ratchet model, independent of the DEM, with its claims |
//! | 3 | [`engine`] | the stepper (LAMMPS `nve/sphere` order), pair and wall passes, snapshots |
//! | 4 | [`scene`] | the TOML scene format, its validation, the lattice and start checks |
//! | 5 | [`build`] | scene to simulation: pour, settle, lattices, CSV, dt checks |
//! | 6 | [`observe`] | observables and probes, each computed only when asked for |
//! | 7 | [`run`], [`interop`] | one scene run with outputs and checkpoints; LAMMPS / LIGGGHTS decks and the cross-check |
//! | 8 | [`study`] | sweeps, the claim harness, the DEM claims, the robustness study, benchmarks and the report |
//!
//! The binaries of `experiments/` sit on top: they parse the command line, call the library and
//! set the exit code.
//!
//! # Claims
//!
//! Generated from the registry of claims ([`study::claims::CLAIMS`], `tests/registry.rs` checks it):
//!
//! | claim (paper) | binary | decision rules | test | figures |
//! |---|---|---|---|---|
//! | random packings: coherent drift at low Gamma, variance set by the driving, no drift once fluidized (Fig. 2a-b) | `claim_fluidization` | [`study::claims::fluid`] | `tests/claims_dem.rs` | `report/claim_fluidization/fig2a.png`, `report/claim_fluidization/fig2b.png`, `report/claim_fluidization/fig3_force_velocity.png`, `report/claim_fluidization/fig3_bottom_profile.png` |
//! | FC and SD never drift, every asymmetric layout does; the drift vanishes near Gamma 3 (Fig. 2c) | `claim_symmetry` | [`study::claims::ordered`] | `tests/claims_dem.rs` | `report/claim_symmetry/fig2c.png`, `report/claim_symmetry/fig2d.png`, `report/claim_symmetry/fig2c_whole.png`, `report/claim_symmetry/fig2d_whole.png`, `report/claim_symmetry/fig3_force_velocity.png`, `report/claim_symmetry/fig3_bottom_profile.png` |
//! | the z-mirror reverses the drift; the x-reflection changes its magnitude; sign changes in 0.8 <= Gamma <= 1.05 (Fig. 2c-d) | `claim_mirror` | [`study::claims::ordered`] | `tests/claims_dem.rs` | `report/claim_mirror/fig2c.png`, `report/claim_mirror/fig2d.png`, `report/claim_mirror/fig2c_whole.png`, `report/claim_mirror/fig2d_whole.png`, `report/claim_mirror/fig3_force_velocity.png`, `report/claim_mirror/fig3_bottom_profile.png`, `report/claim_mirror/mirror_divergence.png` |
//! | the drift happens while the bottom layer slides (F_c ~ 0); stick-slip of the two lowest layers; drift towards lower plate friction (Fig. 3e-h, 4a-c) | `claim_sliding` | [`study::claims::sliding`] | `tests/sliding.rs` | `report/claim_sliding/fig4a_fc.png`, `report/claim_sliding/fig4a_per_grain.png`, `report/claim_sliding/fig4b_displacements.png`, `report/claim_sliding/fig4c_stick_slip.png`, `report/claim_sliding/fig4c_aligned.png`, `report/claim_sliding/fig3fh_force_velocity.png` |
//! | random drift ~ N^-1/2, D ~ 1/N above Gamma 1, D/<V>^2 flat; ordered rows with c = 1/N weaken, finite c levels off, stacks suppress (Fig. 4d-e, SM size figure) | `claim_scaling` | [`study::claims::scaling`] | `tests/scaling.rs` | `report/claim_scaling/fig4e.png`, `report/claim_scaling/sm_psd.png`, `report/claim_scaling/fig4d.png` |
//! | the stick-slip ratchet model: threshold, symmetry and sign changes of the drift (SM Fig. 4) | `claim_ratchet` | [`ratchet::claims`] | `tests/ratchet_claims.rs` | `report/claim_ratchet/*.png` |
//! | the drift changes together with the coordination number Z(t) of the contact network (changes < 1 %): the collective motion is sensitive to small deformations of the network (Fig. 3a-b) | `claim_contacts` | [`study::claims::contacts`] | `tests/contacts.rs` | `report/claim_contacts/fig3ab.png` |
//! | persistent single-grain rotations in every setup, beside the collective drift; none evident in FC; in SD only in the single-grain dynamics; TL/TR distributions roughly specular (SM theta panels) | `claim_rotations` | [`study::claims::rotations`] | `tests/rotations.rs` | `report/claim_rotations/theta_panels.png`, `report/claim_rotations/theta_bottom_tr_tl.png`, `report/claim_rotations/theta_bottom_c_d.png`, `report/claim_rotations/rolling_ratio.png`, `report/claim_rotations/rates.png` |
//! | collective drifts in the 3D cubic cell, with the same correlation between V_xy^CM and Z(t) (Fig. 1h, 3c, SM cubic panels) | `claim_cubic` | [`study::claims::cubic`] | `tests/cubic.rs` | `report/claim_cubic/theta_xy.png`, `report/claim_cubic/fig3c.png` |
//! | key verdicts of claim_fluidization, claim_symmetry and claim_mirror kept under the choices the paper does not fix (stiffness x10/x100, dt/2, preparation, settle, window, reading); the ratchet's noise sensitivity beside (all DEM claims (issue 13)) | `claim_robustness` | [`study::robustness`] | `tests/claims_dem.rs` | `report/claim_robustness/robustness.png`, `report/claim_robustness/ratchet_noise.png` |
//! | in the 3D cone-base cylinder the collective motion is a rotation about the axis (Omega_c), correlated with Z(t) (Fig. 1i, 3d, SM cylinder panels) | `claim_cylinder` | [`study::claims::cylinder`] | `tests/cylinder.rs` | `report/claim_cylinder/fig3d.png`, `report/claim_cylinder/theta_z.png` |

// Index loops over the three axes read like the formulas they implement.
#![allow(clippy::needless_range_loop, clippy::too_many_arguments)]
// `!(x > 0.0)` is the NaN-rejecting form of a range check, used on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod util;

pub mod verdict;

pub mod model;
pub mod ratchet;

pub mod engine;

pub mod scene;

pub mod build;

pub mod observe;

pub mod interop;
pub mod run;

pub mod study;
