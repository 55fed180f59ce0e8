//! `claim_mirror`: not implemented yet (work in progress on main).

fn main() {
    eprintln!("claim_mirror: not implemented yet");
    std::process::exit(2);
}
