//! Many copies of the loop stepped in one call: the core of `flexlink.gym.FlexlinkVectorEnv` (and,
//! with one copy, of `FlexlinkEnv`).
//!
//! Each copy is a [`LoopSim`] with its metrics skipped (the reward scores the run), its own stream of
//! episodes (a generator seeded by `reset`'s seed for that copy: every episode's run seed and its
//! randomised values come from it, so a seed gives the same episodes whatever the other copies do),
//! and its episode's scenario: the base one, or the base one with the randomised keys drawn afresh
//! (`base (1 + pct/100 U(-1, 1))`, Monte Carlo's jitter) at each episode. A step sets every copy's
//! command and runs the copies on threads that own them ([`crate::lanes`]), the interpreter
//! released, writing the observation,
//! reward and flags into flat buffers that become NumPy arrays: nothing per copy passes through
//! Python.

use std::sync::Arc;

use flexlink::closed_loop::overrides::{apply, value_at, Override};
use flexlink::closed_loop::scenario::Loaded;
use flexlink::closed_loop::sensors::G0;
use flexlink::closed_loop::sim::{MetricsMode, Observation, Sim as LoopSim};
use flexlink::io::scenario_file::from_text_without_replay;
use flexlink::studies::monte_carlo::Jitter;
use numpy::ndarray::ArrayView2;
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, ToPyArray};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat, PyString};
use rand::{Rng as _, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::lanes::Lanes;
use crate::scenario::{reference_bounds, Scenario};
use crate::{run_error, scenario_error, RunError};

/// The observation's entries, in order; a strain gauge's reading comes last where the scenario has
/// one.
const OBSERVATION: [&str; 5] =
    ["hub_angle_rad", "tip_accel_mps2", "reference_rad", "reference_radps", "reference_radps2"];
const GAUGE: &str = "link_deflection_rad";
/// The most entries an observation has: [`OBSERVATION`] and the gauge.
const MOST: usize = OBSERVATION.len() + 1;

/// The truth reported beside each observation (`infos`), in order.
const TRUTH: [&str; 4] = ["hub_angle_rad", "hub_rate_radps", "tip_deflection_m", "tip_accel_mps2"];

/// How a step is scored and when an episode fails.
#[derive(Clone, Debug)]
struct Shaping {
    max_command: f64,
    max_angle_rad: f64,
    tracking_weight: f64,
    vibration_weight: f64,
    command_weight: f64,
    failure_reward: f64,
    link_length_m: f64,
    /// The observation's bounds (symmetric).
    high: Vec<f32>,
}

impl Shaping {
    /// The reward of arriving at `o` under command `u`: `-(w_t |angle - reference| + w_v |tip
    /// deflection| / L + w_u (u / max_command)^2)`, the angle the encoder's.
    fn reward(&self, o: &Observation, u: f64) -> f64 {
        let e = (o.sensors.hub_angle_rad - o.reference.pos_rad).abs();
        let v = o.truth.tip_deflection_m.abs() / self.link_length_m;
        let c = u / self.max_command;
        -(self.tracking_weight * e + self.vibration_weight * v + self.command_weight * c * c)
    }

    /// What a copy gives out of sample `o`: its observation clipped to the bounds, the truth, the
    /// time.
    fn seen(&self, o: &Observation) -> Seen {
        let (s, r, t) = (&o.sensors, &o.reference, &o.truth);
        let values = [
            s.hub_angle_rad,
            s.tip_accel_mps2,
            r.pos_rad,
            r.vel_radps,
            r.acc_radps2,
            s.link_deflection_rad.unwrap_or(0.0),
        ];
        let mut obs = [0f32; MOST];
        for ((x, v), h) in obs.iter_mut().zip(values).zip(&self.high) {
            *x = (v as f32).clamp(-h, *h);
        }
        let truth = [t.hub_angle_rad, t.hub_rate_radps, t.tip_deflection_m, t.tip_accel_mps2];
        Seen { obs, truth, t_secs: o.t_secs }
    }
}

/// What a copy's last sample gives out: its observation row (the first `width` entries), the
/// truth ([`TRUTH`]), the time (s).
#[derive(Clone, Copy, Debug, Default)]
struct Seen {
    obs: [f32; MOST],
    truth: [f64; 4],
    t_secs: f64,
}

/// One copy: its loop, its stream of episodes, this episode's draws.
struct Copy {
    sim: LoopSim<Arc<Loaded>>,
    episodes: ChaCha8Rng,
    /// This episode's value of each randomised key.
    draws: Vec<f64>,
    /// This episode's run seed.
    seed: u64,
    /// What the sample waiting for the command gives out.
    last: Seen,
    /// The episode ended at the last step: the next step starts the next episode (autoreset).
    ended: bool,
}

/// What a step gives of one copy.
#[derive(Clone, Debug, Default)]
struct Outcome {
    reward: f64,
    terminated: bool,
    truncated: bool,
    error: Option<String>,
}

/// What a step does with a copy whose episode ended at the step before (gymnasium's
/// `AutoresetMode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Autoreset {
    /// Starts the next episode, the action ignored: reward 0, neither flag set.
    NextStep,
    /// Refuses the step: the caller resets.
    Disabled,
}

