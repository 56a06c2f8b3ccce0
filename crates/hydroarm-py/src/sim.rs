//! `_core.simulate(arm, spec, progress=None)`: the rollout of `hydroarm::sim`, with the spec
//! given as a dict shaped like the model file's `[simulation]` table.

use hydroarm::io::SimulationSpec;
use hydroarm::sim::{simulate as run, simulate_many, summarise_many, Simulation, Trajectory, BREAKDOWN_NAMES, SUMMARY_NAMES};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde::Deserialize;

use crate::{to_py, Arm};

/// A Python value (dict, list, tuple, array, number, string, bool) as a TOML value; `None`
/// entries of a dict are left out (the default applies). `path` names it in errors.
fn to_toml(path: &str, obj: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if obj.hasattr("tolist")? && !obj.is_instance_of::<PyList>() {
        return to_toml(path, &obj.call_method0("tolist")?);
    }
    if obj.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        return Ok(match obj.extract::<i64>() {
            Ok(i) => toml::Value::Integer(i),
            Err(_) => toml::Value::Float(obj.extract()?),
        });
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(obj.extract()?));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(obj.extract()?));
    }
    if let Ok(d) = obj.downcast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| PyValueError::new_err(format!("{path}: keys must be strings")))?;
            if v.is_none() {
                continue;
            }
            let sub = if path.is_empty() { key.clone() } else { format!("{path}.{key}") };
            t.insert(key, to_toml(&sub, &v)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = obj.try_iter()?.collect::<PyResult<_>>()?;
        return Ok(toml::Value::Array(items.iter().map(|v| to_toml(path, v)).collect::<PyResult<_>>()?));
    }
    let type_name = obj.get_type().name()?.to_string();
    Err(PyValueError::new_err(format!("{}: cannot use a value of type {type_name}", if path.is_empty() { "spec" } else { path })))
}

/// The memory of a result array: a run's series, handed back to the core
/// ([`hydroarm::sim::memory`]) when Python frees the last array on it, for a later run to
/// fill without first touching fresh pages (the seed run from Python: 900 page faults,
/// 1.3 ms of 17.5 ms, without it).
#[pyclass(frozen, module = "hydroarm._core")]
struct Series(Vec<f64>);

impl Drop for Series {
    fn drop(&mut self) {
        // (a frozen class is dropped once, by its last reference)
        hydroarm::sim::memory::give(std::mem::take(&mut self.0));
    }
}

/// A flat `(N·n)` series as an `(N, n)` array (`(N,)` for `n = None`) on the `Vec` itself:
/// no copy (a run's series are megabytes), and its memory goes back to the core with it.
fn series<'py>(py: Python<'py>, x: Vec<f64>, n: Option<usize>) -> PyResult<Bound<'py, PyAny>> {
    let len = x.len();
    let owner = Bound::new(py, Series(x))?;
    let view = numpy::ndarray::ArrayView1::from(&owner.get().0[..]);
    // SAFETY: the array keeps `owner` alive, and the vector is never changed while it lives
    // (`Series` is frozen and has no methods), so its buffer stays where the array points.
    let flat = unsafe { PyArray1::borrow_from_array(&view, owner.clone().into_any()) };
    Ok(match n {
        Some(n) => flat.reshape([len / n.max(1), n])?.into_any(),
        None => flat.into_any(),
    })
}

