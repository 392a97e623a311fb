//! Readers and writers: particle files, CSV time series, JSON summaries, VTK.

pub mod atomic;
pub mod snapshot_csv;
pub mod timeseries;
