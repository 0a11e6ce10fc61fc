//! The readings of the paper's open choices (`reproduce --ablations`, model.md §6.2), each a
//! reproduction tree `OUT/ablations/<name>/` with the default layout and the base experiment ids.
//!
//! A reading is applied per learner, to its run configuration: a learner it does not affect keeps
//! its configuration and `config_hash`, so its run is one job shared with the default tree. The
//! seed key stays the base experiment's (common random numbers).

use fqi::{Experiment, LearnerKind, Offsets, Order, PlantConfig, RunConfig, ValidRunConfig};
use fqi_cmac::LmsStep;
use fqi_plants::Integrator;

use crate::PaperError;

/// One reading of the open choices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reading {
    /// the readings of model.md: `OUT/` itself.
    Default,
    /// Each pattern `n_duplicates` times in a row.
    OrderConsecutive,
    /// One seeded shuffle of TF per iteration.
    OrderShuffled,
    /// Every grid shifted along the diagonal.
    OffsetsUniform,
    /// Seeded random grid offsets.
    OffsetsRandom,
    /// The AE-CMAC read as exact means: judged on the `aecmac-exact` runs, no runs of its own.
    AecmacExactMeans,
    /// Acrobot start states that are goal states are drawn again.
    RedrawGoalStarts,
    /// The mountain car integrated with plain RK4 across x = 0.
    McPlainRk4,
    /// The LMS step α/m instead of α per active weight.
    LmsNormalized,
}

/// Every reading, `default` first: the rows of the report's tables.
pub const READINGS: [Reading; 9] = [
    Reading::Default,
    Reading::OrderConsecutive,
    Reading::OrderShuffled,
    Reading::OffsetsUniform,
    Reading::OffsetsRandom,
    Reading::AecmacExactMeans,
    Reading::RedrawGoalStarts,
    Reading::McPlainRk4,
    Reading::LmsNormalized,
];

/// The directory under `OUT/` that holds the readings' trees.
pub const ABLATIONS_DIR: &str = "ablations";

const ALL: &[&str] = &crate::experiments::EXPERIMENTS;
const MOUNTAIN_CAR: &[&str] = &["mc-50", "mc-150"];
const ACROBOT: &[&str] = &["acrobot", "acrobot-large", "acrobot-reset"];
const WITH_AECMAC: &[&str] = &["mc-50", "mc-150", "acrobot"];

