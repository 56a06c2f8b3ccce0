//! Thin PyO3 bindings of the hydroarm engine: numpy in, numpy out, the GIL released and the
//! work spread over rayon for batches. No numerics here: every number comes from the core.

mod args;
mod sim;

use std::sync::{Arc, Mutex};

use hydroarm::algo::batch::{for_each_row, rnea_batch, torque_terms_batch};
use hydroarm::algo::TERM_NAMES;
use hydroarm::spatial::{Pose, Vec3, Vec6};
use hydroarm::{Data, Error, Model};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyUserWarning, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use args::{state_args, Rows};

create_exception!(hydroarm, ModelError, PyValueError, "A model file or model that cannot be used.");
create_exception!(hydroarm, SimulationError, PyRuntimeError, "A simulation that could not go on.");
create_exception!(hydroarm, ModelWarning, PyUserWarning, "A suspicious but usable value in a model file (`FILE:LINE: FIELD: what`).");

/// Map an engine error to the Python exception a user expects.
pub(crate) fn to_py(e: Error) -> PyErr {
    match e {
        Error::Model { .. } => ModelError::new_err(e.to_string()),
        Error::Simulation { .. } => SimulationError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// A fluid: density (kg/m³), kinematic viscosity (m²/s), uniform current (m/s, base frame).
#[pyclass(module = "hydroarm", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct Fluid {
    pub(crate) inner: hydroarm::Fluid,
}

#[pymethods]
impl Fluid {
    #[new]
    #[pyo3(signature = (density = 1025.0, kinematic_viscosity = 1.19e-6, current = None))]
    fn new(py: Python<'_>, density: f64, kinematic_viscosity: f64, current: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        if !(density.is_finite() && density > 0.0) {
            return Err(PyValueError::new_err(format!("density: must be positive, got {density}")));
        }
        // any sequence of three numbers (a tuple, a list, an array), named when it is not
        let current: Vec<f64> = match current {
            None => vec![0.0; 3],
            Some(c) => c.extract::<Vec<f64>>().map_err(|_| {
                PyValueError::new_err(format!("current: expected [x, y, z] in m/s, got {}", c.repr().map_or("?".into(), |r| r.to_string())))
            })?,
        };
        if current.len() != 3 {
            return Err(PyValueError::new_err(format!("current: expected 3 numbers [x, y, z] in m/s, got {}", current.len())));
        }
        let current = (current[0], current[1], current[2]);
        if !(500.0..=2000.0).contains(&density) {
            // as the model file's loader says it of a [fluid] density
            let message = std::ffi::CString::new(format!(
                "Fluid(density={density}): {density} kg/m³ is not a liquid's density (sea water: 1025); check the units"
            ))?;
            PyErr::warn(py, &py.get_type::<ModelWarning>(), &message, 1)?;
        }
        if !(kinematic_viscosity.is_finite() && kinematic_viscosity > 0.0) {
            return Err(PyValueError::new_err(format!(
                "kinematic_viscosity: must be positive, got {kinematic_viscosity}"
            )));
        }
        if ![current.0, current.1, current.2].iter().all(|c| c.is_finite()) {
            return Err(PyValueError::new_err("current: must be finite"));
        }
        Ok(Fluid {
            inner: hydroarm::Fluid { density, kinematic_viscosity, current: Vec3::new(current.0, current.1, current.2) },
        })
    }
    /// Sea water at 15 °C: 1025 kg/m³, 1.19e-6 m²/s.
    #[staticmethod]
    fn seawater() -> Self {
        Fluid { inner: hydroarm::Fluid::seawater() }
    }
    /// Fresh water at 20 °C: 998.2 kg/m³, 1.004e-6 m²/s.
    #[staticmethod]
    fn freshwater() -> Self {
        Fluid { inner: hydroarm::Fluid::freshwater() }
    }
    #[getter]
    fn density(&self) -> f64 {
        self.inner.density
    }
    #[getter]
    fn kinematic_viscosity(&self) -> f64 {
        self.inner.kinematic_viscosity
    }
    #[getter]
    fn current(&self) -> (f64, f64, f64) {
        let c = self.inner.current;
        (c[0], c[1], c[2])
    }
    /// A copy with another current (m/s, base frame).
    fn with_current(&self, py: Python<'_>, current: &Bound<'_, PyAny>) -> PyResult<Self> {
        Fluid::new(py, self.inner.density, self.inner.kinematic_viscosity, Some(current))
    }
    fn __repr__(&self) -> String {
        let c = self.inner.current;
        format!(
            "Fluid(density={}, kinematic_viscosity={:e}, current=({}, {}, {}))",
            self.inner.density, self.inner.kinematic_viscosity, c[0], c[1], c[2]
        )
    }
}

/// A serial arm, read-only: every method computes from the state it is given.
#[pyclass(module = "hydroarm", frozen)]
pub struct Arm {
    pub(crate) model: Arc<Model>,
    source: Option<String>,
    file: String,
    /// A workspace kept for one-state calls (a call that finds it busy makes its own).
    scratch: Mutex<Option<Data>>,
}

impl Clone for Arm {
    fn clone(&self) -> Self {
        Arm::new(self.model.clone(), self.source.clone(), self.file.clone())
    }
}

