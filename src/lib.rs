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
//! | claim (paper) | binary | decision rules | test | figures |
//! |---|---|---|---|---|
//! | FC/SD never drift, asymmetric layouts do (Fig. 2c) | `claim_symmetry` | [`study::claims::ordered`] | `tests/claims_dem.rs` | `report/claim_symmetry/fig2c.png`, `fig2d.png` |
//! | z-mirror reverses the drift; x-reflection; sign changes with Gamma (Fig. 2c-d) | `claim_mirror` | [`study::claims::ordered`] | `tests/claims_dem.rs` | `report/claim_mirror/fig2c.png`, `fig2d.png`, `fig3_*.png` |
//! | random packings: coherent drift, variance set by the driving, no drift once fluidized (Fig. 2a-b) | `claim_fluidization` | [`study::claims::fluid`] | `tests/claims_dem.rs` | `report/claim_fluidization/fig2a.png`, `fig2b.png` |
//! | the drift happens while the bottom layer slides; stick-slip between layers; drift towards lower plate friction (Fig. 3f-h, 4a-c) | `claim_sliding` | [`study::claims::sliding`] | `tests/sliding.rs` | `report/claim_sliding/fig4a_fc.png`, `fig4b_displacements.png`, `fig4c_stick_slip.png`, `fig4c_aligned.png`, `fig3fh_force_velocity.png` |
//! | size effects: random drift ~ N^-1/2, D ~ 1/N, D/<V>^2 flat; ordered rows c = 1/N weaken, finite c level off, stacks suppress (Fig. 4d-e, SM size effects) | `claim_scaling` | [`study::claims::scaling`] | `tests/scaling.rs` | `report/claim_scaling/fig4e.png`, `sm_psd.png`, `fig4d.png` |
//! | persistent single-grain rotations theta_y: hard-x-wall and periodic random packings, none in FC, TR/TL specular, SD without drift, bottom-layer rolling (SM theta panels) | `claim_rotations` | [`study::claims::rotations`] | `tests/rotations.rs` | `report/claim_rotations/theta_panels.png`, `theta_bottom_tr_tl.png`, `rolling_ratio.png`, `rates.png` |
//! | Z(t) and V_x^CM(t) of random packings change together; Z's changes can be < 1 % (Fig. 3a-b) | `claim_contacts` | [`study::claims::contacts`] | `tests/contacts.rs` | `report/claim_contacts/fig3ab.png` |
//! | the 3D cubic cell drifts in xy, its grains rotate persistently about x and y, the speed of V_xy^CM changes with Z (Fig. 1h, 3c, SM cubic panels) | `claim_cubic` | [`study::claims::cubic`] | `tests/cubic.rs` | `report/claim_cubic/theta_xy.png`, `fig3c.png` |
//! | the 3D cylinder with a conical base rotates collectively about its axis (Omega_c), Omega_c changes with Z, grains rotate persistently about z (Fig. 1i, 3d, SM cylinder panels) | `claim_cylinder` | [`study::claims::cylinder`] | `tests/cylinder.rs` | `report/claim_cylinder/fig3d.png`, `theta_z.png` |
//! | the stick-slip ratchet model (SM Fig. 4) | `claim_ratchet` | [`ratchet::claims`] | `tests/ratchet_claims.rs` | `report/claim_ratchet/*.png` |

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