fn trajectory_dict<'py>(py: Python<'py>, r: Trajectory) -> PyResult<Bound<'py, PyDict>> {
    let n = r.dof;
    let samples = r.t.len();
    let d = PyDict::new(py);
    d.set_item("t", series(py, r.t, None)?)?;
    for (name, x) in [("q", r.q), ("qd", r.qd), ("qdd", r.qdd), ("tau", r.tau), ("q_ref", r.q_ref), ("qd_ref", r.qd_ref), ("qdd_ref", r.qdd_ref)] {
        d.set_item(name, series(py, x, Some(n))?)?;
    }
    let terms = PyDict::new(py);
    for (name, x) in BREAKDOWN_NAMES.iter().zip(r.terms) {
        terms.set_item(*name, series(py, x, Some(n))?)?;
    }
    d.set_item("terms", terms)?;
    d.set_item("steps", r.steps)?;
    d.set_item("rejected", r.rejected)?;
    if let Some(v) = r.vehicle {
        let vd = PyDict::new(py);
        vd.set_item("mode", v.mode.map(|m| m.name()))?;
        for (name, x, w) in [
            ("pose", v.pose, 7),
            ("velocity", v.velocity, 6),
            ("error", v.error, 6),
            ("demand", v.demand, 6),
            ("delivered", v.delivered, 6),
        ] {
            vd.set_item(name, series(py, x, Some(w))?)?;
        }
        let m = v.thruster_names.len();
        vd.set_item("thrust", if m > 0 { series(py, v.thrust, Some(m))? } else { numpy::PyArray2::<f64>::zeros(py, [samples, 0], false).into_any() })?;
        vd.set_item("thruster_names", v.thruster_names)?;
        d.set_item("vehicle", vd)?;
    }
    Ok(d)
}

/// Run a controlled simulation of `arm` (the plant) as `spec` says — a dict shaped like the
/// model file's `[simulation]` table (`docs/simulation.md`) — and return a dict of arrays:
/// `t (N,)`, `q, qd, qdd, tau, q_ref, qd_ref, qdd_ref (N, n)`, `terms` (name → `(N, n)`),
/// `steps`, `rejected`, `gains` (kp, kd, ki as used) and `period` (the controller's, s).
/// `progress(fraction)` is called about a hundred times along the run (with the GIL); an
/// exception it raises stops the run and propagates.
#[pyfunction]
#[pyo3(signature = (arm, spec, progress = None))]
fn simulate<'py>(py: Python<'py>, arm: &Arm, spec: &Bound<'py, PyAny>, progress: Option<PyObject>) -> PyResult<Bound<'py, PyDict>> {
    let value = to_toml("", spec)?;
    let spec = SimulationSpec::deserialize(value).map_err(|e| PyValueError::new_err(format!("simulation spec: {}", hydroarm::io::reword_serde(e.message()))))?;
    let sim = spec.build(&arm.model).map_err(to_py)?;
    let model = arm.model.clone();
    let mut failure: Option<PyErr> = None;
    let result = py.allow_threads(|| {
        // about a hundred times a run: Ctrl-C (a pending KeyboardInterrupt) stops it, as does
        // an exception from the caller's callback. Without a callback, signals are checked at
        // most every SIGNALS_EVERY: taking the GIL costs microseconds, a hundred times half a
        // millisecond of a 27 ms run
        let mut checked = std::time::Instant::now();
        let mut report = |fraction: f64| -> bool {
            if progress.is_none() {
                if checked.elapsed() < SIGNALS_EVERY {
                    return true;
                }
                checked = std::time::Instant::now();
            }
            Python::with_gil(|py| {
                let called = match py.check_signals() {
                    Err(e) => Err(e),
                    Ok(()) => match progress.as_ref() {
                        Some(cb) => cb.call1(py, (fraction,)).map(|_| ()),
                        None => Ok(()),
                    },
                };
                match called {
                    Ok(()) => true,
                    Err(e) => {
                        failure = Some(e);
                        false
                    }
                }
            })
        };
        run(&model, &sim, Some(&mut report))
    });
    if let Some(e) = failure {
        return Err(e);
    }
    run_dict(py, result.map_err(to_py)?, &sim)
}

/// How often a run without a progress callback looks for Ctrl-C.
const SIGNALS_EVERY: std::time::Duration = std::time::Duration::from_millis(50);

