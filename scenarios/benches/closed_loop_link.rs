//! The closed loop with and without the in-process MAVLink link: one simulated second
//! (1200 physics steps, 400 control ticks) of a vehicle on the ground running its firmware,
//! (a) with no client, (b) with the vehicle endpoint's telemetry and HEARTBEAT encoded and
//! decoded through the real MAVLink 2 codec every tick, as the runner's link does.
//! Real-time factor = 1 s / the time per iteration.

use autopilot_shim::endpoint::VehicleEndpoint;
use autopilot_shim::mavlink::streams::GeoOrigin;
use criterion::{criterion_group, criterion_main, Criterion};
use scenarios::link::{Sender, VEHICLE_COMPONENT_ID, VEHICLE_SYSTEM_ID};
use scenarios::runner::VehicleSim;
use std::hint::black_box;
use std::path::Path;

fn scenario() -> scenarios::format::Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/land_10m.toml");
    match scenarios::format::load(&path) {
        Ok(s) => s,
        Err(e) => panic!("bench scenario must load: {e}"),
    }
}

fn bench_closed_loop(c: &mut Criterion) {
    let sc = scenario();
    let mut g = c.benchmark_group("closed_loop_one_sim_second");
    g.sample_size(20);
    g.bench_function("no_link", |b| {
        let mut sim = match VehicleSim::new(&sc, 1) {
            Ok(s) => s,
            Err(e) => panic!("{e}"),
        };
        b.iter(|| {
            for _ in 0..1200 {
                let r: Result<(), ()> = sim.step(|ap, _| {
                    black_box(ap.take_outgoing());
                    Ok(())
                });
                black_box(r).ok();
            }
        })
    });
    g.bench_function("endpoint_and_codec", |b| {
        let mut sim = match VehicleSim::new(&sc, 1) {
            Ok(s) => s,
            Err(e) => panic!("{e}"),
        };
        let mut ep = VehicleEndpoint::new(GeoOrigin::default());
        let mut tx = Sender::new(VEHICLE_SYSTEM_ID, VEHICLE_COMPONENT_ID);
        b.iter(|| {
            for _ in 0..1200 {
                let r = sim.step(|ap, now| {
                    let t = (now * 1e6) as u64;
                    for m in ep.tick(ap, t) {
                        black_box(tx.transfer(&m, t, None)?);
                    }
                    Ok::<(), scenarios::link::LinkError>(())
                });
                black_box(r).ok();
            }
        })
    });
    g.finish();
}

criterion_group!(benches, bench_closed_loop);
criterion_main!(benches);
