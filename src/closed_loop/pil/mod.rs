//! Processor-in-the-loop: the controller crate's firmware (`controller/pil`) on an emulated
//! Cortex-M4F (QEMU's `mps2-an386`), fed the simulated sensor samples over its UART at the loop's
//! clock; its commands drive the plant. Everything else about the run is unchanged.
//!
//! The emulator runs with `-icount shift=7` (every instruction advances the virtual clock by 128 ns),
//! so the target's SysTick, read around each `control_step`, counts instructions: the firmware
//! calibrates it over 1000 `nop`s at configuration. QEMU does not model the pipeline, so these are
//! instruction counts, not cycles; its DWT cycle counter is reported as the target reads it.
//!
//! Each command is checked against the host's own `f32` build of the same controller fed the same
//! sample: the report counts the samples whose command (every term, bit for bit) or reference
//! differs.

mod emulator;

use std::collections::VecDeque;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::Duration;

use emulator::{spawn, Emulator};

use flexlink_controller::serial::{
    self, Configure, Facts, FrameReader, Kind, Reader, Ready, Reply, SerialError, Writer,
};
use flexlink_controller::{AnyController, Command, Controller, ControllerSpec, Trajectory};

use super::run::{run_from, CommandSource, Hooks, RunOutcome};
use super::sample::Recorder;
use super::scenario::{Loaded, Precision};
use super::sim::{Observation, RunError};

/// The emulator program, unless `FLEXLINK_QEMU` names another.
pub const QEMU: &str = "qemu-system-arm";
/// The Debian package that has it.
pub const QEMU_PACKAGE: &str = "qemu-system-arm";
/// Where the workspace builds the firmware image, relative to the workspace root.
pub const IMAGE: &str = "target/pil/thumbv7em-none-eabihf/release/flexlink-pil";
/// The command that builds it, from the workspace root.
pub const BUILD_IMAGE: &str = "cd controller/pil && cargo build --release";

/// How long the target may take to answer one frame.
const ANSWER_TIMEOUT: Duration = Duration::from_secs(10);
/// A sample is "far" from the reference when the measured tracking error exceeds this (rad).
pub const FAR_RAD: f64 = 0.05;

/// Why a processor-in-the-loop run could not go on.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PilError {
    /// The emulator is not installed.
    #[error(
        "`{program}` was not found: install Debian's package `{QEMU_PACKAGE}` (or name the emulator in FLEXLINK_QEMU)"
    )]
    EmulatorMissing {
        /// What was looked for.
        program: String,
    },
    /// The firmware image is not built.
    #[error("the firmware image {} does not exist: build it with `{BUILD_IMAGE}`", path.display())]
    ImageMissing {
        /// Where it was looked for.
        path: PathBuf,
    },
    /// Only the target's arithmetic travels over the link.
    #[error("processor-in-the-loop runs the controller in f32, as the target builds it: the scenario sets controller_precision = \"f64\"")]
    Precision,
    /// The emulator could not be started or talked to.
    #[error("the emulator: {0}")]
    Io(#[from] std::io::Error),
    /// The emulator ended while the run needed it.
    #[error("the emulator exited mid-run ({status}){}", stderr_tail(stderr))]
    Exited {
        /// How it ended.
        status: String,
        /// The end of what it wrote to stderr.
        stderr: String,
    },
    /// The target said nothing in time.
    #[error("the target did not answer within {} s", ANSWER_TIMEOUT.as_secs())]
    Timeout,
    /// A frame from the target was malformed.
    #[error("malformed reply from the target: {0}")]
    Malformed(SerialError),
    /// The target refused a frame.
    #[error("the target refused: {0}")]
    Refused(String),
}

fn stderr_tail(s: &str) -> String {
    let t = s.trim();
    if t.is_empty() {
        String::new()
    } else {
        let tail: String = t.chars().rev().take(400).collect::<Vec<_>>().into_iter().rev().collect();
        format!(": {tail}")
    }
}

impl From<PilError> for RunError {
    fn from(e: PilError) -> Self {
        RunError::Target(e.to_string())
    }
}

