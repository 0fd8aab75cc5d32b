//! Studies across scales and grades: the paper's objectives ([`MAGNIFICATIONS`]), the Sq / Lc
//! study per magnification and per window size ([`multiscale`], Section 4A, Fig. 2) and the paper's
//! published per-grade data ([`grades`]) and the virtual gloss per objective with its dispersion
//! ([`gloss`], Section 4C, Tables 2 and 3), and every method's error against its cost
//! ([`speed_accuracy`]).

pub mod benchmark;
pub mod chart;
pub mod gloss;
pub mod grades;
mod magnification;
pub mod multiscale;
pub mod speed_accuracy;

pub use crate::surface::synthesis::PaperGrade;
pub use magnification::{Magnification, MAGNIFICATIONS, PAPER_NX, PAPER_NY};
pub use multiscale::{
    magnification_table, paper_magnification_study, summarize_maps, window_study, MagnificationRow,
    MapInfo, ScaleRow, StudyError, WindowStudyOptions,
};
