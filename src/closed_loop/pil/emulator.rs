//! The emulator's process: started on pipes in its own process group, stopped by its process id
//! when dropped, and by a watchdog when an answer is overdue.

use std::io::Read;
use std::process::{Child, ChildStdin, ChildStdout, Command as Process, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::{PilError, PilOptions, ANSWER_TIMEOUT};

/// The emulator, killed by its process id when this is dropped (end of run, error, Ctrl-C), or by
/// the watchdog when the target is silent for [`ANSWER_TIMEOUT`] while an answer is due.
pub(super) struct Emulator {
    pub(super) child: Arc<Mutex<Child>>,
    pub(super) stdin: ChildStdin,
    pub(super) stdout: ChildStdout,
    pub(super) stderr: Arc<Mutex<Vec<u8>>>,
    pub(super) watchdog: Arc<Watchdog>,
}

/// When an answer is due (milliseconds since `epoch`, 0 when none is), and whether the watchdog
/// stopped the emulator.
pub(super) struct Watchdog {
    epoch: Instant,
    due_ms: AtomicU64,
    pub(super) fired: AtomicBool,
    done: AtomicBool,
}

impl Watchdog {
    pub(super) fn arm(&self) {
        let due = self.epoch.elapsed() + ANSWER_TIMEOUT;
        self.due_ms.store(due.as_millis().max(1) as u64, Ordering::Relaxed);
    }
    pub(super) fn disarm(&self) {
        self.due_ms.store(0, Ordering::Relaxed);
    }
    /// Checks every 50 ms; kills the emulator when an answer is overdue.
    fn watch(&self, child: &Mutex<Child>) {
        while !self.done.load(Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(50));
            let due = self.due_ms.load(Ordering::Relaxed);
            if due != 0 && self.epoch.elapsed().as_millis() as u64 > due {
                self.fired.store(true, Ordering::Relaxed);
                if let Ok(mut c) = child.lock() {
                    let _ = c.kill();
                }
                return;
            }
        }
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        self.watchdog.done.store(true, Ordering::Relaxed);
        if let Ok(mut c) = self.child.lock() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// Starts the emulator with the image, its UART on pipes, and its watchdog.
pub(super) fn spawn(opts: &PilOptions) -> Result<Emulator, PilError> {
    use std::os::unix::process::CommandExt as _;
    let mut cmd = Process::new(&opts.emulator);
    cmd.args(["-machine", "mps2-an386", "-cpu", "cortex-m4", "-display", "none", "-monitor", "none"])
        // Every instruction 128 ns of virtual time: the 25 MHz SysTick then counts 3.2 ticks per
        // instruction, enough to tell every instruction apart.
        .args(["-serial", "stdio", "-icount", "shift=7", "-kernel"])
        .arg(&opts.image)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        // Its own process group: a terminal's Ctrl-C reaches flexlink, which stops it.
        .process_group(0);
    let mut child = cmd.spawn().map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => PilError::EmulatorMissing { program: opts.emulator.display().to_string() },
        _ => PilError::Io(e),
    })?;
    let (Some(stdin), Some(stdout), Some(mut err)) = (child.stdin.take(), child.stdout.take(), child.stderr.take())
    else {
        let _ = child.kill();
        return Err(PilError::Io(std::io::Error::other("the emulator's pipes were not opened")));
    };
    let stderr = Arc::new(Mutex::new(Vec::new()));
    let sink = Arc::clone(&stderr);
    std::thread::spawn(move || {
        let mut buf = [0u8; 1024];
        while let Ok(n) = err.read(&mut buf) {
            if n == 0 {
                break;
            }
            if let Ok(mut s) = sink.lock() {
                s.extend_from_slice(&buf[..n]);
            }
        }
    });
    let child = Arc::new(Mutex::new(child));
    let watchdog = Arc::new(Watchdog {
        epoch: Instant::now(),
        due_ms: AtomicU64::new(0),
        fired: AtomicBool::new(false),
        done: AtomicBool::new(false),
    });
    let (w, c) = (Arc::clone(&watchdog), Arc::clone(&child));
    std::thread::spawn(move || w.watch(&c));
    Ok(Emulator { child, stdin, stdout, stderr, watchdog })
}