impl Arm {
    pub(crate) fn new(model: Arc<Model>, source: Option<String>, file: String) -> Self {
        Arm { model, source, file, scratch: Mutex::new(None) }
    }

    /// Evaluate a per-state function over one state or a batch; `m` outputs per state.
    fn eval<F>(&self, py: Python<'_>, rows: &Rows, m: usize, f: F) -> PyResult<Vec<f64>>
    where
        F: Fn(&mut Data, &[&[f64]], &mut [f64]) -> hydroarm::Result<()> + Sync + Send,
    {
        let model = &*self.model;
        let mut out = vec![0.0; rows.count * m];
        if rows.count == 1 {
            let row: Vec<&[f64]> = rows.arrays.iter().map(|a| a.as_slice()).collect();
            match self.scratch.try_lock() {
                Ok(mut guard) => {
                    let data = guard.get_or_insert_with(|| Data::new(model));
                    f(data, &row, &mut out).map_err(to_py)?;
                }
                Err(_) => f(&mut Data::new(model), &row, &mut out).map_err(to_py)?,
            }
        } else {
            let inputs: Vec<(&str, &[f64], usize)> =
                rows.names.iter().zip(&rows.arrays).zip(&rows.widths).map(|((n, a), w)| (*n, a.as_slice(), *w)).collect();
            py.allow_threads(|| for_each_row(model, &inputs, &mut out, m, &f)).map_err(to_py)?;
        }
        Ok(out)
    }
}

impl Arm {
    /// The index of the frame a `frame` argument names (a string), or a `ValueError`.
    fn frame_index(&self, frame: &Bound<'_, PyAny>) -> PyResult<usize> {
        let name: String = frame
            .extract()
            .map_err(|_| PyValueError::new_err(format!("frame: expected a frame's name (a string), got {}", frame.repr().map_or("?".into(), |r| r.to_string()))))?;
        self.model.frame(&name).map_err(to_py)
    }

    /// One state given the common way — each argument a 1-D, C-contiguous float64 array of
    /// `n` values — evaluated without converting the arguments: their values are read in
    /// place, `f(data, inputs, out)` fills the `m` outputs of a new array. `None` for
    /// anything else (batches, lists, other dtypes, wrong lengths), which the general path
    /// converts or refuses with its messages.
    fn one_state<'py, F>(&self, py: Python<'py>, args: &[&Bound<'py, PyAny>], m: usize, f: F) -> PyResult<Option<Bound<'py, PyAny>>>
    where
        F: FnOnce(&mut Data, &[&[f64]], &mut [f64]) -> hydroarm::Result<()>,
    {
        let (nq, nv) = (self.model.nq(), self.model.nv());
        let mut arrays = [None, None, None];
        for (k, (slot, a)) in arrays.iter_mut().zip(args).enumerate() {
            let Ok(a) = a.downcast::<PyArray1<f64>>() else { return Ok(None) };
            // (every caller passes q first)
            if a.len() != if k == 0 { nq } else { nv } || !a.is_c_contiguous() {
                return Ok(None);
            }
            *slot = Some(a);
        }
        let mut values = [&[][..], &[][..], &[][..]];
        for (v, a) in values.iter_mut().zip(arrays.iter().flatten()) {
            // SAFETY: read while this thread holds the GIL and before it runs any Python code,
            // so nothing can write the array meanwhile (numpy's borrow tracking would cost
            // more than the recursion).
            *v = unsafe { a.as_slice() }.map_err(|e| PyValueError::new_err(e.to_string()))?;
        }
        let out = PyArray1::<f64>::zeros(py, m, false);
        {
            // SAFETY: `out` is new and not yet shared.
            let o = unsafe { out.as_slice_mut() }.map_err(|e| PyValueError::new_err(e.to_string()))?;
            let values = &values[..args.len()];
            match self.scratch.try_lock() {
                Ok(mut guard) => f(guard.get_or_insert_with(|| Data::new(&self.model)), values, o),
                Err(_) => f(&mut Data::new(&self.model), values, o),
            }
            .map_err(to_py)?;
        }
        Ok(Some(out.into_any()))
    }

    /// RNEA of `terms` over a batch of states given as C-contiguous float64 `(N, n)` arrays,
    /// several states per instruction (`algo::batch`), in parallel with the GIL released,
    /// reading the arrays in place and writing the result into a new array. `None` for
    /// anything else (one state, other dtypes or layouts, wrong shapes), which the general
    /// path converts or refuses with its messages.
    fn rnea_lanes<'py>(
        &self,
        py: Python<'py>,
        args: &[&Bound<'py, PyAny>],
        terms: hydroarm::Terms,
    ) -> PyResult<Option<Bound<'py, PyAny>>> {
        let n = self.model.dof();
        if self.model.floating() {
            // (lanes are for fixed bases: a floating base takes the per-state path)
            return Ok(None);
        }
        let mut arrays = Vec::with_capacity(3);
        for a in args {
            let Ok(a) = a.downcast::<PyArray2<f64>>() else { return Ok(None) };
            if !a.is_c_contiguous() || a.shape()[1] != n || a.shape()[0] < 2 {
                return Ok(None);
            }
            arrays.push(a.readonly());
        }
        let rows = arrays[0].shape()[0];
        if arrays.iter().any(|a| a.shape()[0] != rows) {
            return Ok(None);
        }
        let slices: Vec<&[f64]> = arrays.iter().map(|a| a.as_slice().expect("checked C-contiguous")).collect();
        self.lanes_out(py, rows, &slices, terms).map(Some)
    }

