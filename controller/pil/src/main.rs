//! Processor-in-the-loop firmware for QEMU's `mps2-an386` (a Cortex-M4 with its single-precision
//! FPU): the controller crate's `control_step`, in `f32`, behind a [`Device`] whose samples arrive
//! over UART0 from a host that simulates the plant (the simulator's `run --pil`).
//!
//! The link is the controller crate's [`link`] protocol. The firmware waits for a configuration,
//! builds the controller it names (no heap: [`AnyController`] by value), then answers every sample
//! with the command, the reference it evaluated, the learned weights and what the step cost:
//! SysTick ticks (the processor clock) and DWT cycles, both read around `control_step`. On request
//! it reports its stack's high-water mark (the stack is painted at reset) and its sections' sizes
//! from the linker's symbols.
//!
//! Build: `cargo build --release` in this folder (its `.cargo/config.toml` names the target, which
//! cargo reads from the folder it runs in); the image is
//! `target/pil/thumbv7em-none-eabihf/release/flexlink-pil` under the workspace.
#![no_std]
#![no_main]

use core::fmt::Write as _;
use core::ptr::{addr_of, read_volatile, write_volatile};

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::{DWT, SYST};
use cortex_m_rt::entry;
use flexlink_controller::device::{control_step, Device};
use flexlink_controller::serial::{
    self, Configure, Facts, FrameReader, Kind, Reader, Ready, Reply, SerialError, StepCost, Writer, MAX_PAYLOAD,
    MAX_WEIGHTS, OVERHEAD,
};
use flexlink_controller::{AnyController, Controller, Measurement, Trajectory};

/// CMSDK APB UART0 of the MPS2 board (QEMU's first `-serial`).
const UART0: usize = 0x4000_4000;
const DATA: usize = 0x00;
const STATE: usize = 0x04;
const CTRL: usize = 0x08;
const INTCLEAR: usize = 0x0C;
const BAUDDIV: usize = 0x10;
const TX_FULL: u32 = 1;
const RX_FULL: u32 = 2;
/// CTRL: transmitter and receiver on, the receive interrupt on (it only wakes `wfi`).
const TX_RX_RX_INT: u32 = 0b1011;
/// INTSTATUS / INTCLEAR: the receive interrupt.
const RX_INT: u32 = 2;

/// UART0's receive interrupt (the board's IRQ 0).
#[derive(Clone, Copy)]
struct UartRx;

// SAFETY: 0 is UART0 RX's line on the MPS2 AN385/AN386 images.
unsafe impl cortex_m::interrupt::InterruptNumber for UartRx {
    fn number(self) -> u16 {
        0
    }
}

/// The pattern the stack is painted with at reset.
const PAINT: u32 = 0xC0FF_EE11;

extern "C" {
    static __stext: u32;
    static __etext: u32;
    static __srodata: u32;
    static __erodata: u32;
    static __sdata: u32;
    static __edata: u32;
    static __sbss: u32;
    static __ebss: u32;
    static __sheap: u32;
    static _stack_start: u32;
}

fn reg(offset: usize) -> *mut u32 {
    (UART0 + offset) as *mut u32
}

/// UART0. The receiver waits in `wfi` for its interrupt (masked: it wakes the core and runs no
/// handler), as a low-power firmware would; the transmitter is polled.
struct Uart;

impl Uart {
    fn new() -> Self {
        cortex_m::interrupt::disable();
        // SAFETY: the UART's registers, at the board's documented addresses; only this firmware
        // touches them. Its interrupt is unmasked in the NVIC with interrupts disabled (PRIMASK),
        // so no handler ever runs.
        unsafe {
            write_volatile(reg(BAUDDIV), 16);
            write_volatile(reg(CTRL), TX_RX_RX_INT);
            cortex_m::peripheral::NVIC::unmask(UartRx);
        }
        Uart
    }

    fn read(&mut self) -> u8 {
        loop {
            // SAFETY: as in `new`.
            unsafe {
                if read_volatile(reg(STATE)) & RX_FULL != 0 {
                    let b = read_volatile(reg(DATA)) as u8;
                    write_volatile(reg(INTCLEAR), RX_INT);
                    cortex_m::peripheral::NVIC::unpend(UartRx);
                    return b;
                }
            }
            cortex_m::asm::wfi();
        }
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            // SAFETY: as in `new`.
            unsafe {
                while read_volatile(reg(STATE)) & TX_FULL != 0 {}
                write_volatile(reg(DATA), u32::from(b));
            }
        }
    }

    /// Sends one frame.
    fn send(&mut self, kind: Kind, payload: &[u8]) {
        let mut out = [0u8; MAX_PAYLOAD + OVERHEAD];
        if let Ok(n) = serial::frame(kind, payload, &mut out) {
            self.write(&out[..n]);
        }
    }

    /// Sends a refusal with its reason.
    fn refuse(&mut self, why: core::fmt::Arguments) {
        let mut text = Text::default();
        let _ = text.write_fmt(why);
        self.send(Kind::Refused, text.as_bytes());
    }

    /// The next whole frame: its kind, its payload copied into `payload`, its length.
    fn next_frame(
        &mut self,
        rd: &mut FrameReader,
        payload: &mut [u8; MAX_PAYLOAD],
    ) -> Result<(Kind, usize), SerialError> {
        loop {
            if let Some(kind) = rd.push(self.read())? {
                let p = rd.payload();
                payload[..p.len()].copy_from_slice(p);
                return Ok((kind, p.len()));
            }
        }
    }
}

