//! `taut._native`: the Python module's native half, a thin layer over the
//! taut library. Shapes, dtypes and broadcasting are settled in Python
//! (`python/taut/__init__.py`); this side checks them again, converts, runs
//! the library with the GIL released and maps its errors to Python
//! exceptions (`to_py`).

use numpy::PyUntypedArrayMethods;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::create_exception;
use pyo3::exceptions::{
    PyFileExistsError, PyFileNotFoundError, PyOSError, PyPermissionError, PyRuntimeError,
    PyValueError,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;
use std::error::Error as StdError;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;
use taut_core::model::AnyNetwork;
use taut_core::saturation::{self, Infeasible, Prepared};

create_exception!(
    taut,
    TautError,
    PyRuntimeError,
    "An error of the taut library that is neither bad input (ValueError) nor a file system failure (OSError)."
);

/// The message of `e`: its Display, then each source whose text the
/// message does not already hold (as `anyhow`'s `{:#}` prints a chain).
fn message(e: &(dyn StdError + 'static)) -> String {
    let mut msg = e.to_string();
    let mut src = e.source();
    while let Some(s) = src {
        let t = s.to_string();
        if !msg.contains(&t) {
            msg = format!("{msg}: {t}");
        }
        src = s.source();
    }
    msg
}

/// Whether `e` is bad input: a study, network, model, number or limit
/// error, or a shard outside its range.
fn is_value_error(e: &(dyn StdError + 'static)) -> bool {
    e.is::<taut_core::study::StudyError>()
        || e.is::<taut_core::model::ModelError>()
        || e.is::<taut_core::model::file::NetworkError>()
        || e.is::<taut_core::numeric::NumberError>()
        || e.is::<taut_core::run::LimitError>()
        || matches!(
            e.downcast_ref::<taut_plot::PlotError>(),
            Some(taut_plot::PlotError::Request(_))
        )
        || matches!(
            e.downcast_ref::<taut_core::run::RunError>(),
            Some(taut_core::run::RunError::BadShard { .. } | taut_core::run::RunError::Limits(_))
        )
}

/// The Python exception for a library error: an `OSError` (by kind) when an
/// I/O error is in its chain, a `ValueError` for bad input, else
/// [`TautError`]; the message is [`message`].
fn py_err(e: &(dyn StdError + 'static)) -> PyErr {
    let msg = message(e);
    let mut io = None;
    let mut value = false;
    let mut cur: Option<&(dyn StdError + 'static)> = Some(e);
    while let Some(c) = cur {
        if let Some(i) = c.downcast_ref::<std::io::Error>() {
            io.get_or_insert(i.kind());
        }
        value |= is_value_error(c);
        cur = c.source();
    }
    use std::io::ErrorKind;
    match io {
        Some(ErrorKind::NotFound) => PyFileNotFoundError::new_err(msg),
        Some(ErrorKind::PermissionDenied) => PyPermissionError::new_err(msg),
        Some(ErrorKind::AlreadyExists) => PyFileExistsError::new_err(msg),
        Some(_) => PyOSError::new_err(msg),
        None if value => PyValueError::new_err(msg),
        None => TautError::new_err(msg),
    }
}

fn to_py<E: StdError + 'static>(e: E) -> PyErr {
    py_err(&e)
}

/// Reason codes of `saturation` (documented in `taut/__init__.py`).
const OK: i8 = 0;
const OUT_OF_RANGE: i8 = 1;
const INVALID_INPUT: i8 = 2;
const SOLVER_FAILED: i8 = 3;
const OTHER: i8 = 4;
const BEYOND_RANGE: i8 = 5;

/// Largest `n` (generalized forces) and `m` (tendons) of `saturation`: a
/// point's work arrays are `n × n` and `m × m`, its cost cubic in them.
const MAX_N: usize = 4096;
const MAX_M: usize = 4096;

fn reason_of(why: &Infeasible) -> i8 {
    match why {
        Infeasible::OutOfRange { .. } => OUT_OF_RANGE,
        Infeasible::Numerical(_) => SOLVER_FAILED,
        Infeasible::InvalidModel(_) => INVALID_INPUT,
        _ => OTHER,
    }
}

/// `2^e` for a normal exponent (`-1022 ≤ e ≤ 1023`).
fn pow2(e: i32) -> f64 {
    debug_assert!((-1022..=1023).contains(&e));
    f64::from_bits(((e + 1023) as u64) << 52)
}

/// The exponent `e` of `x` (finite, ≠ 0): `2^e ≤ |x| < 2^(e+1)`, subnormals
/// included (C's `frexp` exponent minus one).
fn exponent(x: f64) -> i32 {
    let biased = ((x.to_bits() >> 52) & 0x7ff) as i32;
    if biased == 0 {
        // subnormal: 2^64 x is normal and exact
        return exponent(x * pow2(64)) - 64;
    }
    biased - 1023
}

/// `x · 2^k` rounded once (C's `scalbn`, as musl computes it: the steps
/// before the last are exact, so a subnormal result is rounded once).
fn scalbn(mut x: f64, mut k: i32) -> f64 {
    if k > 1023 {
        x *= pow2(1023);
        k -= 1023;
        if k > 1023 {
            x *= pow2(1023);
            k -= 1023;
            k = k.min(1023);
        }
    } else if k < -1022 {
        // 2^-969 = 2^-1022 · 2^53: keeps the intermediate normal
        x *= pow2(-969);
        k += 969;
        if k < -1022 {
            x *= pow2(-969);
            k += 969;
            k = k.max(-1022);
        }
    }
    x * pow2(k)
}

/// Points per rayon task.
const BLOCK: usize = 256;

/// A worker's buffers for one point: `G` column-major, `τ` and the yields,
/// each normalised ([`point`]).
struct Scratch {
    gcol: Vec<f64>,
    tau: Vec<f64>,
    fy: Vec<f64>,
}

impl Scratch {
    fn new(n: usize, m: usize) -> Scratch {
        Scratch {
            gcol: vec![0.0; n * m],
            tau: vec![0.0; n],
            fy: vec![0.0; m],
        }
    }
}

/// The values of one point into its slots (NaN where there is none).
///
/// The point is first normalised by exact powers of two: `G` by `2^-e_G`
/// and the yields by `2^-e_f` (`e_G`, `e_f` the exponents of the largest
/// `|G|` and yield, so both come to `[1, 2)`), `τ` by `2^-(e_G + e_f)`.
/// `S∞` and `S₂` are invariant under that scaling (`G t = τ` ⇔
/// `(cG) t = cτ`, and `t ↦ ct` maps the problem of `(τ, f_y)` onto that of
/// `(cτ, c f_y)`), the tensions scale back by `2^e_f`; and since the scaling
/// is exact, a problem scaled by a power of two gives the same bits. The
/// normalised point then passes the command line's number guard
/// (`taut_core::numeric`): every yield ≥ `MIN_POSITIVE` (1e-12 of the largest)
/// and `|τ| ≤ MAX_MAGNITUDE` (1e12 · max|G| · max f_y, to within a factor
/// of 4), else [`BEYOND_RANGE`]; so are values that overflow on the way
/// back. Never a value out of range flagged ok.
#[allow(clippy::too_many_arguments)]
fn point(
    g_row_major: &[f64],
    tau: &[f64],
    fy: &[f64],
    n: usize,
    m: usize,
    want: (bool, bool, bool),
    scratch: &mut Scratch,
    out: (&mut f64, &mut f64, &mut [f64], &mut [f64]),
) -> i8 {
    let (s_inf, s_ls, t_inf, t_ls) = out;
    let (want_inf, want_ls, tensions) = want;
    let clear = |s_inf: &mut f64, s_ls: &mut f64, t_inf: &mut [f64], t_ls: &mut [f64]| {
        *s_inf = f64::NAN;
        *s_ls = f64::NAN;
        t_inf.fill(f64::NAN);
        t_ls.fill(f64::NAN);
    };
    clear(s_inf, s_ls, t_inf, t_ls);
    let finite = g_row_major.iter().chain(tau).all(|v| v.is_finite())
        && fy.iter().all(|f| f.is_finite() && *f > 0.0);
    if !finite {
        return INVALID_INPUT;
    }
    let g_max = g_row_major.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let e_g = if g_max > 0.0 { exponent(g_max) } else { 0 };
    let e_f = exponent(fy.iter().copied().fold(0.0f64, f64::max));
    let Scratch {
        gcol,
        tau: tau_n,
        fy: fy_n,
    } = scratch;
    for i in 0..n {
        for j in 0..m {
            gcol[j * n + i] = scalbn(g_row_major[i * m + j], -e_g);
        }
    }
    for (t, v) in tau_n.iter_mut().zip(tau) {
        *t = scalbn(*v, -(e_g + e_f));
    }
    for (f, v) in fy_n.iter_mut().zip(fy) {
        *f = scalbn(*v, -e_f);
    }
    let (tau, fy) = (&tau_n[..], &fy_n[..]);
    if !tau
        .iter()
        .all(|t| t.abs() <= taut_core::numeric::MAX_MAGNITUDE)
        || fy.iter().any(|f| *f < taut_core::numeric::MIN_POSITIVE)
    {
        return BEYOND_RANGE;
    }
    let reason = if tensions {
        let g = nalgebra::DMatrix::from_column_slice(n, m, gcol);
        match saturation::evaluate(&g, fy, tau) {
            Ok(e) => {
                *s_inf = e.s_inf;
                *s_ls = e.s_ls;
                for (o, t) in t_inf.iter_mut().zip(&e.t_inf) {
                    *o = scalbn(*t, e_f);
                }
                for (o, t) in t_ls.iter_mut().zip(&e.t_ls) {
                    *o = scalbn(*t, e_f);
                }
                OK
            }
            Err(why) => reason_of(&why),
        }
    } else {
        let p = Prepared::from_col_major(gcol, n, m, fy);
        let mut r = p.check_range(tau).err().map(|why| reason_of(&why));
        if r.is_none() && want_ls {
            match p.s_ls(tau) {
                Ok(v) => *s_ls = v,
                Err(why) => r = Some(reason_of(&why)),
            }
        }
        if r.is_none() && want_inf {
            match p.s_inf(tau) {
                Ok(v) => *s_inf = v,
                Err(why) => r = Some(reason_of(&why)),
            }
        }
        r.unwrap_or(OK)
    };
    if reason != OK {
        clear(s_inf, s_ls, t_inf, t_ls);
        return reason;
    }
    let finite = [(want_inf || tensions, *s_inf), (want_ls || tensions, *s_ls)]
        .iter()
        .all(|&(w, v)| !w || v.is_finite())
        && t_inf.iter().chain(t_ls.iter()).all(|t| t.is_finite());
    if !finite {
        clear(s_inf, s_ls, t_inf, t_ls);
        return BEYOND_RANGE;
    }
    OK
}

/// How often a waiting call checks for signals (Ctrl-C).
const POLL: Duration = Duration::from_millis(25);

/// Runs `work` on a scoped thread with the GIL released while this thread
/// waits for it, checking for signals (`PyErr_CheckSignals`) every
/// [`POLL`]. When a signal handler raises (Ctrl-C: `KeyboardInterrupt`),
/// `cancel` is set, the worker is joined (it checks `cancel` between
/// pieces of its work and stops) and the handler's exception is returned.
/// A panic of the worker is resumed here (pyo3 turns it into
/// `PanicException`).
fn interruptible<T: Send>(
    py: Python<'_>,
    cancel: &AtomicBool,
    work: impl FnOnce() -> PyResult<T> + Send,
) -> PyResult<T> {
    py.allow_threads(|| {
        let (done, wait) = std::sync::mpsc::channel::<()>();
        std::thread::scope(|s| {
            let worker = s.spawn(move || {
                // dropped when the work ends, however it ends: wakes `wait`
                let _done = done;
                work()
            });
            let mut interrupt = None;
            while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) = wait.recv_timeout(POLL) {
                if let Err(e) = Python::with_gil(|py| py.check_signals()) {
                    cancel.store(true, Ordering::Relaxed);
                    interrupt = Some(e);
                    break;
                }
            }
            let result = worker
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
            match interrupt {
                Some(e) => Err(e),
                None => result,
            }
        })
    })
}

/// The batch behind `taut.saturation`: `g` (Ng, n, m), `tau` (Nt, n),
/// `fy` (Nf, m), each leading size 1 or the batch size N; returns a dict of
/// flat arrays (`s_inf`, `s_ls` of N; `t_inf`, `t_ls` of N·m) and `reason`.
#[pyfunction]
#[pyo3(signature = (g, tau, fy, s_inf = true, s_ls = true, tensions = false))]
fn saturation_batch<'py>(
    py: Python<'py>,
    g: PyReadonlyArray3<'py, f64>,
    tau: PyReadonlyArray2<'py, f64>,
    fy: PyReadonlyArray2<'py, f64>,
    s_inf: bool,
    s_ls: bool,
    tensions: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let [ng, n, m] = <[usize; 3]>::try_from(g.shape()).expect("3-D");
    let [nt, tn] = <[usize; 2]>::try_from(tau.shape()).expect("2-D");
    let [nf, fm] = <[usize; 2]>::try_from(fy.shape()).expect("2-D");
    if n == 0 || m == 0 {
        return Err(PyValueError::new_err(format!(
            "G must have shape (..., n, m) with n, m ≥ 1; got (..., {n}, {m})"
        )));
    }
    if n > MAX_N || m > MAX_M {
        return Err(PyValueError::new_err(format!(
            "G has shape (..., {n}, {m}): taut.saturation takes n ≤ {MAX_N} and m ≤ {MAX_M}"
        )));
    }
    if tn != n {
        return Err(PyValueError::new_err(format!(
            "tau must have shape (..., {n}) for G of shape (..., {n}, {m}); got (..., {tn})"
        )));
    }
    if fm != m {
        return Err(PyValueError::new_err(format!(
            "yields must have shape (..., {m}) for G of shape (..., {n}, {m}); got (..., {fm})"
        )));
    }
    let total = ng.max(nt).max(nf);
    for (what, k) in [("G", ng), ("tau", nt), ("yields", nf)] {
        if k != 1 && k != total {
            return Err(PyValueError::new_err(format!(
                "{what} has {k} points, the batch has {total}: shapes do not broadcast"
            )));
        }
    }
    let (gs, ts, fs) = (g.as_slice()?, tau.as_slice()?, fy.as_slice()?);
    let width = if tensions { m } else { 1 };
    // The outputs are 2·(1 + width) values a point, a few times the inputs
    // (which exist); `taut.saturation` has checked the total against the
    // memory before converting anything.
    let mut out_inf = vec![f64::NAN; total];
    let mut out_ls = vec![f64::NAN; total];
    let mut out_tinf = vec![f64::NAN; total * width];
    let mut out_tls = vec![f64::NAN; total * width];
    let mut reason = vec![OK; total];
    let want = (s_inf, s_ls, tensions);
    let cancel = AtomicBool::new(false);
    let stop = &cancel;
    interruptible(py, &cancel, || {
        out_inf
            .par_chunks_mut(BLOCK)
            .zip(out_ls.par_chunks_mut(BLOCK))
            .zip(out_tinf.par_chunks_mut(BLOCK * width))
            .zip(out_tls.par_chunks_mut(BLOCK * width))
            .zip(reason.par_chunks_mut(BLOCK))
            .enumerate()
            .for_each(|(b, ((((si, sl), ti), tl), rs))| {
                let mut scratch = Scratch::new(n, m);
                for (k, r) in rs.iter_mut().enumerate() {
                    // a point can take long (8 × 16: ~50 ms); the batch is
                    // abandoned on Ctrl-C, its outputs never returned
                    if stop.load(Ordering::Relaxed) {
                        return;
                    }
                    let p = b * BLOCK + k;
                    let (ip, it, iff) = (
                        if ng == 1 { 0 } else { p },
                        if nt == 1 { 0 } else { p },
                        if nf == 1 { 0 } else { p },
                    );
                    let tw = k * width..(k + 1) * width;
                    let (ti, tl) = if tensions {
                        (&mut ti[tw.clone()], &mut tl[tw])
                    } else {
                        (&mut [][..], &mut [][..])
                    };
                    *r = point(
                        &gs[ip * n * m..(ip + 1) * n * m],
                        &ts[it * n..(it + 1) * n],
                        &fs[iff * m..(iff + 1) * m],
                        n,
                        m,
                        want,
                        &mut scratch,
                        (&mut si[k], &mut sl[k], ti, tl),
                    );
                }
            });
        Ok(())
    })?;
    let d = PyDict::new(py);
    if s_inf {
        d.set_item("s_inf", out_inf.into_pyarray(py))?;
    }
    if s_ls {
        d.set_item("s_ls", out_ls.into_pyarray(py))?;
    }
    if tensions {
        d.set_item("t_inf", out_tinf.into_pyarray(py))?;
        d.set_item("t_ls", out_tls.into_pyarray(py))?;
    }
    d.set_item("reason", reason.into_pyarray(py))?;
    Ok(d)
}

/// A tendon network: planar chains of bars or 3-D bars, nodes and tendons
/// (`taut.network(name_or_path)`; built-in plants and TOML files).
///
/// `n` generalized coordinates (`coordinates` names them), `m` tendons
/// (`tendons`), `coupling(q)` the `n × m` matrix `G(q)` with `τ = G t`,
/// `draw(q, tau, path=...)` a drawing. Immutable; `with_yield(fy)` copies.
#[pyclass(module = "taut", name = "Network", frozen)]
struct Network {
    net: AnyNetwork,
}

/// `v` (a sequence of numbers) as a vector, its length checked against
/// `want` before anything is allocated (a broadcast array of 2³¹ entries
/// is refused, not copied); `wrong` is the error of another length.
fn vector_of(
    v: &Bound<'_, PyAny>,
    want: usize,
    wrong: impl FnOnce(usize) -> PyErr,
) -> PyResult<Vec<f64>> {
    let len = v.len()?;
    if len != want {
        return Err(wrong(len));
    }
    v.extract()
}

impl Network {
    /// `q`, or the network's default configuration, checked.
    fn config(&self, q: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<f64>> {
        let want = self.net.n();
        let q = match q {
            None => self.net.default_q(),
            Some(q) => vector_of(q, want, |got| {
                to_py(taut_core::model::ModelError::ConfigurationLength {
                    network: self.net.name().to_string(),
                    got,
                    want,
                })
            })?,
        };
        match &self.net {
            AnyNetwork::Spatial(s) => s.check_q(&q).map_err(to_py)?,
            AnyNetwork::Planar(_) | AnyNetwork::Bodies(_) => {
                taut_core::numeric::signed_all("configuration", &q).map_err(to_py)?
            }
        }
        Ok(q)
    }

    fn torque(&self, tau: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        let tau = vector_of(tau, self.net.n(), |got| {
            PyValueError::new_err(format!(
                "tau has {got} entries, network `{}` has {} generalized forces",
                self.net.name(),
                self.net.n()
            ))
        })?;
        taut_core::numeric::signed_all("tau", &tau).map_err(to_py)?;
        Ok(tau)
    }
}

#[pymethods]
impl Network {
    /// The network's name.
    #[getter]
    fn name(&self) -> &str {
        self.net.name()
    }
    /// `"planar"` or `"3-D"`.
    #[getter]
    fn kind(&self) -> &'static str {
        self.net.kind()
    }
    /// Number of generalized coordinates.
    #[getter]
    fn n(&self) -> usize {
        self.net.n()
    }
    /// Number of tendons.
    #[getter]
    fn m(&self) -> usize {
        self.net.m()
    }
    /// The tendon names, in column order of `G`.
    #[getter]
    fn tendons(&self) -> Vec<String> {
        self.net
            .tendon_names()
            .into_iter()
            .map(String::from)
            .collect()
    }
    /// A name per generalized coordinate, in `q` order: bar names (absolute
    /// bar angles, rad) for a planar network; `BAR.theta`, `BAR.phi` per
    /// pinned bar and `BAR.x`, `BAR.y`, `BAR.z`, `BAR.theta`, `BAR.phi` per
    /// free bar of a 3-D one.
    #[getter]
    fn coordinates(&self) -> Vec<String> {
        self.net.coordinate_names()
    }
    /// The unit of each coordinate of `q`: `"rad"` for an angle, `"m"` for
    /// a length (a free bar's x, y, z). Python takes and returns SI values;
    /// these say which SI unit each entry is in.
    #[getter]
    fn coordinate_units(&self) -> Vec<&'static str> {
        (0..self.net.n())
            .map(|k| self.net.coordinate_kind(k).si())
            .collect()
    }
    /// The unit of each generalized force of `tau`: `"Nm"` (a torque, on an
    /// angle) or `"N"` (a force, on a length).
    #[getter]
    fn force_units(&self) -> Vec<&'static str> {
        (0..self.net.n())
            .map(|k| self.net.force_kind(k).si())
            .collect()
    }
    /// The yield force of each tendon (N), shape `(m,)`.
    #[getter]
    fn yields<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.net.yields().into_pyarray(py)
    }
    /// The configuration used when none is given: zeros for a planar
    /// network, the home pose of a 3-D one. Shape `(n,)`.
    #[getter]
    fn default_q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.net.default_q().into_pyarray(py)
    }
    /// A copy with every tendon's yield force set to `fy`.
    fn with_yield(&self, fy: f64) -> PyResult<Network> {
        taut_core::numeric::positive("fy", fy).map_err(to_py)?;
        let mut net = self.net.clone();
        net.set_uniform_yield(fy);
        Ok(Network { net })
    }
    /// `G(q)`, the `n × m` coupling matrix (`τ = G t`, virtual work), as a
    /// float64 array; `q` defaults to `default_q`. A zero-length tendon
    /// raises `ValueError`.
    #[pyo3(signature = (q = None))]
    fn coupling<'py>(
        &self,
        py: Python<'py>,
        q: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.config(q.as_ref())?;
        let g = self
            .net
            .coupling(&q)
            .map_err(|d| PyValueError::new_err(format!("G(q) of `{}`: {d}", self.net.name())))?;
        let g = nalgebra::DMatrix::<f64>::from(g);
        let rows: Vec<Vec<f64>> = (0..g.nrows())
            .map(|i| g.row(i).iter().copied().collect())
            .collect();
        PyArray2::from_vec2(py, &rows).map_err(|e| TautError::new_err(e.to_string()))
    }
    /// `taut eval --json` as text (`taut.evaluate` parses it).
    #[pyo3(signature = (q, tau, fy = None))]
    fn evaluate_json(
        &self,
        q: Option<Bound<'_, PyAny>>,
        tau: Bound<'_, PyAny>,
        fy: Option<f64>,
    ) -> PyResult<String> {
        let q = self.config(q.as_ref())?;
        let tau = self.torque(&tau)?;
        let mut net = self.net.clone();
        if let Some(fy) = fy {
            taut_core::numeric::positive("fy", fy).map_err(to_py)?;
            net.set_uniform_yield(fy);
        }
        let v = saturation::report::eval_json(&net, &q, &tau);
        serde_json::to_string(&v).map_err(|e| TautError::new_err(e.to_string()))
    }
    /// Draws the network at `q` (default: `default_q`) to `path` (`.png` or
    /// `.svg`), to scale; with `tau`, each tendon coloured by its
    /// `S∞`-optimal tension. Returns the path written.
    #[pyo3(signature = (q = None, tau = None, path = None, width = 900, height = 720))]
    fn draw(
        &self,
        py: Python<'_>,
        q: Option<Bound<'_, PyAny>>,
        tau: Option<Bound<'_, PyAny>>,
        path: Option<PathBuf>,
        width: u32,
        height: u32,
    ) -> PyResult<PathBuf> {
        let Some(path) = path else {
            return Err(PyValueError::new_err(
                "draw needs path= (a .png or .svg file to write)",
            ));
        };
        let q = self.config(q.as_ref())?;
        let tau = tau.map(|t| self.torque(&t)).transpose()?;
        taut_plot::check_size(width, height).map_err(to_py)?;
        let d = py
            .allow_threads(|| match &self.net {
                AnyNetwork::Planar(n) => {
                    taut_plot::draw::draw_network(n, &q, tau.as_deref(), &path, (width, height))
                }
                AnyNetwork::Spatial(n) => {
                    taut_plot::draw3d::draw_spatial(n, &q, tau.as_deref(), &path, (width, height))
                }
                AnyNetwork::Bodies(b) => Err(taut_plot::PlotError::Request(format!(
                    "`{}` is a multibody network (a CASPR model); draw takes planar and 3-D bar networks",
                    b.name
                ))),
            })
            .map_err(to_py)?;
        Ok(d.file)
    }
    /// The network as TOML text (`taut` reads it back).
    fn to_toml(&self) -> PyResult<String> {
        taut_core::model::file::any_to_toml(&self.net).map_err(to_py)
    }
    fn __repr__(&self) -> String {
        format!(
            "<taut.Network {:?} ({}, n={}, m={})>",
            self.net.name(),
            self.net.kind(),
            self.net.n(),
            self.net.m()
        )
    }
}

