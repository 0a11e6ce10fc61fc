//! Job planning: experiments × learners × runs → jobs keyed by `config_hash`, runs shared by
//! experiments or trees merged into one job with several targets, shards selected (model.md §7).

use std::fmt;
use std::str::FromStr;

/// Where a run's result is written: a reproduction tree (`""` for `OUT/` itself, else a path
/// relative to it such as `ablations/order-shuffled`) and an experiment id in it.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Target {
    /// The tree, relative to `OUT/` (empty: the default tree, `OUT/` itself).
    pub tree: String,
    /// The experiment id (the directory under the tree's `results/`).
    pub experiment: String,
}

impl Target {
    /// A target in the default tree.
    #[cfg(test)]
    pub(crate) fn default_tree(experiment: &str) -> Self {
        Target {
            tree: String::new(),
            experiment: experiment.to_owned(),
        }
    }
}

impl fmt::Display for Target {
    /// `mc-50` in the default tree; `order-shuffled/mc-50` in `ablations/order-shuffled`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let reading = self.tree.rsplit('/').next().unwrap_or_default();
        if reading.is_empty() {
            write!(f, "{}", self.experiment)
        } else {
            write!(f, "{reading}/{}", self.experiment)
        }
    }
}

/// One experiment as the planner sees it: its tree, its id, its runs per learner, and the run
/// configuration of each learner (by learner name, in the experiment's order).
#[derive(Debug, Clone)]
pub struct PlannedExperiment<C> {
    /// The reproduction tree it is written to (see [`Target::tree`]; empty: `OUT/`).
    pub tree: String,
    /// The experiment's id (the directory under `results/`).
    pub id: String,
    /// Runs per learner, at least 1.
    pub runs: u32,
    /// `(learner name, run configuration)`, in the experiment's order.
    pub learners: Vec<(String, C)>,
}

/// One run to compute: a run configuration, a run index and every experiment it belongs to.
#[derive(Debug, Clone)]
pub struct Job<C> {
    /// The learner's name (the directory under `results/<experiment>/`).
    pub learner: String,
    /// The run index k.
    pub run: u32,
    /// The hash of the run configuration and run index: the job's identity.
    pub config_hash: String,
    /// The run configuration.
    pub config: C,
    /// The experiments (in their trees) whose results hold this run, in plan order (at least
    /// one).
    pub experiments: Vec<Target>,
}

impl<C> Job<C> {
    /// A short human name: `mc-50 cmac run 3`, with `(also acrobot-reset)` for shared runs.
    pub fn name(&self) -> String {
        let name = format!("{} {} run {}", self.experiments[0], self.learner, self.run);
        let others: Vec<String> = self.experiments[1..]
            .iter()
            .map(Target::to_string)
            .collect();
        if others.is_empty() {
            name
        } else {
            format!("{name} (also {})", others.join(", "))
        }
    }
}

/// Expands experiments into jobs, in plan order; runs with the same `(config_hash, learner,
/// run)` become one job with several targets (experiments, in one tree or several).
pub fn plan<C: Clone>(
    experiments: &[PlannedExperiment<C>],
    hash: impl Fn(&C, u32) -> String,
) -> Vec<Job<C>> {
    let mut jobs: Vec<Job<C>> = Vec::new();
    let mut by_key = std::collections::HashMap::<(String, String, u32), usize>::new();
    for experiment in experiments {
        for (learner, config) in &experiment.learners {
            let target = Target {
                tree: experiment.tree.clone(),
                experiment: experiment.id.clone(),
            };
            for run in 0..experiment.runs {
                let config_hash = hash(config, run);
                let key = (config_hash.clone(), learner.clone(), run);
                let at = *by_key.entry(key).or_insert_with(|| {
                    jobs.push(Job {
                        learner: learner.clone(),
                        run,
                        config_hash,
                        config: config.clone(),
                        experiments: Vec::new(),
                    });
                    jobs.len() - 1
                });
                if !jobs[at].experiments.contains(&target) {
                    jobs[at].experiments.push(target.clone());
                }
            }
        }
    }
    jobs
}

/// `--shard K/N`: the K-th of N parts of the jobs, 1 ≤ K ≤ N.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// Which part, 1-based.
    pub k: u32,
    /// How many parts.
    pub n: u32,
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let shape = || format!("a shard should be K/N with 1 ≤ K ≤ N (such as 1/4), but is `{s}`");
        let (k, n) = s.split_once('/').ok_or_else(shape)?;
        let k: u32 = k.trim().parse().map_err(|_| shape())?;
        let n: u32 = n.trim().parse().map_err(|_| shape())?;
        if n == 0 {
            return Err(format!(
                "the shard count N should be at least 1, but is 0 (in `{s}`)"
            ));
        }
        if k == 0 || k > n {
            return Err(format!(
                "the shard index K should be in [1, {n}], but is {k} (in `{s}`)"
            ));
        }
        Ok(Shard { k, n })
    }
}

