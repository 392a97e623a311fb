//! Readers and writers: particle files, CSV time series, JSON summaries, VTK.

pub mod particle_file;
pub mod aggregate_table;
