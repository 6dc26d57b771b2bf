//! `SphApp`: the builder a program's `main` calls. It resolves the scene's kernel to a type,
//! builds the world with the built-in plugin group and the program's own plugins, kernels and
//! pair terms, and (through `run_cli`, in the CLI layer) gives them the whole program: scene
//! loading with `--set`, `--plan`, every output, health checks, checkpoints, Ctrl-C.
//!
//! ```no_run
//! use sph_ecs::app::sph_app::SphApp;
//! std::process::exit(SphApp::new().run_cli());
//! ```

use bevy_ecs::prelude::*;
use std::marker::PhantomData;
use std::sync::Arc;

use crate::app::install::create_schedules;
use crate::app::setup::build_base;
use crate::app::state::{ParticleState, StateField};
use crate::numerics::kernels::{BuiltinKernels, Kernel, KernelList, KernelVisitor, kernel_name};
use crate::numerics::pair_term::PairTerm;
use crate::plugins::api::{BuildingPlugin, SphPlugin};
use crate::plugins::group::{PluginGroup, builtin_plugins};
use crate::scene::{Boundary, Scene};

/// Why a world could not be built for a scene.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AppError {
    /// The scene names a kernel this program does not have.
    #[error("the scene's kernel `{name}` is not one this program has (it has: {known})")]
    UnknownKernel {
        /// The name asked for.
        name: String,
        /// The names the program has, comma-separated.
        known: String,
    },
    /// The walls are thinner than the kernel's support (the scene checks only against 2h).
    #[error(
        "the kernel `{kernel}` reaches {support:.2} l0, so the walls need at least {need} layers of particles (`boundary` has {layers})"
    )]
    WallsTooThin {
        /// The kernel's name.
        kernel: &'static str,
        /// Its support in spacings.
        support: f64,
        /// Layers needed.
        need: u32,
        /// Layers the scene has.
        layers: u32,
    },
    /// A plugin to leave out or replace is not in the built-in group.
    #[error("no built-in plugin is named `{0}` (they are: {1})")]
    UnknownPlugin(String, String),
}

/// Builds a simulation's world from a scene: what the driver and checkpoints need of an app.
pub trait WorldFactory: Send + Sync {
    /// The world of `scene`, particles, resources, schedules and systems.
    fn build_world(&self, scene: &Scene) -> Result<World, AppError>;
    /// The per-particle state checkpoints save.
    fn particle_state(&self) -> &ParticleState;
}

/// A world builder for one app type.
type BuildFn<Ks, X> = fn(&SphApp<Ks, X>, &Scene) -> Result<World, AppError>;

/// A change to the built-in plugin group.
enum GroupEdit {
    Disable(&'static str),
    Replace(&'static str, Arc<dyn SphPlugin>),
}

/// A shared plugin, so one app can build many worlds (a run, a resumed run, a test).
struct Shared(Arc<dyn SphPlugin>);

impl SphPlugin for Shared {
    fn name(&self) -> &'static str {
        self.0.name()
    }
    fn build(&self, world: &mut World) {
        self.0.build(world)
    }
}

/// The application builder: built-in physics, plus a program's kernels `Ks`, pair terms `X`
/// and plugins.
pub struct SphApp<Ks: KernelList = BuiltinKernels, X: PairTerm = ()> {
    /// [`build_world_with`] for these `Ks` and `X`, taken where the type is made: the built-in
    /// app's (every physics type combination) is compiled once, in this library, instead of again
    /// in each program and test that only adds plugins.
    build: BuildFn<Ks, X>,
    extra: X,
    plugins: Vec<Arc<dyn SphPlugin>>,
    edits: Vec<GroupEdit>,
    state: ParticleState,
    kernels: PhantomData<fn() -> Ks>,
}

impl Default for SphApp {
    fn default() -> Self {
        SphApp::new()
    }
}

impl SphApp {
    /// The built-in physics and kernels, no additions.
    pub fn new() -> Self {
        SphApp {
            build: build_world_with::<BuiltinKernels, ()>,
            extra: (),
            plugins: Vec::new(),
            edits: Vec::new(),
            state: ParticleState::builtin(),
            kernels: PhantomData,
        }
    }
}

impl<Ks: KernelList, X: PairTerm> SphApp<Ks, X> {
    /// Adds plugins, built after the built-in ones in the order given.
    pub fn add_plugins(mut self, plugins: impl IntoPlugins) -> Self {
        plugins.into_plugins(&mut self.plugins);
        self
    }

    /// Leaves the built-in plugin `name` out (e.g. `"free surface"`).
    pub fn disable_plugin(mut self, name: &'static str) -> Self {
        self.edits.push(GroupEdit::Disable(name));
        self
    }

    /// Puts `plugin` in the place of the built-in plugin `name`.
    pub fn replace_plugin(mut self, name: &'static str, plugin: impl SphPlugin + 'static) -> Self {
        self.edits.push(GroupEdit::Replace(name, Arc::new(plugin)));
        self
    }

