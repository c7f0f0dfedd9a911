//! Argument groups and value types the subcommands share, flattened into
//! each (`#[command(flatten)]`), so an option reads and parses the same
//! everywhere.

use std::path::PathBuf;
use wl_model::VehicleModel;

pub use wl_node::args::{ControllerMode, ModeArg};

/// The machine's parameters: a file and the overlays on it.
#[derive(Debug, Clone, clap::Args)]
pub struct Machine {
    /// ROS 2 parameter file with the machine and every node's settings.
    #[arg(long, default_value = "config/iha_machine.yaml")]
    pub params: PathBuf,
    /// Further parameter files whose values override `--params` (repeatable;
    /// later wins), e.g. the variants in config/appendix_c/ or config/fuel/.
    #[arg(long)]
    pub overlay: Vec<PathBuf>,
    /// Vehicle model, overriding the scenario and the parameter file.
    #[arg(long)]
    pub model: Option<ModelArg>,
}

impl Machine {
    /// The `--model` override.
    pub fn model(&self) -> Option<VehicleModel> {
        self.model.map(|m| m.0)
    }
}

/// A vehicle model on a command line, by its name in parameter files
/// ([`VehicleModel::name`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ModelArg(pub VehicleModel);

impl clap::ValueEnum for ModelArg {
    fn value_variants<'a>() -> &'a [Self] {
        const ALL: [ModelArg; 2] = [
            ModelArg(VehicleModel::ALL[0]),
            ModelArg(VehicleModel::ALL[1]),
        ];
        &ALL
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.0.name()))
    }
}

/// The optimiser's engine-speed strategy on a command line, by its name in
/// parameter files (`power_optimizer.strategy`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StrategyArg(pub wl_control::optimizer::Strategy);

impl StrategyArg {
    /// The name parameter files give it.
    pub fn name(self) -> &'static str {
        use wl_control::optimizer::Strategy;
        match self.0 {
            Strategy::LowestRpm => "lowest_rpm",
            Strategy::MinFuel => "min_fuel",
        }
    }
}

impl clap::ValueEnum for StrategyArg {
    fn value_variants<'a>() -> &'a [Self] {
        use wl_control::optimizer::Strategy;
        const ALL: [StrategyArg; 2] = [
            StrategyArg(Strategy::LowestRpm),
            StrategyArg(Strategy::MinFuel),
        ];
        &ALL
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.name()))
    }
}