impl Autoreset {
    fn named(mode: &str) -> PyResult<Self> {
        match mode {
            "NextStep" => Ok(Autoreset::NextStep),
            "Disabled" => Ok(Autoreset::Disabled),
            other => Err(PyValueError::new_err(format!(
                "autoreset_mode {other:?}: \"NextStep\" (gymnasium's default) or \"Disabled\""
            ))),
        }
    }
}

/// The randomised keys, with the base value each is drawn around.
#[derive(Clone, Debug)]
struct Randomised {
    jitter: Jitter,
    base: f64,
}

/// Where episodes come from: the base scenario (and its text with every default written out, so
/// that a key of a table the file leaves to its defaults can be set alone) and the keys drawn
/// afresh for each.
struct Source {
    base: Arc<Loaded>,
    full_text: String,
    keys: Vec<Randomised>,
}

/// Starts a copy's next episode: draws, the scenario they make, a run seed, the first sample.
fn start_episode(src: &Source, shaping: &Shaping, c: &mut Copy) -> Result<(), String> {
    let keys = &src.keys[..];
    c.draws = keys.iter().map(|k| k.jitter.draw(k.base, &mut c.episodes)).collect();
    c.seed = c.episodes.next_u64();
    let first = if keys.is_empty() {
        c.sim.reset(Some(c.seed)).map_err(|e| e.to_string())?
    } else {
        let overrides: Vec<Override> =
            keys.iter().zip(&c.draws).map(|(k, v)| Override::number(&k.jitter.key, *v)).collect();
        let mut loaded = episode_scenario(src, &overrides).map_err(|e| {
            let drawn: Vec<String> = overrides.iter().map(|o| format!("{}={}", o.key, o.value_text())).collect();
            format!("the randomised scenario ({}) was refused: {e}", drawn.join(", "))
        })?;
        // The episode's run seed as the scenario's: the new loop starts on it (no reset after).
        loaded.scenario.seed = c.seed;
        c.sim = LoopSim::new(Arc::new(loaded)).map_err(|e| e.to_string())?;
        c.sim.set_metrics(MetricsMode::Skipped);
        c.sim.observation().copied()
    };
    let first = first.ok_or_else(|| "the scenario ends before its first control sample".to_string())?;
    c.last = shaping.seen(&first);
    c.ended = false;
    Ok(())
}

/// The base scenario, its defaults written out, with `overrides` applied (as `--set` applies them);
/// its replayed clock and start kept.
fn episode_scenario(src: &Source, overrides: &[Override]) -> Result<Loaded, String> {
    let base = &*src.base;
    let text = apply(&src.full_text, overrides).map_err(|e| e.to_string())?;
    let dir = base.file.parent().unwrap_or(std::path::Path::new("."));
    let mut l = from_text_without_replay(&text, &base.file, dir).map_err(|e| e.to_string())?;
    l.sample_times_secs.clone_from(&base.sample_times_secs);
    l.replayed_log.clone_from(&base.replayed_log);
    l.start.clone_from(&base.start);
    Ok(l)
}

