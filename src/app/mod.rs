//! The chapter binaries' shared code: common flags and runner ([`cli`]) and each chapter's
//! experiment ([`experiments`]).

pub mod cli;
pub mod experiments;
