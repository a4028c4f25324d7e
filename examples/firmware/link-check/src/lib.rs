//! A stand-in firmware binary (see `Cargo.toml`): no std, a panic handler, a static arena.

#![no_std]

use mpc_firmware_example::{step, NU, NX, OBSTACLES_LEN, XREF_LEN};
use static_alloc::Bump;

/// The heap of the one-time construction: 1 MiB, well above what the solver allocates.
#[global_allocator]
static ARENA: Bump<[u8; 1 << 20]> = Bump::uninit();

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}

/// The control cycle for C: writes `u_0` and returns 0, or returns 1 (busy) or 2 (no solution).
#[no_mangle]
pub extern "C" fn mpc_step(
    x: &[f64; NX],
    xref: &[f64; XREF_LEN],
    obstacles: &[f64; OBSTACLES_LEN],
    u0: &mut [f64; NU],
) -> i32 {
    match step(x, xref, obstacles) {
        Ok(u) => {
            *u0 = u;
            0
        }
        Err(mpc_firmware_example::StepError::Busy) => 1,
        Err(_) => 2,
    }
}
