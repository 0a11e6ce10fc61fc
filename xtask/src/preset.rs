//! `cargo xtask preset NAME`: prints an experiment of SPEC §6 as TOML, in exactly the format that
//! `cargo xtask run --config` reads, so that a user starts from a preset and edits it (SPEC §7).

use clap::Args;
use fqi::{ExperimentConfig, PRESET_NAMES};

use crate::Failure;

/// Arguments of `cargo xtask preset`.
#[derive(Debug, Args)]
pub(crate) struct PresetArgs {
    /// The experiment (mc-50, mc-150, acrobot, acrobot-large, acrobot-reset).
    #[arg(value_parser = clap::builder::PossibleValuesParser::new(PRESET_NAMES))]
    name: String,
}

/// Runs the task: prints the preset's TOML to standard output.
pub(crate) fn run(args: &PresetArgs) -> Result<(), Failure> {
    let text = preset_toml(&args.name)?;
    #[allow(clippy::print_stdout)]
    {
        print!("{text}");
    }
    Ok(())
}

/// The TOML text of the preset `name`.
fn preset_toml(name: &str) -> Result<String, Failure> {
    let preset = ExperimentConfig::preset(name).map_err(Failure::input)?;
    preset.to_toml().map_err(|e| Failure {
        code: 1,
        message: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_prints_what_run_reads() {
        for name in PRESET_NAMES {
            let text = preset_toml(name).unwrap();
            let back = ExperimentConfig::from_toml(&text).unwrap();
            assert_eq!(back, ExperimentConfig::preset(name).unwrap());
            assert!(back.check().is_ok(), "{name}");
        }
        assert_eq!(preset_toml("mc-51").unwrap_err().code, 2);
    }
}
