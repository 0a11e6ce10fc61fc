//! The experiments of "Fitted Q Iteration with CMACs" (Timmer & Riedmiller, ADPRL 2007), end to
//! end: the experiment table, the reproduction (plan, schedule, result store, the readings of the
//! paper's open choices, the Theorem 1 check), and the report (the claims with their criteria,
//! the statistics, the figures and `REPORT.md`). `cargo xtask` is its command line; every task
//! there parses its arguments and calls this crate.
//!
//! What is computed, and every criterion, is specified in the repository's `docs/model.md`: §6
//! the experiments and claims, §7 the output layout and file formats.
//!
//! # Judging the claims on one's own result files
//!
//! [`report::load::load_results`] reads a results directory (`OUT/results/`, with
//! `<experiment>/<learner>/run-<k>.json` files of [`fqi::RunResult`]);
//! [`report::claims::judge_all`] judges every claim of model.md §6 on it, each with its
//! criterion written down and the numbers that decided it; [`report::write_report`] writes the
//! summaries, the figures and `REPORT.md`.
//!
//! # Layers
//!
//! Dependencies point one way, from the top of this list to the bottom:
//!
//! 1. [`reproduce`]: experiments → planned jobs → result files, then the report.
//! 2. [`report`]: result files → claims, statistics, figures, `REPORT.md`.
//! 3. [`readings`] (the ablations' readings of the open choices), [`store`] (the output layout
//!    and atomic writes), [`experiments`] (the one table of experiment ids and learner names,
//!    the quick profile, loading presets and TOML files), [`PaperError`].
//!
//! [`preset`], [`rollout`] and [`transitions`] stand beside them: the text of the other tasks.

#![forbid(unsafe_code)]

mod error;
pub mod experiments;
pub mod preset;
pub mod readings;
pub mod report;
pub mod reproduce;
pub mod rollout;
pub mod store;
pub mod transitions;

pub use crate::error::PaperError;

// The README's example, compiled and run with the doctests (never built otherwise).
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
