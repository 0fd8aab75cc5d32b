//! Studies across scales and grades: the paper's objectives ([`MAGNIFICATIONS`]), the Sq / Lc
//! study per magnification and per window size ([`multiscale`], Section 4A, Fig. 2) and the paper's
//! published per-grade data ([`grades`]) and the virtual gloss per objective with its dispersion
//! ([`gloss`], Section 4C, Tables 2 and 3), a study of several grades as one unit against the
//! goniometer's values ([`grade_study`], described by a [`manifest`], with the synthetic
//! [`demo`] and the [`agreement`] statistics), every method's error against its cost
//! ([`speed_accuracy`]), where each method fails ([`stability`]), and the cheapest model that
//! meets a precision ([`model_choice`]), the traced BRDF at several incidences ([`brdf`],
//! written by [`brdf_file`]), and how a simulated indicatrix agrees with a measured curve
//! ([`curve_agreement`]).

pub mod agreement;
pub mod benchmark;
pub mod brdf;
pub mod brdf_file;
pub mod chart;
pub mod curve_agreement;
pub mod demo;
pub mod gloss;
pub mod grade_study;
pub mod grades;
mod magnification;
pub mod manifest;
pub mod model_choice;
pub mod multiscale;
pub mod representative;
pub mod run_config;
pub mod scene;
pub mod speed_accuracy;
pub mod stability;
pub mod stability_chart;
pub mod study_chart;

pub use crate::surface::synthesis::PaperGrade;
pub use magnification::{Magnification, MAGNIFICATIONS, PAPER_NX, PAPER_NY};
pub use multiscale::{
    magnification_table, paper_magnification_study, summarize_maps, window_study, MagnificationRow,
    MapInfo, ScaleRow, StudyError, WindowStudyOptions,
};
