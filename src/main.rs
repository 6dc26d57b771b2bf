//! The `sph-ecs` binary: a thin wrapper over the library's command line.

fn main() {
    std::process::exit(sph_ecs::cli::main_with_args(std::env::args_os()));
}
