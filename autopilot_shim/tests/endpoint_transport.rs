//! The socket transports on loopback: MAVLink 1 and 2 in, MAVLink 2 out, several links at
//! once, and MAVLink 2 signing (unsigned input refused, output signed and verifiable).

use ::mavlink::dialects::ardupilotmega::*;
use ::mavlink::{MavHeader, MavlinkVersion, SigningConfig, SigningData};
use autopilot_shim::transport::{Address, Incoming, Signing, StreamDecoder, Transports};
use std::io::{Read, Write};
use std::net::{TcpStream, UdpSocket};
use std::time::Duration;

const GCS: MavHeader = MavHeader {
    system_id: 255,
    component_id: 190,
    sequence: 0,
};
const VEHICLE: MavHeader = MavHeader {
    system_id: 1,
    component_id: 1,
    sequence: 0,
};

fn gcs_heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        mavlink_version: 3,
        ..Default::default()
    })
}

fn encode(version: MavlinkVersion, msg: &MavMessage) -> Vec<u8> {
    let mut v = Vec::new();
    ::mavlink::write_versioned_msg(&mut v, version, GCS, msg).unwrap();
    v
}

/// Polls `t` until `n` messages arrived (bounded: 400 polls, 5 ms apart).
fn receive_n(t: &mut Transports, n: usize) -> Vec<Incoming> {
    let mut got = Vec::new();
    for _ in 0..400 {
        got.extend(t.receive());
        if got.len() >= n {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    got
}

fn port_of(desc: &str) -> u16 {
    desc.rsplit(':').next().unwrap().parse().unwrap()
}

#[test]
fn udpin_and_tcpin_at_once_receive_v1_and_v2_and_reply_in_v2() {
    let addrs: Vec<Address> = ["udpin:127.0.0.1:0", "tcpin:127.0.0.1:0"]
        .iter()
        .map(|a| a.parse().unwrap())
        .collect();
    let mut t = Transports::open(&addrs, None).unwrap();
    let bound = t.local_addresses();
    assert!(bound[0].starts_with("udpin:127.0.0.1:") && bound[1].starts_with("tcpin:127.0.0.1:"));
    let udp = UdpSocket::bind("127.0.0.1:0").unwrap();
    udp.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    udp.send_to(
        &encode(MavlinkVersion::V1, &gcs_heartbeat()),
        ("127.0.0.1", port_of(&bound[0])),
    )
    .unwrap();
    let mut tcp = TcpStream::connect(("127.0.0.1", port_of(&bound[1]))).unwrap();
    tcp.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    tcp.write_all(&encode(MavlinkVersion::V2, &gcs_heartbeat()))
        .unwrap();
    let got = receive_n(&mut t, 2);
    assert_eq!(got.len(), 2, "one heartbeat per link: {got:?}");
    for i in &got {
        assert!(
            matches!(i, Incoming::Message { message: MavMessage::HEARTBEAT(_), header, .. } if header.system_id == 255)
        );
    }
    assert_eq!(t.peers(), 2, "the UDP sender and the TCP client");
    // the reply goes to both, as MAVLink 2 (magic 0xFD)
    let sent = t.send(VEHICLE, &gcs_heartbeat()).unwrap().to_vec();
    assert_eq!(sent[0], 0xFD);
    let mut buf = [0u8; 512];
    let (n, _) = udp.recv_from(&mut buf).unwrap();
    assert_eq!(&buf[..n], sent.as_slice());
    let mut got_tcp = vec![0u8; sent.len()];
    tcp.read_exact(&mut got_tcp).unwrap();
    assert_eq!(got_tcp, sent);
}

#[test]
fn udpout_sends_to_its_target_and_hears_replies() {
    let gcs = UdpSocket::bind("127.0.0.1:0").unwrap();
    gcs.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    let target = format!("udpout:127.0.0.1:{}", gcs.local_addr().unwrap().port());
    let mut t = Transports::open(&[target.parse().unwrap()], None).unwrap();
    t.send(VEHICLE, &gcs_heartbeat()).unwrap();
    let mut buf = [0u8; 512];
    let (n, from) = gcs.recv_from(&mut buf).unwrap();
    let back = StreamDecoder::new().feed(&buf[..n]);
    assert!(matches!(back.as_slice(), [Incoming::Message { header, .. }] if header.system_id == 1));
    assert!(
        from.ip().is_loopback(),
        "bound to loopback for a loopback target"
    );
    gcs.send_to(&encode(MavlinkVersion::V1, &gcs_heartbeat()), from)
        .unwrap();
    assert_eq!(receive_n(&mut t, 1).len(), 1);
}

#[test]
fn signing_refuses_unsigned_input_and_signs_output() {
    let key = [7u8; 32];
    let mut t = Transports::open(
        &["udpin:127.0.0.1:0".parse().unwrap()],
        Some(&Signing {
            key,
            allow_unsigned: false,
        }),
    )
    .unwrap();
    let port = port_of(&t.local_addresses()[0]);
    let gcs = UdpSocket::bind("127.0.0.1:0").unwrap();
    gcs.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    // unsigned MAVLink 2 and MAVLink 1: dropped
    gcs.send_to(
        &encode(MavlinkVersion::V2, &gcs_heartbeat()),
        ("127.0.0.1", port),
    )
    .unwrap();
    gcs.send_to(
        &encode(MavlinkVersion::V1, &gcs_heartbeat()),
        ("127.0.0.1", port),
    )
    .unwrap();
    // signed with the wrong key: dropped; with the right key: accepted
    for (k, link) in [([9u8; 32], 1u8), (key, 2u8)] {
        let signer = SigningData::from_config(SigningConfig::new(k, link, true, false));
        let mut v = Vec::new();
        ::mavlink::write_v2_msg_signed(&mut v, GCS, &gcs_heartbeat(), Some(&signer)).unwrap();
        gcs.send_to(&v, ("127.0.0.1", port)).unwrap();
    }
    let got = receive_n(&mut t, 1);
    std::thread::sleep(Duration::from_millis(50));
    let mut all = got;
    all.extend(t.receive());
    assert_eq!(all.len(), 1, "only the correctly signed frame: {all:?}");
    // our output carries the signature flag and verifies with the key
    let sent = t.send(VEHICLE, &gcs_heartbeat()).unwrap().to_vec();
    assert_eq!(sent[2] & 0x01, 0x01, "IFLAG_SIGNED");
    assert_eq!(sent.len(), 10 + usize::from(sent[1]) + 2 + 13);
    let verifier = SigningData::from_config(SigningConfig::new(key, 0, false, false));
    let mut r = ::mavlink::MavlinkReader::new(sent.as_slice());
    let ok: Result<(MavHeader, MavMessage), _> = r.read_any_message_signed(Some(&verifier));
    assert!(ok.is_ok(), "our signature verifies: {ok:?}");
}