    /// RNEA of `terms` over `rows` states, `args` the `(rows, n)` row-major `q` and, if
    /// given, `q̇` and `q̈` (zero otherwise), into a new `(rows, n)` array.
    fn lanes_out<'py>(
        &self,
        py: Python<'py>,
        rows: usize,
        args: &[&[f64]],
        terms: hydroarm::Terms,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.model.dof();
        let zeros = if args.len() < 3 { vec![0.0; rows * n] } else { vec![] };
        let part = |k: usize| args.get(k).copied().unwrap_or(&zeros);
        let (q, qd, qdd) = (part(0), part(1), part(2));
        // SAFETY: `new` leaves the values uninitialised; `rnea_batch` writes every one of them
        // before the array is returned, and on an error the array is dropped unseen.
        let out = unsafe { PyArray2::<f64>::new(py, [rows, n], false) };
        {
            let mut out_rw = out.readwrite();
            let out_slice = out_rw.as_slice_mut().map_err(|e| PyValueError::new_err(e.to_string()))?;
            let model = &*self.model;
            // numpy's own loops read arrays without the GIL too: another thread that writes
            // them meanwhile gets no guarantee about the result
            py.allow_threads(|| rnea_batch(model, q, qd, qdd, terms, out_slice, None)).map_err(to_py)?;
        }
        Ok(out.into_any())
    }
}

/// The row-major data of converted arguments, as slices.
fn slices(rows: &Rows) -> Vec<&[f64]> {
    rows.arrays.iter().map(|a| a.as_slice()).collect()
}

fn pose_matrix(p: &Pose) -> [[f64; 4]; 4] {
    p.to_matrix()
}

/// Shape a flat result as `(m,)` or `(N, m)`.
fn vector_out<'py>(py: Python<'py>, rows: &Rows, m: usize, out: Vec<f64>) -> PyResult<Bound<'py, PyAny>> {
    if rows.batched {
        Ok(PyArray1::from_vec(py, out).reshape([rows.count, m])?.into_any())
    } else {
        Ok(PyArray1::from_vec(py, out).into_any())
    }
}

/// Shape a flat result as `(r, c)` or `(N, r, c)`.
fn matrix_out<'py>(py: Python<'py>, rows: &Rows, r: usize, c: usize, out: Vec<f64>) -> PyResult<Bound<'py, PyAny>> {
    let flat = PyArray1::from_vec(py, out);
    if rows.batched {
        Ok(flat.reshape([rows.count, r, c])?.into_any())
    } else {
        Ok(flat.reshape([r, c])?.into_any())
    }
}

/// The external wrenches of one state, if they were given (the fourth input).
fn fext_rows(x: &[&[f64]]) -> Option<Vec<Vec6>> {
    x.get(3).map(|f| f.chunks(6).map(Vec6::from_column_slice).collect())
}


