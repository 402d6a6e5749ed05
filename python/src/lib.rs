//! `cosim._cosim`: the Rust half of the Python package `cosim` (PyO3).
//!
//! The node protocol (iceoryx2, the futex wake-up, the handshake) stays in
//! `node::ControllerNode` and `ObserverNode`; this module hands each step to Python as
//! NumPy arrays and takes the torque back, with the GIL released while it
//! waits. `cosim.run` runs a scenario with either engine into a run
//! directory, the distributed one with `python -m cosim node` as cosim's
//! own nodes. python/cosim/__init__.py is the documented interface.

use std::path::PathBuf;

use graph::nodes::{ControllerNode, JoinedRun, ObserverNode, UserNodeError};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

pyo3::create_exception!(_cosim, NodeError, PyRuntimeError, "The node protocol failed: the run is over for this node.");

fn node_err(e: UserNodeError) -> PyErr {
    NodeError::new_err(e.to_string())
}

/// One control step: `k`, `t` (s), the estimate `q`, `qd` and the
/// reference `q_ref`, `qd_ref`, `qdd_ref` at `t` (fresh float64 arrays).
#[pyclass(frozen, module = "cosim._cosim")]
struct Step {
    /// Control step number.
    #[pyo3(get)]
    k: u64,
    /// The sampling instant of step `k` (s): `k · period`, plus the
    /// step's draw of `timing.jitter` when the scenario sets one.
    #[pyo3(get)]
    t: f64,
    /// Estimated positions q̂ (rad).
    #[pyo3(get)]
    q: Py<PyArray1<f64>>,
    /// Estimated velocities q̂̇ (rad/s).
    #[pyo3(get)]
    qd: Py<PyArray1<f64>>,
    /// Reference positions (rad).
    #[pyo3(get)]
    q_ref: Py<PyArray1<f64>>,
    /// Reference velocities (rad/s).
    #[pyo3(get)]
    qd_ref: Py<PyArray1<f64>>,
    /// Reference accelerations (rad/s²).
    #[pyo3(get)]
    qdd_ref: Py<PyArray1<f64>>,
}

#[pymethods]
impl Step {
    fn __repr__(&self, py: Python<'_>) -> String {
        let v = |a: &Py<PyArray1<f64>>| format!("{:?}", a.bind(py).to_vec().unwrap_or_default());
        format!(
            "Step(k={}, t={}, q={}, qd={}, q_ref={}, qd_ref={}, qdd_ref={})",
            self.k,
            self.t,
            v(&self.q),
            v(&self.qd),
            v(&self.q_ref),
            v(&self.qd_ref),
            v(&self.qdd_ref)
        )
    }
}

/// What a node knows of the run it joined (the base of `Controller` and
/// `Observer`).
#[pyclass(unsendable, subclass, module = "cosim._cosim")]
struct Joined {
    dof: usize,
    period: f64,
    scenario_toml: String,
    /// The run is over for this node (BYE or ERROR sent).
    done: bool,
}

#[pymethods]
impl Joined {
    /// Joint count of the robot.
    #[getter]
    fn dof(&self) -> usize {
        self.dof
    }

    /// Control period (s).
    #[getter]
    fn period(&self) -> f64 {
        self.period
    }

    /// The resolved scenario as TOML text.
    #[getter]
    fn scenario_toml(&self) -> &str {
        &self.scenario_toml
    }

    /// True once the run is over for this node.
    #[getter]
    fn done(&self) -> bool {
        self.done
    }
}

impl Joined {
    fn of(run: &JoinedRun) -> Self {
        Joined { dof: run.dof(), period: run.period(), scenario_toml: run.scenario_toml().to_string(), done: false }
    }

    /// `r`, the node's next step; the run is over for the node unless it is one.
    fn next<T>(&mut self, r: Result<Option<T>, UserNodeError>) -> PyResult<Option<T>> {
        self.done |= !matches!(r, Ok(Some(_)));
        r.map_err(node_err)
    }

    /// True the first time the node fails (then the failure is to be sent).
    fn fails(&mut self) -> bool {
        !std::mem::replace(&mut self.done, true)
    }
}

/// Runs `f` with the GIL released, on this thread (node ports are `!Send`).
fn without_gil<T>(py: Python<'_>, f: impl FnOnce() -> T) -> T {
    let f = SameThread(f);
    py.detach(move || {
        let f = f;
        SameThread((f.0)())
    })
    .0
}

