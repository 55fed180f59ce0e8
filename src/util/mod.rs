pub mod spectra;
