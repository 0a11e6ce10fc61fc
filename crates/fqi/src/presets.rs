//! The five experiments of model.md §6 as named presets.
//!
//! A preset is data: print it with [`ExperimentConfig::to_toml`], edit it, read it back with
//! [`ExperimentConfig::from_toml`]. Common to all (the paper's §IV): resolution 10 in every state
//! dimension, one cell per action, γ = 0.98, α = 0.01, 10 duplicates, sweeps in collection order,
//! warm start, evaluation every 10 iterations (25 in `acrobot-large`) on 1000 test episodes.

use fqi_cmac::Order;
use fqi_plants::{AcrobotParams, MountainCarParams};

use crate::config::{
    ExperimentConfig, FqiSettings, LearnerConfig, LearnerKind, Offsets, PlantConfig, ScoreConfig,
    SeedConfig, TilesConfig,
};
use crate::error::FqiError;

/// The ids of the presets, in the order of model.md §6.
pub const PRESET_NAMES: [&str; 5] = [
    "mc-50",
    "mc-150",
    "acrobot",
    "acrobot-large",
    "acrobot-reset",
];

/// The data sizes of the `ernst-car` presets (Ernst et al.'s Table 3): episodes per set.
pub const ERNST_CAR_EPISODES: [u32; 3] = [100, 300, 1000];

/// The master seed of every preset (model.md §5).
const MASTER_SEED: u64 = 2007;

const ALL_FOUR: [LearnerKind; 4] = [
    LearnerKind::Cmac,
    LearnerKind::ACmac,
    LearnerKind::AeCmac,
    LearnerKind::AeCmacExact,
];

fn mountain_car(id: &str, episodes: i64) -> ExperimentConfig {
    ExperimentConfig {
        id: id.to_owned(),
        runs: 20,
        seed: SeedConfig {
            master: MASTER_SEED,
            key: id.to_owned(),
        },
        transitions: None,
        fqi: FqiSettings {
            rounds: 1,
            episodes_per_round: episodes,
            iterations_per_round: 500,
            epsilon: 1.0,
            discount: 0.98,
            n_duplicates: 10,
            order: Order::Sweeps,
            eval_every: 10,
            n_eval_episodes: 1000,
            max_steps_learn: 300,
            max_steps_test: 300,
            score: None,
        },
        plant: PlantConfig::MountainCar(MountainCarParams::paper()),
        tiles: TilesConfig {
            n_grids: 10,
            resolution: 10,
            offsets: Offsets::Displacement,
        },
        learners: ALL_FOUR.map(LearnerConfig::paper).to_vec(),
    }
}

/// The acrobot experiments: the mountain car's settings but for the plant, 20 grids, 10 runs,
/// ε = 0.1 and the step limits.
fn acrobot_base(id: &str, rounds: i64, episodes: i64, iterations: i64) -> ExperimentConfig {
    let mut e = mountain_car(id, episodes);
    e.runs = 10;
    e.fqi.rounds = rounds;
    e.fqi.iterations_per_round = iterations;
    e.fqi.epsilon = 0.1;
    e.fqi.max_steps_learn = 500;
    e.fqi.max_steps_test = 1000;
    e.plant = PlantConfig::Acrobot(AcrobotParams::paper());
    e.tiles.n_grids = 20;
    e
}

impl ExperimentConfig {
    /// `mc-50` (the paper's Figs. 4–7): mountain car, 50 random episodes (ε = 1) in one round,
    /// 500 iterations, 20 runs of CMAC, A-CMAC, AE-CMAC and the exact-mean CMAC; 10 grids,
    /// step limit 300 when learning and testing. The paper reports about 6,200 transitions.
    pub fn mc_50() -> Self {
        mountain_car("mc-50", 50)
    }

    /// `mc-150` (Figs. 8–11): as `mc-50` with 150 random episodes (about 18,600 transitions).
    pub fn mc_150() -> Self {
        mountain_car("mc-150", 150)
    }

    /// `acrobot` (Figs. 12–13, Table I): 6 rounds of 100 ε-greedy episodes (ε = 0.1), 100
    /// iterations per round (600 in all), 10 runs of the four learners; 20 grids, step limits
    /// 500 when learning and 1000 when testing.
    pub fn acrobot() -> Self {
        acrobot_base("acrobot", 6, 100, 100)
    }