/// A built-in network by name, a network TOML file, or a CASPR model (a
/// folder with NAME_bodies.xml and NAME_cables.xml, or the bodies file)
/// with its cable set `cable_set` (default: the file's default).
#[pyfunction]
#[pyo3(signature = (spec, cable_set=None))]
fn network(spec: &str, cable_set: Option<&str>) -> PyResult<Network> {
    let (net, _) = taut_core::model::file::resolve_network(spec, None, cable_set).map_err(to_py)?;
    Ok(Network { net })
}

/// The built-in network names.
#[pyfunction]
fn builtins() -> Vec<String> {
    let mut names: Vec<String> = taut_core::model::builtin::names()
        .into_iter()
        .map(String::from)
        .collect();
    names.extend(
        taut_core::model::spatial::SPATIAL_PLANTS
            .iter()
            .map(|(n, _)| n.to_string()),
    );
    names
}

/// `taut run STUDY --out OUT`: returns whether the result is complete (a
/// shard run leaves it for `merge`).
#[pyfunction]
#[pyo3(signature = (study, out, backend = "auto", shard = None, progress = true, resume = false, threads = None, max_points = None))]
#[allow(clippy::too_many_arguments)]
fn run(
    py: Python<'_>,
    study: PathBuf,
    out: PathBuf,
    backend: &str,
    shard: Option<(u64, u64)>,
    progress: bool,
    resume: bool,
    threads: Option<usize>,
    max_points: Option<u64>,
) -> PyResult<bool> {
    use taut_gpu::select::BackendChoice;
    let choice = match backend {
        "auto" => BackendChoice::Auto,
        "cpu" => BackendChoice::Cpu,
        "gpu" => BackendChoice::Gpu,
        other => {
            return Err(PyValueError::new_err(format!(
                "backend must be \"auto\", \"cpu\" or \"gpu\"; got {other:?}"
            )))
        }
    };
    if let Some((k, n)) = shard {
        if !(1..=n).contains(&k) {
            return Err(to_py(taut_core::run::RunError::BadShard { k, n }));
        }
    }
    if threads == Some(0) {
        return Err(PyValueError::new_err("threads must be ≥ 1"));
    }
    let opts = taut_job::JobOptions {
        backend: choice,
        search: None,
        run: taut_core::run::RunOptions {
            out,
            shard,
            resume,
            quiet: !progress,
            max_points: max_points.unwrap_or(taut_core::study::DEFAULT_MAX_POINTS),
            threads,
        },
        verify: None,
    };
    // Ctrl-C sets `cancel`: the run stops before its next chunk and leaves
    // a directory that `resume=True` completes (`run_study_cancellable`);
    // after a complete run the figures wait for `resume=True`.
    let cancel = AtomicBool::new(false);
    let stop = &cancel;
    interruptible(py, &cancel, move || -> PyResult<bool> {
        // the same pipeline as `taut run` (`taut_job`)
        let job = taut_job::run_job(&study, &opts, Some(stop)).map_err(job_py)?;
        Ok(job.manifest().is_some())
    })
}

