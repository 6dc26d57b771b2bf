//! `wave-tank SCENE [OPTIONS]`: the `sph-ecs` command line with this crate's physics.

fn main() {
    std::process::exit(wave_tank::app().run_cli());
}
