//! Fuzz target `ply` (see the crate docs). Built with `--features afl` it runs under AFL++; without, it
//! replays the files named on the command line (crash reproduction, corpus checks).
fn main() {
    #[cfg(feature = "afl")]
    afl::fuzz!(|data: &[u8]| asbuilt_fuzz::run("ply", data));
    #[cfg(not(feature = "afl"))]
    asbuilt_fuzz::replay::main("ply");
}
