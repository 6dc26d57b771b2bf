//! Checkpoints: the whole state between two steps, saved exactly and restored so that a resumed
//! run is bit-identical to an uninterrupted one.
//!
//! Between steps the state is the particle components the [`ParticleState`] registry lists
//! (built-in and a program's own), their `GhostOf` links, the clock, the solver layout and the
//! resources that carry state between steps (adaptive Δt, Verlet history, obstacle members;
//! the solver arrays and the integrator's start-of-step copies are rebuilt every step). The
//! neighbour gather sorts particles by cell with a stable sort over the query's iteration order,
//! and sums within a cell follow that order, so a restored world must iterate its particles in
//! the same order: particles are saved in query order and re-inserted in that order.
//!
//! The file is little-endian binary: a magic, a format version, the scene's physics fingerprint,
//! the clock, the names of the saved fields, the particles (each its fields' bytes, every `f64` as
//! its bits), the resources, the driver's state (time series, snapshot list), and a 64-bit
//! FNV-1a checksum of everything before it. Files are written atomically.

use bevy_ecs::prelude::*;
use glam::DVec2;
use std::path::Path;

use crate::app::sph_app::WorldFactory;
use crate::app::state::{ParticleState, load_resources, save_resources};
use crate::ecs::components::*;
use crate::ecs::health::Health;
use crate::ecs::plan::Plan;
use crate::ecs::resources::{SetupInfo, SimClock};
use crate::numerics::solver_arrays::SolverArrays;
use crate::output::diagnostics::Sample;
use crate::scene::Scene;
use crate::systems::periodic::{PeriodicBox, restore_images};

/// The first bytes of every checkpoint.
pub const MAGIC: &[u8; 8] = b"SPHECKPT";
/// The format version written; others are refused.
pub const VERSION: u32 = 4;

/// Why a checkpoint could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// Reading or writing the file failed.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// The file is not a checkpoint, is damaged, or is of another version.
    #[error("{path}: not a usable checkpoint: {why}")]
    Corrupt {
        /// The file.
        path: String,
        /// What is wrong.
        why: String,
    },
    /// The checkpoint belongs to another scene.
    #[error("{0}")]
    WrongScene(String),
    /// The world holds particle state a checkpoint would not save.
    #[error(
        "cannot checkpoint: particles carry the component {0}, which checkpoints do not save (declare it with SphApp::add_particle_state)"
    )]
    UnknownComponent(String),
}

/// One particle as saved.
#[derive(Clone, Debug, PartialEq)]
pub struct ParticleRecord {
    /// Its registered state fields ([`ParticleState`]), each a presence byte and its bytes.
    pub state: Vec<u8>,
    /// Index (in the saved order) of the wall particle a ghost copies.
    pub ghost_of: Option<u32>,
    /// The particle's slot in the solver arrays (u32::MAX if it had none): the layout the
    /// neighbour lists are kept in, so a resumed run sums in the same order.
    pub slot: u32,
    /// Its position when the neighbour lists were last built (NaN without lists).
    pub pos_build: DVec2,
}

/// The driver's state at the checkpoint, so a resumed run writes the same files.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DriverState {
    /// Time-series rows so far.
    pub samples: Vec<Sample>,
    /// Snapshots written so far: (time, file name).
    pub series: Vec<(f64, String)>,
    /// The box of the snapshot figures, once fixed.
    pub bounds: Option<(DVec2, DVec2)>,
}

/// A whole checkpoint.
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    /// The scene's physics, as [`fingerprint`] writes it.
    pub fingerprint: String,
    /// The program version that wrote it.
    pub program: String,
    /// The clock.
    pub clock: SimClock,
    /// Initial particle counts and mass.
    pub info: SetupInfo,
    /// Fluid particles dropped by health checks so far.
    pub dropped: u64,
    /// The names of the saved particle fields, in order.
    pub fields: Vec<String>,
    /// Particles in query order.
    pub particles: Vec<ParticleRecord>,
    /// The resources that carry state between steps ([`save_resources`]).
    pub resources: Vec<u8>,
    /// The driver's state.
    pub driver: DriverState,
}