/// Where the emulator and the image are.
#[derive(Clone, Debug)]
pub struct PilOptions {
    /// The emulator program.
    pub emulator: PathBuf,
    /// The firmware image (ELF).
    pub image: PathBuf,
}

impl PilOptions {
    /// The emulator from `FLEXLINK_QEMU` (else [`QEMU`] on the path), the image given or the
    /// workspace's build of it under `root`.
    pub fn new(image: Option<PathBuf>, root: &Path) -> Self {
        let emulator = std::env::var_os("FLEXLINK_QEMU").map_or_else(|| PathBuf::from(QEMU), PathBuf::from);
        Self { emulator, image: image.unwrap_or_else(|| root.join(IMAGE)) }
    }
}

/// The commands' cost over a class of samples, in target instructions (SysTick ticks over the
/// calibration's ticks per instruction) and DWT cycles.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct CostStats {
    /// Samples in the class.
    pub steps: usize,
    /// Median instructions per `control_step`.
    pub median_instructions: f64,
    /// Largest.
    pub max_instructions: f64,
    /// Median DWT cycles (0 where the counter does not count).
    pub median_dwt_cycles: f64,
    /// Median instructions of evaluating the reference (part of the step's).
    pub median_reference_instructions: f64,
}

impl CostStats {
    fn of(c: Costs) -> Self {
        let Costs { instructions: mut instr, mut cycles, mut reference } = c;
        let median = |v: &mut Vec<f64>| {
            if v.is_empty() {
                return 0.0;
            }
            v.sort_by(f64::total_cmp);
            let n = v.len();
            if n % 2 == 1 {
                v[n / 2]
            } else {
                0.5 * (v[n / 2 - 1] + v[n / 2])
            }
        };
        Self {
            steps: instr.len(),
            median_instructions: median(&mut instr),
            max_instructions: instr.iter().copied().fold(0.0, f64::max),
            median_dwt_cycles: median(&mut cycles),
            median_reference_instructions: median(&mut reference),
        }
    }
}

/// Per-step costs of one class of samples.
#[derive(Default)]
struct Costs {
    instructions: Vec<f64>,
    cycles: Vec<f64>,
    reference: Vec<f64>,
}

/// What a processor-in-the-loop run measured on the target.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct PilReport {
    /// Control samples exchanged.
    pub samples: usize,
    /// SysTick ticks over 1000 `nop`s (the instruction calibration).
    pub ticks_per_1000_nops: u32,
    /// DWT cycles over the same (0: QEMU's counter does not count).
    pub dwt_cycles_per_1000_nops: u32,
    /// Samples far from the reference (`|e| >` [`FAR_RAD`]).
    pub far: CostStats,
    /// Samples tracking it.
    pub tracking: CostStats,
    /// Samples whose command differs from the host `f32` build's, bit for bit in any term.
    pub host_mismatches: usize,
    /// Largest `|u_target - u_host|`.
    pub max_abs_du: f64,
    /// Samples whose reference differs from the host's evaluation.
    pub reference_mismatches: usize,
    /// The control period (s).
    pub period_secs: f64,
    /// Steps longer than the period at 120 MHz and one cycle per instruction (a lower bound on a
    /// real M4F's time).
    pub overruns_at_120mhz: usize,
    /// The target's own facts: stack high-water mark and sections.
    #[serde(flatten)]
    pub target: Facts,
}

/// The controller on the emulated target: a [`CommandSource`] for [`super::run::run_from`].
pub struct Target {
    emulator: Emulator,
    frames: FrameReader,
    pending: VecDeque<u8>,
    ready: Ready,
    reply: Reply,
    host: AnyController<f32>,
    period_secs: f64,
    costs: [Costs; 2],
    report: PilReport,
}

