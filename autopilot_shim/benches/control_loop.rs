//! Cost of one 400 Hz autopilot loop (estimator, modes, attitude control, mixer) in flight.

use autopilot_shim::hal::SensorInput;
use autopilot_shim::params::Params;
use autopilot_shim::{Autopilot, PilotInput};
use criterion::{criterion_group, criterion_main, Criterion};

fn bench_update(c: &mut Criterion) {
    let mut ap = match Autopilot::new(Params::defaults()) {
        Ok(ap) => ap,
        Err(e) => panic!("defaults must build: {e}"),
    };
    let mut t = 0u64;
    for _ in 0..800 {
        t += 2500;
        ap.update(&SensorInput::at_rest(t, 12.4));
    }
    ap.set_pilot_input(PilotInput {
        throttle: 0.0,
        ..PilotInput::CENTRED
    });
    let _ = ap.arm(false);
    ap.set_pilot_input(PilotInput::CENTRED);
    c.bench_function("autopilot_update_stabilize", |b| {
        b.iter(|| {
            t += 2500;
            ap.update(&SensorInput::at_rest(t, 12.4))
        })
    });
}

criterion_group!(benches, bench_update);
criterion_main!(benches);