impl Reading {
    /// The reading's name (the directory `OUT/ablations/<name>`).
    pub fn name(self) -> &'static str {
        match self {
            Reading::Default => "default",
            Reading::OrderConsecutive => "order-consecutive",
            Reading::OrderShuffled => "order-shuffled",
            Reading::OffsetsUniform => "offsets-uniform",
            Reading::OffsetsRandom => "offsets-random",
            Reading::AecmacExactMeans => "aecmac-exact-means",
            Reading::RedrawGoalStarts => "redraw-goal-starts",
            Reading::McPlainRk4 => "mc-plain-rk4",
            Reading::LmsNormalized => "lms-normalized",
        }
    }

    /// What the reading changes, in a few words, for the report.
    pub fn what(self) -> &'static str {
        match self {
            Reading::Default => "the readings of model.md",
            Reading::OrderConsecutive => "`fqi.order = \"consecutive\"` (all but aecmac-exact)",
            Reading::OrderShuffled => "`fqi.order = \"shuffled\"` (all but aecmac-exact)",
            Reading::OffsetsUniform => "`tiles.offsets = \"uniform\"`",
            Reading::OffsetsRandom => "`tiles.offsets = \"random\"`",
            Reading::AecmacExactMeans => {
                "the AE-CMAC as exact means: the aecmac-exact runs play the AE-CMAC (no new runs)"
            }
            Reading::RedrawGoalStarts => "acrobot `plant.redraw_goal_starts = true`",
            Reading::McPlainRk4 => "mountain car `plant.integrator = \"plain-rk4\"`",
            Reading::LmsNormalized => "`learner.lms_step = \"normalized\"` (cmac, cmac-reset)",
        }
    }

    /// The experiments the reading applies to.
    pub fn experiments(self) -> &'static [&'static str] {
        match self {
            Reading::AecmacExactMeans => WITH_AECMAC,
            Reading::RedrawGoalStarts => ACROBOT,
            Reading::McPlainRk4 => MOUNTAIN_CAR,
            _ => ALL,
        }
    }

    /// Whether the reading applies to `experiment`.
    pub fn applies_to(self, experiment: &str) -> bool {
        self.experiments().contains(&experiment)
    }

    /// The reading's tree relative to `OUT/` (`ablations/<name>`); `None` for the default
    /// (`OUT/` itself) and for `aecmac-exact-means` (no runs of its own).
    pub fn tree(self) -> Option<String> {
        match self {
            Reading::Default | Reading::AecmacExactMeans => None,
            r => Some(format!("{ABLATIONS_DIR}/{}", r.name())),
        }
    }

    /// The reading's run configuration of `config`, or `None` if the reading does not affect
    /// this learner on this plant (its run configuration stays the default's).
    pub fn apply(self, config: &RunConfig) -> Option<RunConfig> {
        let mut c = config.clone();
        let kind = c.learner.kind;
        match self {
            Reading::Default | Reading::AecmacExactMeans => return None,
            Reading::OrderConsecutive | Reading::OrderShuffled
                if kind == LearnerKind::AeCmacExact =>
            {
                return None;
            }
            Reading::OrderConsecutive => c.fqi.order = Order::Consecutive,
            Reading::OrderShuffled => c.fqi.order = Order::Shuffled,
            Reading::OffsetsUniform => c.tiles.offsets = Offsets::Uniform,
            Reading::OffsetsRandom => c.tiles.offsets = Offsets::Random,
            Reading::RedrawGoalStarts => match &mut c.plant {
                PlantConfig::Acrobot(p) => p.redraw_goal_starts = true,
                _ => return None,
            },
            Reading::McPlainRk4 => match &mut c.plant {
                PlantConfig::MountainCar(p) => p.integrator = Integrator::PlainRk4,
                _ => return None,
            },
            Reading::LmsNormalized if kind != LearnerKind::Cmac => return None,
            Reading::LmsNormalized => c.learner.lms_step = LmsStep::Normalized,
        }
        (c != *config).then_some(c)
    }

    /// The reading's run configuration of each learner of `experiment`, by learner name: the
    /// transformed and checked one where the reading affects the learner, else the default's.
    ///
    /// # Errors
    /// [`PaperError::Input`] if a transformed configuration fails its check (it names the field).
    pub fn run_configs(
        self,
        experiment: &Experiment,
    ) -> Result<Vec<(String, ValidRunConfig)>, PaperError> {
        experiment
            .run_configs()
            .iter()
            .map(|config| {
                let name = config.config().learner.name();
                let checked = match self.apply(config.config()) {
                    None => config.clone(),
                    Some(changed) => changed.check().map_err(|e| {
                        let (reading, id) = (self.name(), experiment.id());
                        PaperError::input(format!("reading {reading} of {id} {name}: {e}"))
                    })?,
                };
                Ok((name, checked))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use fqi::ExperimentConfig;

    use super::*;

    fn preset(name: &str) -> Experiment {
        ExperimentConfig::preset(name).unwrap().check().unwrap()
    }

    /// Every field path whose value differs between two run configurations, as JSON.
    fn changed_fields(a: &RunConfig, b: &RunConfig) -> Vec<String> {
        fn walk(a: &serde_json::Value, b: &serde_json::Value, at: &str, out: &mut Vec<String>) {
            match (a, b) {
                (serde_json::Value::Object(x), serde_json::Value::Object(y)) => {
                    let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
                    keys.sort();
                    keys.dedup();
                    for k in keys {
                        let null = serde_json::Value::Null;
                        let path = if at.is_empty() {
                            k.clone()
                        } else {
                            format!("{at}.{k}")
                        };
                        walk(
                            x.get(k).unwrap_or(&null),
                            y.get(k).unwrap_or(&null),
                            &path,
                            out,
                        );
                    }
                }
                _ if a != b => out.push(at.to_owned()),
                _ => {}
            }
        }
        let mut out = Vec::new();
        walk(
            &serde_json::to_value(a).unwrap(),
            &serde_json::to_value(b).unwrap(),
            "",
            &mut out,
        );
        out
    }

    /// The reading's effect on each learner of `experiment`: the changed fields (empty: the
    /// default's configuration, with the default's hash).
    #[track_caller]
    fn check(reading: Reading, experiment: &str, expected: &[(&str, &[&str])]) {
        let e = preset(experiment);
        let configs = reading.run_configs(&e).unwrap();
        assert_eq!(configs.len(), expected.len(), "{experiment}");
        for ((name, config), (base, (want_name, want_fields))) in
            configs.iter().zip(e.run_configs().iter().zip(expected))
        {
            assert_eq!(name, want_name);
            let fields = changed_fields(base.config(), config.config());
            assert_eq!(
                &fields,
                want_fields,
                "{} {experiment} {name}",
                reading.name()
            );
            // The hash changes exactly when the configuration does; the seed key never changes.
            let same_hash = base.config_hash(0) == config.config_hash(0);
            assert_eq!(same_hash, want_fields.is_empty(), "{name}");
            assert_eq!(config.config().seed, base.config().seed);
        }
    }

    const ORDER: &[&str] = &["fqi.order"];
    const OFFSETS: &[&str] = &["tiles.offsets"];
    const NONE: &[&str] = &[];

    #[test]
    fn order_readings_leave_the_exact_mean_cmac_alone() {
        for reading in [Reading::OrderConsecutive, Reading::OrderShuffled] {
            let four = [
                ("cmac", ORDER),
                ("acmac", ORDER),
                ("aecmac", ORDER),
                ("aecmac-exact", NONE),
            ];
            check(reading, "mc-50", &four);
            check(reading, "acrobot", &four);
            check(
                reading,
                "acrobot-reset",
                &[("cmac-reset", ORDER), ("acmac", ORDER)],
            );
        }
        let e = preset("mc-50");
        let shuffled = Reading::OrderShuffled.run_configs(&e).unwrap();
        assert_eq!(shuffled[0].1.config().fqi.order, Order::Shuffled);
        let consecutive = Reading::OrderConsecutive.run_configs(&e).unwrap();
        assert_eq!(consecutive[1].1.config().fqi.order, Order::Consecutive);
    }

    #[test]
    fn offsets_readings_change_every_learner() {
        for reading in [Reading::OffsetsUniform, Reading::OffsetsRandom] {
            check(
                reading,
                "acrobot-large",
                &[("cmac", OFFSETS), ("acmac", OFFSETS)],
            );
            check(
                reading,
                "mc-150",
                &[
                    ("cmac", OFFSETS),
                    ("acmac", OFFSETS),
                    ("aecmac", OFFSETS),
                    ("aecmac-exact", OFFSETS),
                ],
            );
        }
        let e = preset("mc-50");
        let random = Reading::OffsetsRandom.run_configs(&e).unwrap();
        assert_eq!(random[3].1.config().tiles.offsets, Offsets::Random);
    }

    #[test]
    fn plant_readings_change_their_plant_only() {
        let redraw: &[&str] = &["plant.redraw_goal_starts"];
        check(
            Reading::RedrawGoalStarts,
            "acrobot-reset",
            &[("cmac-reset", redraw), ("acmac", redraw)],
        );
        // The mountain car has no goal starts to redraw; the acrobot has no integrator field.
        check(
            Reading::RedrawGoalStarts,
            "mc-50",
            &[
                ("cmac", NONE),
                ("acmac", NONE),
                ("aecmac", NONE),
                ("aecmac-exact", NONE),
            ],
        );
        check(
            Reading::McPlainRk4,
            "acrobot-large",
            &[("cmac", NONE), ("acmac", NONE)],
        );
        // `integrator` is omitted from the default's JSON, so it appears only in the reading's.
        let rk4: &[&str] = &["plant.integrator"];
        check(
            Reading::McPlainRk4,
            "mc-50",
            &[
                ("cmac", rk4),
                ("acmac", rk4),
                ("aecmac", rk4),
                ("aecmac-exact", rk4),
            ],
        );
        let json = serde_json::to_value(preset("mc-50").run_configs()[0].config()).unwrap();
        assert!(json["plant"].get("integrator").is_none(), "{json}");
        let changed = Reading::McPlainRk4
            .apply(preset("mc-50").run_configs()[0].config())
            .unwrap();
        let json = serde_json::to_value(&changed).unwrap();
        assert_eq!(json["plant"]["integrator"], "plain-rk4");
    }

    #[test]
    fn lms_normalized_changes_the_lms_learners_only() {
        let lms: &[&str] = &["learner.lms_step"];
        check(
            Reading::LmsNormalized,
            "acrobot",
            &[
                ("cmac", lms),
                ("acmac", NONE),
                ("aecmac", NONE),
                ("aecmac-exact", NONE),
            ],
        );
        check(
            Reading::LmsNormalized,
            "acrobot-reset",
            &[("cmac-reset", lms), ("acmac", NONE)],
        );
    }

    #[test]
    fn default_and_exact_means_change_nothing() {
        for reading in [Reading::Default, Reading::AecmacExactMeans] {
            check(reading, "acrobot-large", &[("cmac", NONE), ("acmac", NONE)]);
            assert_eq!(reading.tree(), None);
        }
    }

    #[test]
    fn names_trees_and_experiments() {
        let names: Vec<&str> = READINGS.iter().map(|r| r.name()).collect();
        assert_eq!(
            names,
            [
                "default",
                "order-consecutive",
                "order-shuffled",
                "offsets-uniform",
                "offsets-random",
                "aecmac-exact-means",
                "redraw-goal-starts",
                "mc-plain-rk4",
                "lms-normalized"
            ]
        );
        assert_eq!(
            Reading::OrderShuffled.tree().as_deref(),
            Some("ablations/order-shuffled")
        );
        assert!(Reading::McPlainRk4.applies_to("mc-150"));
        assert!(!Reading::McPlainRk4.applies_to("acrobot"));
        assert!(!Reading::RedrawGoalStarts.applies_to("mc-50"));
        assert!(Reading::LmsNormalized.applies_to("acrobot-reset"));
        assert!(!Reading::AecmacExactMeans.applies_to("acrobot-large"));
    }
}
