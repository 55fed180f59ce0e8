//! `accuracy_cost`: not implemented yet (work in progress on main).

fn main() {
    eprintln!("accuracy_cost: not implemented yet");
    std::process::exit(2);
}
