//! UDP links: `udpout` (send to a fixed ground station) and `udpin` (listen, reply to every
//! peer heard from).

use std::net::{IpAddr, Ipv4Addr, SocketAddr, UdpSocket};

use ::mavlink::SigningData;

use super::decoder::{FrameReader, Incoming};
use super::Address;

/// Most peers a `udpin` link remembers (the oldest is forgotten beyond this).
const MAX_PEERS: usize = 8;

pub(crate) struct UdpLink {
    socket: UdpSocket,
    peers: Vec<SocketAddr>,
    fixed: bool,
    reader: FrameReader,
    buf: Vec<u8>,
}

impl UdpLink {
    /// Sends to `target` from an ephemeral port (loopback when the target is).
    pub(crate) fn udpout(target: SocketAddr) -> std::io::Result<UdpLink> {
        let local = if target.ip().is_loopback() {
            IpAddr::V4(Ipv4Addr::LOCALHOST)
        } else {
            IpAddr::V4(Ipv4Addr::UNSPECIFIED)
        };
        let socket = UdpSocket::bind(SocketAddr::new(local, 0))?;
        socket.set_nonblocking(true)?;
        Ok(UdpLink {
            socket,
            peers: vec![target],
            fixed: true,
            reader: FrameReader::new(),
            buf: vec![0; 65536],
        })
    }

    /// Listens on `bind`.
    pub(crate) fn udpin(bind: SocketAddr) -> std::io::Result<UdpLink> {
        let socket = UdpSocket::bind(bind)?;
        socket.set_nonblocking(true)?;
        Ok(UdpLink {
            socket,
            peers: Vec::new(),
            fixed: false,
            reader: FrameReader::new(),
            buf: vec![0; 65536],
        })
    }

    pub(crate) fn describe(&self, a: &Address) -> String {
        match (self.fixed, self.socket.local_addr()) {
            (false, Ok(local)) => format!("udpin:{local}"),
            _ => a.to_string(),
        }
    }

    pub(crate) fn peers(&self) -> usize {
        self.peers.len()
    }

    pub(crate) fn receive(&mut self, signing: Option<&SigningData>, out: &mut Vec<Incoming>) {
        // Stops at WouldBlock (nothing more now) and at any other error: ICMP port
        // unreachable from a ground station not yet listening (reported on Linux as
        // ConnectionRefused) is transient for a datagram socket.
        while let Ok((n, from)) = self.socket.recv_from(&mut self.buf) {
            if !self.fixed && !self.peers.contains(&from) {
                if self.peers.len() >= MAX_PEERS {
                    self.peers.remove(0);
                }
                self.peers.push(from);
            }
            self.reader.push(&self.buf[..n]);
            self.reader.drain(signing, out);
        }
    }

    pub(crate) fn send(&mut self, bytes: &[u8]) {
        for p in &self.peers {
            // A full socket buffer or an absent listener loses this datagram, as UDP does.
            let _ = self.socket.send_to(bytes, p);
        }
    }
}