    /// `acrobot-large` (Figs. 14–15): 3 rounds of 500 episodes, 500 iterations per round,
    /// evaluation every 25 iterations, CMAC and A-CMAC. The paper reports about 242,720
    /// transitions and about 55 steps for the A-CMAC.
    pub fn acrobot_large() -> Self {
        let mut e = acrobot_base("acrobot-large", 3, 500, 500);
        e.fqi.eval_every = 25;
        e.learners = [LearnerKind::Cmac, LearnerKind::ACmac]
            .map(LearnerConfig::paper)
            .to_vec();
        e
    }

    /// `acrobot-reset` (Fig. 16): the `acrobot` setting with the CMAC's weights reset before
    /// every iteration, against the A-CMAC. Its seed key is `acrobot`, so its A-CMAC runs are
    /// exactly `acrobot`'s (same run configuration, same `config_hash`).
    pub fn acrobot_reset() -> Self {
        let mut e = acrobot_base("acrobot-reset", 6, 100, 100);
        e.seed.key = "acrobot".to_owned();
        let mut reset = LearnerConfig::paper(LearnerKind::Cmac);
        reset.weight_reset = true;
        e.learners = vec![reset, LearnerConfig::paper(LearnerKind::ACmac)];
        e
    }

    /// `ernst-car-<episodes>` (model.md §6.4): Ernst, Geurts & Wehenkel's (2005) car on the hill
    /// and protocol. `episodes` random episodes (ε = 1) from (−0.5, 0), each until it ends, in one
    /// round; 50 iterations with γ = 0.95; the score J of model.md §5.12 on the 17 × 17 grid
    /// every 5 iterations, test episodes of at most 1,000 steps; 10 runs (independent sets) of
    /// Extra-Trees, totally randomized trees (structure frozen) and the four CMAC learners with
    /// the `mc-50` layout over Ernst et al.'s box (10 grids, 10 cells per dimension, α = 0.01,
    /// 10 duplicates, sweeps).
    pub fn ernst_car(episodes: u32) -> Self {
        let id = format!("ernst-car-{episodes}");
        let mut e = mountain_car(&id, i64::from(episodes));
        e.runs = 10;
        e.fqi.iterations_per_round = 50;
        e.fqi.discount = 0.95;
        e.fqi.eval_every = 5;
        e.fqi.n_eval_episodes = 17 * 17;
        e.fqi.max_steps_learn = 10_000;
        e.fqi.max_steps_test = 1000;
        e.fqi.score = Some(ScoreConfig { grid: 17 });
        e.plant = PlantConfig::MountainCar(MountainCarParams::ernst());
        let trees = [LearnerKind::ExtraTrees, LearnerKind::TotallyRandomizedTrees];
        e.learners = trees.map(|k| LearnerConfig::ernst_trees(k, 2)).to_vec();
        e.learners.extend(ALL_FOUR.map(LearnerConfig::paper));
        e
    }

    /// The preset of id `name`: one of [`PRESET_NAMES`], or `ernst-car-<n>` for n in
    /// [`ERNST_CAR_EPISODES`].
    ///
    /// # Errors
    /// [`FqiError::UnknownName`] for any other name.
    pub fn preset(name: &str) -> Result<Self, FqiError> {
        let ernst = name
            .strip_prefix("ernst-car-")
            .and_then(|n| n.parse::<u32>().ok())
            .filter(|n| ERNST_CAR_EPISODES.contains(n));
        match name {
            "mc-50" => Ok(Self::mc_50()),
            "mc-150" => Ok(Self::mc_150()),
            "acrobot" => Ok(Self::acrobot()),
            "acrobot-large" => Ok(Self::acrobot_large()),
            "acrobot-reset" => Ok(Self::acrobot_reset()),
            _ if ernst.is_some() => Ok(Self::ernst_car(ernst.unwrap_or_default())),
            _ => Err(FqiError::UnknownName {
                what: "experiment",
                name: name.to_owned(),
                expected: format!(
                    "{}, {}",
                    PRESET_NAMES.join(", "),
                    ERNST_CAR_EPISODES
                        .map(|n| format!("ernst-car-{n}"))
                        .join(", ")
                ),
            }),
        }
    }
}
