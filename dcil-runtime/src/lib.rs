#![no_std]
#![forbid(unsafe_code)]
//! dcil-runtime: the deterministic controller loop (issue 5).