#[pymethods]
impl Arm {
    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.model.dof()
    }
    /// Model name.
    #[getter]
    fn name(&self) -> String {
        self.model.name.clone()
    }
    /// Joint names, base to tip.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joints.iter().map(|j| j.name.clone()).collect()
    }
    /// Joint types of the moving joints: `"revolute"`, `"continuous"` or `"prismatic"`.
    #[getter]
    fn joint_types(&self) -> Vec<&'static str> {
        self.model.joints.iter().map(|j| j.kind.name()).collect()
    }
    /// Number of position coordinates (equal to `nv` while every joint has one degree of
    /// freedom).
    #[getter]
    fn nq(&self) -> usize {
        self.model.nq()
    }
    /// Number of velocity coordinates: the length of `q̇`, `q̈` and `τ`.
    #[getter]
    fn nv(&self) -> usize {
        self.model.nv()
    }
    /// The moving bodies' link names, body order (fixed links are merged into their parents:
    /// see `frame_names`).
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.model.links.iter().map(|l| l.name.clone()).collect()
    }
    /// Whether the base floats (a vehicle): then `nq = 7 + dof`, `nv = 6 + dof`, and `q`
    /// starts with the vehicle's position in the world and unit quaternion `x y z w`, `v` with
    /// its body-frame linear and angular velocity (Pinocchio's free flyer).
    #[getter]
    fn floating(&self) -> bool {
        self.model.floating()
    }

    /// The vehicle of a floating base, or `None`: a dict with `name`, `mass` (kg), `com`,
    /// `volume` (m³), `cob`, `added_mass` (6×6, Fossen's order `[u v w p q r]`, about the
    /// base origin) and `thrusters` (a list of dicts: `name`, `at`, `direction`, `min`,
    /// `max`, `time_constant`).
    fn vehicle<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(v) = &self.model.vehicle else { return Ok(None) };
        let b = &self.model.base;
        let d = PyDict::new(py);
        d.set_item("name", &v.name)?;
        d.set_item("mass", b.mass)?;
        d.set_item("com", b.com.as_slice().to_vec())?;
        d.set_item("volume", b.volume)?;
        d.set_item("cob", b.cob.as_slice().to_vec())?;
        // [angular; linear] inside, Fossen's [linear; angular] here
        let a = &v.body.added;
        let fossen: Vec<Vec<f64>> = (0..6).map(|r| (0..6).map(|c| a[((r + 3) % 6, (c + 3) % 6)]).collect()).collect();
        d.set_item("added_mass", fossen)?;
        let thrusters = pyo3::types::PyList::empty(py);
        for t in &v.thrusters {
            let td = PyDict::new(py);
            td.set_item("name", &t.name)?;
            td.set_item("at", t.position.as_slice().to_vec())?;
            td.set_item("direction", t.direction.as_slice().to_vec())?;
            td.set_item("min", t.min)?;
            td.set_item("max", t.max)?;
            td.set_item("time_constant", t.time_constant)?;
            thrusters.append(td)?;
        }
        d.set_item("thrusters", thrusters)?;
        Ok(Some(d))
    }

    /// Where the base frame is in the world (4×4; the model file's `[base]`, identity by
    /// default). Every other pose and vector of the arm is in the base frame.
    #[getter]
    fn mount(&self) -> [[f64; 4]; 4] {
        self.model.mount.to_matrix()
    }
    /// Each body's parent body, `-1` for the base.
    #[getter]
    fn parents(&self) -> Vec<i64> {
        self.model.parents.iter().map(|p| p.map_or(-1, |p| p as i64)).collect()
    }
    /// Every named frame: each body's own, the merged fixed links', `"tool"`, the others.
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model.frames.iter().map(|f| f.name.clone()).collect()
    }
    /// The named frames as a list of dicts: name, body (its index, `-1` for the base) and
    /// placement (4×4, in that body's frame).
    fn frames<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.model
            .frames
            .iter()
            .map(|f| {
                let d = PyDict::new(py);
                d.set_item("name", &f.name)?;
                d.set_item("body", f.body.map_or(-1, |b| b as i64))?;
                d.set_item("placement", pose_matrix(&f.placement))?;
                Ok(d)
            })
            .collect()
    }
    /// The fluid the arm is in, or None (vacuum/air).
    #[getter]
    fn fluid(&self) -> Option<Fluid> {
        self.model.fluid.map(|inner| Fluid { inner })
    }
    /// Gravitational acceleration, m/s², base frame.
    #[getter]
    fn gravity_vector(&self) -> (f64, f64, f64) {
        let g = self.model.gravity;
        (g[0], g[1], g[2])
    }
    /// The model file's text, where the arm came from one.
    #[getter]
    fn source(&self) -> Option<String> {
        self.source.clone()
    }
    /// The model file's name (a path, `<builtin NAME>` or `<string>`).
    #[getter]
    fn file(&self) -> String {
        self.file.clone()
    }
    /// Warnings found while loading (suspicious but usable values).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.model.warnings.clone()
    }

    /// Per-link properties as a list of dicts: name, mass, com, inertia, volume, cob,
    /// cylinders (from, to, diameter, cd, ca, cf), lumped bodies (placement, added_mass,
    /// linear_damping, quadratic_damping; Fossen's order), and the 6×6 rigid and added-mass
    /// matrices about the link origin.
    fn links<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.model
            .links
            .iter()
            .zip(&self.model.bodies)
            .map(|(l, b)| {
                let d = PyDict::new(py);
                d.set_item("name", &l.name)?;
                d.set_item("mass", l.mass)?;
                d.set_item("com", [l.com[0], l.com[1], l.com[2]])?;
                let i: [[f64; 3]; 3] = std::array::from_fn(|r| std::array::from_fn(|c| l.inertia[(r, c)]));
                d.set_item("inertia", i)?;
                d.set_item("volume", l.volume)?;
                d.set_item("cob", [l.cob[0], l.cob[1], l.cob[2]])?;
                let cyls = l
                    .cylinders
                    .iter()
                    .map(|c| {
                        let cd = PyDict::new(py);
                        cd.set_item("from", [c.from[0], c.from[1], c.from[2]])?;
                        cd.set_item("to", [c.to[0], c.to[1], c.to[2]])?;
                        cd.set_item("diameter", c.diameter)?;
                        match c.cd {
                            hydroarm::DragCoefficient::Fixed(v) => cd.set_item("cd", v)?,
                            hydroarm::DragCoefficient::Dnv => cd.set_item("cd", "dnv")?,
                        }
                        cd.set_item("ca", c.ca)?;
                        cd.set_item("cf", c.cf)?;
                        Ok(cd)
                    })
                    .collect::<PyResult<Vec<_>>>()?;
                d.set_item("cylinders", cyls)?;
                let six = |m: &hydroarm::spatial::Mat6| -> [[f64; 6]; 6] {
                    std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)]))
                };
                let lumped = l
                    .lumped
                    .iter()
                    .map(|b| {
                        let ld = PyDict::new(py);
                        ld.set_item("placement", b.placement.to_matrix())?;
                        ld.set_item("added_mass", six(&b.added_mass))?;
                        ld.set_item("linear_damping", six(&b.linear))?;
                        ld.set_item("quadratic_damping", b.quadratic)?;
                        let cross: Vec<(usize, usize, usize, f64, bool)> =
                            b.cross.iter().map(|t| (t.i + 1, t.j + 1, t.k + 1, t.c, t.abs)).collect();
                        ld.set_item("quadratic_cross", cross)?;
                        Ok(ld)
                    })
                    .collect::<PyResult<Vec<_>>>()?;
                d.set_item("lumped", lumped)?;
                d.set_item("rigid_inertia", six(&b.rigid))?;
                d.set_item("added_mass", six(&b.added))?;
                Ok(d)
            })
            .collect()
    }

    /// Per-joint placement as a list of dicts: name, type, `pre` (4×4), `axis` (unit, in the
    /// frame after `pre`), `offset`, `post` (4×4), and `S` (the motion subspace, body frame,
    /// `[ω; v]`). Body `i` sits in its parent at `pre · J(q + offset) · post`.
    fn joints<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.model
            .joints
            .iter()
            .map(|j| {
                let d = PyDict::new(py);
                d.set_item("name", &j.name)?;
                d.set_item("type", j.kind.name())?;
                d.set_item("pre", pose_matrix(&j.pre))?;
                d.set_item("axis", [j.axis[0], j.axis[1], j.axis[2]])?;
                d.set_item("offset", j.offset)?;
                d.set_item("post", pose_matrix(&j.post))?;
                d.set_item("S", j.s.as_slice().to_vec())?;
                Ok(d)
            })
            .collect()
    }

    /// The tool frame in the frame of the link it is fixed on (4×4).
    #[getter]
    fn tool(&self) -> [[f64; 4]; 4] {
        pose_matrix(&self.model.frames[self.model.tool].placement)
    }

    /// The payload as a dict (mass, com, inertia, volume, cob), or None.
    fn payload<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.model
            .payload
            .as_ref()
            .map(|p| {
                let d = PyDict::new(py);
                d.set_item("mass", p.mass)?;
                d.set_item("com", [p.com[0], p.com[1], p.com[2]])?;
                let i: [[f64; 3]; 3] = std::array::from_fn(|r| std::array::from_fn(|c| p.inertia[(r, c)]));
                d.set_item("inertia", i)?;
                d.set_item("volume", p.volume)?;
                d.set_item("cob", [p.cob[0], p.cob[1], p.cob[2]])?;
                Ok(d)
            })
            .transpose()
    }

    /// A copy of the arm in `fluid` (a `Fluid`), or in vacuum/air (`None`).
    #[pyo3(signature = (fluid))]
    fn with_fluid(&self, fluid: Option<Fluid>) -> Arm {
        Arm::new(Arc::new(self.model.with_fluid(fluid.map(|f| f.inner))), self.source.clone(), self.file.clone())
    }

    /// The arm with its vehicle held still at the world's origin: a fixed base, the vehicle's
    /// weight and buoyancy the base's static load (the model of `mode = "held"`). A fixed-base
    /// arm comes back as it is.
    fn held_still(&self) -> Arm {
        if !self.model.floating() {
            return self.clone();
        }
        Arm::new(Arc::new(self.model.held_still()), None, self.file.clone())
    }

    /// A copy of the arm without its payload.
    fn without_payload(&self) -> Arm {
        Arm::new(Arc::new(self.model.with_payload(None)), self.source.clone(), self.file.clone())
    }

    /// Joint torques `τ = D'(q) q̈ + H(q, q̇) + G(q) + T(q, q̇) - Σ Jᵢᵀ fextᵢ`.
    #[pyo3(signature = (q, qd, qdd, fext = None))]
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        fext: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.model.nv();
        if fext.is_none_or(|f| f.is_none()) {
            let one = self.one_state(py, &[q, qd, qdd], n, |data, x, out| {
                out.copy_from_slice(hydroarm::rnea(&self.model, data, x[0], x[1], x[2], None, hydroarm::Terms::ALL)?);
                Ok(())
            })?;
            if let Some(out) = one {
                return Ok(out);
            }
            if let Some(out) = self.rnea_lanes(py, &[q, qd, qdd], hydroarm::Terms::ALL)? {
                return Ok(out);
            }
        }
        let mut rows = state_args(py, &[("q", q), ("qd", qd), ("qdd", qdd)], self.model.nq(), self.model.nv())?;
        args::add_fext(py, &mut rows, fext, self.model.dof())?;
        if rows.batched && rows.arrays.len() == 3 && !self.model.floating() {
            return self.lanes_out(py, rows.count, &slices(&rows), hydroarm::Terms::ALL);
        }
        let out = self.eval(py, &rows, n, |data, x, out| {
            let fr = fext_rows(x);
            let tau = hydroarm::rnea(&self.model, data, x[0], x[1], x[2], fr.as_deref(), hydroarm::Terms::ALL)?;
            out.copy_from_slice(tau);
            Ok(())
        })?;
        vector_out(py, &rows, n, out)
    }

    /// The joint-space mass matrix `D'(q)`, added mass included: `(n, n)` or `(N, n, n)`.
    fn mass_matrix<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.model.nv();
        let rows = state_args(py, &[("q", q)], self.model.nq(), self.model.nv())?;
        let out = self.eval(py, &rows, n * n, |data, x, out| {
            hydroarm::mass_matrix(&self.model, data, x[0])?;
            out.copy_from_slice(&data.m);
            Ok(())
        })?;
        matrix_out(py, &rows, n, n, out)
    }

    /// The inertial regressor `Y(q, q̇, q̈)`: `(n, 10 n)` or `(N, n, 10 n)`, ten columns per
    /// body in the order of `INERTIAL_PARAMETER_NAMES`; `Y @ arm.inertial_parameters().ravel()`
    /// is the torque the arm needs in vacuum. A fixed base only.
    fn regressor<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.model.dof();
        if self.model.floating() {
            return Err(to_py(hydroarm::Error::model(
                "vehicle",
                "the inertial regressor is for an arm on a fixed base (arm.held_still() gives one)",
            )));
        }
        let rows = state_args(py, &[("q", q), ("qd", qd), ("qdd", qdd)], self.model.nq(), self.model.nv())?;
        let out = self.eval(py, &rows, n * 10 * n, |data, x, out| {
            out.copy_from_slice(hydroarm::algo::regressor(&self.model, data, x[0], x[1], x[2])?);
            Ok(())
        })?;
        matrix_out(py, &rows, n, 10 * n, out)
    }

    /// Each body's ten inertial parameters, link and payload together: `(n, 10)`, in the
    /// order of `INERTIAL_PARAMETER_NAMES` (mass kg, first moment `m c` kg m, inertia about
    /// the body origin kg m², body coordinates).
    fn inertial_parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pi = hydroarm::algo::inertial_parameters(&self.model);
        let n = self.model.dof();
        Ok(numpy::PyArray1::from_vec(py, pi).reshape([n, 10])?.into_any())
    }

    /// Joint accelerations `q̈` under torques `tau` (articulated-body algorithm).
    #[pyo3(signature = (q, qd, tau, fext = None))]
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        fext: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.model.nv();
        if fext.is_none_or(|f| f.is_none()) {
            let one = self.one_state(py, &[q, qd, tau], n, |data, x, out| {
                out.copy_from_slice(hydroarm::forward_dynamics(&self.model, data, x[0], x[1], x[2], None)?);
                Ok(())
            })?;
            if let Some(out) = one {
                return Ok(out);
            }
        }
        let mut rows = state_args(py, &[("q", q), ("qd", qd), ("tau", tau)], self.model.nq(), self.model.nv())?;
        args::add_fext(py, &mut rows, fext, self.model.dof())?;
        let out = self.eval(py, &rows, n, |data, x, out| {
            let fr = fext_rows(x);
            let qdd = hydroarm::forward_dynamics(&self.model, data, x[0], x[1], x[2], fr.as_deref())?;
            out.copy_from_slice(qdd);
            Ok(())
        })?;
        vector_out(py, &rows, n, out)
    }

    /// `G(q)`: torques holding the arm still against weight and buoyancy (payload included).
    fn gravity<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.model.nv();
        let one = self.one_state(py, &[q], n, |data, x, out| {
            out.copy_from_slice(hydroarm::gravity(&self.model, data, x[0])?);
            Ok(())
        })?;
        if let Some(out) = one {
            return Ok(out);
        }
        if let Some(out) = self.rnea_lanes(py, &[q], hydroarm::algo::GRAVITY)? {
            return Ok(out);
        }
        let rows = state_args(py, &[("q", q)], self.model.nq(), self.model.nv())?;
        if rows.batched && !self.model.floating() {
            return self.lanes_out(py, rows.count, &slices(&rows), hydroarm::algo::GRAVITY);
        }
        let out = self.eval(py, &rows, n, |data, x, out| {
            out.copy_from_slice(hydroarm::gravity(&self.model, data, x[0])?);
            Ok(())
        })?;
        vector_out(py, &rows, n, out)
    }

    /// `H(q, q̇)`: Coriolis and centrifugal torques, rigid and added mass; no weight, no drag.
    fn bias<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, qd: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.model.nv();
        let one = self.one_state(py, &[q, qd], n, |data, x, out| {
            out.copy_from_slice(hydroarm::bias(&self.model, data, x[0], x[1])?);
            Ok(())
        })?;
        if let Some(out) = one {
            return Ok(out);
        }
        if let Some(out) = self.rnea_lanes(py, &[q, qd], hydroarm::algo::BIAS)? {
            return Ok(out);
        }
        let rows = state_args(py, &[("q", q), ("qd", qd)], self.model.nq(), self.model.nv())?;
        if rows.batched && !self.model.floating() {
            return self.lanes_out(py, rows.count, &slices(&rows), hydroarm::algo::BIAS);
        }
        let out = self.eval(py, &rows, n, |data, x, out| {
            out.copy_from_slice(hydroarm::bias(&self.model, data, x[0], x[1])?);
            Ok(())
        })?;
        vector_out(py, &rows, n, out)
    }

    /// `T(q, q̇)`: torques overcoming strip-theory drag (zero in vacuum).
    fn drag<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, qd: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.model.nv();
        let one = self.one_state(py, &[q, qd], n, |data, x, out| {
            out.copy_from_slice(hydroarm::drag(&self.model, data, x[0], x[1])?);
            Ok(())
        })?;
        if let Some(out) = one {
            return Ok(out);
        }
        if let Some(out) = self.rnea_lanes(py, &[q, qd], hydroarm::algo::DRAG)? {
            return Ok(out);
        }
        let rows = state_args(py, &[("q", q), ("qd", qd)], self.model.nq(), self.model.nv())?;
        if rows.batched && !self.model.floating() {
            return self.lanes_out(py, rows.count, &slices(&rows), hydroarm::algo::DRAG);
        }
        let out = self.eval(py, &rows, n, |data, x, out| {
            out.copy_from_slice(hydroarm::drag(&self.model, data, x[0], x[1])?);
            Ok(())
        })?;
        vector_out(py, &rows, n, out)
    }

    /// Wrench `[moment; force]` the arm applies to its base (the vehicle), base frame, about
    /// the base origin: `(6,)` or `(N, 6)`.
    fn base_wrench<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let rows = state_args(py, &[("q", q), ("qd", qd), ("qdd", qdd)], self.model.nq(), self.model.nv())?;
        let out = self.eval(py, &rows, 6, |data, x, out| {
            let w = hydroarm::base_wrench(&self.model, data, x[0], x[1], x[2])?;
            out.copy_from_slice(w.as_slice());
            Ok(())
        })?;
        vector_out(py, &rows, 6, out)
    }

    /// Poses (4×4, base frame) of every link frame and then the tool frame: `(n+1, 4, 4)`
    /// or `(N, n+1, 4, 4)`.
    fn forward_kinematics<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.model.dof();
        let rows = state_args(py, &[("q", q)], self.model.nq(), self.model.nv())?;
        let out = self.eval(py, &rows, (n + 1) * 16, |data, x, out| {
            let tool = hydroarm::forward_kinematics(&self.model, data, x[0])?;
            for (k, p) in data.o.iter().chain(std::iter::once(&tool)).enumerate() {
                let m = pose_matrix(p);
                for r in 0..4 {
                    out[k * 16 + r * 4..k * 16 + r * 4 + 4].copy_from_slice(&m[r]);
                }
            }
            Ok(())
        })?;
        let flat = PyArray1::from_vec(py, out);
        if rows.batched {
            Ok(flat.reshape([rows.count, n + 1, 4, 4])?.into_any())
        } else {
            Ok(flat.reshape([n + 1, 4, 4])?.into_any())
        }
    }

    /// The tool frame's pose (4×4, base frame): `(4, 4)` or `(N, 4, 4)`.
    fn tool_pose<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let rows = state_args(py, &[("q", q)], self.model.nq(), self.model.nv())?;
        let out = self.eval(py, &rows, 16, |data, x, out| {
            let m = pose_matrix(&hydroarm::forward_kinematics(&self.model, data, x[0])?);
            for r in 0..4 {
                out[r * 4..r * 4 + 4].copy_from_slice(&m[r]);
            }
            Ok(())
        })?;
        matrix_out(py, &rows, 4, 4, out)
    }

    /// The pose (4×4, base frame) of the named frame: `(4, 4)` or `(N, 4, 4)`.
    fn frame_pose<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, frame: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let k = self.frame_index(frame)?;
        let rows = state_args(py, &[("q", q)], self.model.nq(), self.model.nv())?;
        let out = self.eval(py, &rows, 16, |data, x, out| {
            hydroarm::forward_kinematics(&self.model, data, x[0])?;
            let m = pose_matrix(&hydroarm::frame_pose(&self.model, data, k));
            for r in 0..4 {
                out[r * 4..r * 4 + 4].copy_from_slice(&m[r]);
            }
            Ok(())
        })?;
        matrix_out(py, &rows, 4, 4, out)
    }

    /// Geometric Jacobian of a named frame (the tool's by default), base frame, rows
    /// `[ω; v]` (the frame's angular velocity, the velocity of its origin): `(6, n)` or
    /// `(N, 6, n)`. Columns of joints that do not move the frame are zero.
    #[pyo3(signature = (q, frame = None))]
    fn jacobian<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, frame: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.model.nv();
        let k = match frame {
            Some(f) if !f.is_none() => self.frame_index(f)?,
            _ => self.model.tool,
        };
        let rows = state_args(py, &[("q", q)], self.model.nq(), self.model.nv())?;
        let out = self.eval(py, &rows, 6 * n, |data, x, out| {
            let j = hydroarm::frame_jacobian(&self.model, data, x[0], k)?;
            for r in 0..6 {
                for c in 0..n {
                    out[r * n + c] = j[(r, c)];
                }
            }
            Ok(())
        })?;
        matrix_out(py, &rows, 6, n, out)
    }

    /// The torques split by origin: a dict of name → `(n,)` or `(N, n)` arrays, names
    /// `rigid_inertia, rigid_coriolis, gravity, buoyancy, added_mass, drag, payload`; they
    /// sum to `inverse_dynamics`.
    fn torque_terms<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.model.nv();
        let k = TERM_NAMES.len();
        let rows = state_args(py, &[("q", q), ("qd", qd), ("qdd", qdd)], self.model.nq(), self.model.nv())?;
        let out = if rows.count > 1 {
            // many states: a state per SIMD lane
            let mut out = vec![0.0; rows.count * k * n];
            let (q, qd, qdd) = (&rows.arrays[0], &rows.arrays[1], &rows.arrays[2]);
            py.allow_threads(|| torque_terms_batch(&self.model, q, qd, qdd, &mut out)).map_err(to_py)?;
            out
        } else {
            self.eval(py, &rows, k * n, |data, x, out| {
                let t = hydroarm::torque_terms(&self.model, data, x[0], x[1], x[2])?;
                for (p, part) in t.parts.iter().enumerate() {
                    out[p * n..(p + 1) * n].copy_from_slice(part);
                }
                Ok(())
            })?
        };
        // out is (N, k, n); hand back one (N, n) array per part
        let d = PyDict::new(py);
        for (p, name) in TERM_NAMES.iter().enumerate() {
            let part: Vec<f64> = (0..rows.count).flat_map(|r| out[(r * k + p) * n..(r * k + p + 1) * n].iter().copied()).collect();
            d.set_item(*name, vector_out(py, &rows, n, part)?)?;
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let fluid = match &self.model.fluid {
            Some(f) => format!("fluid density {} kg/m³", f.density),
            None => "dry".into(),
        };
        let base = match &self.model.vehicle {
            Some(v) => format!(" on a floating vehicle '{}'", v.name),
            None => String::new(),
        };
        format!("<hydroarm.Arm '{}': {} joints{base}, {}>", self.model.name, self.model.dof(), fluid)
    }
}

