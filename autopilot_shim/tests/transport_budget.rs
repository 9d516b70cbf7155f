//! Receive budgets and per-peer parsers on loopback sockets: a flooding TCP client gets its
//! budget per tick and no more while another client's frames pass at once; clients over the
//! limit are refused; a UDP peer's garbage never delays another peer's frames; a datagram is
//! decoded as a unit; arbitrary bytes never panic.

use ::mavlink::dialects::ardupilotmega::*;
use ::mavlink::{MavHeader, MavlinkVersion};
use autopilot_shim::transport::budget::{
    LINK_FRAMES_PER_TICK, MAX_TCP_CLIENTS, PEER_BYTES_PER_TICK, PEER_FRAMES_PER_TICK,
};
use autopilot_shim::transport::{Address, Incoming, StreamDecoder, Transports};
use proptest::prelude::*;
use std::io::{Read, Write};
use std::net::{TcpStream, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

fn header(system_id: u32) -> MavHeader {
    MavHeader {
        system_id,
        component_id: 190,
        sequence: 0,
    }
}

fn heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        mavlink_version: 3,
        ..Default::default()
    })
}

fn encode(system_id: u32, msg: &MavMessage) -> Vec<u8> {
    let mut v = Vec::new();
    ::mavlink::write_versioned_msg(&mut v, MavlinkVersion::V2, header(system_id), msg).unwrap();
    v
}

fn from_system(got: &[Incoming], system_id: u32) -> usize {
    got.iter()
        .filter(|i| matches!(i, Incoming::Message { header, .. } if header.system_id == system_id))
        .count()
}

fn open(addr: &str) -> (Transports, u16) {
    let a: Address = addr.parse().unwrap();
    let t = Transports::open(&[a], None).unwrap();
    let port = t.local_addresses()[0]
        .rsplit(':')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    (t, port)
}