/// The scene with every field that does not change the computed states set to a fixed value, as
/// text: a run may be resumed with another end, snapshots, output interval or format, name or
/// health settings, but not other physics.
pub fn fingerprint(scene: &Scene) -> String {
    let mut s = scene.clone();
    s.name = String::new();
    s.description = String::new();
    s.end = crate::scene::Time::Seconds(0.0);
    s.snapshots.clear();
    s.output_every = 1;
    s.vtk_format = Default::default();
    s.reference_data = None;
    s.health = Default::default();
    format!("{s:#?}")
}

/// The scene's [`fingerprint`] and the program's registered systems, one per line: a checkpoint
/// resumes only into the same physics run by the same program.
pub fn world_fingerprint(world: &World, scene: &Scene) -> String {
    let mut s = fingerprint(scene);
    if let Some(plan) = world.get_resource::<Plan>() {
        for e in &plan.entries {
            s.push_str(&format!(
                "\nsystem {} in {}: {}",
                e.system,
                e.slot.set_name(),
                e.plugin
            ));
        }
    }
    s
}

/// Refuses a world whose particles carry a component the state registry does not save.
fn check_components(world: &mut World, state: &ParticleState) -> Result<(), CheckpointError> {
    let Some(kind) = world.component_id::<Kind>() else {
        return Ok(());
    };
    let known = state.component_ids(world);
    for arch in world.archetypes().iter() {
        if arch.is_empty() || !arch.contains(kind) {
            continue;
        }
        if let Some(c) = arch.components().iter().find(|c| !known.contains(c)) {
            let name = world
                .components()
                .get_name(*c)
                .map_or_else(|| format!("{c:?}"), |n| n.to_string());
            return Err(CheckpointError::UnknownComponent(name));
        }
    }
    Ok(())
}

/// Captures the state of a world between steps: every particle's registered fields, the
/// ghosts' links, the solver layout, the clock and the resources that carry state.
pub fn capture(
    world: &mut World,
    scene: &Scene,
    driver: DriverState,
) -> Result<Checkpoint, CheckpointError> {
    let state = world
        .get_resource::<ParticleState>()
        .cloned()
        .unwrap_or_else(ParticleState::builtin);
    let state = &state;
    check_components(world, state)?;
    let order: Vec<Entity> = world
        .query_filtered::<Entity, With<Kind>>()
        .iter(world)
        .collect();
    let index: std::collections::HashMap<Entity, u32> = order
        .iter()
        .enumerate()
        .map(|(i, e)| (*e, i as u32))
        .collect();
    let arrays = world.resource::<SolverArrays>();
    // The layout is saved only while the arrays hold exactly the particles (and their periodic
    // images): after a step that dropped particles the next gather re-sorts from storage order,
    // and a restored layout would be reused instead even when the survivors' slots happen to
    // be 0..n (the dropped particle held the last slot). With images the slots are not saved:
    // the restore sorts again from the build positions (`periodic::restore_images`).
    let layout = arrays.len() == order.len() + arrays.image_slots && !arrays.sort_pending;
    let mut particles = Vec::with_capacity(order.len());
    for e in &order {
        let own = arrays
            .slot_of
            .get(e.index_u32() as usize)
            .copied()
            .filter(|&s| (s as usize) < arrays.len() && arrays.entity[s as usize] == *e)
            .filter(|_| layout);
        let slot = own.filter(|_| arrays.image_slots == 0).unwrap_or(u32::MAX);
        let pos_build = own
            .and_then(|s| arrays.build_position(s as usize))
            .unwrap_or(DVec2::NAN);
        let ghost_of = match world.get::<GhostOf>(*e) {
            Some(g) => Some(*index.get(&g.0).ok_or_else(|| {
                CheckpointError::UnknownComponent(
                    "GhostOf pointing at an entity that is not a particle".into(),
                )
            })?),
            None => None,
        };
        let mut bytes = Vec::with_capacity(64);
        state.save(world, *e, &mut bytes);
        particles.push(ParticleRecord {
            state: bytes,
            ghost_of,
            slot,
            pos_build,
        });
    }
    let mut resources = Vec::new();
    save_resources(world, &order, &mut resources);
    Ok(Checkpoint {
        fingerprint: world_fingerprint(world, scene),
        program: env!("CARGO_PKG_VERSION").to_string(),
        clock: *world.resource::<SimClock>(),
        info: *world.resource::<SetupInfo>(),
        dropped: world.resource::<Health>().dropped,
        fields: state.names().iter().map(|n| n.to_string()).collect(),
        particles,
        resources,
        driver,
    })
}