/// One copy's step under action `a` (a fraction of the command's range).
fn step_copy(src: &Source, shaping: &Shaping, autoreset: Autoreset, c: &mut Copy, a: f64) -> Result<Outcome, String> {
    if c.ended {
        if autoreset == Autoreset::Disabled {
            return Err("the episode has ended: reset the environment".into());
        }
        start_episode(src, shaping, c)?;
        return Ok(Outcome::default());
    }
    let u = shaping.max_command * a.clamp(-1.0, 1.0);
    let out = match c.sim.step_ref(u) {
        Err(e) => Outcome {
            reward: shaping.failure_reward,
            terminated: true,
            error: Some(e.to_string()),
            ..Outcome::default()
        },
        Ok(None) => Outcome { truncated: true, ..Outcome::default() },
        Ok(Some(o)) => {
            c.last = shaping.seen(o);
            if o.sensors.hub_angle_rad.abs() > shaping.max_angle_rad {
                let error = format!("the hub left |angle| <= {} rad", shaping.max_angle_rad);
                Outcome { reward: shaping.failure_reward, terminated: true, error: Some(error), ..Outcome::default() }
            } else {
                Outcome { reward: shaping.reward(o, u), ..Outcome::default() }
            }
        }
    };
    c.ended = out.terminated || out.truncated;
    Ok(out)
}

/// The source of a scenario's episodes: the keys `randomize` names, each with the scenario's value
/// it is drawn around (its defaults included).
fn source(loaded: Arc<Loaded>, randomize: Option<&Bound<'_, PyDict>>) -> PyResult<Source> {
    let table = toml::Table::try_from(&loaded.scenario)
        .map_err(|e| scenario_error(format!("{}: {e}", loaded.file.display())))?;
    let mut keys = Vec::new();
    for (k, v) in randomize.map(|r| r.iter().collect::<Vec<_>>()).unwrap_or_default() {
        let key: String =
            k.extract().map_err(|_| PyValueError::new_err("randomize: keys are dotted scenario keys (str)"))?;
        let pct: f64 = v.extract().map_err(|_| {
            PyValueError::new_err(format!("randomize[{key:?}]: the half-width in % of the value (a number)"))
        })?;
        let jitter = Jitter::new(&key, pct).map_err(|e| PyValueError::new_err(format!("randomize[{key:?}]: {e}")))?;
        let file = loaded.file.display();
        let base = match value_at(&table, &key) {
            Some(toml::Value::Float(f)) => *f,
            Some(toml::Value::Integer(_)) => {
                return Err(scenario_error(format!(
                    "randomize[{key:?}]: {file} has a whole number at this key; only real-valued keys are drawn"
                )))
            }
            _ => {
                return Err(scenario_error(format!(
                    "randomize[{key:?}]: {file} has no number at this key (a typo, or a key of a table the scenario does not use)"
                )))
            }
        };
        keys.push(Randomised { jitter, base });
    }
    let full_text = toml::to_string(&table).map_err(|e| scenario_error(format!("{}: {e}", loaded.file.display())))?;
    Ok(Source { base: loaded, full_text, keys })
}

/// What a command asks of a share's copies.
enum Command {
    /// Seeds (one per copy of the share) or none (each copy's stream goes on), then the episodes.
    Reset(Option<Vec<u64>>),
    /// The actions in [`Rows::actions`].
    Step,
}

/// The buffers a share fills, passed to it with each command and given back (kept from call to
/// call: a step allocates nothing). In: a step's actions, one per copy of the share. Out: per copy,
/// its observation row (`width` entries); by quantity, each a row over the share's copies, the
/// table (a step's reward, then the time, the truth (4) and the randomised values (J)), the flags
/// (`terminated`, then `truncated`); the run seeds; the copies that failed, by their index among
/// all copies.
#[derive(Default)]
struct Rows {
    actions: Vec<f64>,
    obs: Vec<f32>,
    table: Vec<f64>,
    flags: Vec<bool>,
    seeds: Vec<u64>,
    errors: Vec<(usize, String)>,
}

