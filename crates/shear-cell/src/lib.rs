//! `shear-cell`: the fine-scale 3-D shear sweep that measures the FAM rheology (paper
//! Sec. 2.2, Fig. 4, Table 2). A thin layer over the `dem` engine: [`cell`] writes the cell
//! as a dem scene, [`run`] drives one point, [`transient`] decides when its transient is over, [`measure`] holds the estimators, [`slip_control`] steers the wall speed to a
//! target shear rate, [`sweep`] orchestrates points with skip/resume, [`config`] reads `pipeline.toml [fine]`.
pub mod cell;
pub mod config;
pub mod measure;
pub mod run;
pub mod slip_control;
pub mod sweep;
pub mod transient;
