//! `cargo xtask bench [--json] [--quick]`: the performance figures of model.md §8, measured in one
//! process.
//!
//! Every figure is the median over `--repetitions` (default 5) of the thread's CPU time
//! ([`clock`]), each repetition at least 0.3 s long; the median describes what a run meets under
//! load, where a minimum reports one quiet moment. Compared figures (a pass and its plain rule,
//! batched and one-at-a-time stepping) are measured round-robin in the same repetitions, so that
//! their ratio holds. The problems: the mc-150 CMAC and A-CMAC runs (P2, from scratch); the
//! learners' fit and target passes at acrobot size (240,000 transitions of random or swinging
//! episodes, 20 grids) and mountain-car size (18,600, 10 grids) beside `fqi_cmac::rules` (P3); the
//! encoder on 4096 consecutive episode states; the plants one episode after another and the
//! mountain car 1000 episodes at a time through `step_batch` (P5); one Extra-Trees fitted Q
//! iteration on the set of `ernst-car-1000`'s run 0, on one thread. Earlier paths are compared by
//! running the bench of an earlier commit. `--quick` is a smoke test of the plumbing.

use std::hint::black_box;
use std::time::Duration;

use clap::Args;
use fqi::{ExperimentConfig, LearnerKind, ValidRunConfig};
use fqi_cmac::{Learner, LearnerParams, rules};
use fqi_paper::PaperError as Failure;
use fqi_plants::{Acrobot, MountainCar};
use fqi_tiles::LayoutParams;
use serde::Serialize;

mod clock;
mod data;
mod jobs;
mod table;

use clock::{Clock, Job, Plan, measure};
use data::Problem;
use jobs::{acrobot_job, encode_job, mountain_car_batched_job, mountain_car_job};
use table::table;

/// Arguments of `cargo xtask bench`.
#[derive(Debug, Args)]
pub(crate) struct BenchArgs {
    /// Print one JSON object (the figures, the machine and the method) instead of the table.
    #[arg(long)]
    json: bool,
    /// A few seconds: smaller acrobot problems and short repetitions (a smoke test of the
    /// figures, not a measurement against the targets).
    #[arg(long)]
    quick: bool,
    /// Repetitions per figure; each figure is their median (default 5, 2 with --quick).
    #[arg(long)]
    repetitions: Option<usize>,
}

/// Transitions of the acrobot problems (model.md §8 P3's acrobot size).
const ACROBOT_TRANSITIONS: usize = 240_000;
/// Transitions of the acrobot problems with `--quick`.
const ACROBOT_TRANSITIONS_QUICK: usize = 24_000;
/// Transitions of the mountain-car problem (the paper's mc-150 scale).
const MOUNTAIN_CAR_TRANSITIONS: usize = 18_600;
/// Episodes stepped together by the batched mountain car (the evaluation's test episodes).
const LANES: usize = 1000;
/// The discount of the target passes (any value in (0, 1) costs the same).
const DISCOUNT: f64 = 0.98;

/// The figures, in the order of model.md §8 (named as [`table::figures`]), and how they
/// were taken; serialised as one JSON object, the figures first.
#[derive(Debug)]
struct Figures {
    values: Vec<(String, f64)>,
    machine: Machine,
    method: Method,
}

impl Figures {
    /// The figure `name` (NaN if there is none).
    fn get(&self, name: &str) -> f64 {
        self.values
            .iter()
            .find(|(n, _)| *n == name)
            .map_or(f64::NAN, |(_, v)| *v)
    }
}

impl Serialize for Figures {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap as _;
        let mut map = s.serialize_map(Some(self.values.len() + 2))?;
        for (name, value) in &self.values {
            map.serialize_entry(name, value)?;
        }
        map.serialize_entry("machine", &self.machine)?;
        map.serialize_entry("method", &self.method)?;
        map.end()
    }
}

