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
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArrayDyn};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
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

    /// The observation of `o`, clipped to the bounds.
    fn observe(&self, o: &Observation, out: &mut [f32]) {
        let s = &o.sensors;
        let r = &o.reference;
        let values = [s.hub_angle_rad, s.tip_accel_mps2, r.pos_rad, r.vel_radps, r.acc_radps2];
        for (i, v) in values.iter().chain(s.link_deflection_rad.as_ref()).enumerate().take(out.len()) {
            out[i] = (*v as f32).clamp(-self.high[i], self.high[i]);
        }
    }
}

/// One copy: its loop, its stream of episodes, this episode's draws.
struct Copy {
    sim: LoopSim<Arc<Loaded>>,
    episodes: ChaCha8Rng,
    /// This episode's value of each randomised key.
    draws: Vec<f64>,
    /// This episode's run seed.
    seed: u64,
    /// The sample waiting for the command.
    last: Observation,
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
fn start_episode(src: &Source, c: &mut Copy) -> Result<(), String> {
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
    c.last = first.ok_or_else(|| "the scenario ends before its first control sample".to_string())?;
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
        start_episode(src, c)?;
        return Ok(Outcome::default());
    }
    let u = shaping.max_command * a.clamp(-1.0, 1.0);
    let out = match c.sim.step(u) {
        Err(e) => Outcome {
            reward: shaping.failure_reward,
            terminated: true,
            error: Some(e.to_string()),
            ..Outcome::default()
        },
        Ok(None) => Outcome { truncated: true, ..Outcome::default() },
        Ok(Some(o)) => {
            c.last = o;
            if o.sensors.hub_angle_rad.abs() > shaping.max_angle_rad {
                let error = format!("the hub left |angle| <= {} rad", shaping.max_angle_rad);
                Outcome { reward: shaping.failure_reward, terminated: true, error: Some(error), ..Outcome::default() }
            } else {
                Outcome { reward: shaping.reward(&o, u), ..Outcome::default() }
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

/// A command to every copy of a share.
enum Command {
    /// Seeds (one per copy of the share) or none (each copy's stream goes on), then the episodes.
    Reset(Option<Vec<u64>>),
    /// One action per copy of the share.
    Step(Vec<f64>),
}

/// What a share gives back: per copy, its observation row (`width` entries), time, truth row, draws,
/// run seed and, for a step, its outcome.
#[derive(Default)]
struct Rows {
    obs: Vec<f32>,
    t: Vec<f64>,
    truth: Vec<f64>,
    draws: Vec<f64>,
    seeds: Vec<u64>,
    outcomes: Vec<Outcome>,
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

/// One command on a share's copies; an error names its copy.
fn run_share(s: &mut Share, command: Command) -> Result<Rows, String> {
    let named = |i: usize, e: String| format!("copy {}: {e}", s.offset + i);
    let mut rows = Rows::default();
    match command {
        Command::Reset(seeds) => {
            for (i, c) in s.copies.iter_mut().enumerate() {
                if let Some(seeds) = &seeds {
                    c.episodes = ChaCha8Rng::seed_from_u64(seeds[i]);
                }
                start_episode(&s.src, c).map_err(|e| named(i, e))?;
            }
        }
        Command::Step(actions) => {
            for (i, (c, a)) in s.copies.iter_mut().zip(actions).enumerate() {
                let o = step_copy(&s.src, &s.shaping, s.autoreset, c, a).map_err(|e| named(i, e))?;
                rows.outcomes.push(o);
            }
        }
    }
    let n = s.copies.len();
    rows.obs = vec![0f32; n * s.width];
    for (c, o) in s.copies.iter().zip(rows.obs.chunks_exact_mut(s.width)) {
        s.shaping.observe(&c.last, o);
        let t = &c.last.truth;
        rows.truth.extend([t.hub_angle_rad, t.hub_rate_radps, t.tip_deflection_m, t.tip_accel_mps2]);
        rows.t.push(c.last.t_secs);
        rows.draws.extend_from_slice(&c.draws);
        rows.seeds.push(c.seed);
    }
    Ok(rows)
}

type Shares = Lanes<Share, Command, Result<Rows, String>>;

/// K copies of the closed loop stepped together: `reset(seeds)`, `step(actions)`.
#[pyclass(module = "flexlink")]
pub(crate) struct VecSim {
    src: Arc<Source>,
    shaping: Arc<Shaping>,
    lanes: Shares,
    /// Copies per share, in order.
    sizes: Vec<usize>,
    num_envs: usize,
    width: usize,
    /// `reset` has been called.
    started: bool,
}

/// What a reset or a step returns, in as few arrays as it goes (each array costs a microsecond or
/// two to make): the observations (K, D) float32; a float64 table (5 + J, K), rows over the copies:
/// the time (s), the truth (4) and the randomised values (J), a step's reward as a first row before
/// them; and the episodes' run seeds.
type Sample<'py> = (Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyArray1<u64>>);

impl VecSim {
    /// Runs one command per share (the copies' slice of `per_copy` each), the interpreter released.
    fn run<T: Clone>(
        &mut self,
        py: Python<'_>,
        per_copy: Option<&[T]>,
        command: impl Fn(Option<Vec<T>>) -> Command,
    ) -> Result<Rows, String> {
        let mut commands = Vec::with_capacity(self.sizes.len());
        let mut at = 0;
        for n in &self.sizes {
            commands.push(command(per_copy.map(|v| v[at..at + n].to_vec())));
            at += n;
        }
        let lanes = &mut self.lanes;
        let shares = py.detach(|| lanes.run(commands))?;
        let mut all = Rows::default();
        for r in shares {
            let r = r?;
            all.obs.extend(r.obs);
            all.t.extend(r.t);
            all.truth.extend(r.truth);
            all.draws.extend(r.draws);
            all.seeds.extend(r.seeds);
            all.outcomes.extend(r.outcomes);
        }
        Ok(all)
    }

    fn sample<'py>(&self, py: Python<'py>, rows: Rows, rewards: Option<&[f64]>) -> PyResult<Sample<'py>> {
        let (k, j) = (self.num_envs, self.src.keys.len());
        // By quantity, each a row over the copies: what Python splits into `infos` without copies.
        let cols = usize::from(rewards.is_some()) + 1 + TRUTH.len() + j;
        let mut table = Vec::with_capacity(k * cols);
        if let Some(r) = rewards {
            table.extend_from_slice(r);
        }
        table.extend_from_slice(&rows.t);
        for c in 0..TRUTH.len() {
            table.extend((0..k).map(|i| rows.truth[TRUTH.len() * i + c]));
        }
        for c in 0..j {
            table.extend((0..k).map(|i| rows.draws[j * i + c]));
        }
        Ok((
            Array2::from_shape_vec((k, self.width), rows.obs).map_err(run_error)?.into_pyarray(py).into_any(),
            Array2::from_shape_vec((cols, k), table).map_err(run_error)?.into_pyarray(py).into_any(),
            PyArray1::from_vec(py, rows.seeds),
        ))
    }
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
        let autoreset = match autoreset_mode {
            "NextStep" => Autoreset::NextStep,
            "Disabled" => Autoreset::Disabled,
            other => {
                return Err(PyValueError::new_err(format!(
                    "autoreset_mode {other:?}: \"NextStep\" (gymnasium's default) or \"Disabled\""
                )))
            }
        };
        let loaded = scenario.loaded.clone();
        let sc = &loaded.scenario;
        if num_envs == 0 {
            return Err(PyValueError::new_err("num_envs: at least 1 copy"));
        }
        for (name, v) in [("max_command", max_command), ("max_angle_rad", max_angle_rad)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(PyValueError::new_err(format!("{name} = {v}: a finite number > 0")));
            }
        }
        for (name, v) in [
            ("tracking_weight", tracking_weight),
            ("vibration_weight", vibration_weight),
            ("command_weight", command_weight),
            ("failure_reward", failure_reward),
        ] {
            if !v.is_finite() {
                return Err(PyValueError::new_err(format!("{name} = {v}: a finite number")));
            }
        }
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
                let last = sim.observation().copied().unwrap_or_default();
                let episodes = ChaCha8Rng::seed_from_u64(0);
                copies.push(Copy { sim, episodes, draws: Vec::new(), seed: 0, last, ended: true });
            }
            let (src, shaping) = (src.clone(), shaping.clone());
            shares.push(Share { copies, offset, src, shaping, autoreset, width });
            offset += n;
        }
        let lanes = Lanes::new(shares, run_share).map_err(run_error)?;
        Ok(Self { src, shaping, lanes, sizes, num_envs, width, started: false })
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
    /// with no seeds every copy's next episode of its stream. Returns `(observations, table,
    /// run_seeds)`, the table's rows the time, the truth and the randomised values.
    #[pyo3(signature = (seeds = None))]
    fn reset<'py>(&mut self, py: Python<'py>, seeds: Option<Vec<u64>>) -> PyResult<Sample<'py>> {
        if let Some(seeds) = &seeds {
            if seeds.len() != self.num_envs {
                let n = self.num_envs;
                return Err(PyValueError::new_err(format!("seeds: {} given for {n} copies", seeds.len())));
            }
        } else if !self.started {
            return Err(PyValueError::new_err("seeds: the first reset seeds every copy's stream of episodes"));
        }
        let rows = self.run(py, seeds.as_deref(), Command::Reset).map_err(scenario_error)?;
        self.started = true;
        self.sample(py, rows, None)
    }

    /// Applies one action per copy (`actions[i]` in [-1, 1], a fraction of `max_command`) and runs
    /// each to its next sample; a copy whose episode ended at the last step starts its next one
    /// instead (with autoreset: reward 0, neither flag set). Returns `(observations, table, flags,
    /// run_seeds, errors)`: the table's rows are the reward, the time, the truth and the randomised
    /// values, the flags' `terminated` and `truncated` (2, K), `errors` a list of `(copy, reason)`
    /// for the copies that failed.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyAny>,
        Bound<'py, PyAny>,
        Bound<'py, PyAny>,
        Bound<'py, PyArray1<u64>>,
        Vec<(usize, String)>,
    )> {
        if !self.started {
            return Err(RunError::new_err("step before reset: reset the environment first"));
        }
        let k = self.num_envs;
        let shape = || PyValueError::new_err(format!("actions: a contiguous float32 or float64 array of {k} numbers"));
        // float32 as gymnasium's action space samples it, or float64; any shape of K numbers.
        let a: Vec<f64> = if let Ok(a) = actions.extract::<PyReadonlyArrayDyn<'py, f32>>() {
            a.as_slice().map_err(|_| shape())?.iter().map(|x| f64::from(*x)).collect()
        } else if let Ok(a) = actions.extract::<PyReadonlyArrayDyn<'py, f64>>() {
            a.as_slice().map_err(|_| shape())?.to_vec()
        } else {
            return Err(shape());
        };
        if a.len() != k {
            return Err(PyValueError::new_err(format!("actions: {} given for {k} copies", a.len())));
        }
        if let Some(i) = a.iter().position(|x| !x.is_finite()) {
            return Err(PyValueError::new_err(format!("actions[{i}] = {}: not a finite number", a[i])));
        }
        let mut rows = self.run(py, Some(&a), |v| Command::Step(v.unwrap_or_default())).map_err(RunError::new_err)?;
        let outcomes = std::mem::take(&mut rows.outcomes);
        let rewards: Vec<f64> = outcomes.iter().map(|o| o.reward).collect();
        let mut flags: Vec<bool> = outcomes.iter().map(|o| o.terminated).collect();
        flags.extend(outcomes.iter().map(|o| o.truncated));
        let (obs, table, seeds) = self.sample(py, rows, Some(&rewards))?;
        let flags = Array2::from_shape_vec((2, self.num_envs), flags).map_err(run_error)?.into_pyarray(py).into_any();
        let errors: Vec<(usize, String)> =
            outcomes.iter().enumerate().filter_map(|(i, o)| o.error.clone().map(|e| (i, e))).collect();
        Ok((obs, table, flags, seeds, errors))
    }

    /// [`VecSim::step`] of a single copy, without arrays but the observation's: `(observation,
    /// reward, terminated, truncated, t_secs, truth, error)`.
    #[allow(clippy::type_complexity)]
    fn step1<'py>(
        &mut self,
        py: Python<'py>,
        action: f64,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, f64, bool, bool, f64, [f64; 4], Option<String>)> {
        if self.num_envs != 1 {
            return Err(PyValueError::new_err(format!("step1 steps one copy; this has {}", self.num_envs)));
        }
        if !self.started {
            return Err(RunError::new_err("step before reset: reset the environment first"));
        }
        if !action.is_finite() {
            return Err(PyValueError::new_err(format!("action = {action}: not a finite number")));
        }
        let s = self.lanes.first_mut();
        let c = &mut s.copies[0];
        let o = step_copy(&s.src, &s.shaping, s.autoreset, c, action).map_err(RunError::new_err)?;
        let mut obs = vec![0f32; s.width];
        s.shaping.observe(&c.last, &mut obs);
        let t = &c.last.truth;
        let truth = [t.hub_angle_rad, t.hub_rate_radps, t.tip_deflection_m, t.tip_accel_mps2];
        Ok((PyArray1::from_vec(py, obs), o.reward, o.terminated, o.truncated, c.last.t_secs, truth, o.error))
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
