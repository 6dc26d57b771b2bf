//! The `sph-ecs` binary: the built-in physics on the library's command line.

fn main() {
    std::process::exit(sph_ecs::app::sph_app::SphApp::new().run_cli());
}
