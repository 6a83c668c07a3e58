//! Helpers shared by several test modules.
#![allow(dead_code)]

pub mod cli;
pub mod plot;
pub mod response;
pub mod shared;
pub mod sim;
pub mod spectral;