impl Target {
    /// Starts the emulator with the image and configures the controller.
    pub fn start(
        opts: &PilOptions,
        spec: &ControllerSpec,
        reference: &Trajectory,
        period_secs: f64,
    ) -> Result<Self, PilError> {
        if !opts.image.is_file() {
            return Err(PilError::ImageMissing { path: opts.image.clone() });
        }
        let host = spec.build::<f32>().map_err(|e| PilError::Refused(format!("controller: {e}")))?;
        let emulator = spawn(opts)?;
        let mut t = Self {
            emulator,
            frames: FrameReader::default(),
            pending: VecDeque::new(),
            ready: Ready::default(),
            reply: Reply {
                command: Command::default(),
                reference: Default::default(),
                weights: [0.0; serial::MAX_WEIGHTS],
                weight_count: 0,
                cost: Default::default(),
            },
            host,
            period_secs,
            costs: Default::default(),
            report: PilReport { period_secs, ..PilReport::default() },
        };
        let mut buf = [0u8; serial::MAX_PAYLOAD];
        let mut w = Writer::new(&mut buf);
        Configure { spec: *spec, reference: *reference, start_us: 0 }.write(&mut w).map_err(PilError::Malformed)?;
        let payload = t.exchange(Kind::Configure, w.written(), Kind::Ready)?;
        t.ready = Ready::read(&mut Reader::new(&payload)).map_err(PilError::Malformed)?;
        if t.ready.ticks_per_1000_nops == 0 {
            return Err(PilError::Malformed(SerialError::BadValue("ticks_per_1000_nops")));
        }
        Ok(t)
    }

    /// Asks the target for its facts, ends the emulator, and gives the report.
    pub fn finish(mut self) -> Result<PilReport, PilError> {
        let payload = self.exchange(Kind::Report, &[], Kind::Facts)?;
        let f = Facts::read(&mut Reader::new(&payload)).map_err(PilError::Malformed)?;
        let mut r = std::mem::take(&mut self.report);
        r.ticks_per_1000_nops = self.ready.ticks_per_1000_nops;
        r.dwt_cycles_per_1000_nops = self.ready.cycles_per_1000_nops;
        let [far, tracking] = std::mem::take(&mut self.costs);
        r.far = CostStats::of(far);
        r.tracking = CostStats::of(tracking);
        r.target = f;
        Ok(r)
    }

    /// Sends one frame and waits for the answer of kind `expect`; a refusal, another kind, a bad
    /// frame, silence or the emulator's end is an error.
    fn exchange(&mut self, kind: Kind, payload: &[u8], expect: Kind) -> Result<Vec<u8>, PilError> {
        let mut out = vec![0u8; payload.len() + serial::OVERHEAD];
        let n = serial::frame(kind, payload, &mut out).map_err(PilError::Malformed)?;
        if self.emulator.stdin.write_all(&out[..n]).and_then(|()| self.emulator.stdin.flush()).is_err() {
            return Err(self.exited());
        }
        loop {
            while let Some(b) = self.pending.pop_front() {
                match self.frames.push(b).map_err(PilError::Malformed)? {
                    None => {}
                    Some(k) if k == expect => return Ok(self.frames.payload().to_vec()),
                    Some(Kind::Refused) => {
                        return Err(PilError::Refused(String::from_utf8_lossy(self.frames.payload()).into_owned()))
                    }
                    Some(k) => return Err(PilError::Malformed(SerialError::UnexpectedKind(k.byte()))),
                }
            }
            // Read in this thread, whatever has arrived: the UART sends a byte at a time.
            let mut buf = [0u8; 1024];
            self.emulator.watchdog.arm();
            let got = self.emulator.stdout.read(&mut buf);
            self.emulator.watchdog.disarm();
            match got {
                Ok(n) if n > 0 => self.pending.extend(&buf[..n]),
                _ if self.emulator.watchdog.fired.load(Ordering::Relaxed) => return Err(PilError::Timeout),
                _ => return Err(self.exited()),
            }
        }
    }

