//! One module per command: each turns its parsed arguments into library calls and prints.
//! Commands use the modules below them (`flight`, `figures`, `summary_figures`, `plot`,
//! `error`), never each other.

pub mod bench;
pub mod check;
pub mod compare;
pub mod frontier;
pub mod merge;
pub mod reproduce;
pub mod run;
pub mod scenarios;
pub mod suite;
pub mod sweep;
pub mod tune;