/// The first line where two fingerprints differ, for the error message.
fn first_difference(a: &str, b: &str) -> String {
    let (mut a, mut b) = (a.lines(), b.lines());
    loop {
        match (a.next(), b.next()) {
            (Some(x), Some(y)) if x == y => continue,
            (Some(x), Some(y)) => {
                return format!("checkpoint `{}`, now `{}`", x.trim(), y.trim());
            }
            (Some(x), None) => return format!("only the checkpoint has `{}`", x.trim()),
            (None, Some(y)) => return format!("only this run has `{}`", y.trim()),
            (None, None) => return "the scene's structure differs".to_string(),
        }
    }
}

/// Builds the world of `scene` with `app` (as a fresh run has it) holding the checkpoint's
/// state: the same particles, in the same iteration order, with the same bits, links, clock and
/// resources.
pub fn restore(
    app: &dyn WorldFactory,
    scene: &Scene,
    ck: &Checkpoint,
) -> Result<World, CheckpointError> {
    let mut world = app
        .build_world(scene)
        .map_err(|e| CheckpointError::WrongScene(e.to_string()))?;
    let state = app.particle_state();
    check_scene(&mut world, scene, ck, state)?;
    let old: Vec<Entity> = world
        .query_filtered::<Entity, With<Kind>>()
        .iter(&world)
        .collect();
    for e in old {
        world.despawn(e);
    }
    // Reserve every entity first so links can point forward, then insert each particle's
    // components in saved order: each table receives its rows in that order.
    let ids: Vec<Entity> = (0..ck.particles.len())
        .map(|_| world.spawn_empty().id())
        .collect();
    let corrupt = |why: String| CheckpointError::Corrupt {
        path: String::new(),
        why,
    };
    for (i, r) in ck.particles.iter().enumerate() {
        let mut e = world.entity_mut(ids[i]);
        state
            .load(&mut e, &r.state)
            .map_err(|why| corrupt(format!("particle {i}: {why}")))?;
        if let Some(w) = r.ghost_of {
            let target = *ids.get(w as usize).ok_or_else(|| {
                corrupt(format!("ghost {i} links to particle {w} of {}", ids.len()))
            })?;
            e.insert(GhostOf(target));
        }
    }
    load_resources(&mut world, &ids, &ck.resources).map_err(corrupt)?;
    let layout: Vec<(u32, DVec2)> = ck.particles.iter().map(|r| (r.slot, r.pos_build)).collect();
    restore_layout(&mut world, &layout, &ids)?;
    let built: Vec<DVec2> = ck.particles.iter().map(|r| r.pos_build).collect();
    if world.contains_resource::<PeriodicBox>() && built.iter().all(|p| p.is_finite()) {
        restore_images(&mut world, &built).map_err(|why| CheckpointError::Corrupt {
            path: String::new(),
            why,
        })?;
    }
    *world.resource_mut::<SimClock>() = ck.clock;
    let mut health = world.resource_mut::<Health>();
    health.dropped = ck.dropped;
    health.last_good = ck.clock;
    Ok(world)
}

