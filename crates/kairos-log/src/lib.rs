//! Run logs as MCAP (in progress).
