//! The coarse scale (issue 6): the Superpave gyratory compactor. The `[coarse]` config and
//! the mix design (which aggregate is simulated, the FAM coating and its closure inputs,
//! `compactor mix`), the mould scene and the gyration runs (`compactor run`, `status`).
pub mod bench_scene;
pub mod closure_range;
pub mod config;
pub mod curve;
pub mod figure;
pub mod filling;
pub mod mix;
pub mod mould;
pub mod outputs;
pub mod plan;
pub mod probe;
pub mod provenance;
pub mod record;
pub mod report;
pub mod run;
pub mod slope_figure;
pub mod status;
pub mod study;
pub mod summary;
pub mod viscosity_trend;

pub const CODE_VERSION: &str = concat!("compactor ", env!("CARGO_PKG_VERSION"));

/// Version of what a binder's run computes; part of its input hash (bump it with any change
/// of the numbers, as shear-cell's `MODEL_VERSION`).
/// 5: the lubrication's shear-rate ceiling (`levers.lubrication_max_shear_rate_1_s`,
/// default "contact_step"), so the time step is the contacts'.
/// 6: the mould's cylinder reaches below the bottom plate all round (`MouldGeometry::below_m`):
/// in the 150 mm mould small spheres rolled out under the tilted wall's raised rim. The
/// curves of moulds whose rim gap is below the smallest radius are unchanged (checked on the
/// quick preset's and the sensitivity study's base runs).
/// 7: the gyration speed-up is a similarity of the coating (eta(gamma_dot / S) / S, not
/// eta_fl / S alone; the filling in physical time), the coating is the exact shell that
/// holds the FAM (h_max = 2 t, the walls reach t), and the rows report phi_coarse and the
/// height with the coating's binder share and Stokes number, no %Gmm (issue 39).
pub const MODEL_VERSION: u32 = 7;