/// The controller node of a run (`cosim.ControllerNode` subclasses it).
///
/// Not `Send` (iceoryx2 ports): PyO3 keeps it on the thread that made it.
#[pyclass(unsendable, extends = Joined, subclass, module = "cosim._cosim")]
struct Controller {
    node: ControllerNode,
}

/// Lets a `!Send` value cross [`Python::detach`], which runs its closure on
/// the calling thread: the GIL is released, the thread stays the same.
struct SameThread<T>(T);
// SAFETY: `detach` runs the closure on the current thread and returns before
// the value is used again; it never reaches another thread.
unsafe impl<T> Send for SameThread<T> {}
// SAFETY: as above; no other thread sees the reference.
unsafe impl<T> Sync for SameThread<T> {}

/// A vector argument: a float64 array (read without a copy) or any sequence of floats.
fn floats<'py, const M: usize>(v: &Bound<'py, PyAny>, what: &str, buf: &mut [f64; M]) -> PyResult<usize> {
    if let Ok(a) = v.cast::<PyArray1<f64>>() {
        let a = a.readonly();
        let s = a.as_slice().map_err(|_| PyValueError::new_err(format!("{what}: a contiguous float64 array")))?;
        return copy_in(s, what, buf);
    }
    let s: Vec<f64> = v.extract().map_err(|_| PyValueError::new_err(format!("{what}: a sequence of floats")))?;
    copy_in(&s, what, buf)
}

fn copy_in<const M: usize>(s: &[f64], what: &str, buf: &mut [f64; M]) -> PyResult<usize> {
    if s.len() > M {
        return Err(PyValueError::new_err(format!("{what} has {} values, at most {M}", s.len())));
    }
    buf[..s.len()].copy_from_slice(s);
    Ok(s.len())
}

#[pymethods]
impl Controller {
    /// Joins run `run` (default: `COSIM_RUN`, set by `cosim run`): the
    /// handshake HELLO, CONFIG, READY, START, without the GIL. `aux_names`
    /// names the law's diagnostics that `reply(..., aux=...)` sends: the
    /// trace records them as columns of those names.
    #[new]
    #[pyo3(signature = (run = None, aux_names = Vec::new()))]
    fn new(py: Python<'_>, run: Option<String>, aux_names: Vec<String>) -> PyResult<(Self, Joined)> {
        let names: Vec<&str> = aux_names.iter().map(String::as_str).collect();
        let node = without_gil(py, || match run {
            Some(r) => ControllerNode::join_with_aux(&r, &names),
            None => ControllerNode::from_env_with_aux(&names),
        })
        .map_err(node_err)?;
        let base = Joined::of(&node);
        Ok((Controller { node }, base))
    }

    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    /// The next step (waiting without the GIL); `StopIteration` once the
    /// run is over, `NodeError` when the protocol failed.
    fn __next__(mut slf: PyRefMut<'_, Self>, py: Python<'_>) -> PyResult<Option<Step>> {
        let r = without_gil(py, || slf.node.next().transpose());
        let Some(s) = slf.as_super().next(r)? else { return Ok(None) };
        let a = |v: &[f64]| PyArray1::from_slice(py, v).unbind();
        Ok(Some(Step { k: s.k, t: s.t, q: a(s.q()), qd: a(s.qd()), q_ref: a(s.q_ref()), qd_ref: a(s.qd_ref()), qdd_ref: a(s.qdd_ref()) }))
    }

    /// Answers the current step with torque `tau` (N·m, one per joint) and,
    /// optionally, the sliding variable `s` (the trace's `s*`) and the
    /// diagnostics `aux` (one per name of `aux_names`). A `tau` of another
    /// length than the robot's is sent: the supervisor ends the run naming
    /// the step.
    #[pyo3(signature = (tau, s = None, aux = None))]
    fn reply(&mut self, tau: &Bound<'_, PyAny>, s: Option<&Bound<'_, PyAny>>, aux: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let (mut t, mut sv, mut av) = ([0.0; bus::MAX_DOF], [0.0; bus::MAX_DOF], [0.0; bus::AUX]);
        let nt = floats(tau, "tau", &mut t)?;
        let ns = match s {
            Some(s) => floats(s, "s", &mut sv)?,
            None => 0,
        };
        let na = match aux {
            Some(a) => floats(a, "aux", &mut av)?,
            None => 0,
        };
        self.node.reply_with_aux(&t[..nt], &sv[..ns], &av[..na]).map_err(|e| match e {
            UserNodeError::TooLong { .. } => PyValueError::new_err(e.to_string()),
            e => node_err(e),
        })
    }