/// Issue a model's load warnings as `hydroarm.ModelWarning`s, once per load, pointing at
/// the caller's line.
fn warn_model(py: Python<'_>, m: &Model) -> PyResult<()> {
    for w in &m.warnings {
        let message = std::ffi::CString::new(w.replace('\0', "\\0"))?;
        PyErr::warn(py, &py.get_type::<ModelWarning>(), &message, 1)?;
    }
    Ok(())
}

/// Load a model: a built-in name (`"lin2010"`) or a path to a `.toml` model file.
#[pyfunction]
fn load(py: Python<'_>, model: &str) -> PyResult<Arm> {
    let (text, file) = hydroarm::io::read_source(model).map_err(to_py)?;
    let m = hydroarm::io::load_str(&text, &file).map_err(to_py)?;
    warn_model(py, &m)?;
    Ok(Arm::new(Arc::new(m), Some(text), file))
}

/// Load a model from TOML text; `name` labels it in error messages.
#[pyfunction]
#[pyo3(signature = (text, name = "<string>"))]
fn loads(py: Python<'_>, text: &str, name: &str) -> PyResult<Arm> {
    let m = hydroarm::io::load_str(text, name).map_err(to_py)?;
    warn_model(py, &m)?;
    Ok(Arm::new(Arc::new(m), Some(text.to_string()), name.to_string()))
}

