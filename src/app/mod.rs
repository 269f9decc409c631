//! The chapter binaries' shared code: common flags and runner ([`cli`]), each chapter's
//! experiment ([`experiments`]), and the guards of a run: its memory checked before work
//! ([`memory`]) and its stop by a signal ([`signals`]).

pub mod cli;
pub mod experiments;
pub mod memory;
pub mod signals;
