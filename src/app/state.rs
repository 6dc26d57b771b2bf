//! The particle state, declared once: every per-particle component a checkpoint saves (the
//! built-in ones and a program's own), and the resources that carry state from one step to the
//! next (the Verlet history, the adaptive step, the obstacles' members). Checkpoints save and
//! restore exactly what is listed here; a program's own component is added with
//! `SphApp::add_particle_state`, which also keeps a cell-sorted copy of it ([`Column`]) for
//! solver-level systems.

use bevy_ecs::component::ComponentId;
use bevy_ecs::prelude::*;
use glam::DVec2;
use std::collections::HashMap;

use crate::ecs::components::*;
use crate::ecs::plan::RunWhen;
use crate::ecs::resources::TimeStep;
use crate::ecs::sets::StepSystems;
use crate::numerics::solver_arrays::SolverArrays;
use crate::plugins::api::add_system;
use crate::systems::integrate::VerletHistory;
use crate::systems::obstacles::ObstacleSet;

/// A per-particle component saved bit for bit in checkpoints.
pub trait StateField: Component<Mutability = bevy_ecs::component::Mutable> + Sized {
    /// Its name in checkpoints (a resumed run must know the same names).
    const NAME: &'static str;
    /// Appends its bytes.
    fn save(&self, out: &mut Vec<u8>);
    /// Reads it back from the bytes `save` wrote, advancing `input`.
    fn load(input: &mut &[u8]) -> Result<Self, String>;
}

/// Takes `n` bytes off the front of `input`.
pub fn take<'a>(input: &mut &'a [u8], n: usize) -> Result<&'a [u8], String> {
    if input.len() < n {
        return Err(format!("truncated: needs {n} bytes, {} left", input.len()));
    }
    let (head, rest) = input.split_at(n);
    *input = rest;
    Ok(head)
}

/// Appends an `f64` as its bits.
pub fn save_f64(v: f64, out: &mut Vec<u8>) {
    out.extend_from_slice(&v.to_bits().to_le_bytes());
}

/// Reads an `f64` written by [`save_f64`].
pub fn load_f64(input: &mut &[u8]) -> Result<f64, String> {
    let b = take(input, 8)?;
    Ok(f64::from_bits(u64::from_le_bytes(b.try_into().expect("8"))))
}

/// Appends a vector as two `f64`s.
pub fn save_vec2(v: DVec2, out: &mut Vec<u8>) {
    save_f64(v.x, out);
    save_f64(v.y, out);
}

/// Reads a vector written by [`save_vec2`].
pub fn load_vec2(input: &mut &[u8]) -> Result<DVec2, String> {
    Ok(DVec2::new(load_f64(input)?, load_f64(input)?))
}

macro_rules! f64_field {
    ($t:ident, $name:literal) => {
        impl StateField for $t {
            const NAME: &'static str = $name;
            fn save(&self, out: &mut Vec<u8>) {
                save_f64(self.0, out);
            }
            fn load(input: &mut &[u8]) -> Result<Self, String> {
                Ok($t(load_f64(input)?))
            }
        }
    };
}

macro_rules! vec2_field {
    ($t:ident, $name:literal) => {
        impl StateField for $t {
            const NAME: &'static str = $name;
            fn save(&self, out: &mut Vec<u8>) {
                save_vec2(self.0, out);
            }
            fn load(input: &mut &[u8]) -> Result<Self, String> {
                Ok($t(load_vec2(input)?))
            }
        }
    };
}

vec2_field!(Position, "position");
vec2_field!(Velocity, "velocity");
f64_field!(Density, "density");
f64_field!(Pressure, "pressure");
f64_field!(Mass, "mass");

impl StateField for Kind {
    const NAME: &'static str = "kind";
    fn save(&self, out: &mut Vec<u8>) {
        out.push(self.code());
    }
    fn load(input: &mut &[u8]) -> Result<Self, String> {
        match take(input, 1)?[0] {
            0 => Ok(Kind::Fluid),
            1 => Ok(Kind::Wall),
            2 => Ok(Kind::Ghost),
            k => Err(format!("unknown particle kind {k}")),
        }
    }
}

impl StateField for FreeSurface {
    const NAME: &'static str = "free_surface";
    fn save(&self, out: &mut Vec<u8>) {
        out.push(self.0 as u8);
    }
    fn load(input: &mut &[u8]) -> Result<Self, String> {
        Ok(FreeSurface(take(input, 1)?[0] != 0))
    }
}

