//! The boundary's safety net: argument checks with named errors, Rust errors as Python
//! exceptions, panics caught, and long calls with the GIL released and Ctrl-C honoured.

use std::cell::{Cell, RefCell};
use std::fmt::Display;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// How often a long call looks for a pending Ctrl-C.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// A `ValueError` with `message`.
pub(crate) fn value_error(message: impl Display) -> PyErr {
    PyValueError::new_err(message.to_string())
}

/// A transitions error: `OSError` for I/O, `ValueError` otherwise.
pub(crate) fn transitions_error(e: fqi_transitions::Error) -> PyErr {
    match e {
        fqi_transitions::Error::Io { .. } => PyOSError::new_err(e.to_string()),
        e => value_error(e),
    }
}

/// An `fqi` error: `OSError` for a transition file that cannot be read, `ValueError` otherwise.
pub(crate) fn fqi_error(e: fqi::FqiError) -> PyErr {
    match e {
        fqi::FqiError::Transitions(inner @ fqi_transitions::Error::Io { .. }) => {
            PyOSError::new_err(format!("transitions: {inner}"))
        }
        e => value_error(e),
    }
}

/// Runs `f`, turning a panic into a `RuntimeError` (a panic is a bug: it must not cross into
/// Python as an exception that no one expects).
pub(crate) fn no_panic<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|payload| {
        let message = payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_owned())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".to_owned());
        Err(PyRuntimeError::new_err(format!(
            "internal error in fqi_cmac (please report it): {message}"
        )))
    })
}

/// Runs `f` with the GIL released. `f` receives a cancellation check that returns `true` once
/// a signal handler raised (Ctrl-C: `KeyboardInterrupt`); it re-attaches to the interpreter at
/// most every 50 ms to ask. The handler's exception is returned in place of `f`'s result.
pub(crate) fn interruptible<T: Send>(
    py: Python<'_>,
    f: impl FnOnce(&dyn Fn() -> bool) -> PyResult<T> + Send,
) -> PyResult<T> {
    py.detach(|| {
        let raised: RefCell<Option<PyErr>> = RefCell::new(None);
        let last = Cell::new(Instant::now());
        let cancel = || {
            if raised.borrow().is_some() {
                return true;
            }
            if last.get().elapsed() < SIGNAL_POLL {
                return false;
            }
            last.set(Instant::now());
            match Python::attach(|py| py.check_signals()) {
                Ok(()) => false,
                Err(e) => {
                    *raised.borrow_mut() = Some(e);
                    true
                }
            }
        };
        let out = no_panic(|| f(&cancel));
        match raised.into_inner() {
            Some(e) => Err(e),
            None => out,
        }
    })
}

/// Runs `f` on a thread of its own with the GIL released, and waits for it while asking the
/// interpreter for a pending Ctrl-C every 50 ms: for a computation that cannot look for
/// cancellation itself. `f` owns its data, so on Ctrl-C the wait ends with the handler's
/// exception at once and `f`'s result, when it comes, is dropped with its thread (which runs to
/// its end in the background); the caller's objects are untouched.
pub(crate) fn on_worker<T: Send + 'static>(
    py: Python<'_>,
    f: impl FnOnce() -> PyResult<T> + Send + 'static,
) -> PyResult<T> {
    let (done, result) = std::sync::mpsc::sync_channel(1);
    std::thread::Builder::new()
        .name("fqi_cmac-worker".to_owned())
        .spawn(move || {
            // The receiver may be gone (Ctrl-C): then the result has no one to go to.
            let _ = done.send(no_panic(f));
        })
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start a worker thread: {e}")))?;
    py.detach(move || {
        loop {
            match result.recv_timeout(SIGNAL_POLL) {
                Ok(out) => return out,
                Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                    Python::attach(|py| py.check_signals())?;
                }
                Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                    return Err(PyRuntimeError::new_err(
                        "internal error in fqi_cmac (please report it): the worker thread ended \
                         without a result",
                    ));
                }
            }
        }
    })
}

/// Checks that a 2-d array argument has `cols` columns.
pub(crate) fn check_cols(name: &str, shape: &[usize], cols: usize) -> PyResult<usize> {
    match shape {
        [n, c] if *c == cols => Ok(*n),
        [_, c] => Err(value_error(format!(
            "{name} should have {cols} columns (the state dimension), but has {c}"
        ))),
        _ => Err(value_error(format!(
            "{name} should be a 2-d array, but has {} dimensions",
            shape.len()
        ))),
    }
}

/// Checks that every value of `values` is finite: a pass without early exit, which the compiler
/// vectorises, and the search for the first bad value only when there is one.
pub(crate) fn check_finite(name: &str, values: &[f64], cols: usize) -> PyResult<()> {
    if values.iter().fold(true, |ok, v| ok & v.is_finite()) {
        return Ok(());
    }
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) if cols > 1 => Err(value_error(format!(
            "{name} should be finite, but row {} column {} is {}",
            i / cols,
            i % cols,
            values[i]
        ))),
        Some(i) => Err(value_error(format!(
            "{name} should be finite, but entry {i} is {}",
            values[i]
        ))),
    }
}

/// Checks that `actions` has `n` entries, each in [0, n_actions), and returns them as indices
/// (as [`check_finite`], a vectorised pass first; a negative entry wraps above every bound).
pub(crate) fn check_actions(
    name: &str,
    actions: &[i64],
    n: usize,
    n_actions: usize,
) -> PyResult<Vec<usize>> {
    if actions.len() != n {
        return Err(value_error(format!(
            "{name} should have one entry per state ({n}), but has {}",
            actions.len()
        )));
    }
    if actions
        .iter()
        .fold(true, |ok, &a| ok & ((a as u64) < n_actions as u64))
    {
        return Ok(actions.iter().map(|&a| a as usize).collect());
    }
    actions
        .iter()
        .enumerate()
        .map(|(i, &a)| {
            usize::try_from(a)
                .ok()
                .filter(|&a| a < n_actions)
                .ok_or_else(|| {
                    value_error(format!(
                        "{name}[{i}] should be an action index in [0, {n_actions}), but is {a}"
                    ))
                })
        })
        .collect()
}
