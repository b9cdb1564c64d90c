//! Steps four tiny cases on a Cortex-M4F from static storage (the plane-wave strip, the same
//! under multi-rate stepping, a yielding strip under the regularised band, and that strip
//! pulled so that it cleaves under cleavage with a length) and prints
//! `digest[-multi|-nonlocal|-cleaving] <count> <hex>` over semihosting, then exits with
//! status 0 (101 on panic).
#![no_std]
#![no_main]

// Linked for its critical-section implementation (semihosting printing needs one).
use cortex_m as _;
use cortex_m_rt::{entry, exception, ExceptionFrame};
use cortex_m_semihosting::{debug, hprintln};
use shearband_core::presets::{preset, PresetOptions};
use shearband_core::{Plan, Refine, Scene, SceneSpec, Sim, TimeStepping};

/// Storage for the tiny cases (checked against the plan at run time).
const F64_WORDS: usize = 64_000;
const U32_WORDS: usize = 64_000;
static mut F64S: [f64; F64_WORDS] = [0.0; F64_WORDS];
static mut U32S: [u32; U32_WORDS] = [0; U32_WORDS];

/// Steps taken before the digest; `shearband-tests` pins the same count natively.
const STEPS: u64 = 20;

#[entry]
fn main() -> ! {
    let strip = || match preset(
        "plane-wave",
        PresetOptions {
            spacing: Some(4e-3),
            ..PresetOptions::default()
        },
    ) {
        Some(s) => s,
        None => exit(2),
    };
    // The tiny plane-wave case (`shearband_tests::cases::tiny`).
    digest_of(strip(), "digest", 3);
    // The same strip with its middle row of cells from X = 48 mm refined 2× under multi-rate
    // stepping (`shearband_tests::cases::tiny_multi`).
    let mut spec = strip();
    let _ = spec
        .refine
        .push(Refine::new([48e-3, 8e-3], [100e-3, 12e-3], 2));
    spec.time_stepping = TimeStepping::Multi;
    digest_of(spec, "digest-multi", 6);
    // The strip in the viscoplastic steel with a 200 MPa flow stress, under the regularised
    // band with an 8 mm length (`shearband_tests::cases::tiny_regularised`).
    let mut spec = strip();
    spec.material = shearband_core::Material::c300();
    spec.material.sigma0 = 2e8;
    spec.material.band_length = 8e-3;
    digest_of(spec.clone(), "digest-nonlocal", 9);
    // That strip pulled, with cleavage with a length: 300 MPa at a point, 200 MPa averaged
    // (`shearband_tests::cases::tiny_cleaving`).
    let mut spec = spec;
    spec.boundaries[0].amplitude = -spec.boundaries[0].amplitude;
    spec.material.sigma_cr = 3e8;
    spec.material.sigma_cr_nl = 2e8;
    digest_of(spec, "digest-cleaving", 12);
    exit(0)
}

/// Step `spec` [`STEPS`] times in the static storage and print `LABEL <count> <hex>`; exit
/// with `code` if the scene is invalid, `code + 1` if the set-up fails, `code + 2` if a step
/// does. The statics are taken anew for each case, after the previous solver that borrowed
/// them is gone.
fn digest_of(spec: SceneSpec, label: &str, code: u32) {
    let scene = match Scene::new_checked(spec) {
        Ok(s) => s,
        Err(_) => exit(code),
    };
    let plan = Plan::new(&scene);
    hprintln!("plan f64 {} u32 {}", plan.f64_words(), plan.u32_words());
    #[allow(static_mut_refs)]
    let (f, u) = unsafe { (&mut F64S[..], &mut U32S[..]) };
    let mut sim = match Sim::with_plan(scene, plan, f, u) {
        Ok(s) => s,
        Err(e) => {
            hprintln!("set-up: {}", e);
            exit(code + 1)
        }
    };
    if shearband_core::drive::step_count(&mut sim, STEPS).is_err() {
        exit(code + 2);
    }
    let (n, d) = sim.digest();
    hprintln!("{} {} {:016x}", label, n, d);
}

fn exit(code: u32) -> ! {
    // SYS_EXIT_EXTENDED carries the status code on AArch32 (ARM's semihosting specification).
    let block = [0x20026u32, code];
    unsafe {
        cortex_m_semihosting::syscall1(0x20, block.as_ptr() as usize);
    }
    if code == 0 {
        debug::exit(debug::EXIT_SUCCESS);
    } else {
        debug::exit(debug::EXIT_FAILURE);
    }
    loop {}
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    exit(101)
}

#[exception]
unsafe fn HardFault(_: &ExceptionFrame) -> ! {
    exit(102)
}
