//! Code-size probe for a Cortex-M4F: the intelligent controller's `step`, estimators included, as
//! a C-callable function in a `no_std` static library.
//!
//! ```sh
//! CARGO_PROFILE_RELEASE_LTO=true cargo build -p flexlink-size-probe --release --target thumbv7em-none-eabihf
//! $(rustc --print sysroot)/lib/rustlib/x86_64-unknown-linux-gnu/bin/rust-lld -flavor gnu --gc-sections \
//!     -e flexlink_step -o probe.elf target/thumbv7em-none-eabihf/release/libflexlink_size_probe.a
//! llvm-size -A probe.elf
//! ```
//!
//! Linking with `flexlink_step` as the entry keeps only what one step reaches.
#![cfg_attr(target_os = "none", no_std)]

use flexlink_controller::smc::{Intelligent, SmcParams};
use flexlink_controller::{Controller, Measurement, Trajectory};

/// Controller state, statically allocated.
static mut STATE: Option<Intelligent<f32, 7>> = None;

/// One control step: returns the command.
#[no_mangle]
#[allow(unsafe_code)]
pub extern "C" fn flexlink_step(timestamp_us: u64, hub_angle_rad: f32, tip_accel_mps2: f32) -> f32 {
    // SAFETY: single-threaded probe; never called concurrently.
    let state = unsafe { &mut *core::ptr::addr_of_mut!(STATE) };
    let c = state.get_or_insert_with(|| {
        Intelligent::intelligent(SmcParams::default()).unwrap_or_else(|_| loop {
            core::hint::spin_loop()
        })
    });
    let r = Trajectory::PAPER.sample::<f32>(timestamp_us as f64 * 1e-6);
    c.step(&Measurement { timestamp_us, hub_angle_rad, tip_accel_mps2, link_deflection_rad: None }, &r).u
}

#[cfg(target_os = "none")]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}
