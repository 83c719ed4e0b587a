//! `rmt-petsc`: parse, then hand over to the library.
#![deny(unsafe_code)]

fn main() {
    std::process::exit(rmt_petsc::cli::main(std::env::args().collect()));
}
