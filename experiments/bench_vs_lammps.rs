//! `bench_vs_lammps`: not implemented yet (work in progress on main).

fn main() {
    eprintln!("bench_vs_lammps: not implemented yet");
    std::process::exit(2);
}