    /// Adds a kernel a scene can name with `kernel: Named("<K::NAME>")`.
    pub fn add_kernel<K: Kernel>(self) -> SphApp<(K, Ks), X> {
        SphApp {
            build: build_world_with::<(K, Ks), X>,
            extra: self.extra,
            plugins: self.plugins,
            edits: self.edits,
            state: self.state,
            kernels: PhantomData,
        }
    }

    /// Adds a pair term to the interaction loop, after the built-in terms and earlier additions.
    pub fn add_pair_term<T: PairTerm>(self, term: T) -> SphApp<Ks, (X, T)> {
        SphApp {
            build: build_world_with::<Ks, (X, T)>,
            extra: (self.extra, term),
            plugins: self.plugins,
            edits: self.edits,
            state: self.state,
            kernels: PhantomData,
        }
    }

    /// Declares a per-particle component of the program's own: gathered, checkpointed and
    /// restored with the built-in state.
    pub fn add_particle_state<C: StateField + Copy + Default>(mut self) -> Self {
        self.state.add::<C>();
        self
    }

    /// The built-in group with this app's edits applied.
    fn group<K: Kernel>(&self) -> Result<PluginGroup, AppError> {
        let mut group = builtin_plugins::<K, X>(self.extra.clone());
        let names = || group_names::<K, X>(&self.extra);
        for e in &self.edits {
            match e {
                GroupEdit::Disable(n) => {
                    if !group.disable(n) {
                        return Err(AppError::UnknownPlugin(n.to_string(), names()));
                    }
                }
                GroupEdit::Replace(n, p) => {
                    if group.replace(n, Box::new(Shared(p.clone()))).is_err() {
                        return Err(AppError::UnknownPlugin(n.to_string(), names()));
                    }
                }
            }
        }
        Ok(group)
    }
}

fn group_names<K: Kernel, X: PairTerm>(extra: &X) -> String {
    builtin_plugins::<K, X>(extra.clone()).names().join(", ")
}

/// Builds the world once the kernel type is known.
struct Build<'a, Ks: KernelList, X: PairTerm> {
    app: &'a SphApp<Ks, X>,
    scene: &'a Scene,
}

impl<Ks: KernelList, X: PairTerm> KernelVisitor for Build<'_, Ks, X> {
    type Out = Result<World, AppError>;
    fn visit<K: Kernel>(self) -> Self::Out {
        check_walls::<K>(self.scene)?;
        let group = self.app.group::<K>()?;
        let mut world = build_base::<K>(self.scene);
        create_schedules(&mut world);
        let user = self.app.plugins.iter().map(|p| p.as_ref());
        for p in group.plugins.iter().map(|p| p.as_ref()).chain(user) {
            world.insert_resource(BuildingPlugin(p.name(), p.array_level()));
            p.build(&mut world);
        }
        world.insert_resource(BuildingPlugin("particle state", false));
        self.app.state.install(&mut world);
        world.remove_resource::<BuildingPlugin>();
        Ok(world)
    }
}

/// Refuses walls thinner than the kernel's support, which would cut the wall sum short.
fn check_walls<K: Kernel>(scene: &Scene) -> Result<(), AppError> {
    let layers = scene.boundary.layers();
    let support = K::new(scene.h()).support() / scene.spacing;
    // Ghost rows count the wall line itself; the scene's own check asks ceil(2h/l0) rows.
    let need = (support - 1e-9).ceil() as u32
        + u32::from(matches!(scene.boundary, Boundary::GhostRows(_)));
    if layers == 0 || layers >= need {
        return Ok(());
    }
    Err(AppError::WallsTooThin {
        kernel: K::NAME,
        support,
        need,
        layers,
    })
}

/// The world of `scene` built by `app`: resolves the scene's kernel among `Ks`.
fn build_world_with<Ks: KernelList, X: PairTerm>(
    app: &SphApp<Ks, X>,
    scene: &Scene,
) -> Result<World, AppError> {
    let name = kernel_name(&scene.kernel);
    Ks::visit_named(name, Build { app, scene }).unwrap_or_else(|_| {
        Err(AppError::UnknownKernel {
            name: name.to_string(),
            known: Ks::names().join(", "),
        })
    })
}

impl<Ks: KernelList, X: PairTerm> WorldFactory for SphApp<Ks, X> {
    fn build_world(&self, scene: &Scene) -> Result<World, AppError> {
        (self.build)(self, scene)
    }

    fn particle_state(&self) -> &ParticleState {
        &self.state
    }
}

/// One plugin or several, for [`SphApp::add_plugins`].
pub trait IntoPlugins {
    /// Appends the plugins to `out`.
    fn into_plugins(self, out: &mut Vec<Arc<dyn SphPlugin>>);
}

impl<P: SphPlugin + 'static> IntoPlugins for P {
    fn into_plugins(self, out: &mut Vec<Arc<dyn SphPlugin>>) {
        out.push(Arc::new(self));
    }
}

impl IntoPlugins for PluginGroup {
    fn into_plugins(self, out: &mut Vec<Arc<dyn SphPlugin>>) {
        out.extend(self.plugins.into_iter().map(Arc::from));
    }
}
