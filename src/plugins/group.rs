//! The built-in physics as a plugin group, whose members a program can leave out or replace.

use crate::numerics::kernels::Kernel;
use crate::numerics::pair_term::PairTerm;
use crate::plugins::api::SphPlugin;
use crate::plugins::{
    density::DensityPlugin, free_surface::FreeSurfacePlugin, gauges::GaugesPlugin,
    ghosts::GhostsPlugin, health::HealthPlugin, integrator::IntegratorPlugin,
    kernel_correction::KernelCorrectionPlugin, momentum::MomentumPlugin,
    neighbours::NeighboursPlugin, obstacles::ObstaclesPlugin, periodic::PeriodicPlugin,
    settling::SettlingPlugin, shifting::ShiftingPlugin, summation::SummationPlugin,
    writeback::WritebackPlugin,
};

/// An ordered list of plugins; systems of one set run in the order their plugins add them.
#[derive(Default)]
pub struct PluginGroup {
    /// The members, in build order.
    pub plugins: Vec<Box<dyn SphPlugin>>,
}

impl PluginGroup {
    /// Adds a plugin at the end.
    pub fn with(mut self, plugin: impl SphPlugin + 'static) -> Self {
        self.plugins.push(Box::new(plugin));
        self
    }

    /// Leaves out the member named `name`; false if there is none.
    pub fn disable(&mut self, name: &str) -> bool {
        let n = self.plugins.len();
        self.plugins.retain(|p| p.name() != name);
        self.plugins.len() < n
    }

    /// Puts `plugin` in the place of the member named `name`; gives it back if there is none.
    pub fn replace(
        &mut self,
        name: &str,
        plugin: Box<dyn SphPlugin>,
    ) -> Result<(), Box<dyn SphPlugin>> {
        match self.plugins.iter().position(|p| p.name() == name) {
            Some(i) => {
                self.plugins[i] = plugin;
                Ok(())
            }
            None => Err(plugin),
        }
    }

    /// The members' names, in order.
    pub fn names(&self) -> Vec<&'static str> {
        self.plugins.iter().map(|p| p.name()).collect()
    }
}

/// The built-in physics for kernel `K`, with `extra` pair terms in the interaction loop:
/// neighbours, density, summation (skipped unless the scene sums density), ghosts, free
/// surface, momentum, kernel correction, integrator, settling (skipped unless the scene settles),
/// health,
/// writeback, periodic, obstacles, gauges (these three build nothing for a scene without them),
/// shifting and the transport velocity (registered always, skipped unless the scene asks).
pub fn builtin_plugins<K: Kernel, X: PairTerm>(extra: X) -> PluginGroup {
    PluginGroup::default()
        .with(NeighboursPlugin)
        .with(DensityPlugin)
        .with(SummationPlugin::<K>::default())
        .with(GhostsPlugin::<K>::default())
        .with(FreeSurfacePlugin)
        .with(MomentumPlugin::<K, X>::new(extra))
        .with(KernelCorrectionPlugin::<K>::default())
        .with(IntegratorPlugin)
        .with(SettlingPlugin)
        .with(HealthPlugin)
        .with(WritebackPlugin)
        .with(PeriodicPlugin)
        .with(ObstaclesPlugin)
        .with(GaugesPlugin)
        .with(ShiftingPlugin::<K>::default())
}