/// Refuses a checkpoint of other physics, other particle counts or other saved fields.
fn check_scene(
    world: &mut World,
    scene: &Scene,
    ck: &Checkpoint,
    state: &ParticleState,
) -> Result<(), CheckpointError> {
    let fp = world_fingerprint(world, scene);
    if fp != ck.fingerprint {
        return Err(CheckpointError::WrongScene(format!(
            "the checkpoint was written for other physics, in the scene or in the program's systems ({}); only end, snapshots, output_every, vtk_format, name, description, reference_data and health may change on a resume",
            first_difference(&ck.fingerprint, &fp)
        )));
    }
    if *world.resource::<SetupInfo>() != ck.info {
        return Err(CheckpointError::WrongScene(format!(
            "the scene builds {:?} but the checkpoint was written for {:?}",
            world.resource::<SetupInfo>(),
            ck.info
        )));
    }
    let names = state.names();
    if names != ck.fields {
        return Err(CheckpointError::WrongScene(format!(
            "the checkpoint saved the particle fields [{}], this program has [{}]",
            ck.fields.join(", "),
            names.join(", ")
        )));
    }
    Ok(())
}

/// Puts the solver arrays back in the saved slot order, with neighbour lists rebuilt from the
/// saved build positions, so the next step reuses or rebuilds them exactly as the interrupted
/// run would have. Without a saved layout (no slots, or slots of a step that dropped particles)
/// the first step sorts afresh, as the interrupted run's next step would.
fn restore_layout(
    world: &mut World,
    layout: &[(u32, DVec2)],
    ids: &[Entity],
) -> Result<(), CheckpointError> {
    if layout.iter().all(|(s, _)| *s == u32::MAX) {
        return Ok(());
    }
    // After particles were dropped the arrays still hold them: the slots are then no
    // permutation, and the next gather re-sorts from storage order in both runs alike.
    let n = layout.len();
    let mut seen = vec![false; n];
    for (s, _) in layout {
        if (*s as usize) >= n || std::mem::replace(&mut seen[*s as usize], true) {
            return Ok(());
        }
    }
    let mut slot_entities = vec![Entity::PLACEHOLDER; n];
    let mut pos_build = vec![DVec2::NAN; n];
    for (k, (s, pb)) in layout.iter().enumerate() {
        slot_entities[*s as usize] = ids[k];
        pos_build[*s as usize] = *pb;
    }
    let lists = pos_build.iter().all(|p| p.is_finite());
    crate::systems::neighbours::restore_layout(
        world,
        &slot_entities,
        lists.then_some(pos_build.as_slice()),
    )
    .map_err(|why| CheckpointError::Corrupt {
        path: String::new(),
        why,
    })
}

/// 64-bit FNV-1a.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

struct Writer(Vec<u8>);

impl Writer {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    fn vec2(&mut self, v: DVec2) {
        self.f64(v.x);
        self.f64(v.y);
    }
    fn str(&mut self, s: &str) {
        self.u64(s.len() as u64);
        self.0.extend_from_slice(s.as_bytes());
    }
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        if self.b.len() - self.at < n {
            return Err(format!(
                "truncated: needs {n} more bytes at offset {}",
                self.at
            ));
        }
        let s = &self.b[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take(1)?[0])
    }
    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().expect("4")))
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().expect("8")))
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn vec2(&mut self) -> Result<DVec2, String> {
        Ok(DVec2::new(self.f64()?, self.f64()?))
    }
    /// A count of items of at least `item` bytes each, refused if the rest cannot hold them
    /// (so a damaged count cannot make us allocate without bound).
    fn count(&mut self, item: usize) -> Result<usize, String> {
        let n = self.u64()?;
        let room = (self.b.len() - self.at) / item.max(1);
        if n > room as u64 {
            return Err(format!("a count of {n} at offset {} is too large", self.at));
        }
        Ok(n as usize)
    }
    fn str(&mut self) -> Result<String, String> {
        let n = self.count(1)?;
        String::from_utf8(self.take(n)?.to_vec()).map_err(|e| e.to_string())
    }
}

