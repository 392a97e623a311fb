//! Readers and writers: particle files, CSV time series, JSON summaries, VTK.

pub mod aggregate_table;
pub mod atomic;
pub mod bounded;
pub mod particle_file;
pub mod snapshot_csv;
pub mod timeseries;
pub mod vtk;