/// Polls until `pred` holds on everything received (bounded: 2 s).
fn poll_until(t: &mut Transports, mut pred: impl FnMut(&[Incoming]) -> bool) -> Vec<Incoming> {
    let start = Instant::now();
    let mut got = Vec::new();
    while start.elapsed() < Duration::from_secs(2) {
        got.extend(t.receive());
        if pred(&got) {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    got
}

#[test]
fn a_flooding_tcp_client_gets_its_budget_and_another_client_passes_at_once() {
    let (mut t, port) = open("tcpin:127.0.0.1:0");
    let stop = Arc::new(AtomicBool::new(false));
    let flooder = {
        let stop = Arc::clone(&stop);
        std::thread::spawn(move || {
            let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
            let burst: Vec<u8> = (0..2000).flat_map(|_| encode(66, &heartbeat())).collect();
            let mut sent = 0usize;
            while !stop.load(Ordering::Relaxed) {
                match s.write(&burst) {
                    Ok(n) => sent += n,
                    Err(_) => break,
                }
            }
            sent
        })
    };
    let mut good = TcpStream::connect(("127.0.0.1", port)).unwrap();
    // both accepted, and the flood under way
    poll_until(&mut t, |g| from_system(g, 66) > 100);
    assert_eq!(t.peers(), 2);
    let frame = encode(7, &heartbeat());
    for round in 0..50 {
        good.write_all(&frame).unwrap();
        // loopback delivery is immediate; allow a few ticks for the scheduler
        let mut seen = 0;
        for tick in 0..20 {
            let got = t.receive();
            assert!(
                got.len() <= LINK_FRAMES_PER_TICK,
                "link budget: {} frames in one tick",
                got.len()
            );
            assert!(
                from_system(&got, 66) <= PEER_FRAMES_PER_TICK,
                "peer budget: {} flood frames in one tick",
                from_system(&got, 66)
            );
            seen += from_system(&got, 7);
            if seen > 0 {
                assert!(
                    tick < 5,
                    "round {round}: the good frame waited {tick} ticks"
                );
                break;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        assert_eq!(
            seen, 1,
            "round {round}: the good client's frame arrived once"
        );
    }
    assert_eq!(t.take_flood_onsets().len(), 1, "one flood episode");
    stop.store(true, Ordering::Relaxed);
    // closing the link ends the flooder's blocked write
    drop(t);
    let sent = flooder.join().unwrap();
    assert!(sent > PEER_BYTES_PER_TICK, "it did flood: {sent} bytes");
}

#[test]
fn flood_counters_and_one_onset_per_episode() {
    let (mut t, port) = open("tcpin:127.0.0.1:0");
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    let burst: Vec<u8> = (0..3000).flat_map(|_| encode(66, &heartbeat())).collect();
    s.write_all(&burst).unwrap();
    let mut frames = 0;
    let mut onsets = Vec::new();
    for _ in 0..2000 {
        let got = t.receive();
        assert!(from_system(&got, 66) <= PEER_FRAMES_PER_TICK);
        frames += got.len();
        onsets.extend(t.take_flood_onsets());
        if frames == 3000 {
            break;
        }
    }
    assert_eq!(
        frames, 3000,
        "everything arrives, deferred, none lost (TCP)"
    );
    assert_eq!(onsets.len(), 1, "one episode: {onsets:?}");
    assert!(onsets[0]
        .to_string()
        .starts_with("link_flooded: tcpin:127.0.0.1:"));
    let stats = &t.stats()[0];
    assert_eq!(stats.frames_received, 3000);
    assert_eq!(stats.bytes_received as usize, burst.len());
    assert!(stats.budget_hits >= (3000 / PEER_FRAMES_PER_TICK as u64) - 1);
    assert_eq!(stats.flood_episodes, 1);
    assert_eq!(stats.clients_accepted, 1);
}

#[test]
fn tcp_clients_over_the_limit_are_refused_and_counted() {
    let (mut t, port) = open("tcpin:127.0.0.1:0");
    let clients: Vec<TcpStream> = (0..MAX_TCP_CLIENTS)
        .map(|_| TcpStream::connect(("127.0.0.1", port)).unwrap())
        .collect();
    for _ in 0..20 {
        t.receive();
        std::thread::sleep(Duration::from_millis(2));
    }
    assert_eq!(t.peers(), MAX_TCP_CLIENTS);
    let mut extra = TcpStream::connect(("127.0.0.1", port)).unwrap();
    extra
        .set_read_timeout(Some(Duration::from_secs(2)))
        .unwrap();
    for _ in 0..20 {
        t.receive();
        std::thread::sleep(Duration::from_millis(2));
    }
    let mut b = [0u8; 16];
    let n = extra.read(&mut b).unwrap_or(0);
    assert_eq!(n, 0, "the extra client is closed at once");
    let s = &t.stats()[0];
    assert_eq!(s.clients_refused, 1);
    assert_eq!(s.clients_accepted, MAX_TCP_CLIENTS as u64);
    assert_eq!(t.peers(), MAX_TCP_CLIENTS);
    drop(clients);
}

/// A MAVLink 2 header that announces a 255-byte payload and stops (what a confused or
/// hostile peer sends).
const BOGUS_HEADER: [u8; 10] = [0xFD, 0xFF, 0, 0, 0, 1, 1, 0, 0, 0];

#[test]
fn a_bogus_header_from_one_udp_peer_does_not_delay_another() {
    let (mut t, port) = open("udpin:127.0.0.1:0");
    let bad = UdpSocket::bind("127.0.0.1:0").unwrap();
    let good = UdpSocket::bind("127.0.0.1:0").unwrap();
    for round in 0..20 {
        bad.send_to(&BOGUS_HEADER, ("127.0.0.1", port)).unwrap();
        good.send_to(&encode(7, &heartbeat()), ("127.0.0.1", port))
            .unwrap();
        // and the bad peer's own next frame decodes too: its datagram is a unit
        bad.send_to(&encode(9, &heartbeat()), ("127.0.0.1", port))
            .unwrap();
        let got = poll_until(&mut t, |g| from_system(g, 7) + from_system(g, 9) >= 2);
        assert_eq!(from_system(&got, 7), 1, "round {round}: {got:?}");
        assert_eq!(from_system(&got, 9), 1, "round {round}: {got:?}");
    }
    assert_eq!(t.peers(), 2);
}

#[test]
fn udp_datagrams_over_a_peers_budget_are_dropped_and_counted() {
    let (mut t, port) = open("udpin:127.0.0.1:0");
    let flood = UdpSocket::bind("127.0.0.1:0").unwrap();
    let good = UdpSocket::bind("127.0.0.1:0").unwrap();
    let one = encode(66, &heartbeat());
    for _ in 0..30 {
        flood.send_to(&one, ("127.0.0.1", port)).unwrap();
    }
    good.send_to(&encode(7, &heartbeat()), ("127.0.0.1", port))
        .unwrap();
    std::thread::sleep(Duration::from_millis(20));
    let got = t.receive();
    assert_eq!(from_system(&got, 66), PEER_FRAMES_PER_TICK);
    assert_eq!(from_system(&got, 7), 1, "the good peer has its own budget");
    let s = &t.stats()[0];
    assert_eq!(s.datagrams_dropped, 30 - PEER_FRAMES_PER_TICK as u64);
    assert_eq!(s.budget_hits, 1);
    assert_eq!(t.take_flood_onsets().len(), 1);
    // a datagram larger than the byte budget: only its first budget's worth is decoded
    let big: Vec<u8> = (0..200).flat_map(|_| encode(5, &heartbeat())).collect();
    assert!(big.len() > PEER_BYTES_PER_TICK);
    flood.send_to(&big, ("127.0.0.1", port)).unwrap();
    std::thread::sleep(Duration::from_millis(20));
    let got = t.receive();
    assert_eq!(from_system(&got, 5), PEER_FRAMES_PER_TICK);
}

#[test]
fn a_frame_split_over_two_datagrams_is_not_reassembled() {
    let frame = encode(7, &heartbeat());
    let mut d = StreamDecoder::new();
    for cut in 1..frame.len() {
        assert!(d.feed_datagram(&frame[..cut]).is_empty(), "cut {cut}");
        assert!(d.feed_datagram(&frame[cut..]).is_empty(), "cut {cut}");
        assert_eq!(
            d.feed_datagram(&frame).len(),
            1,
            "a whole one still decodes"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn arbitrary_datagrams_never_panic_and_garbage_never_hides_a_frame(
        garbage in proptest::collection::vec(any::<u8>(), 0..600),
        tail in proptest::collection::vec(any::<u8>(), 0..40),
    ) {
        let mut d = StreamDecoder::new();
        let _ = d.feed_datagram(&garbage);
        let _ = d.feed(&garbage);
        let frame = encode(7, &heartbeat());
        let mut datagram = garbage.clone();
        datagram.extend_from_slice(&frame);
        datagram.extend_from_slice(&tail);
        let got = StreamDecoder::new().feed_datagram(&datagram);
        prop_assert!(from_system(&got, 7) >= 1, "{got:?}");
        // and the next datagram decodes alone, whatever this one left
        let mut d = StreamDecoder::new();
        let _ = d.feed_datagram(&garbage);
        prop_assert_eq!(from_system(&d.feed_datagram(&frame), 7), 1);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn a_good_udp_peer_decodes_whatever_a_bad_peer_sends(
        junk in proptest::collection::vec(
            proptest::collection::vec(any::<u8>(), 1..300), 1..6),
    ) {
        let (mut t, port) = open("udpin:127.0.0.1:0");
        let bad = UdpSocket::bind("127.0.0.1:0").unwrap();
        let good = UdpSocket::bind("127.0.0.1:0").unwrap();
        for j in &junk {
            bad.send_to(j, ("127.0.0.1", port)).unwrap();
        }
        good.send_to(&encode(7, &heartbeat()), ("127.0.0.1", port)).unwrap();
        let got = poll_until(&mut t, |g| from_system(g, 7) >= 1);
        prop_assert_eq!(from_system(&got, 7), 1);
    }
}