/// The machine the figures were taken on.
#[derive(Debug, Serialize)]
struct Machine {
    /// Logical cores the process may use.
    cores: usize,
    /// `model name` of /proc/cpuinfo ("unknown" where it is missing).
    cpu_model: String,
    /// Whether the CPU has AVX2 (the batched mountain car's fast path).
    avx2: bool,
}

/// How the figures were taken.
#[derive(Debug, Serialize)]
struct Method {
    clock: &'static str,
    statistic: &'static str,
    repetitions: usize,
    min_repetition_seconds: f64,
    quick: bool,
    acrobot_transitions: usize,
    mountain_car_transitions: usize,
    n_duplicates: u32,
    /// The weights that the LMS problems' rows touch (the size of the fast fit's dense copy):
    /// acrobot random episodes, swinging episodes, mountain car.
    touched_weights: [usize; 3],
    /// The mc-150 runs' iterations and test episodes (500 and 1000; fewer with `--quick`).
    mc150_iterations: i64,
    mc150_test_episodes: i64,
}

/// Runs the task: measures, then prints the table or the JSON object to standard output.
#[allow(clippy::print_stdout)]
pub(crate) fn run(args: &BenchArgs) -> Result<(), Failure> {
    let (repetitions, min_repetition, acrobot_n) = if args.quick {
        (2, Duration::from_millis(5), ACROBOT_TRANSITIONS_QUICK)
    } else {
        (5, Duration::from_millis(300), ACROBOT_TRANSITIONS)
    };
    let repetitions = args.repetitions.unwrap_or(repetitions);
    if repetitions == 0 {
        return Err(Failure::input(
            "--repetitions should be at least 1, but is 0",
        ));
    }
    let plan = Plan {
        repetitions,
        min_repetition,
    };
    let figures = measure_all(plan, acrobot_n, args.quick);
    let text = if args.json {
        serde_json::to_string_pretty(&figures)
            .map_err(|e| Failure::input(format!("cannot write the figures as json: {e}")))?
    } else {
        table(&figures)
    };
    println!("{text}");
    Ok(())
}

/// A progress line on standard error (the figures go to standard output).
#[allow(clippy::print_stderr)]
fn progress(what: &str) {
    eprintln!("bench: {what}");
}

/// The learner figures of one problem, in ns per pattern update or per transition: LMS fit,
/// A-CMAC fit, target pass, the plain rules' LMS fit and target pass, and the LMS fit's bound
/// without the dependency between patterns ([`lms_without_dependency`]).
type LearnerFigures = [f64; 6];

fn measure_all(plan: Plan, acrobot_n: usize, quick: bool) -> Figures {
    let clock = Clock::new();
    let acrobot = Acrobot::paper();

    progress("building the problems from real episodes");
    let mc = data::problem(
        &MountainCar::paper(),
        &LayoutParams::mountain_car(),
        data::random_policy(2),
        MOUNTAIN_CAR_TRANSITIONS,
        300,
    );
    let [ac, swing] = [data::random_policy(3), data::swing_policy]
        .map(|policy| data::problem(&acrobot, &LayoutParams::acrobot(), policy, acrobot_n, 500));

    progress("mc-150 runs (P2)");
    let mc150_full = mc150_config(LearnerKind::Cmac, quick, true);
    let inference = mc150_config(LearnerKind::Cmac, quick, false);
    let acmac = mc150_config(LearnerKind::ACmac, quick, true);
    let [cmac_run, cmac_inference, acmac_run]: [RunFigures; 3] =
        mc150_runs(&clock, plan.repetitions, &[&mc150_full, &inference, &acmac])
            .try_into()
            .unwrap_or_else(|_| unreachable!("three jobs give three figures"));

    progress("learners at acrobot size (random episodes)");
    let (ac_fig, ac_touched) = learners(&clock, plan, &ac);
    progress("learners at acrobot size (swinging episodes)");
    let (swing_fig, swing_touched) = learners(&clock, plan, &swing);
    progress("learners at mountain-car size");
    let (mc_fig, mc_touched) = learners(&clock, plan, &mc);

    progress("tile encoding");
    let encode = measure(&clock, plan, &mut [encode_job(&ac), encode_job(&mc)]);

    progress("plant steps");
    let steps = measure(
        &clock,
        plan,
        &mut [
            acrobot_job(),
            mountain_car_job(),
            mountain_car_batched_job(),
        ],
    );
    progress("one Extra-Trees iteration on Ernst et al.'s car");
    let trees = extra_trees_iteration(&clock, plan.repetitions, quick);

    let values = [
        cmac_run.seconds,
        cmac_inference.seconds,
        acmac_run.seconds,
        cmac_run.steps_at_most,
        acmac_run.steps_at_most,
        cmac_run.steps.stepped as f64,
    ]
    .into_iter()
    .chain(ac_fig)
    .chain(swing_fig)
    .chain(mc_fig)
    .chain(encode)
    .chain(steps.into_iter().map(|ns| 1e9 / ns))
    .chain([trees]);
    Figures {
        values: table::figures()
            .into_iter()
            .map(|f| f.0)
            .zip(values)
            .collect(),
        machine: machine(),
        method: Method {
            clock: clock.source().name(),
            statistic: "median",
            repetitions: plan.repetitions,
            min_repetition_seconds: plan.min_repetition.as_secs_f64(),
            quick,
            acrobot_transitions: acrobot_n,
            mountain_car_transitions: MOUNTAIN_CAR_TRANSITIONS,
            n_duplicates: LearnerParams::cmac().n_duplicates,
            touched_weights: [ac_touched, swing_touched, mc_touched],
            mc150_iterations: mc150_full.config().fqi.iterations_per_round,
            mc150_test_episodes: mc150_full.config().fqi.n_eval_episodes,
        },
    }
}

