//! UDP links: `udpout` (send to a fixed ground station) and `udpin` (listen, reply to every
//! peer heard from).
//!
//! Each peer (source address) has its own frame parser and its own per-tick budget, and each
//! datagram is decoded as a unit ([`FrameReader::decode_datagram`]): garbage from one peer
//! never delays or corrupts another's frames, nor its own next datagram.

use std::net::{IpAddr, Ipv4Addr, SocketAddr, UdpSocket};

use ::mavlink::SigningData;

use super::budget::{
    LinkStats, PeerBudget, LINK_FRAMES_PER_TICK, MAX_UDP_PEERS, UDP_DATAGRAMS_PER_TICK,
};
use super::decoder::{FrameReader, Incoming};
use super::Address;

struct Peer {
    addr: SocketAddr,
    reader: FrameReader,
    budget: PeerBudget,
    /// Tick this peer was last heard from (least recent is forgotten first).
    heard: u64,
    /// Whether it reached its budget this tick (counted once per tick).
    hit: bool,
    /// Whether it is sent to: every `udpin` peer; for `udpout`, only the target.
    reply: bool,
}

impl Peer {
    fn new(addr: SocketAddr, tick: u64, reply: bool) -> Peer {
        Peer {
            addr,
            reader: FrameReader::new(),
            budget: PeerBudget::default(),
            heard: tick,
            hit: false,
            reply,
        }
    }
}

pub(crate) struct UdpLink {
    socket: UdpSocket,
    peers: Vec<Peer>,
    fixed: bool,
    buf: Vec<u8>,
    tick: u64,
    stats: LinkStats,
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
            peers: vec![Peer::new(target, 0, true)],
            fixed: true,
            buf: vec![0; 65536],
            tick: 0,
            stats: LinkStats {
                max_peers: 1,
                ..LinkStats::default()
            },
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
            buf: vec![0; 65536],
            tick: 0,
            stats: LinkStats::default(),
        })
    }

    pub(crate) fn describe(&self, a: &Address) -> String {
        match (self.fixed, self.socket.local_addr()) {
            (false, Ok(local)) => format!("udpin:{local}"),
            _ => a.to_string(),
        }
    }

    pub(crate) fn peers(&self) -> usize {
        self.peers.iter().filter(|p| p.reply).count()
    }

    pub(crate) fn stats(&self) -> &LinkStats {
        &self.stats
    }

    /// The peer entry for `from`, created if new, forgetting the least recently heard peer
    /// when the table is full (never a `udpout` link's target). On `udpout`, a sender other
    /// than the target gets a parser but is not sent to.
    fn peer(&mut self, from: SocketAddr) -> usize {
        if let Some(i) = self.peers.iter().position(|p| p.addr == from) {
            return i;
        }
        if self.peers.len() >= MAX_UDP_PEERS {
            if let Some((oldest, _)) = self
                .peers
                .iter()
                .enumerate()
                .filter(|(_, p)| !(self.fixed && p.reply))
                .min_by_key(|(_, p)| p.heard)
            {
                self.peers.remove(oldest);
                self.stats.peers_evicted += 1;
            }
        }
        self.peers.push(Peer::new(from, self.tick, !self.fixed));
        self.stats.max_peers = self.stats.max_peers.max(self.peers.len() as u64);
        self.peers.len() - 1
    }

    /// Receives within budget; returns the first peer that reached its budget.
    pub(crate) fn receive(
        &mut self,
        signing: Option<&SigningData>,
        out: &mut Vec<Incoming>,
    ) -> Option<SocketAddr> {
        self.tick += 1;
        for p in &mut self.peers {
            p.budget = PeerBudget::default();
            p.hit = false;
        }
        let mut first_hit = None;
        let mut link_frames = 0;
        // Stops at WouldBlock (nothing more now) and at any other error: ICMP port
        // unreachable from a ground station not yet listening (reported on Linux as
        // ConnectionRefused) is transient for a datagram socket.
        for _ in 0..UDP_DATAGRAMS_PER_TICK {
            let Ok((n, from)) = self.socket.recv_from(&mut self.buf) else {
                break;
            };
            self.stats.bytes_received += n as u64;
            let i = self.peer(from);
            let tick = self.tick;
            let p = &mut self.peers[i];
            p.heard = tick;
            let frames_left = p
                .budget
                .frames_left()
                .min(LINK_FRAMES_PER_TICK - link_frames);
            let bytes_left = p.budget.bytes_left();
            // A datagram is decoded whole or not at all, except that the first one of a
            // tick may be longer than the byte budget (then only its first budget's worth
            // is decoded): the budget bounds the decoding work, not a legitimate size.
            let over = frames_left == 0 || (p.budget.bytes > 0 && n > bytes_left);
            if over {
                self.stats.datagrams_dropped += 1;
                self.stats.bytes_dropped += n as u64;
            } else {
                let take = n.min(bytes_left);
                self.stats.bytes_dropped += (n - take) as u64;
                p.budget.bytes += take;
                let before = out.len();
                let dropped =
                    p.reader
                        .decode_datagram(&self.buf[..take], signing, out, frames_left);
                let got = out.len() - before;
                p.budget.frames += got;
                link_frames += got;
                self.stats.frames_received += got as u64;
                self.stats.frames_dropped += dropped as u64;
                if dropped == 0 && take == n {
                    continue;
                }
            }
            if !p.hit {
                p.hit = true;
                self.stats.budget_hits += 1;
                first_hit.get_or_insert(from);
            }
        }
        first_hit
    }

    pub(crate) fn send(&mut self, bytes: &[u8]) {
        for p in self.peers.iter().filter(|p| p.reply) {
            // A full socket buffer or an absent listener loses this datagram, as UDP does.
            let _ = self.socket.send_to(bytes, p.addr);
        }
    }
}
