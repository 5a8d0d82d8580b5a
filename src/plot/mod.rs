//! Plots, as SVG or PNG files: [`figures`] turns plants and controllers into
//! the paper's figures as data (pure), [`chart`] draws panels of series with
//! plotters, [`font`] finds the font their text is set in.
//!
//! In: plants, gains, tuning results. Out: files.

pub mod chart;
pub mod figures;
mod font;

pub use chart::{render, Panel, Series, Style};

/// Why a plot was not written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("{0}: a plot is written as .svg or .png")]
    Format(String),
    #[error("{0}")]
    Font(String),
    #[error("drawing: {0}")]
    Draw(String),
    #[error(transparent)]
    Plant(#[from] crate::model::lti::PlantError),
    #[error("{0}")]
    Design(String),
}
