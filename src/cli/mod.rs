//! The `flocdem` command line.