/// The seconds of one Extra-Trees fitted Q iteration (Ernst et al.'s M = 50, K = 2, n_min = 2,
/// one ensemble per action), the fit of both ensembles and the next targets together, on one
/// thread: the median over `repetitions`, each from the targets of iteration 10 on the set of run
/// 0 of `ernst-car-1000` (about 60,000 transitions; `--quick`: `ernst-car-100` and iteration 2).
fn extra_trees_iteration(clock: &Clock, repetitions: usize, quick: bool) -> f64 {
    use fqi::{Approximator as _, LearnerKind, TreeEnsembles};
    let mut e = ExperimentConfig::ernst_car(if quick { 100 } else { 1000 });
    // The set: run 0's, which every learner shares (ε = 1); an A-CMAC collects it fast.
    e.fqi.iterations_per_round = 1;
    e.learners
        .retain(|l| [LearnerKind::ACmac, LearnerKind::ExtraTrees].contains(&l.kind));
    let e = e.check().expect("the ernst-car preset is valid");
    let [acmac, extra_trees] = [LearnerKind::ACmac, LearnerKind::ExtraTrees].map(|kind| {
        e.run_configs()
            .iter()
            .find(|c| c.config().learner.kind == kind)
            .expect("the ernst-car preset has both learners")
    });
    let set = fqi::run_configured(acmac, 0, e.id(), &|| false)
        .expect("the ernst-car preset runs")
        .transitions;
    let plant = MountainCar::new(fqi_plants::MountainCarParams::ernst())
        .expect("Ernst et al.'s car is valid");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a pool of one thread starts");
    pool.install(|| {
        let mut q = TreeEnsembles::for_run(extra_trees, &plant, 0).expect("a tree learner");
        let data = fqi::Transitions::encoded(set, &q).expect("the set fits the car");
        let discount = extra_trees.config().fqi.discount;
        let mut targets = data.rewards().to_vec();
        for _ in 0..if quick { 2 } else { 10 } {
            q.fit(&data, &targets).expect("finite targets");
            q.targets(&data, discount, &mut targets)
                .expect("one target per transition");
        }
        let mut next = vec![0.0; data.len()];
        let times = (0..repetitions.max(1))
            .map(|_| {
                clock.time(|| {
                    q.fit(&data, black_box(&targets)).expect("finite targets");
                    q.targets(&data, discount, &mut next)
                        .expect("one target per transition");
                    black_box(&next);
                }) / 1e9
            })
            .collect();
        clock::median(times)
    })
}