/// The copies one thread owns, from copy `offset` on, and what they are stepped with.
struct Share {
    copies: Vec<Copy>,
    offset: usize,
    src: Arc<Source>,
    shaping: Arc<Shaping>,
    autoreset: Autoreset,
    width: usize,
}

/// One command on a share's copies, written into `rows`; an error that stops the command names its
/// copy.
fn run_share(s: &mut Share, (command, mut rows): (Command, Rows)) -> Result<Rows, String> {
    let named = |i: usize, e: String| format!("copy {}: {e}", s.offset + i);
    let n = s.copies.len();
    let step = matches!(command, Command::Step);
    let cols = usize::from(step) + 1 + TRUTH.len() + s.src.keys.len();
    rows.table.resize(cols * n, 0.0);
    rows.flags.clear();
    rows.errors.clear();
    match command {
        Command::Reset(seeds) => {
            for (i, c) in s.copies.iter_mut().enumerate() {
                if let Some(seeds) = &seeds {
                    c.episodes = ChaCha8Rng::seed_from_u64(seeds[i]);
                }
                start_episode(&s.src, &s.shaping, c).map_err(|e| named(i, e))?;
            }
        }
        Command::Step => {
            rows.flags.resize(2 * n, false);
            let (rewards, _) = rows.table.split_at_mut(n);
            let (terminated, truncated) = rows.flags.split_at_mut(n);
            for (i, (c, a)) in s.copies.iter_mut().zip(&rows.actions).enumerate() {
                let o = step_copy(&s.src, &s.shaping, s.autoreset, c, *a).map_err(|e| named(i, e))?;
                (rewards[i], terminated[i], truncated[i]) = (o.reward, o.terminated, o.truncated);
                if let Some(e) = o.error {
                    rows.errors.push((s.offset + i, e));
                }
            }
        }
    }
    rows.obs.resize(n * s.width, 0.0);
    rows.seeds.clear();
    let quantities = &mut rows.table[usize::from(step) * n..];
    for (i, (c, o)) in s.copies.iter().zip(rows.obs.chunks_exact_mut(s.width)).enumerate() {
        let last = &c.last;
        o.copy_from_slice(&last.obs[..s.width]);
        quantities[i] = last.t_secs;
        for (q, v) in last.truth.iter().chain(&c.draws).enumerate() {
            quantities[(q + 1) * n + i] = *v;
        }
        rows.seeds.push(c.seed);
    }
    Ok(rows)
}

type Shares = Lanes<Share, (Command, Rows), Result<Rows, String>>;

/// K copies of the closed loop stepped together: `reset(seeds)`, `step(actions)`.
#[pyclass(module = "flexlink")]
pub(crate) struct VecSim {
    src: Arc<Source>,
    shaping: Arc<Shaping>,
    lanes: Shares,
    /// Copies per share, in order.
    sizes: Vec<usize>,
    /// Each share's buffers, between commands.
    buffers: Vec<Rows>,
    /// The shares' buffers gathered, copies in order (kept from call to call).
    gathered: Rows,
    /// The infos' keys, made once: the time, the truth, the randomised keys, `run_seed`; each
    /// one's mask key (`_key`); the mask, every copy, read-only.
    keys: Vec<Py<PyString>>,
    mask_keys: Vec<Py<PyString>>,
    mask: Py<PyAny>,
    num_envs: usize,
    width: usize,
    /// `reset` has been called.
    started: bool,
}