/// A model file's text as a TOML document (nested dicts, lists, floats, ints, strings,
/// bools; a date or time as its TOML text), parsed by the model loader's own parser (TOML
/// 1.1): the one reader of model files, for the package's layers that read their tables.
#[pyfunction]
fn parse_toml(py: Python<'_>, text: &str, name: &str) -> PyResult<PyObject> {
    let doc = hydroarm::io::parse_document(text, name).map_err(to_py)?;
    toml_to_py(py, &toml::Value::Table(doc))
}

fn toml_to_py(py: Python<'_>, v: &toml::Value) -> PyResult<PyObject> {
    use pyo3::IntoPyObjectExt;
    Ok(match v {
        toml::Value::String(s) => s.into_py_any(py)?,
        toml::Value::Integer(i) => i.into_py_any(py)?,
        toml::Value::Float(f) => f.into_py_any(py)?,
        toml::Value::Boolean(b) => b.into_py_any(py)?,
        toml::Value::Datetime(d) => d.to_string().into_py_any(py)?,
        toml::Value::Array(a) => {
            let list = pyo3::types::PyList::empty(py);
            for x in a {
                list.append(toml_to_py(py, x)?)?;
            }
            list.into_any().unbind()
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, toml_to_py(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

/// The number of states a batch runs side by side in SIMD lanes on this CPU:
/// `HYDROARM_LANES`, or the fastest width measured at the first call.
#[pyfunction]
fn lane_width(py: Python<'_>) -> usize {
    py.allow_threads(|| hydroarm::algo::batch::best_width().lanes())
}

/// [`lane_width`] in words, with the instructions (e.g. "8 lanes (AVX-512)").
#[pyfunction]
fn lane_kind(py: Python<'_>) -> &'static str {
    py.allow_threads(|| hydroarm::algo::batch::best_width().describe())
}

/// Names of the built-in models.
#[pyfunction]
fn builtin_models() -> Vec<&'static str> {
    hydroarm::io::BUILTIN.iter().map(|(n, _)| *n).collect()
}

/// The text of a built-in model file.
#[pyfunction]
fn builtin_source(name: &str) -> PyResult<String> {
    hydroarm::io::BUILTIN
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| t.to_string())
        .ok_or_else(|| ModelError::new_err(format!("{name}: not a built-in model")))
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<Arm>()?;
    m.add_class::<Fluid>()?;
    m.add("ModelError", py.get_type::<ModelError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("ModelWarning", py.get_type::<ModelWarning>())?;
    m.add("TERM_NAMES", TERM_NAMES.to_vec())?;
    m.add("INERTIAL_PARAMETER_NAMES", hydroarm::algo::PARAMETER_NAMES.to_vec())?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(loads, m)?)?;
    m.add_function(wrap_pyfunction!(parse_toml, m)?)?;
    m.add_function(wrap_pyfunction!(builtin_models, m)?)?;
    m.add_function(wrap_pyfunction!(lane_width, m)?)?;
    m.add_function(wrap_pyfunction!(lane_kind, m)?)?;
    m.add_function(wrap_pyfunction!(builtin_source, m)?)?;
    sim::register(m)?;
    Ok(())
}