impl StateField for Obstacle {
    const NAME: &'static str = "obstacle";
    fn save(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.0.to_le_bytes());
    }
    fn load(input: &mut &[u8]) -> Result<Self, String> {
        Ok(Obstacle(u32::from_le_bytes(
            take(input, 4)?.try_into().expect("4"),
        )))
    }
}

/// How one registered component is saved, restored and kept in the solver's slot order.
#[derive(Clone, Copy)]
struct FieldOps {
    name: &'static str,
    id: fn(&mut World) -> ComponentId,
    save: fn(&World, Entity, &mut Vec<u8>),
    load: fn(&mut EntityWorldMut, &mut &[u8]) -> Result<(), String>,
    columns: Option<fn(&mut World)>,
}

fn field_ops<C: StateField>() -> FieldOps {
    FieldOps {
        name: C::NAME,
        id: |w| w.register_component::<C>(),
        save: |w, e, out| match w.get::<C>(e) {
            Some(c) => {
                out.push(1);
                c.save(out);
            }
            None => out.push(0),
        },
        load: |e, input| {
            if take(input, 1)?[0] != 0 {
                e.insert(C::load(input)?);
            }
            Ok(())
        },
        columns: None,
    }
}

/// A program's component in the solver's slot order, gathered after the neighbour rebuild and
/// written back after the built-in writeback (periodic images hold the default value).
#[derive(Resource, Clone, Debug, Default)]
pub struct Column<C>(pub Vec<C>);

/// Gathers `C` of every slot into [`Column<C>`].
pub fn gather_column<C: StateField + Copy + Default>(
    arrays: Res<SolverArrays>,
    q: Query<&C>,
    mut col: ResMut<Column<C>>,
) {
    col.0.clear();
    col.0.extend(
        arrays
            .entity
            .iter()
            .map(|e| q.get(*e).copied().unwrap_or_default()),
    );
}

/// Writes [`Column<C>`] back to the components.
pub fn writeback_column<C: StateField + Copy + Default>(
    arrays: Res<SolverArrays>,
    mut q: Query<&mut C>,
    col: Res<Column<C>>,
) {
    for (e, v) in arrays.entity.iter().zip(&col.0) {
        if let Ok(mut c) = q.get_mut(*e) {
            *c = *v;
        }
    }
}

fn column_systems<C: StateField + Copy + Default>(world: &mut World) {
    world.init_resource::<Column<C>>();
    // Gathered once the slots are final: last in the neighbour set, after every system that
    // re-sorts or appends (the rebuild, periodic images); the state installs after all plugins.
    let n = StepSystems::Neighbours;
    add_system(world, n, gather_column::<C>, RunWhen::Always, C::NAME);
    let wb = StepSystems::Writeback;
    add_system(world, wb, writeback_column::<C>, RunWhen::Healthy, C::NAME);
}

/// The components and resources a checkpoint saves, in order.
#[derive(Resource, Clone)]
pub struct ParticleState {
    fields: Vec<FieldOps>,
}

impl ParticleState {
    /// The built-in particle state.
    pub fn builtin() -> Self {
        ParticleState {
            fields: vec![
                field_ops::<Kind>(),
                field_ops::<Position>(),
                field_ops::<Velocity>(),
                field_ops::<Density>(),
                field_ops::<Pressure>(),
                field_ops::<Mass>(),
                field_ops::<FreeSurface>(),
                field_ops::<Obstacle>(),
            ],
        }
    }

    /// Adds a program's component, with its cell-sorted [`Column`].
    pub fn add<C: StateField + Copy + Default>(&mut self) {
        let mut ops = field_ops::<C>();
        ops.columns = Some(column_systems::<C>);
        self.fields.push(ops);
    }

