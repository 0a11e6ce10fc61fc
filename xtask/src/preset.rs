//! `cargo xtask preset NAME`: prints an experiment of model.md §6 as commented TOML, the format
//! that `cargo xtask run --config` reads (`fqi_paper::preset`).

use clap::Args;
use fqi::PRESET_NAMES;
use fqi_paper::PaperError;
use fqi_paper::experiments::ERNST_CAR;

/// Arguments of `cargo xtask preset`.
#[derive(Debug, Args)]
pub(crate) struct PresetArgs {
    /// The experiment (mc-50, mc-150, acrobot, acrobot-large, acrobot-reset, ernst-car-100,
    /// ernst-car-300, ernst-car-1000).
    #[arg(value_parser = clap::builder::PossibleValuesParser::new(PRESET_NAMES.iter().chain(&ERNST_CAR)))]
    name: String,
}

/// Runs the task: prints the preset's TOML to standard output.
#[allow(clippy::print_stdout)]
pub(crate) fn run(args: &PresetArgs) -> Result<(), PaperError> {
    let text = fqi_paper::preset::preset_toml(&args.name)?;
    print!("{text}");
    Ok(())
}