    fn exited(&mut self) -> PilError {
        let status = match self.emulator.child.lock().map(|mut c| c.wait()) {
            Ok(Ok(s)) => s.to_string(),
            Ok(Err(e)) => e.to_string(),
            Err(_) => "unknown status".into(),
        };
        let stderr =
            String::from_utf8_lossy(&self.emulator.stderr.lock().map(|s| s.clone()).unwrap_or_default()).into_owned();
        PilError::Exited { status, stderr }
    }
}

/// Whether two commands agree in every term, bit for bit: their encodings as the link carries them.
fn same_bits(a: &Command<f32>, b: &Command<f32>) -> bool {
    let encode = |c: &Command<f32>, buf: &mut [u8; serial::MAX_PAYLOAD]| {
        let r = Reply {
            command: *c,
            reference: Default::default(),
            weights: [0.0; serial::MAX_WEIGHTS],
            weight_count: 0,
            cost: Default::default(),
        };
        let mut w = Writer::new(buf);
        let _ = r.write(&mut w);
        w.len()
    };
    let (mut x, mut y) = ([0u8; serial::MAX_PAYLOAD], [0u8; serial::MAX_PAYLOAD]);
    let (n, m) = (encode(a, &mut x), encode(b, &mut y));
    x[..n] == y[..m]
}

impl CommandSource<f32> for Target {
    fn command(&mut self, obs: &Observation, reference: &Trajectory) -> Result<Command<f32>, RunError> {
        let m = obs.measurement::<f32>();
        let mut buf = [0u8; 32];
        let mut w = Writer::new(&mut buf);
        serial::write_sample(&m, &mut w).map_err(PilError::Malformed)?;
        let payload = self.exchange(Kind::Sample, w.written(), Kind::Reply)?;
        self.reply = Reply::read(&mut Reader::new(&payload)).map_err(PilError::Malformed)?;
        // The host's own f32 build, fed the same sample.
        let r = reference.sample::<f32>(m.timestamp_us as f64 * 1e-6);
        let host = self.host.step(&m, &r);
        let rep = &mut self.report;
        rep.samples += 1;
        if !same_bits(&host, &self.reply.command) {
            rep.host_mismatches += 1;
            rep.max_abs_du = rep.max_abs_du.max(f64::from((host.u - self.reply.command.u).abs()));
        }
        let same_ref = [r.pos_rad, r.vel_radps, r.acc_radps2, r.jerk_radps3].map(f32::to_bits)
            == [
                self.reply.reference.pos_rad,
                self.reply.reference.vel_radps,
                self.reply.reference.acc_radps2,
                self.reply.reference.jerk_radps3,
            ]
            .map(f32::to_bits);
        if !same_ref {
            rep.reference_mismatches += 1;
        }
        let per = 1000.0 / f64::from(self.ready.ticks_per_1000_nops);
        let instr = f64::from(self.reply.cost.ticks) * per;
        if instr / 120e6 > self.period_secs {
            rep.overruns_at_120mhz += 1;
        }
        let class = usize::from((obs.reference.pos_rad - f64::from(m.hub_angle_rad)).abs() <= FAR_RAD);
        let costs = &mut self.costs[class];
        costs.instructions.push(instr);
        costs.cycles.push(f64::from(self.reply.cost.cycles));
        costs.reference.push(f64::from(self.reply.cost.reference_ticks) * per);
        Ok(self.reply.command)
    }

    fn weights(&self) -> &[f32] {
        self.reply.weights()
    }
}

/// Runs a loaded scenario with its controller on the emulated target: the run's outputs as
/// [`super::run::run`] gives them, and what the target measured.
pub fn run_pil(
    loaded: &Loaded,
    opts: &PilOptions,
    recorders: &mut [&mut dyn Recorder],
    hooks: Hooks,
) -> Result<(RunOutcome, PilReport), RunError> {
    let sc = &loaded.scenario;
    if sc.controller_precision != Precision::F32 {
        return Err(PilError::Precision.into());
    }
    let mut target = Target::start(opts, &sc.controller, &sc.reference, sc.timing.period_secs)?;
    let outcome = run_from(loaded, &mut target, recorders, hooks)?;
    let report = target.finish()?;
    Ok((outcome, report))
}