impl VecSim {
    /// Steps every share with its part of `actions`, or with `None` resets them (with their part
    /// of `seeds`, if given), the interpreter released; then gathers their buffers.
    fn run(&mut self, py: Python<'_>, actions: Option<&[f64]>, seeds: Option<&[u64]>) -> Result<(), String> {
        let mut commands = Vec::with_capacity(self.sizes.len());
        let mut at = 0;
        for (n, mut rows) in self.sizes.iter().zip(std::mem::take(&mut self.buffers)) {
            rows.actions.clear();
            let command = match actions {
                Some(a) => {
                    rows.actions.extend_from_slice(&a[at..at + n]);
                    Command::Step
                }
                None => Command::Reset(seeds.map(|s| s[at..at + n].to_vec())),
            };
            commands.push((command, rows));
            at += n;
        }
        let lanes = &mut self.lanes;
        let shares = py.detach(|| lanes.run(commands))?;
        let mut failed = None;
        for r in shares {
            match r {
                Ok(rows) => self.buffers.push(rows),
                Err(e) => {
                    failed = failed.or(Some(e));
                    self.buffers.push(Rows::default());
                }
            }
        }
        if let Some(e) = failed {
            return Err(e);
        }
        self.gather();
        Ok(())
    }

    /// The shares' buffers into `gathered`: the observations copy after copy, the table's and
    /// the flags' rows over all copies.
    fn gather(&mut self) {
        let k = self.num_envs;
        let cols = self.buffers[0].table.len() / self.sizes[0];
        let g = &mut self.gathered;
        g.obs.clear();
        g.seeds.clear();
        g.errors.clear();
        for r in &self.buffers {
            g.obs.extend_from_slice(&r.obs);
            g.seeds.extend_from_slice(&r.seeds);
            g.errors.extend(r.errors.iter().cloned());
        }
        let flags = self.buffers[0].flags.len() / self.sizes[0];
        g.table.resize(cols * k, 0.0);
        g.flags.resize(flags * k, false);
        let mut at = 0;
        for (n, r) in self.sizes.iter().zip(&self.buffers) {
            for (q, row) in r.table.chunks_exact(*n).enumerate() {
                g.table[q * k + at..q * k + at + n].copy_from_slice(row);
            }
            for (q, row) in r.flags.chunks_exact(*n).enumerate() {
                g.flags[q * k + at..q * k + at + n].copy_from_slice(row);
            }
            at += n;
        }
    }

    /// The gathered observations, (K, D) float32.
    fn observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let view = ArrayView2::from_shape((self.num_envs, self.width), &self.gathered.obs).map_err(run_error)?;
        Ok(view.to_pyarray(py).into_any())
    }

    /// gymnasium's vector infos of the gathered sample from its table's rows `quantities` (the
    /// time, the truth, the randomised values): per key an array over the copies and its `_key`
    /// mask, `run_seed`, and `error` with its mask where a copy failed.
    fn infos<'py>(&self, py: Python<'py>, quantities: &[f64]) -> PyResult<Bound<'py, PyDict>> {
        let k = self.num_envs;
        let d = PyDict::new(py);
        let mask = self.mask.bind(py);
        for ((key, masked), row) in self.keys.iter().zip(&self.mask_keys).zip(quantities.chunks_exact(k)) {
            d.set_item(key.bind(py), PyArray1::from_slice(py, row))?;
            d.set_item(masked.bind(py), mask)?;
        }
        let (key, masked) = (&self.keys[self.keys.len() - 1], &self.mask_keys[self.keys.len() - 1]);
        d.set_item(key.bind(py), PyArray1::from_slice(py, &self.gathered.seeds))?;
        d.set_item(masked.bind(py), mask)?;
        if !self.gathered.errors.is_empty() {
            let mut error: Vec<Py<PyAny>> = (0..k).map(|_| py.None()).collect();
            let mut failed = vec![false; k];
            for (i, e) in &self.gathered.errors {
                error[*i] = PyString::new(py, e).into_any().unbind();
                failed[*i] = true;
            }
            d.set_item("error", PyArray1::from_vec(py, error))?;
            d.set_item("_error", PyArray1::from_vec(py, failed))?;
        }
        Ok(d)
    }
}

/// Refuses a value that is not a finite number, or not above `above` where given.
fn check_finite(values: &[(&str, f64)], above: Option<f64>) -> PyResult<()> {
    for (name, v) in values {
        match above {
            Some(low) if !(v.is_finite() && *v > low) => {
                return Err(PyValueError::new_err(format!("{name} = {v}: a finite number > {low}")))
            }
            None if !v.is_finite() => return Err(PyValueError::new_err(format!("{name} = {v}: a finite number"))),
            _ => {}
        }
    }
    Ok(())
}

