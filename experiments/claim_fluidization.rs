//! `claim_fluidization`: not implemented yet (work in progress on main).

fn main() {
    eprintln!("claim_fluidization: not implemented yet");
    std::process::exit(2);
}