/// The Python exception for a failed job: as [`py_err`] of the step's own
/// error, with the messages `taut.run` has always given for a backend and
/// for the figures of a complete result.
fn job_py(e: taut_job::JobError) -> PyErr {
    use taut_job::JobError;
    match e {
        JobError::Study(e) => to_py(e),
        JobError::PlotRequest { path, source } => {
            PyValueError::new_err(format!("study {path}: {}", message(&source)))
        }
        JobError::Limits(e) => to_py(e),
        JobError::Backend(e) => TautError::new_err(format!("backend gpu: {}", message(&e))),
        JobError::Run(e) => to_py(e),
        JobError::Search(e) => to_py(e),
        JobError::Outputs { dir, source } => {
            let e = to_py(source);
            Python::with_gil(|py| {
                let msg = format!(
                    "{}; the numeric result in {} is complete and valid, only the figures or rankings failed",
                    e.value(py),
                    dir.display()
                );
                PyErr::from_type(e.get_type(py), msg)
            })
        }
        JobError::Verify(e) => to_py(e),
        JobError::Manifest(e) => to_py(e),
    }
}

/// `taut merge DIRS... --out OUT`.
#[pyfunction]
fn merge(py: Python<'_>, dirs: Vec<PathBuf>, out: PathBuf) -> PyResult<()> {
    if dirs.iter().any(|d| d == &out) {
        return Err(PyValueError::new_err(
            "out must differ from the shard directories",
        ));
    }
    py.allow_threads(|| {
        taut_core::run::merge(&dirs, &out)
            .map(|_| ())
            .map_err(to_py)
    })
}

/// The library's version.
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    taut_gpu::quiet_display_probing();
    m.add("TautError", m.py().get_type::<TautError>())?;
    m.add("MAX_N", MAX_N)?;
    m.add("MAX_M", MAX_M)?;
    m.add_class::<Network>()?;
    m.add_function(wrap_pyfunction!(saturation_batch, m)?)?;
    m.add_function(wrap_pyfunction!(network, m)?)?;
    m.add_function(wrap_pyfunction!(builtins, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(merge, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    Ok(())
}