/// The jobs of `shard`: with the jobs sorted by `config_hash` (then learner and run, which a
/// hash already implies), job i of that order belongs to shard `i mod N + 1`. The result keeps
/// plan order.
///
/// Sorting by hash makes the split independent of the order in which experiments were named and
/// mixes cheap and expensive experiments in every shard. Shards of one job list are disjoint
/// and together hold every job.
pub fn select_shard<C>(jobs: Vec<Job<C>>, shard: Option<Shard>) -> Vec<Job<C>> {
    let Some(shard) = shard else {
        return jobs;
    };
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    order.sort_by_key(|&i| (&jobs[i].config_hash, &jobs[i].learner, jobs[i].run));
    let mut keep = vec![false; jobs.len()];
    for (i, &at) in order.iter().enumerate() {
        keep[at] = i as u64 % u64::from(shard.n) == u64::from(shard.k - 1);
    }
    jobs.into_iter()
        .zip(keep)
        .filter_map(|(job, keep)| keep.then_some(job))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn experiment(id: &str, runs: u32, learners: &[(&str, &str)]) -> PlannedExperiment<String> {
        PlannedExperiment {
            tree: String::new(),
            id: id.to_owned(),
            runs,
            learners: learners
                .iter()
                .map(|&(l, c)| (l.to_owned(), c.to_owned()))
                .collect(),
        }
    }

    fn hash(config: &String, run: u32) -> String {
        format!("{config}#{run}")
    }

    #[test]
    fn expands_experiments_learners_runs_in_order() {
        let jobs = plan(
            &[experiment("a", 2, &[("cmac", "x"), ("acmac", "y")])],
            hash,
        );
        let names: Vec<String> = jobs.iter().map(Job::name).collect();
        assert_eq!(
            names,
            [
                "a cmac run 0",
                "a cmac run 1",
                "a acmac run 0",
                "a acmac run 1"
            ]
        );
        assert_eq!(jobs[3].config_hash, "y#1");
    }

    #[test]
    fn shared_runs_are_one_job_with_two_experiments() {
        let jobs = plan(
            &[
                experiment("acrobot", 2, &[("cmac", "c"), ("acmac", "a")]),
                experiment("acrobot-reset", 2, &[("cmac-reset", "r"), ("acmac", "a")]),
            ],
            hash,
        );
        assert_eq!(jobs.len(), 6);
        let shared: Vec<&Job<String>> = jobs.iter().filter(|j| j.experiments.len() > 1).collect();
        assert_eq!(shared.len(), 2);
        for job in shared {
            assert_eq!(job.learner, "acmac");
            assert_eq!(
                job.experiments,
                [
                    Target::default_tree("acrobot"),
                    Target::default_tree("acrobot-reset")
                ]
            );
        }
        assert_eq!(jobs[2].name(), "acrobot acmac run 0 (also acrobot-reset)");
    }

    #[test]
    fn runs_equal_in_two_trees_are_one_job() {
        let default = experiment("a", 1, &[("cmac", "x"), ("acmac", "y")]);
        let mut reading = experiment("a", 1, &[("cmac", "x2"), ("acmac", "y")]);
        reading.tree = "ablations/r".to_owned();
        let jobs = plan(&[default, reading], hash);
        let names: Vec<String> = jobs.iter().map(Job::name).collect();
        assert_eq!(
            names,
            ["a cmac run 0", "a acmac run 0 (also r/a)", "r/a cmac run 0"]
        );
        assert_eq!(jobs[1].experiments[1].tree, "ablations/r");
    }

    #[test]
    fn same_learner_with_another_config_is_not_shared() {
        let jobs = plan(
            &[
                experiment("a", 1, &[("acmac", "p")]),
                experiment("b", 1, &[("acmac", "q")]),
            ],
            hash,
        );
        assert_eq!(jobs.len(), 2);
    }

    #[track_caller]
    fn check_shard(text: &str, expected: Result<(u32, u32), &str>) {
        match (text.parse::<Shard>(), expected) {
            (Ok(s), Ok((k, n))) => assert_eq!((s.k, s.n), (k, n)),
            (Err(e), Err(part)) => assert!(e.contains(part), "{e}"),
            (got, want) => panic!("{text}: got {got:?}, want {want:?}"),
        }
    }

    #[test]
    fn shard_parsing() {
        check_shard("1/2", Ok((1, 2)));
        check_shard("2/2", Ok((2, 2)));
        check_shard("1/1", Ok((1, 1)));
        check_shard("3/2", Err("should be in [1, 2], but is 3"));
        check_shard("0/2", Err("should be in [1, 2], but is 0"));
        check_shard("1/0", Err("at least 1, but is 0"));
        check_shard("1", Err("K/N"));
        check_shard("a/b", Err("K/N"));
        check_shard("-1/2", Err("K/N"));
    }

    #[test]
    fn shards_partition_the_jobs() {
        let jobs = plan(
            &[
                experiment("a", 5, &[("cmac", "x"), ("acmac", "y")]),
                experiment("b", 3, &[("cmac", "z")]),
            ],
            hash,
        );
        for n in 1..=4 {
            let position = |job: &Job<String>| {
                jobs.iter()
                    .position(|j| j.config_hash == job.config_hash)
                    .unwrap()
            };
            let mut seen: Vec<usize> = Vec::new();
            for k in 1..=n {
                let part = select_shard(jobs.clone(), Some(Shard { k, n }));
                // Each shard holds ⌊13/n⌋ or ⌈13/n⌉ jobs, in plan order.
                assert!(part.len() == 13 / n as usize || part.len() == 13 / n as usize + 1);
                assert!(part.windows(2).all(|w| position(&w[0]) < position(&w[1])));
                seen.extend(part.iter().map(position));
            }
            seen.sort_unstable();
            assert_eq!(seen, (0..13).collect::<Vec<_>>());
        }
    }

    #[test]
    fn shards_do_not_depend_on_experiment_order() {
        let a = experiment("a", 3, &[("cmac", "x")]);
        let b = experiment("b", 3, &[("cmac", "y")]);
        let one = select_shard(
            plan(&[a.clone(), b.clone()], hash),
            Some(Shard { k: 1, n: 2 }),
        );
        let two = select_shard(plan(&[b, a], hash), Some(Shard { k: 1, n: 2 }));
        let mut one: Vec<String> = one.into_iter().map(|j| j.config_hash).collect();
        let mut two: Vec<String> = two.into_iter().map(|j| j.config_hash).collect();
        one.sort();
        two.sort();
        assert_eq!(one, two);
    }
}
