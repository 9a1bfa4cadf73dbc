//! Fitting characteristic parameters: per element kind on clouds of known surfaces ([`support`]), on the
//! synthetic bridge, on the foreign scans, and through `asbuilt fit`.

mod support;

mod cli;
mod footing;
mod foreign;
mod girder;
mod pier;
mod synth;
mod table;
mod terrain;