    /// The nominal model at (q, qd): `(M, C(q, qd) qd, G)`.
    fn terms<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, qd: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyTuple>> {
        let n = self.node.dof();
        let (mut a, mut b) = ([0.0; bus::MAX_DOF], [0.0; bus::MAX_DOF]);
        for (what, v, buf) in [("q", q, &mut a), ("qd", qd, &mut b)] {
            if floats(v, what, buf)? != n {
                return Err(PyValueError::new_err(format!("{what} needs {n} values, one per joint")));
            }
        }
        let m = self.node.model(&a[..n], &b[..n]);
        let rows: Vec<Vec<f64>> = (0..n).map(|i| m.m[i][..n].to_vec()).collect();
        let mm = PyArray2::from_vec2(py, &rows).map_err(|e| PyValueError::new_err(e.to_string()))?;
        (mm, PyArray1::from_slice(py, &m.cqd[..n]), PyArray1::from_slice(py, &m.g[..n])).into_pyobject(py)
    }

    /// Reports `why` to the supervisor, which ends the run naming this node
    /// and the current step; returns the text sent ("" when the run was
    /// already over for this node).
    fn fail(mut slf: PyRefMut<'_, Self>, why: &str) -> String {
        if !slf.as_super().fails() {
            return String::new();
        }
        slf.node.fail(why).to_string()
    }
}

/// One observer step: `k`, `t` (s), the measurement `q`, `qd` (the
/// measured velocity), `tau` (the torque applied over the previous period)
/// and `held` (bit i: joint i's sample is a held one, a sensor dropout).
#[pyclass(frozen, module = "cosim._cosim")]
struct ObserverStep {
    /// Control step number.
    #[pyo3(get)]
    k: u64,
    /// The sampling instant of step `k` (s): `k · period`, plus the
    /// step's draw of `timing.jitter` when the scenario sets one.
    #[pyo3(get)]
    t: f64,
    /// Measured positions (rad).
    #[pyo3(get)]
    q: Py<PyArray1<f64>>,
    /// Measured velocities (rad/s).
    #[pyo3(get)]
    qd: Py<PyArray1<f64>>,
    /// Torque applied over the previous period (N·m).
    #[pyo3(get)]
    tau: Py<PyArray1<f64>>,
    /// Dropout mask: bit i set when joint i's sample is held.
    #[pyo3(get)]
    held: u32,
}

/// The observer node of a run (`cosim.ObserverNode` subclasses it).
///
/// Not `Send` (iceoryx2 ports): PyO3 keeps it on the thread that made it.
#[pyclass(unsendable, extends = Joined, subclass, module = "cosim._cosim")]
struct Observer {
    node: ObserverNode,
}

#[pymethods]
impl Observer {
    /// Joins run `run` (default: `COSIM_RUN`, set by `cosim run`) without the GIL.
    #[new]
    #[pyo3(signature = (run = None))]
    fn new(py: Python<'_>, run: Option<String>) -> PyResult<(Self, Joined)> {
        let node = without_gil(py, || match run {
            Some(r) => ObserverNode::join(&r),
            None => ObserverNode::from_env(),
        })
        .map_err(node_err)?;
        let base = Joined::of(&node);
        Ok((Observer { node }, base))
    }

    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    /// The next measurement (waiting without the GIL); `StopIteration`
    /// once the run is over, `NodeError` when the protocol failed.
    fn __next__(mut slf: PyRefMut<'_, Self>, py: Python<'_>) -> PyResult<Option<ObserverStep>> {
        let r = without_gil(py, || slf.node.next().transpose());
        let Some(s) = slf.as_super().next(r)? else { return Ok(None) };
        let a = |v: &[f64]| PyArray1::from_slice(py, v).unbind();
        Ok(Some(ObserverStep { k: s.k, t: s.t, q: a(s.q()), qd: a(s.qd()), tau: a(s.tau()), held: s.held() }))
    }

