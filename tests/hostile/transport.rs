//! Hostile transport probes against the `landsim serve` binary, at real time on 127.0.0.1: a
//! TCP client flooding valid frames as fast as it can and a UDP peer sending bogus headers
//! 4×/s, while a well-behaved TCP client and a well-behaved UDP peer measure heartbeat gaps
//! and expect a reply to every request; TCP clients over the limit refused; a 65535 Hz
//! stream request capped at 50 Hz; a port in use is exit 2 with one message.

use mavlink::dialects::ardupilotmega::*;
use mavlink::error::MessageReadError;
use mavlink::{MavHeader, MavlinkReader, MavlinkVersion, MessageData};
use std::collections::HashMap;
use std::io::{BufRead, BufReader, ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};

const SCENE: &str = "scenarios/scenes/land_10m.toml";

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// A `landsim serve` process, killed if the test panics half-way.
struct Served {
    child: Option<Child>,
    tcp: Option<u16>,
    udp: Option<u16>,
    out: PathBuf,
    _dir: tempfile::TempDir,
}

impl Drop for Served {
    fn drop(&mut self) {
        if let Some(c) = self.child.as_mut() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

impl Served {
    /// Starts serving `links` for `duration` simulated seconds at `speedup`, and waits (60 s
    /// at most) for its `listening ...` lines.
    fn start(links: &[&str], speedup: f64, duration: f64) -> Served {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("serve");
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_landsim"));
        cmd.arg("serve").arg(repo(SCENE));
        for l in links {
            cmd.args(["--mavlink", l]);
        }
        let mut child = cmd
            .args(["--speedup", &speedup.to_string()])
            .args(["--duration", &duration.to_string()])
            .arg("--out")
            .arg(&out)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("landsim runs");
        let stdout = child.stdout.take().expect("piped stdout");
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                let _ = tx.send(line);
            }
        });
        let mut served = Served {
            child: Some(child),
            tcp: None,
            udp: None,
            out,
            _dir: dir,
        };
        let port = |l: &str| l.rsplit(':').next().unwrap().parse::<u16>().unwrap();
        loop {
            let line = rx
                .recv_timeout(Duration::from_secs(60))
                .expect("landsim serve prints its listening addresses");
            if let Some(a) = line.strip_prefix("listening tcpin:") {
                served.tcp = Some(port(a));
            } else if let Some(a) = line.strip_prefix("listening udpin:") {
                served.udp = Some(port(a));
            } else if line.starts_with("serving ") {
                break;
            }
        }
        served
    }

    /// Waits (bounded) for the session to end by its duration; returns `result.json`.
    /// The server's resident memory now, MiB (Linux; `None` elsewhere).
    fn rss_mib(&self) -> Option<f64> {
        let pid = self.child.as_ref()?.id();
        let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
        let kb: f64 = status
            .lines()
            .find_map(|l| l.strip_prefix("VmRSS:"))?
            .trim()
            .trim_end_matches("kB")
            .trim()
            .parse()
            .ok()?;
        Some(kb / 1024.0)
    }

    fn finish(mut self, limit: Duration) -> serde_json::Value {
        let mut child = self.child.take().unwrap();
        let status = crate::bounded::wait_or_kill(&mut child, limit, "landsim serve");
        assert!(status.success(), "serve exits 0: {status}");
        let text = std::fs::read_to_string(self.out.join("result.json")).unwrap();
        serde_json::from_str(&text).unwrap()
    }
}

const GCS: MavHeader = MavHeader {
    system_id: 255,
    component_id: 190,
    sequence: 0,
};

fn encode(msg: &MavMessage) -> Vec<u8> {
    let mut v = Vec::new();
    mavlink::write_versioned_msg(&mut v, MavlinkVersion::V2, GCS, msg).unwrap();
    v
}

fn gcs_heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        mavlink_version: 3,
        ..Default::default()
    })
}

fn param_read(index: i16) -> MavMessage {
    MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: index,
        target_system: 1,
        target_component: 1,
        ..Default::default()
    })
}

fn command(command: MavCmd, param1: f32, param2: f32) -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command,
        param1,
        param2,
        target_system: 1,
        target_component: 1,
        ..Default::default()
    })
}