/// Bytes of one saved particle, at least (links, slot, build position, state length).
const PARTICLE_BYTES: usize = 4 + 4 + 16 + 8;
/// Bytes of one saved time-series row.
const SAMPLE_BYTES: usize = 10 * 8;

impl Checkpoint {
    /// The file's bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut w = Writer(Vec::with_capacity(
            128 + self.fingerprint.len() + self.particles.len() * PARTICLE_BYTES,
        ));
        w.0.extend_from_slice(MAGIC);
        w.u32(VERSION);
        w.str(&self.program);
        w.str(&self.fingerprint);
        w.u64(self.clock.step);
        w.f64(self.clock.time);
        w.u64(self.info.fluid as u64);
        w.u64(self.info.wall as u64);
        w.u64(self.info.ghost as u64);
        w.f64(self.info.mass);
        w.u64(self.dropped);
        w.u64(self.fields.len() as u64);
        for f in &self.fields {
            w.str(f);
        }
        w.u64(self.particles.len() as u64);
        for p in &self.particles {
            w.u32(p.ghost_of.unwrap_or(u32::MAX));
            w.u32(p.slot);
            w.vec2(p.pos_build);
            w.u64(p.state.len() as u64);
            w.0.extend_from_slice(&p.state);
        }
        w.u64(self.resources.len() as u64);
        w.0.extend_from_slice(&self.resources);
        let d = &self.driver;
        w.u64(d.samples.len() as u64);
        for s in &d.samples {
            for v in [
                s.t,
                s.tn,
                s.front,
                s.column_height,
                s.e_kin,
                s.e_pot,
                s.e_elastic,
                s.max_speed,
                s.rho_min,
                s.rho_max,
            ] {
                w.f64(v);
            }
        }
        w.u64(d.series.len() as u64);
        for (t, f) in &d.series {
            w.f64(*t);
            w.str(f);
        }
        match d.bounds {
            Some((lo, hi)) => {
                w.u8(1);
                w.vec2(lo);
                w.vec2(hi);
            }
            None => w.u8(0),
        }
        let sum = fnv1a(&w.0);
        w.u64(sum);
        w.0
    }

    /// Parses a checkpoint's bytes; `path` names it in errors.
    pub fn from_bytes(bytes: &[u8], path: &str) -> Result<Checkpoint, CheckpointError> {
        let corrupt = |why: String| CheckpointError::Corrupt {
            path: path.to_string(),
            why,
        };
        if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
            return Err(corrupt(
                "it does not start with the checkpoint magic".into(),
            ));
        }
        if bytes.len() < MAGIC.len() + 12 {
            return Err(corrupt("truncated".into()));
        }
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        let mut r = Reader {
            b: body,
            at: MAGIC.len(),
        };
        let version = r.u32().map_err(corrupt)?;
        if version != VERSION {
            return Err(corrupt(format!(
                "format version {version}; this program reads version {VERSION}"
            )));
        }
        if fnv1a(body) != u64::from_le_bytes(sum.try_into().expect("8")) {
            return Err(corrupt(
                "the checksum does not match (damaged or truncated)".into(),
            ));
        }
        Self::parse_body(&mut r).map_err(corrupt)
    }

    /// The particle records.
    fn parse_particles(r: &mut Reader) -> Result<Vec<ParticleRecord>, String> {
        let n = r.count(PARTICLE_BYTES)?;
        let mut particles = Vec::with_capacity(n);
        for i in 0..n {
            let g = r.u32()?;
            let ghost_of = if g == u32::MAX {
                None
            } else if (g as usize) < n {
                Some(g)
            } else {
                return Err(format!("particle {i} links to particle {g} of {n}"));
            };
            let slot = r.u32()?;
            let pos_build = r.vec2()?;
            let len = r.count(1)?;
            let state = r.take(len)?.to_vec();
            particles.push(ParticleRecord {
                state,
                ghost_of,
                slot,
                pos_build,
            });
        }
        Ok(particles)
    }

    /// The driver's time-series rows.
    fn parse_samples(r: &mut Reader) -> Result<Vec<Sample>, String> {
        let ns = r.count(SAMPLE_BYTES)?;
        let mut samples = Vec::with_capacity(ns);
        for _ in 0..ns {
            let mut v = [0.0; 10];
            for x in &mut v {
                *x = r.f64()?;
            }
            samples.push(Sample {
                t: v[0],
                tn: v[1],
                front: v[2],
                column_height: v[3],
                e_kin: v[4],
                e_pot: v[5],
                e_elastic: v[6],
                max_speed: v[7],
                rho_min: v[8],
                rho_max: v[9],
            });
        }
        Ok(samples)
    }

    fn parse_body(r: &mut Reader) -> Result<Checkpoint, String> {
        let program = r.str()?;
        let fingerprint = r.str()?;
        let clock = SimClock {
            step: r.u64()?,
            time: r.f64()?,
        };
        let info = SetupInfo {
            fluid: r.u64()? as usize,
            wall: r.u64()? as usize,
            ghost: r.u64()? as usize,
            mass: r.f64()?,
        };
        let dropped = r.u64()?;
        let nfields = r.count(8)?;
        let fields = (0..nfields)
            .map(|_| r.str())
            .collect::<Result<Vec<_>, _>>()?;
        let particles = Self::parse_particles(r)?;
        let len = r.count(1)?;
        let resources = r.take(len)?.to_vec();
        let samples = Self::parse_samples(r)?;
        let nf = r.count(16)?;
        let mut series = Vec::with_capacity(nf);
        for _ in 0..nf {
            let t = r.f64()?;
            series.push((t, r.str()?));
        }
        let bounds = match r.u8()? {
            0 => None,
            _ => Some((r.vec2()?, r.vec2()?)),
        };
        if r.at != r.b.len() {
            return Err(format!("{} unexpected bytes at the end", r.b.len() - r.at));
        }
        Ok(Checkpoint {
            fingerprint,
            program,
            clock,
            info,
            dropped,
            fields,
            particles,
            resources,
            driver: DriverState {
                samples,
                series,
                bounds,
            },
        })
    }

    /// Writes the checkpoint atomically: a kill at any moment leaves the previous file whole.
    pub fn write(&self, path: &Path) -> Result<(), CheckpointError> {
        crate::output::atomic::write_bytes_atomic(path, &self.to_bytes())?;
        Ok(())
    }

    /// Reads a checkpoint file.
    pub fn read(path: &Path) -> Result<Checkpoint, CheckpointError> {
        let bytes = std::fs::read(path).map_err(|e| {
            std::io::Error::new(
                e.kind(),
                format!("cannot read the checkpoint {}: {e}", path.display()),
            )
        })?;
        Self::from_bytes(&bytes, &path.display().to_string())
    }
}

/// A hash of every particle's state (in query order, all bits) and the clock, for comparing runs.
pub fn state_hash(world: &mut World) -> u64 {
    let mut w = Writer(Vec::new());
    let clock = *world.resource::<SimClock>();
    w.u64(clock.step);
    w.f64(clock.time);
    let mut q = world.query::<(
        &Kind,
        &Position,
        &Velocity,
        &Density,
        &Pressure,
        &Mass,
        &FreeSurface,
    )>();
    for (k, x, v, rho, p, m, fs) in q.iter(world) {
        w.u8(k.code());
        w.vec2(x.0);
        w.vec2(v.0);
        w.f64(rho.0);
        w.f64(p.0);
        w.f64(m.0);
        w.u8(fs.0 as u8);
    }
    fnv1a(&w.0)
}
