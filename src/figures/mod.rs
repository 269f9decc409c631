//! What the chapter binaries write: the book's charts and the output files (folders,
//! `summary.json`, CSV tables).

mod drawing;
pub mod error_image;
pub mod output;
pub mod plot;