/// What a well-behaved client heard from the vehicle.
#[derive(Default)]
struct Heard {
    heartbeats: Vec<Instant>,
    params: HashMap<u16, Instant>,
    acks: Vec<(MavCmd, MavResult)>,
    attitude_ms: Vec<u32>,
    intervals: HashMap<u16, i32>,
}

impl Heard {
    fn take(&mut self, header: &MavHeader, msg: &MavMessage) {
        if header.system_id != 1 {
            return;
        }
        match msg {
            MavMessage::HEARTBEAT(_) => self.heartbeats.push(Instant::now()),
            MavMessage::PARAM_VALUE(p) => {
                self.params
                    .entry(p.param_index)
                    .or_insert_with(Instant::now);
            }
            MavMessage::COMMAND_ACK(a) => self.acks.push((a.command, a.result)),
            MavMessage::ATTITUDE(a) => self.attitude_ms.push(a.time_boot_ms),
            MavMessage::MESSAGE_INTERVAL(m) => {
                self.intervals.insert(m.message_id, m.interval_us);
            }
            _ => {}
        }
    }

    /// The longest silence between vehicle heartbeats in `[from, to]`, seconds.
    fn max_heartbeat_gap_s(&self, from: Instant, to: Instant) -> f64 {
        let mut last = from;
        let mut worst: f64 = 0.0;
        for &t in self.heartbeats.iter().filter(|t| **t >= from && **t <= to) {
            worst = worst.max((t - last).as_secs_f64());
            last = t;
        }
        worst.max((to - last).as_secs_f64())
    }
}

/// Writes one encoded frame to the vehicle.
type Sender = Box<dyn FnMut(&[u8]) + Send>;

/// A well-behaved ground station on TCP or UDP, built on the `mavlink` crate's reader.
struct Client {
    send: Sender,
    heard: Arc<Mutex<Heard>>,
    stop: Arc<AtomicBool>,
}

fn is_timeout(e: &MessageReadError) -> bool {
    matches!(e, MessageReadError::Io(io) if matches!(io.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut))
}

impl Client {
    fn tcp(port: u16) -> Client {
        let stream = TcpStream::connect(("127.0.0.1", port)).unwrap();
        stream
            .set_read_timeout(Some(Duration::from_millis(100)))
            .unwrap();
        let heard = Arc::new(Mutex::new(Heard::default()));
        let stop = Arc::new(AtomicBool::new(false));
        {
            let (heard, stop) = (Arc::clone(&heard), Arc::clone(&stop));
            let mut reader = MavlinkReader::new(stream.try_clone().unwrap());
            std::thread::spawn(move || {
                while !stop.load(Ordering::Relaxed) {
                    match reader.read_any_message::<MavMessage>() {
                        Ok((h, m)) => heard.lock().unwrap().take(&h, &m),
                        Err(e) if is_timeout(&e) => {}
                        Err(MessageReadError::Io(_)) => break,
                        Err(_) => {}
                    }
                }
            });
        }
        let mut w = stream;
        Client {
            send: Box::new(move |b| {
                let _ = w.write_all(b);
            }),
            heard,
            stop,
        }
    }

    fn udp(port: u16) -> Client {
        let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
        socket
            .set_read_timeout(Some(Duration::from_millis(100)))
            .unwrap();
        let target: SocketAddr = ([127, 0, 0, 1], port).into();
        let heard = Arc::new(Mutex::new(Heard::default()));
        let stop = Arc::new(AtomicBool::new(false));
        {
            let (heard, stop) = (Arc::clone(&heard), Arc::clone(&stop));
            let socket = socket.try_clone().unwrap();
            std::thread::spawn(move || {
                let mut buf = vec![0u8; 65536];
                while !stop.load(Ordering::Relaxed) {
                    let Ok((n, _)) = socket.recv_from(&mut buf) else {
                        continue;
                    };
                    let mut reader = MavlinkReader::new(&buf[..n]);
                    while let Ok((h, m)) = reader.read_any_message::<MavMessage>() {
                        heard.lock().unwrap().take(&h, &m);
                    }
                }
            });
        }
        Client {
            send: Box::new(move |b| {
                let _ = socket.send_to(b, target);
            }),
            heard,
            stop,
        }
    }

    fn send(&mut self, msg: &MavMessage) {
        (self.send)(&encode(msg));
    }

