//! Scene files: what the user asked for, parsed, validated and resolved.