/// The infos' keys of `src`'s episodes (the time, the truth, the randomised keys, `run_seed`), their
/// mask keys and the mask of `k` copies, read-only.
#[allow(clippy::type_complexity)]
fn info_keys(py: Python<'_>, src: &Source, k: usize) -> PyResult<(Vec<Py<PyString>>, Vec<Py<PyString>>, Py<PyAny>)> {
    let names: Vec<String> = std::iter::once("t_secs")
        .chain(TRUTH)
        .map(str::to_string)
        .chain(src.keys.iter().map(|k| k.jitter.key.clone()))
        .chain(std::iter::once("run_seed".to_string()))
        .collect();
    let keys = names.iter().map(|n| PyString::intern(py, n).unbind()).collect();
    let mask_keys = names.iter().map(|n| PyString::intern(py, &format!("_{n}")).unbind()).collect();
    let mask = PyArray1::from_vec(py, vec![true; k]);
    mask.getattr("flags")?.setattr("writeable", false)?;
    Ok((keys, mask_keys, mask.into_any().unbind()))
}

/// The actions of a step as float64: a contiguous float32 array (as gymnasium's action space
/// samples them) or float64 one read as it is, anything else through `numpy.ascontiguousarray`.
fn actions_of(actions: &Bound<'_, PyAny>, k: usize) -> PyResult<Vec<f64>> {
    let shape = || PyValueError::new_err(format!("actions: an array of {k} numbers"));
    let a: Vec<f64> = if let Some(v) = actions
        .cast::<PyArrayDyn<f32>>()
        .ok()
        .and_then(|a| a.try_readonly().ok())
        .and_then(|a| a.as_slice().ok().map(|s| s.iter().map(|x| f64::from(*x)).collect()))
    {
        v
    } else if let Some(v) =
        actions.cast::<PyArrayDyn<f64>>().ok().and_then(|a| a.try_readonly().ok()).and_then(|a| a.to_vec().ok())
    {
        v
    } else {
        let numpy = actions.py().import("numpy")?;
        let a = numpy.call_method1("ascontiguousarray", (actions, "float64")).map_err(|_| shape())?;
        let a = a.cast::<PyArrayDyn<f64>>().map_err(|_| shape())?;
        a.try_readonly().map_err(|_| shape())?.to_vec().map_err(|_| shape())?
    };
    if a.len() != k {
        return Err(PyValueError::new_err(format!("actions: {} given for {k} copies", a.len())));
    }
    if let Some(i) = a.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!("actions[{i}] = {}: not a finite number", a[i])));
    }
    Ok(a)
}