/// A reason, truncated to what a frame carries.
struct Text {
    buf: [u8; 200],
    n: usize,
}

impl Default for Text {
    fn default() -> Self {
        Self { buf: [0; 200], n: 0 }
    }
}

impl Text {
    fn as_bytes(&self) -> &[u8] {
        &self.buf[..self.n]
    }
}

impl core::fmt::Write for Text {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        let room = self.buf.len() - self.n;
        let k = s.len().min(room);
        self.buf[self.n..self.n + k].copy_from_slice(&s.as_bytes()[..k]);
        self.n += k;
        Ok(())
    }
}

/// The device `control_step` talks to: the sample that just arrived in, the command out, and the
/// timer read at both ends.
struct HostDevice {
    sample: Measurement<f32>,
    start: (u32, u32),
    cost: StepCost,
    applied: f32,
}

/// Marks where a step begins in an instruction trace (`qemu -d exec`; tools/bench/pil_cycles.py):
/// called before the timer is read, so not counted in the step's ticks.
#[inline(never)]
#[no_mangle]
extern "C" fn pil_step_begins() {
    // SAFETY: no memory, no registers; one `nop` (the two markers must differ, or the compiler
    // merges them).
    unsafe { core::arch::asm!("nop", options(nomem, nostack, preserves_flags)) };
}

/// Marks where it ends, after the timer is read.
#[inline(never)]
#[no_mangle]
extern "C" fn pil_step_ends() {
    // SAFETY: as above; two `nop`s.
    unsafe { core::arch::asm!("nop", "nop", options(nomem, nostack, preserves_flags)) };
}

impl Device<f32> for HostDevice {
    type Error = core::convert::Infallible;
    fn read(&mut self) -> Result<Measurement<f32>, Self::Error> {
        pil_step_begins();
        self.start = (SYST::get_current(), DWT::cycle_count());
        Ok(self.sample)
    }
    fn apply(&mut self, u: f32) -> Result<(), Self::Error> {
        let (t1, c1) = (SYST::get_current(), DWT::cycle_count());
        pil_step_ends();
        // SysTick counts down, 24 bits.
        self.cost = StepCost {
            ticks: self.start.0.wrapping_sub(t1) & 0x00FF_FFFF,
            cycles: c1.wrapping_sub(self.start.1),
            reference_ticks: 0,
        };
        self.applied = u;
        Ok(())
    }
}

/// Paints the free stack below the current frame.
fn paint_stack() {
    let bottom = addr_of!(__sheap) as usize;
    let sp = cortex_m::register::msp::read() as usize;
    let mut a = bottom;
    while a + 256 < sp {
        // SAFETY: between the end of .bss/.uninit and 256 bytes below the live frame: unused stack.
        unsafe { write_volatile(a as *mut u32, PAINT) };
        a += 4;
    }
}

/// The deepest stack use since reset: the first word above the heap start the paint lost.
fn stack_used() -> (u32, u32) {
    let bottom = addr_of!(__sheap) as usize;
    let top = addr_of!(_stack_start) as usize;
    let mut a = bottom;
    // SAFETY: reading the stack region, word by word.
    while a < top && unsafe { read_volatile(a as *const u32) } == PAINT {
        a += 4;
    }
    ((top - a) as u32, (top - bottom) as u32)
}

fn span(start: *const u32, end: *const u32) -> u32 {
    (end as usize - start as usize) as u32
}

/// SysTick ticks and DWT cycles over 1000 `nop`s (out of line: the block is too long for the
/// literal pool of a function around it).
#[inline(never)]
fn calibrate() -> Ready {
    let (t0, c0) = (SYST::get_current(), DWT::cycle_count());
    // SAFETY: 1000 `nop`s: no memory, no registers.
    unsafe { core::arch::asm!(".rept 1000", "nop", ".endr", options(nomem, nostack, preserves_flags)) };
    let (t1, c1) = (SYST::get_current(), DWT::cycle_count());
    Ready { ticks_per_1000_nops: t0.wrapping_sub(t1) & 0x00FF_FFFF, cycles_per_1000_nops: c1.wrapping_sub(c0) }
}

