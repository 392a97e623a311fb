//! Scene files: what the user asked for, parsed, validated and resolved.

pub mod chemistry;
pub mod interactions;