/// A run's dict: its series ([`trajectory_dict`]) and the gains and period it ran with.
fn run_dict<'py>(py: Python<'py>, r: Trajectory, sim: &Simulation) -> PyResult<Bound<'py, PyDict>> {
    let d = trajectory_dict(py, r)?;
    let c = &sim.controller;
    let gains = PyDict::new(py);
    gains.set_item("kp", PyArray1::from_slice(py, &c.kp))?;
    gains.set_item("kd", PyArray1::from_slice(py, &c.kd))?;
    gains.set_item("ki", PyArray1::from_slice(py, &c.ki))?;
    d.set_item("gains", gains)?;
    d.set_item("period", c.period)?;
    if let Some(v) = &sim.vehicle {
        let vg = PyDict::new(py);
        vg.set_item("kp", v.kp.to_vec())?;
        vg.set_item("kd", v.kd.to_vec())?;
        vg.set_item("ki", v.ki.to_vec())?;
        vg.set_item("mode", v.mode.name())?;
        d.set_item("vehicle_gains", vg)?;
    }
    Ok(d)
}

/// Run many simulations at once: `arms[k]` under `specs[k]` (dicts as `simulate` takes),
/// in parallel over the cores with the GIL released. With `summary`, a dict of
/// `SUMMARY_NAMES` → `(runs, n)` arrays (per run and joint: peak and RMS torque, peak speed
/// and power, positive work, peak and RMS tracking error); else a list of the runs' dicts, as
/// `simulate` returns. A bad spec or a failed run raises, naming the run (`run 3: …`).
#[pyfunction]
#[pyo3(signature = (arms, specs, summary = true))]
fn simulate_batch<'py>(py: Python<'py>, arms: Vec<PyRef<'py, Arm>>, specs: Vec<Bound<'py, PyAny>>, summary: bool) -> PyResult<Bound<'py, PyAny>> {
    if arms.len() != specs.len() {
        return Err(PyValueError::new_err(format!("simulate_batch: {} arms but {} specs", arms.len(), specs.len())));
    }
    let mut sims: Vec<Simulation> = Vec::with_capacity(specs.len());
    for (k, (arm, spec)) in arms.iter().zip(&specs).enumerate() {
        let value = to_toml("", spec).map_err(|e| PyValueError::new_err(format!("run {k}: {e}")))?;
        let spec = SimulationSpec::deserialize(value)
            .map_err(|e| PyValueError::new_err(format!("run {k}: simulation spec: {}", hydroarm::io::reword_serde(e.message()))))?;
        let sim = spec.build(&arm.model).map_err(|e| {
            let err = to_py(e);
            PyValueError::new_err(format!("run {k}: {}", err.value(py)))
        })?;
        sims.push(sim);
    }
    let models: Vec<std::sync::Arc<hydroarm::Model>> = arms.iter().map(|a| a.model.clone()).collect();
    let pairs: Vec<(&hydroarm::Model, &Simulation)> = models.iter().map(|m| &**m).zip(&sims).collect();
    if summary {
        let out = py.allow_threads(|| summarise_many(&pairs));
        let runs = out.len();
        let n = models.first().map_or(0, |m| m.dof());
        if models.iter().any(|m| m.dof() != n) {
            return Err(PyValueError::new_err("simulate_batch: summaries need every run's arm to have the same joints"));
        }
        let mut fields: Vec<Vec<f64>> = vec![Vec::with_capacity(runs * n); SUMMARY_NAMES.len()];
        for r in out {
            let s = r.map_err(to_py)?;
            for (f, x) in fields.iter_mut().zip(s.fields()) {
                f.extend_from_slice(x);
            }
        }
        let d = PyDict::new(py);
        for (name, f) in SUMMARY_NAMES.iter().zip(fields) {
            d.set_item(*name, PyArray1::from_vec(py, f).reshape([runs, n])?)?;
        }
        return Ok(d.into_any());
    }
    let out = py.allow_threads(|| simulate_many(&pairs));
    let list = PyList::empty(py);
    for (r, sim) in out.into_iter().zip(&sims) {
        list.append(run_dict(py, r.map_err(to_py)?, sim)?)?;
    }
    Ok(list.into_any())
}

/// Add `simulate`, `simulate_batch`, `BREAKDOWN_NAMES` and `SUMMARY_NAMES` to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_batch, m)?)?;
    m.add("SUMMARY_NAMES", SUMMARY_NAMES.to_vec())?;
    m.add("BREAKDOWN_NAMES", BREAKDOWN_NAMES.to_vec())?;
    Ok(())
}
