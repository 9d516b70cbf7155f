//! Per-tick cost of the vehicle endpoint: a tick with no stream due (the common case, one
//! comparison), and a 400-tick second at default rates (what a control loop pays per second
//! of flight for its telemetry).

use autopilot_shim::endpoint::VehicleEndpoint;
use autopilot_shim::hal::SensorInput;
use autopilot_shim::mavlink::streams::GeoOrigin;
use autopilot_shim::params::Params;
use autopilot_shim::Autopilot;
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn autopilot() -> Autopilot {
    let mut ap = match Autopilot::new(Params::defaults()) {
        Ok(ap) => ap,
        Err(e) => panic!("defaults must build: {e}"),
    };
    for i in 1..=800u64 {
        ap.update(&SensorInput::at_rest(i * 2500, 12.4));
    }
    ap
}

fn bench_endpoint(c: &mut Criterion) {
    let mut ap = autopilot();
    let mut ep = VehicleEndpoint::new(GeoOrigin::default());
    let t0 = ap.time_us();
    // everything just sent: the next ticks have nothing due
    let _ = ep.tick(&mut ap, t0);
    c.bench_function("endpoint_tick_nothing_due", |b| {
        b.iter(|| black_box(ep.tick(&mut ap, black_box(t0 + 2500))))
    });
    let mut ep = VehicleEndpoint::new(GeoOrigin::default());
    let mut t = t0;
    c.bench_function("endpoint_one_second_default_rates_400_ticks", |b| {
        b.iter(|| {
            let mut n = 0;
            for _ in 0..400 {
                t += 2500;
                n += ep.tick(&mut ap, t).len();
            }
            black_box(n)
        })
    });
}

criterion_group!(benches, bench_endpoint);
criterion_main!(benches);