    /// Answers the current step with the estimate `q_hat`, `qd_hat` (one
    /// value per joint each). Another length than the robot's is sent: the
    /// supervisor ends the run naming the step.
    fn reply(&mut self, q_hat: &Bound<'_, PyAny>, qd_hat: &Bound<'_, PyAny>) -> PyResult<()> {
        let (mut a, mut b) = ([0.0; bus::MAX_DOF], [0.0; bus::MAX_DOF]);
        let na = floats(q_hat, "q_hat", &mut a)?;
        let nb = floats(qd_hat, "qd_hat", &mut b)?;
        self.node.reply(&a[..na], &b[..nb]).map_err(node_err)
    }

    /// Reports `why` to the supervisor, which ends the run naming this node
    /// and the current step; returns the text sent ("" when the run was
    /// already over for this node).
    fn fail(mut slf: PyRefMut<'_, Self>, why: &str) -> String {
        if !slf.as_super().fails() {
            return String::new();
        }
        slf.node.fail(why).to_string()
    }
}

/// Runs scenario `path` (the embedded default when `None`) with `sets`
/// applied into `out` with engine `engine` ("in-process" or
/// "distributed"), as `cosim run` does: the same bounded reader, the same
/// checks before anything is written (`graph::launch`), an existing run
/// directory kept unless `force`. Bad input is a `ValueError` naming the
/// field; a run that fails after it started returns its summary (status
/// `aborted`, `reason`; `unstable` and its `reason` for a blow-up).
/// Returns the summary as JSON and the run directory (`out`, default
/// `runs/<run id>`).
#[pyfunction]
#[pyo3(signature = (path, sets, engine, out, name, node_program, step_deadline, force))]
#[allow(clippy::too_many_arguments)]
fn run(
    py: Python<'_>,
    path: Option<PathBuf>,
    sets: Vec<String>,
    engine: &str,
    out: Option<PathBuf>,
    name: Option<String>,
    node_program: Vec<String>,
    step_deadline: f64,
    force: bool,
) -> PyResult<(String, PathBuf)> {
    let bad = |e: String| PyValueError::new_err(e);
    let in_process = match engine {
        "in-process" => true,
        "distributed" => false,
        e => return Err(bad(format!("engine {e:?}: use \"in-process\" or \"distributed\""))),
    };
    let loaded = supervisor::source::read(path.as_deref(), &sets).map_err(|e| bad(e.to_string()))?;
    let run_id = graph::launch::run_id(name, "name", &loaded).map_err(bad)?;
    let step_deadline = graph::launch::seconds("step_deadline", step_deadline, 0.001).map_err(bad)?;
    graph::launch::check_engine(&loaded, &run_id, in_process).map_err(bad)?;
    let out = out.unwrap_or_else(|| supervisor::run::default_dir(&run_id));
    supervisor::run::prepare_dir(&out, force).map_err(|e| bad(format!("{e:#} (in Python: force=True)")))?;
    let summary = if in_process {
        py.detach(|| supervisor::run::run_in_process(&loaded, &run_id, &out)).map_err(|e| PyRuntimeError::new_err(format!("{e:#}")))?
    } else {
        let opts = graph::distributed::Options { node_program: Some(node_program), step_deadline, ..Default::default() };
        py.detach(|| graph::distributed::run_distributed(&loaded, &run_id, &out, &opts))
            .map_err(|e| PyRuntimeError::new_err(format!("{e:#}")))?
    };
    let json = serde_json::to_string(&summary).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok((json, out))
}

/// Runs cosim's own node `role` of run `run` (`python -m cosim node ROLE --run ID`).
#[pyfunction]
fn node(py: Python<'_>, role: &str, run: &str) -> PyResult<()> {
    let r = match role {
        "plant" => bus::Role::Plant,
        "observer" => bus::Role::Observer,
        "controller" => bus::Role::Controller,
        r => return Err(PyValueError::new_err(format!("role {r:?}: plant, observer or controller"))),
    };
    py.detach(|| graph::nodes::run_node(r, run, graph::transport::Wake::Block)).map_err(|e| NodeError::new_err(e.to_string()))
}

/// The module `cosim._cosim`.
#[pymodule]
fn _cosim(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Joined>()?;
    m.add_class::<Controller>()?;
    m.add_class::<Step>()?;
    m.add_class::<Observer>()?;
    m.add_class::<ObserverStep>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(node, m)?)?;
    m.add("NodeError", m.py().get_type::<NodeError>())?;
    m.add("PROTOCOL_VERSION", bus::PROTOCOL_VERSION)?;
    Ok(())
}
