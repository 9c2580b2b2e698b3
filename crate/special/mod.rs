//! Special functions shared by the spectra and the engines that expand periodic kernels.

pub mod bessel;