    /// The names saved, in order.
    pub fn names(&self) -> Vec<&'static str> {
        self.fields.iter().map(|f| f.name).collect()
    }

    /// Adds the columns' gather and writeback systems (after the built-in plugins).
    pub fn install(&self, world: &mut World) {
        world.insert_resource(self.clone());
        for f in &self.fields {
            if let Some(add) = f.columns {
                add(world);
            }
        }
    }

    /// The component ids a checkpoint saves (`GhostOf` too, saved as a link).
    pub fn component_ids(&self, world: &mut World) -> Vec<ComponentId> {
        let mut ids: Vec<ComponentId> = self.fields.iter().map(|f| (f.id)(world)).collect();
        ids.push(world.register_component::<GhostOf>());
        ids
    }

    /// Appends every field of `e` (a presence byte, then its bytes).
    pub fn save(&self, world: &World, e: Entity, out: &mut Vec<u8>) {
        for f in &self.fields {
            (f.save)(world, e, out);
        }
    }

    /// Inserts the fields saved by [`save`](Self::save) into `e`.
    pub fn load(&self, e: &mut EntityWorldMut, mut input: &[u8]) -> Result<(), String> {
        for f in &self.fields {
            (f.load)(e, &mut input).map_err(|why| format!("{}: {why}", f.name))?;
        }
        if input.is_empty() {
            Ok(())
        } else {
            Err(format!("{} unexpected bytes in a particle", input.len()))
        }
    }
}

/// Saves the resources that carry state between steps, per particle in `order` where they are
/// per-particle.
pub fn save_resources(world: &World, order: &[Entity], out: &mut Vec<u8>) {
    let ts = world.resource::<TimeStep>();
    save_f64(ts.dt, out);
    save_f64(ts.max_acc, out);
    match world.get_resource::<VerletHistory>() {
        Some(h) => {
            out.push(1);
            for e in order {
                let k = e.index_u32() as usize;
                let valid = h.valid.get(k).copied().unwrap_or(false);
                out.push(valid as u8);
                save_vec2(if valid { h.vel[k] } else { DVec2::ZERO }, out);
                save_f64(if valid { h.rho[k] } else { 0.0 }, out);
            }
        }
        None => out.push(0),
    }
    let index: HashMap<Entity, u32> = order
        .iter()
        .enumerate()
        .map(|(i, e)| (*e, i as u32))
        .collect();
    match world.get_resource::<ObstacleSet>() {
        Some(set) => {
            out.push(1);
            out.extend_from_slice(&(set.members.len() as u64).to_le_bytes());
            for m in &set.members {
                out.extend_from_slice(&(m.len() as u64).to_le_bytes());
                for e in m {
                    let i = index.get(e).copied().unwrap_or(u32::MAX);
                    out.extend_from_slice(&i.to_le_bytes());
                }
            }
        }
        None => out.push(0),
    }
}

/// Restores what [`save_resources`] saved, with `ids[i]` the restored particle `i`.
pub fn load_resources(world: &mut World, ids: &[Entity], mut input: &[u8]) -> Result<(), String> {
    let input = &mut input;
    {
        let mut ts = world.resource_mut::<TimeStep>();
        ts.dt = load_f64(input)?;
        ts.max_acc = load_f64(input)?;
    }
    if take(input, 1)?[0] != 0 {
        let need = ids
            .iter()
            .map(|e| e.index_u32() as usize + 1)
            .max()
            .unwrap_or(0);
        let mut h = VerletHistory {
            vel: vec![DVec2::ZERO; need],
            rho: vec![0.0; need],
            valid: vec![false; need],
        };
        for e in ids {
            let k = e.index_u32() as usize;
            h.valid[k] = take(input, 1)?[0] != 0;
            h.vel[k] = load_vec2(input)?;
            h.rho[k] = load_f64(input)?;
        }
        world.insert_resource(h);
    }
    if take(input, 1)?[0] != 0 {
        let count = |input: &mut &[u8]| -> Result<usize, String> {
            let n = u64::from_le_bytes(take(input, 8)?.try_into().expect("8"));
            usize::try_from(n)
                .ok()
                .filter(|&n| n <= input.len())
                .ok_or("a bad count".to_string())
        };
        let n = count(input)?;
        let mut members = Vec::with_capacity(n);
        for _ in 0..n {
            let m = count(input)?;
            let mut v = Vec::with_capacity(m);
            for _ in 0..m {
                let i = u32::from_le_bytes(take(input, 4)?.try_into().expect("4"));
                v.push(
                    *ids.get(i as usize)
                        .ok_or("an obstacle member out of range")?,
                );
            }
            members.push(v);
        }
        world
            .get_resource_mut::<ObstacleSet>()
            .ok_or("the checkpoint has obstacles, the scene none")?
            .members = members;
    }
    if input.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "{} unexpected bytes after the resources",
            input.len()
        ))
    }
}
