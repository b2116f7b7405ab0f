//! Reporting: text and JSON summaries, CSV files and figures. Commands call these; nothing
//! here runs a simulation.

pub mod csv;
pub mod figures;
pub mod gif;
pub mod html;
pub mod json;
pub mod plot;
pub mod sweep;
pub mod text;