/// Run 0 of the mc-150 preset's `kind` (warm start), with its evaluations or without them.
/// `--quick` cuts it to 20 iterations and 100 test episodes.
fn mc150_config(kind: LearnerKind, quick: bool, evaluate: bool) -> ValidRunConfig {
    let mut e = ExperimentConfig::mc_150();
    e.learners.retain(|l| l.kind == kind && !l.weight_reset);
    if quick {
        e.fqi.iterations_per_round = 20;
        e.fqi.n_eval_episodes = 100;
    }
    if !evaluate {
        e.fqi.n_eval_episodes = 0;
    }
    e.check().expect("the mc-150 preset is valid").run_configs()[0].clone()
}

/// One mc-150 run's figures: the median seconds, the test steps at most (Σ `mean_steps_capped` ×
/// test episodes) and the test steps by how they were taken.
struct RunFigures {
    seconds: f64,
    steps_at_most: f64,
    steps: fqi::TestSteps,
}

/// Run 0 of each configuration, `repetitions` times round-robin, each from scratch
/// (no warm-up: a run starts cold, and its first allocation and page faults are part of its
/// cost).
fn mc150_runs(clock: &Clock, repetitions: usize, jobs: &[&ValidRunConfig]) -> Vec<RunFigures> {
    let mut times = vec![Vec::new(); jobs.len()];
    let mut outcomes: Vec<Option<fqi::RunOutcome>> = vec![None; jobs.len()];
    for _ in 0..repetitions.max(1) {
        for (j, &config) in jobs.iter().enumerate() {
            // The previous outcome is freed before the clock starts.
            drop(outcomes[j].take());
            let slot = &mut outcomes[j];
            times[j].push(
                clock.time(|| {
                    *slot = Some(black_box(
                        fqi::fitted_q_iteration(black_box(config), 0, "mc-150")
                            .expect("the mc-150 preset runs on a built-in plant"),
                    ));
                }) / 1e9,
            );
        }
    }
    jobs.iter()
        .zip(times)
        .zip(outcomes)
        .map(|((&config, times), outcome)| {
            let n_test = config.config().fqi.n_eval_episodes as f64;
            let outcome = outcome.expect("at least one repetition");
            RunFigures {
                seconds: clock::median(times),
                steps_at_most: outcome
                    .result
                    .evaluations
                    .iter()
                    .map(|e| e.mean_steps_capped * n_test)
                    .sum(),
                steps: outcome.test_steps,
            }
        })
        .collect()
}