#[pymethods]
impl VecSim {
    /// See `flexlink.gym.FlexlinkVectorEnv` for the arguments; `randomize` maps dotted scenario keys
    /// to the half-width of their uniform variation (% of the scenario's value).
    #[new]
    #[pyo3(signature = (scenario, num_envs, *, max_command = 3.0, max_angle_rad = std::f64::consts::TAU,
        tracking_weight = 1.0, vibration_weight = 0.0, command_weight = 0.0, failure_reward = -100.0,
        randomize = None, autoreset_mode = "NextStep", threads = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scenario: &Scenario,
        num_envs: usize,
        max_command: f64,
        max_angle_rad: f64,
        tracking_weight: f64,
        vibration_weight: f64,
        command_weight: f64,
        failure_reward: f64,
        randomize: Option<&Bound<'_, PyDict>>,
        autoreset_mode: &str,
        threads: Option<usize>,
    ) -> PyResult<Self> {
        let autoreset = Autoreset::named(autoreset_mode)?;
        let loaded = scenario.loaded.clone();
        let sc = &loaded.scenario;
        if num_envs == 0 {
            return Err(PyValueError::new_err("num_envs: at least 1 copy"));
        }
        check_finite(&[("max_command", max_command), ("max_angle_rad", max_angle_rad)], Some(0.0))?;
        let weights = [
            ("tracking_weight", tracking_weight),
            ("vibration_weight", vibration_weight),
            ("command_weight", command_weight),
            ("failure_reward", failure_reward),
        ];
        check_finite(&weights, None)?;
        let src = source(loaded.clone(), randomize)?;
        // The tip's distance from the hub axis: the link's length.
        let length = loaded.model.tip_m[0].hypot(loaded.model.tip_m[1]);
        let (pos, vel, acc) = reference_bounds(sc);
        let accel = f64::from(sc.sensors.accel.range_g.g()) * G0;
        let mut high: Vec<f32> = [max_angle_rad, accel, 1.05 * pos + 1e-6, 1.05 * vel + 1e-6, 1.05 * acc + 1e-6]
            .iter()
            .map(|v| *v as f32)
            .collect();
        if sc.sensors.deflection.is_some() {
            high.push(std::f32::consts::FRAC_PI_2);
        }
        let shaping = Shaping {
            max_command,
            max_angle_rad,
            tracking_weight,
            vibration_weight,
            command_weight,
            failure_reward,
            link_length_m: length,
            high,
        };
        let threads =
            threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())).clamp(1, num_envs);
        let (src, shaping) = (Arc::new(src), Arc::new(shaping));
        let width = shaping.high.len();
        // Copies split as evenly as they go, the first shares one more.
        let sizes: Vec<usize> =
            (0..threads).map(|i| num_envs / threads + usize::from(i < num_envs % threads)).collect();
        let mut shares = Vec::with_capacity(threads);
        let mut offset = 0;
        for n in &sizes {
            let mut copies = Vec::with_capacity(*n);
            for _ in 0..*n {
                let mut sim = LoopSim::new(loaded.clone()).map_err(run_error)?;
                sim.set_metrics(MetricsMode::Skipped);
                let last = sim.observation().map(|o| shaping.seen(o)).unwrap_or_default();
                let episodes = ChaCha8Rng::seed_from_u64(0);
                copies.push(Copy { sim, episodes, draws: Vec::new(), seed: 0, last, ended: true });
            }
            let (src, shaping) = (src.clone(), shaping.clone());
            shares.push(Share { copies, offset, src, shaping, autoreset, width });
            offset += n;
        }
        let lanes = Lanes::new(shares, run_share).map_err(run_error)?;
        let buffers = sizes.iter().map(|_| Rows::default()).collect();
        let (keys, mask_keys, mask) = info_keys(py, &src, num_envs)?;
        Ok(Self {
            src,
            shaping,
            lanes,
            sizes,
            buffers,
            gathered: Rows::default(),
            keys,
            mask_keys,
            mask,
            num_envs,
            width,
            started: false,
        })
    }

    /// Number of copies.
    #[getter]
    fn num_envs(&self) -> usize {
        self.num_envs
    }

    /// Threads the copies are stepped on.
    #[getter]
    fn threads(&self) -> usize {
        self.lanes.len()
    }

    /// The observation's entries.
    #[getter]
    fn observation_names(&self) -> Vec<&'static str> {
        let mut v = OBSERVATION.to_vec();
        v.truncate(self.width);
        if self.width > OBSERVATION.len() {
            v.push(GAUGE);
        }
        v
    }

    /// The observation's bounds (`-high` to `high`).
    #[getter]
    fn observation_high(&self) -> Vec<f32> {
        self.shaping.high.clone()
    }

    /// The truth's entries (the columns of the truth array).
    #[getter]
    fn truth_names(&self) -> Vec<&'static str> {
        TRUTH.to_vec()
    }

    /// The randomised keys (the columns of the draws array).
    #[getter]
    fn randomized(&self) -> Vec<String> {
        self.src.keys.iter().map(|k| k.jitter.key.clone()).collect()
    }

    /// The command's range (the action 1 is `max_command`).
    #[getter]
    fn max_command(&self) -> f64 {
        self.shaping.max_command
    }

    /// The reward of a step: `(encoder angle, reference, tip deflection, command)` scored as a step.
    fn reward(&self, hub_angle_rad: f64, reference_rad: f64, tip_deflection_m: f64, u: f64) -> f64 {
        let mut o = Observation::default();
        o.sensors.hub_angle_rad = hub_angle_rad;
        o.reference.pos_rad = reference_rad;
        o.truth.tip_deflection_m = tip_deflection_m;
        self.shaping.reward(&o, u)
    }

    /// Starts every copy's episode stream from its seed (one per copy) and its first episode, or
    /// with no seeds every copy's next episode of its stream. Returns gymnasium's `(observations,
    /// infos)`.
    #[pyo3(signature = (seeds = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Option<Vec<u64>>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyDict>)> {
        if let Some(seeds) = &seeds {
            if seeds.len() != self.num_envs {
                let n = self.num_envs;
                return Err(PyValueError::new_err(format!("seeds: {} given for {n} copies", seeds.len())));
            }
        } else if !self.started {
            return Err(PyValueError::new_err("seeds: the first reset seeds every copy's stream of episodes"));
        }
        self.run(py, None, seeds.as_deref()).map_err(scenario_error)?;
        self.started = true;
        Ok((self.observations(py)?, self.infos(py, &self.gathered.table)?))
    }

    /// Applies one action per copy (`actions[i]` in [-1, 1], a fraction of `max_command`; any
    /// array-like of K numbers) and runs each to its next sample; a copy whose episode ended at the
    /// last step starts its next one instead (with autoreset: reward 0, neither flag set). Returns
    /// gymnasium's `(observations, rewards, terminated, truncated, infos)`.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyAny>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyDict>,
    )> {
        if !self.started {
            return Err(RunError::new_err("step before reset: reset the environment first"));
        }
        let k = self.num_envs;
        let a = actions_of(actions, k)?;
        self.run(py, Some(&a), None).map_err(RunError::new_err)?;
        let g = &self.gathered;
        let (rewards, quantities) = g.table.split_at(k);
        let (terminated, truncated) = g.flags.split_at(k);
        Ok((
            self.observations(py)?,
            PyArray1::from_slice(py, rewards),
            PyArray1::from_slice(py, terminated),
            PyArray1::from_slice(py, truncated),
            self.infos(py, quantities)?,
        ))
    }

    /// [`VecSim::step`] of a single copy, as gymnasium's `Env.step` returns it: `(observation,
    /// reward, terminated, truncated, info)`, the info's values numbers (the truth, the time, the
    /// randomised values) and `error` on a failure. The action: a number or an array of one.
    #[allow(clippy::type_complexity)]
    fn step1<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, f64, bool, bool, Bound<'py, PyDict>)> {
        if self.num_envs != 1 {
            return Err(PyValueError::new_err(format!("step1 steps one copy; this has {}", self.num_envs)));
        }
        if !self.started {
            return Err(RunError::new_err("step before reset: reset the environment first"));
        }
        let action = match action.cast::<PyFloat>() {
            Ok(x) => x.value(),
            Err(_) => actions_of(action, 1)?[0],
        };
        if !action.is_finite() {
            return Err(PyValueError::new_err(format!("action = {action}: not a finite number")));
        }
        let s = self.lanes.first_mut();
        let c = &mut s.copies[0];
        let o = step_copy(&s.src, &s.shaping, s.autoreset, c, action).map_err(RunError::new_err)?;
        let last = c.last;
        let info = PyDict::new(py);
        let j = c.draws.len();
        for (key, v) in self.keys[1..1 + TRUTH.len()].iter().zip(last.truth) {
            info.set_item(key.bind(py), v)?;
        }
        info.set_item(self.keys[0].bind(py), last.t_secs)?;
        for (key, v) in self.keys[1 + TRUTH.len()..1 + TRUTH.len() + j].iter().zip(&c.draws) {
            info.set_item(key.bind(py), v)?;
        }
        if let Some(e) = o.error {
            info.set_item("error", e)?;
        }
        Ok((PyArray1::from_slice(py, &last.obs[..s.width]), o.reward, o.terminated, o.truncated, info))
    }

    fn __repr__(&self) -> String {
        format!(
            "VecSim({} copies of {:?}, {} threads)",
            self.num_envs,
            self.src.base.file.display().to_string(),
            self.threads()
        )
    }
}