    /// Waits up to `limit` for `pred` on what was heard; returns whether it held.
    fn wait(&self, limit: Duration, pred: impl Fn(&Heard) -> bool) -> bool {
        let start = Instant::now();
        while start.elapsed() < limit {
            if pred(&self.heard.lock().unwrap()) {
                return true;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        false
    }
}

impl Drop for Client {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

/// Floods `port` with valid frames (HEARTBEAT and PARAM_REQUEST_READ of index 0) as fast as
/// the connection takes them, draining the replies so it is never dropped as a slow reader,
/// until `stop`; returns the frames written.
fn flood_tcp(port: u16, stop: Arc<AtomicBool>) -> std::thread::JoinHandle<u64> {
    std::thread::spawn(move || {
        let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
        s.set_write_timeout(Some(Duration::from_millis(100)))
            .unwrap();
        let mut r = s.try_clone().unwrap();
        r.set_read_timeout(Some(Duration::from_millis(100)))
            .unwrap();
        {
            let stop = Arc::clone(&stop);
            std::thread::spawn(move || {
                let mut buf = vec![0u8; 65536];
                while !stop.load(Ordering::Relaxed) {
                    match r.read(&mut buf) {
                        Ok(0) => break,
                        Ok(_) => {}
                        Err(e)
                            if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
                        Err(_) => break,
                    }
                }
            });
        }
        let pair = [encode(&gcs_heartbeat()), encode(&param_read(0))].concat();
        let burst: Vec<u8> = pair.repeat(2000);
        let per_byte = 2.0 / pair.len() as f64;
        let mut bytes = 0u64;
        while !stop.load(Ordering::Relaxed) {
            match s.write(&burst) {
                Ok(n) => bytes += n as u64,
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
                Err(_) => break,
            }
        }
        (bytes as f64 * per_byte) as u64
    })
}

/// A MAVLink 2 header that announces a 255-byte payload and stops.
const BOGUS_HEADER: [u8; 10] = [0xFD, 0xFF, 0, 0, 0, 1, 1, 0, 0, 0];

fn bogus_udp(port: u16, stop: Arc<AtomicBool>, sent: Arc<AtomicU64>) {
    std::thread::spawn(move || {
        let s = UdpSocket::bind("127.0.0.1:0").unwrap();
        while !stop.load(Ordering::Relaxed) {
            let _ = s.send_to(&BOGUS_HEADER, ("127.0.0.1", port));
            sent.fetch_add(1, Ordering::Relaxed);
            std::thread::sleep(Duration::from_millis(250));
        }
    });
}

fn link<'a>(result: &'a serde_json::Value, prefix: &str) -> &'a serde_json::Value {
    result["links"]
        .as_array()
        .expect("links in a served result.json")
        .iter()
        .find(|l| l["address"].as_str().unwrap().starts_with(prefix))
        .unwrap_or_else(|| panic!("a {prefix} link in {result}"))
}

#[test]
fn a_tcp_flood_and_a_bogus_udp_peer_leave_the_other_clients_served_at_real_time() {
    let served = Served::start(&["tcpin:127.0.0.1:0", "udpin:127.0.0.1:0"], 1.0, 11.0);
    let (tcp, udp) = (served.tcp.unwrap(), served.udp.unwrap());
    let mut good_tcp = Client::tcp(tcp);
    let mut good_udp = Client::udp(udp);
    good_tcp.send(&gcs_heartbeat());
    good_udp.send(&gcs_heartbeat());
    assert!(
        good_udp.wait(Duration::from_secs(3), |h| !h.heartbeats.is_empty()),
        "the UDP client hears the vehicle"
    );
    let stop = Arc::new(AtomicBool::new(false));
    let bogus_sent = Arc::new(AtomicU64::new(0));
    let flooder = flood_tcp(tcp, Arc::clone(&stop));
    bogus_udp(udp, Arc::clone(&stop), Arc::clone(&bogus_sent));
    let rss_before = served.rss_mib();
    let from = Instant::now();
    // 8 s under attack: each good client asks every 0.35 s and expects each answer within
    // 1 s (no retry): TCP by PARAM_REQUEST_READ (indices 1…), UDP by COMMAND_LONG
    // REQUEST_MESSAGE(AUTOPILOT_VERSION), each answered by a COMMAND_ACK.
    let (mut asked, mut lost_tcp, mut lost_udp) = (0u16, 0, 0);
    let mut last_gcs_heartbeat = Instant::now();
    while from.elapsed() < Duration::from_secs(8) {
        asked += 1;
        let index = asked;
        good_tcp.send(&param_read(index as i16));
        let acks_before = good_udp.heard.lock().unwrap().acks.len();
        good_udp.send(&command(
            MavCmd::MAV_CMD_REQUEST_MESSAGE,
            AUTOPILOT_VERSION_DATA::ID as f32,
            0.0,
        ));
        if !good_tcp.wait(Duration::from_secs(1), |h| h.params.contains_key(&index)) {
            lost_tcp += 1;
        }
        if !good_udp.wait(Duration::from_secs(1), |h| h.acks.len() > acks_before) {
            lost_udp += 1;
        }
        if last_gcs_heartbeat.elapsed() > Duration::from_secs(1) {
            good_tcp.send(&gcs_heartbeat());
            good_udp.send(&gcs_heartbeat());
            last_gcs_heartbeat = Instant::now();
        }
        std::thread::sleep(Duration::from_millis(350));
    }
    let to = Instant::now();
    let rss_after = served.rss_mib();
    stop.store(true, Ordering::Relaxed);
    let flood_frames = flooder.join().unwrap();
    let gap_tcp = good_tcp.heard.lock().unwrap().max_heartbeat_gap_s(from, to);
    let gap_udp = good_udp.heard.lock().unwrap().max_heartbeat_gap_s(from, to);
    let udp_acks = good_udp.heard.lock().unwrap().acks.len();
    drop((good_tcp, good_udp));
    let result = served.finish(Duration::from_secs(30));
    let lag = result["max_wall_lag_s"].as_f64().expect("max_wall_lag_s");
    let t = link(&result, "tcpin:");
    let u = link(&result, "udpin:");
    let flooded: Vec<&str> = result["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|e| e["text"].as_str())
        .filter(|t| t.starts_with("link_flooded"))
        .collect();
    println!(
        "flood: {flood_frames} frames written on TCP in {:.1} s, {} bogus headers on UDP",
        (to - from).as_secs_f64(),
        bogus_sent.load(Ordering::Relaxed)
    );
    println!(
        "good TCP client: {} requests, {lost_tcp} lost, max heartbeat gap {gap_tcp:.2} s",
        asked
    );
    println!(
        "good UDP client: {asked} requests, {lost_udp} lost ({udp_acks} ACKs), max heartbeat gap {gap_udp:.2} s"
    );
    println!(
        "max_wall_lag_s {lag:.4}, real_time_factor {:.3}",
        result["real_time_factor"]
    );
    println!("server memory (VmRSS): {rss_before:?} MiB before the flood, {rss_after:?} MiB after");
    println!("tcp link: {t}");
    println!("udp link: {u}");
    println!("events: {flooded:?}");
    if let (Some(a), Some(b)) = (rss_before, rss_after) {
        assert!(
            b - a < 16.0,
            "memory grew {a:.1} → {b:.1} MiB under the flood"
        );
    }
    assert!(
        flood_frames > 20_000,
        "the flood was a flood: {flood_frames}"
    );
    assert_eq!(lost_tcp, 0, "every TCP request answered");
    assert_eq!(lost_udp, 0, "every UDP request answered");
    assert!(gap_tcp <= 1.5, "TCP heartbeat gap {gap_tcp:.2} s");
    assert!(gap_udp <= 1.5, "UDP heartbeat gap {gap_udp:.2} s");
    assert!(lag < 0.2, "the world lagged the wall clock by {lag:.3} s");
    assert!(t["budget_hits"].as_u64().unwrap() > 100, "{t}");
    assert!(
        t["bytes_received"].as_u64().unwrap() > 300_000,
        "the flood reached the server: {t}"
    );
    assert!(t["flood_episodes"].as_u64().unwrap() >= 1, "{t}");
    assert!(
        u["frames_received"].as_u64().unwrap() >= asked as u64,
        "every UDP request was received: {u}"
    );
    assert!(
        flooded.iter().any(|e| e.contains("tcpin:127.0.0.1:")),
        "a link_flooded event for the TCP link: {flooded:?}"
    );
    assert!(
        flooded.len() <= 4,
        "one event per flood episode, not per tick: {flooded:?}"
    );
}

#[test]
fn tcp_clients_over_the_limit_are_refused_and_counted() {
    let served = Served::start(&["tcpin:127.0.0.1:0"], 1.0, 3.0);
    let port = served.tcp.unwrap();
    let limit = autopilot_shim::transport::budget::MAX_TCP_CLIENTS;
    let kept: Vec<TcpStream> = (0..limit)
        .map(|_| TcpStream::connect(("127.0.0.1", port)).unwrap())
        .collect();
    std::thread::sleep(Duration::from_millis(300));
    let mut extra = TcpStream::connect(("127.0.0.1", port)).unwrap();
    extra
        .set_read_timeout(Some(Duration::from_secs(2)))
        .unwrap();
    let mut b = [0u8; 64];
    let n = extra.read(&mut b).unwrap_or(0);
    assert_eq!(n, 0, "the client over the limit is closed at once");
    drop(kept);
    let result = served.finish(Duration::from_secs(30));
    let t = link(&result, "tcpin:");
    println!("tcp link: {t}");
    assert_eq!(t["clients_refused"].as_u64(), Some(1), "{t}");
    assert_eq!(t["clients_accepted"].as_u64(), Some(limit as u64), "{t}");
}

#[test]
#[allow(deprecated)] // REQUEST_DATA_STREAM: still what ground stations send
fn a_65535_hz_stream_request_is_capped_at_50_hz() {
    let served = Served::start(&["tcpin:127.0.0.1:0"], 4.0, 8.0);
    let mut c = Client::tcp(served.tcp.unwrap());
    c.send(&MavMessage::REQUEST_DATA_STREAM(REQUEST_DATA_STREAM_DATA {
        req_message_rate: u16::MAX,
        target_system: 1,
        target_component: 1,
        req_stream_id: MavDataStream::MAV_DATA_STREAM_EXTRA1,
        start_stop: 1,
    }));
    c.send(&command(MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, 33.0, 1.0));
    c.send(&command(MavCmd::MAV_CMD_GET_MESSAGE_INTERVAL, 33.0, 0.0));
    // 1.5 s of simulated time, counted by ATTITUDE's own time stamps, from 0.5 s after the
    // first one (the request is in force by then)
    assert!(
        c.wait(Duration::from_secs(10), |h| {
            h.attitude_ms.len() > 10 && h.attitude_ms.last().unwrap() - h.attitude_ms[0] > 2100
        }),
        "ATTITUDE keeps coming"
    );
    let h = c.heard.lock().unwrap();
    let t0 = h.attitude_ms[0] + 500;
    let n = h
        .attitude_ms
        .iter()
        .filter(|&&t| t > t0 && t <= t0 + 1500)
        .count();
    println!("ATTITUDE after asking 65535 Hz: {n} in 1.5 s of simulated time");
    assert!((74..=76).contains(&n), "50 Hz is 75 in 1.5 s, got {n}");
    assert!(
        h.acks.contains(&(
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            MavResult::MAV_RESULT_ACCEPTED
        )),
        "{:?}",
        h.acks
    );
    assert_eq!(
        h.intervals.get(&33),
        Some(&20_000),
        "a 1 µs interval becomes 20 ms"
    );
}

#[test]
fn a_port_in_use_is_exit_2_with_one_message_naming_it() {
    let taken_tcp = TcpListener::bind("127.0.0.1:0").unwrap();
    let taken_udp = UdpSocket::bind("127.0.0.1:0").unwrap();
    for addr in [
        format!("tcpin:{}", taken_tcp.local_addr().unwrap()),
        format!("udpin:{}", taken_udp.local_addr().unwrap()),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_landsim"))
            .arg("serve")
            .arg(repo(SCENE))
            .args(["--mavlink", &addr, "--duration", "1", "--out"])
            .arg(dir.path().join("o"))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        println!("{addr}: exit {:?}: {stderr}", out.status.code());
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert_eq!(stderr.matches(addr.as_str()).count(), 1, "{stderr}");
        assert_eq!(stderr.matches("in use").count(), 1, "said once: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "one message: {stderr}");
    }
}