/// Fit passes (LMS CMAC, A-CMAC, plain LMS) and target passes (fast, plain) on `p`, from weights
/// warmed by one fit to −1 targets and with the targets that those weights give.
/// The learner figures of `p`, and the number of weights its rows touch.
fn learners(clock: &Clock, plan: Plan, p: &Problem) -> (LearnerFigures, usize) {
    let warm = |params: LearnerParams| {
        let params = params
            .check()
            .expect("the paper's learner parameters are valid");
        let mut l = Learner::for_layout(&params, &p.layout).expect("a layout's sizes are valid");
        l.fit(&p.inputs, &vec![-1.0; p.len()])
            .expect("inputs of the layout and one target per row");
        l
    };
    let mut lms = warm(LearnerParams::cmac());
    let mut acmac = warm(LearnerParams::acmac());
    let mut plain_lms = lms.clone();
    let q = lms.q_function().clone();
    let (bound_rows, mut bound_weights) = first_activation(p.inputs.as_slice(), q.weights());
    let touched = bound_weights.len();
    let (alpha, sweeps) = (
        LearnerParams::cmac().alpha,
        LearnerParams::cmac().n_duplicates as usize,
    );
    let mut y = vec![0.0; p.len()];
    q.targets(&p.next_bases, &p.rewards, &p.terminal, DISCOUNT, &mut y)
        .expect("next bases of the layout, one reward and flag per row");
    let patterns = p.len() * sweeps;
    let (mut out_fast, mut out_plain) = (vec![0.0; p.len()], vec![0.0; p.len()]);
    let (y, q) = (&y, &q);
    let fit_error = "inputs of the layout and one target per row";
    let target_error = "next bases of the layout, one reward and flag per row";
    let ns = measure(
        clock,
        plan,
        &mut [
            Job::new(patterns, || {
                black_box(lms.fit(&p.inputs, y).expect(fit_error));
            }),
            Job::new(patterns, || {
                black_box(rules::fit(&mut plain_lms, &p.inputs, y).expect(fit_error));
            }),
            Job::new(patterns, || {
                black_box(acmac.fit(&p.inputs, y).expect(fit_error));
            }),
            Job::new(patterns, || {
                let m = p.inputs.n_grids();
                lms_without_dependency(&mut bound_weights, &bound_rows, m, y, alpha, sweeps);
                black_box(&bound_weights);
            }),
            Job::new(p.len(), || {
                q.targets(
                    &p.next_bases,
                    &p.rewards,
                    &p.terminal,
                    DISCOUNT,
                    &mut out_fast,
                )
                .expect(target_error);
                black_box(&out_fast);
            }),
            Job::new(p.len(), || {
                rules::targets(
                    q,
                    &p.next_bases,
                    &p.rewards,
                    &p.terminal,
                    DISCOUNT,
                    &mut out_plain,
                )
                .expect(target_error);
                black_box(&out_plain);
            }),
        ],
    );
    ([ns[0], ns[2], ns[4], ns[1], ns[5], ns[3]], touched)
}

/// The layout of the fast LMS fit: the features that `idx` touches numbered in the order the rows
/// first activate them, the rows in that numbering, and the touched weights of `w` in that order.
fn first_activation(idx: &[u32], w: &[f64]) -> (Vec<u32>, Vec<f64>) {
    let mut number = vec![u32::MAX; w.len()];
    let mut dense = Vec::new();
    let rows = idx
        .iter()
        .map(|&i| {
            if number[i as usize] == u32::MAX {
                number[i as usize] = dense.len() as u32;
                dense.push(w[i as usize]);
            }
            number[i as usize]
        })
        .collect();
    (rows, dense)
}

/// The LMS fit's gathers and scatters with the dependency between patterns removed: the bound on
/// a fit's time if each pattern's sum did not wait for the previous patterns' updates. Each block
/// of 8 consecutive patterns reads its sums from the weights as the block starts, then adds each
/// pattern's step α (y − sum) to its weights in order; `sweeps` passes in collection order, with
/// checked indexing as the plain loop beside it, on the fast fit's layout ([`first_activation`]).
/// Not eq. (2): within a block the sums miss the block's earlier steps.
fn lms_without_dependency(
    w: &mut [f64],
    idx: &[u32],
    m: usize,
    targets: &[f64],
    alpha: f64,
    sweeps: usize,
) {
    const BLOCK: usize = 8;
    let mut steps = [0.0; BLOCK];
    for _ in 0..sweeps {
        for (rows, ys) in idx.chunks(BLOCK * m).zip(targets.chunks(BLOCK)) {
            for ((step, row), &y) in steps.iter_mut().zip(rows.chunks_exact(m)).zip(ys) {
                *step = alpha * (y - rules::sum(w, row));
            }
            for (&step, row) in steps.iter().zip(rows.chunks_exact(m)) {
                for &i in row {
                    w[i as usize] += step;
                }
            }
        }
    }
}

fn machine() -> Machine {
    let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let cpu_model = cpuinfo
        .lines()
        .find_map(|l| {
            let (key, value) = l.split_once(':')?;
            (key.trim() == "model name").then(|| value.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".to_string());
    #[cfg(target_arch = "x86_64")]
    let avx2 = std::arch::is_x86_feature_detected!("avx2");
    #[cfg(not(target_arch = "x86_64"))]
    let avx2 = false;
    Machine {
        cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
        cpu_model,
        avx2,
    }
}