struct Configured {
    controller: AnyController<f32>,
    reference: Trajectory,
    start_us: u64,
}

#[entry]
fn main() -> ! {
    paint_stack();
    let main_frame_bytes = (addr_of!(_stack_start) as usize - cortex_m::register::msp::read() as usize) as u32;
    // Taken once, here, at reset: it cannot be gone.
    let Some(mut cp) = cortex_m::Peripherals::take() else { panic!("the core peripherals were taken") };
    cp.SYST.set_clock_source(SystClkSource::Core);
    cp.SYST.set_reload(0x00FF_FFFF);
    cp.SYST.clear_current();
    cp.SYST.enable_counter();
    cp.DCB.enable_trace();
    cp.DWT.enable_cycle_counter();
    let mut uart = Uart::new();
    let mut rd = FrameReader::default();
    let mut payload = [0u8; MAX_PAYLOAD];
    let mut out = [0u8; MAX_PAYLOAD];
    let mut state: Option<Configured> = None;
    let mut device =
        HostDevice { sample: Measurement::default(), start: (0, 0), cost: StepCost::default(), applied: 0.0 };
    let mut max_ticks = 0u32;
    loop {
        let (kind, n) = match uart.next_frame(&mut rd, &mut payload) {
            Ok(f) => f,
            Err(e) => {
                uart.refuse(format_args!("bad frame: {e}"));
                continue;
            }
        };
        let mut r = Reader::new(&payload[..n]);
        let mut w = Writer::new(&mut out);
        match kind {
            Kind::Configure => match Configure::read(&mut r) {
                Err(e) => uart.refuse(format_args!("bad configuration: {e}")),
                Ok(c) => match c.spec.validate().and_then(|()| c.spec.build::<f32>()) {
                    Err(e) => uart.refuse(format_args!("controller: {e}")),
                    Ok(controller) => {
                        state = Some(Configured { controller, reference: c.reference, start_us: c.start_us });
                        max_ticks = 0;
                        let _ = calibrate().write(&mut w);
                        uart.send(Kind::Ready, w.written());
                    }
                },
            },
            Kind::Sample => {
                let Some(s) = state.as_mut() else {
                    uart.refuse(format_args!("a sample before the configuration"));
                    continue;
                };
                match serial::read_sample(&mut r) {
                    Err(e) => uart.refuse(format_args!("bad sample: {e}")),
                    Ok(m) => {
                        device.sample = m;
                        let command = match control_step(&mut device, &mut s.controller, &s.reference, s.start_us) {
                            Ok(c) => c,
                            Err(never) => match never {},
                        };
                        max_ticks = max_ticks.max(device.cost.ticks);
                        let t = m.timestamp_us.saturating_sub(s.start_us) as f64 * 1e-6;
                        // The reference again, alone, timed: what control_step evaluated.
                        let t0 = SYST::get_current();
                        let reference = s.reference.sample::<f32>(t);
                        device.cost.reference_ticks = t0.wrapping_sub(SYST::get_current()) & 0x00FF_FFFF;
                        let learned = s.controller.weights();
                        let mut weights = [0.0; MAX_WEIGHTS];
                        let k = learned.len().min(MAX_WEIGHTS);
                        weights[..k].copy_from_slice(&learned[..k]);
                        let reply = Reply { command, reference, weights, weight_count: k, cost: device.cost };
                        let _ = reply.write(&mut w);
                        uart.send(Kind::Reply, w.written());
                    }
                }
            }
            Kind::Report => {
                let (stack_used_bytes, stack_size_bytes) = stack_used();
                let facts = Facts {
                    stack_used_bytes,
                    stack_size_bytes,
                    main_frame_bytes,
                    text_bytes: span(addr_of!(__stext), addr_of!(__etext)),
                    rodata_bytes: span(addr_of!(__srodata), addr_of!(__erodata)),
                    data_bytes: span(addr_of!(__sdata), addr_of!(__edata)),
                    bss_bytes: span(addr_of!(__sbss), addr_of!(__ebss)),
                    max_step_ticks: max_ticks,
                };
                let _ = facts.write(&mut w);
                uart.send(Kind::Facts, w.written());
            }
            other => uart.refuse(format_args!("unexpected frame kind 0x{:02x}", other.byte())),
        }
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    let mut uart = Uart::new();
    uart.refuse(format_args!("panic: {}", info.message()));
    loop {
        cortex_m::asm::wfi();
    }
}
