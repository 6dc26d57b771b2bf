//! Second-reader checks of the layered refactor: each test settles one suspicion.

use bevy_ecs::prelude::*;

use sph_ecs::app::simulation::Simulation;
use sph_ecs::app::sph_app::SphApp;
use sph_ecs::app::state::{StateField, load_f64, save_f64};
use sph_ecs::ecs::components::*;
use sph_ecs::testing::TinyWorld;

/// A per-particle label nothing in the solver changes.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
struct Tag(f64);

impl StateField for Tag {
    const NAME: &'static str = "tag";
    fn save(&self, out: &mut Vec<u8>) {
        save_f64(self.0, out);
    }
    fn load(input: &mut &[u8]) -> Result<Self, String> {
        Ok(Tag(load_f64(input)?))
    }
}

fn tag_all(sim: &mut Simulation) -> Vec<(Entity, f64)> {
    let es: Vec<Entity> = sim
        .world
        .query_filtered::<Entity, With<Kind>>()
        .iter(&sim.world)
        .collect();
    es.iter()
        .enumerate()
        .map(|(i, e)| {
            sim.world.entity_mut(*e).insert(Tag(i as f64 + 1.0));
            (*e, i as f64 + 1.0)
        })
        .collect()
}

/// `Column<C>` is gathered right after `rebuild_neighbours`; with periodic images the arrays are
/// appended to and re-sorted after that, so the column must be gathered after the images.
#[test]
fn a_user_column_survives_steps_with_periodic_images() {
    let s = TinyWorld::scene(&[
        "gravity=0.0",
        "sound_speed=Fixed(10.0)",
        "boundary=NoWalls",
        "free_surface=Off",
        "periodic=(x: true, y: true)",
        "tank=(length: 0.2, height: 0.2)",
        "column=(width: 0.2, height: 0.2)",
        "h_ratio=1.3",
        "kernel=WendlandC2",
        "viscosity=0.0",
        "time_step=2e-4",
    ]);
    let app = SphApp::new().add_particle_state::<Tag>();
    let mut sim = Simulation::from_app(&app, &s).unwrap();
    let tags = tag_all(&mut sim);
    for _ in 0..3 {
        sim.step().unwrap();
    }
    let wrong = tags
        .iter()
        .filter(|(e, t)| sim.world.get::<Tag>(*e).unwrap().0 != *t)
        .count();
    assert_eq!(
        wrong,
        0,
        "{wrong} of {} particles lost their own Tag",
        tags.len()
    );
}
