//! The output side of `wec regress` (the case format and the comparisons are
//! `twin::regress`): the table, the failure report and the JUnit XML (`report`), and
//! the overlay plots of drifted signals (`plot`, PNG without system fonts, and SVG).

pub mod plot;
pub mod report;
