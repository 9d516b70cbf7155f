//! `tcpin`: a TCP listener serving up to [`MAX_TCP_CLIENTS`] clients at once (ArduPilot SITL
//! on 5760 serves one), each read within its per-tick budget.

use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};

use ::mavlink::SigningData;

use super::budget::{
    LinkStats, PeerBudget, ACCEPTS_PER_TICK, LINK_FRAMES_PER_TICK, MAX_PENDING_OUTPUT,
    MAX_TCP_CLIENTS,
};
use super::decoder::{FrameReader, Incoming};
use super::Address;

struct Client {
    stream: TcpStream,
    peer: SocketAddr,
    reader: FrameReader,
    pending: Vec<u8>,
    alive: bool,
}

impl Client {
    fn flush(&mut self) {
        while !self.pending.is_empty() {
            match self.stream.write(&self.pending) {
                Ok(0) => {
                    self.alive = false;
                    return;
                }
                Ok(n) => {
                    self.pending.drain(..n);
                }
                Err(e) if e.kind() == ErrorKind::WouldBlock => return,
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(_) => {
                    self.alive = false;
                    return;
                }
            }
        }
    }

    /// Reads and decodes within this tick's budget; returns whether the budget was reached
    /// with input left unread or undecoded.
    fn receive(
        &mut self,
        buf: &mut [u8],
        signing: Option<&SigningData>,
        out: &mut Vec<Incoming>,
        frames_allowed: usize,
        stats: &mut LinkStats,
    ) -> bool {
        let mut budget = PeerBudget::default();
        let mut hit = false;
        // Read only up to a tick's worth, counting what is still queued from earlier ticks:
        // the inbox stays within the budget and the rest waits in the kernel, which slows
        // the sender down (TCP back-pressure).
        loop {
            let room = budget.bytes_left().saturating_sub(self.reader.queued());
            if room == 0 {
                hit = true;
                break;
            }
            let n = room.min(buf.len());
            match self.stream.read(&mut buf[..n]) {
                Ok(0) => {
                    self.alive = false;
                    break;
                }
                Ok(got) => {
                    budget.bytes += got;
                    stats.bytes_received += got as u64;
                    self.reader.push(&buf[..got]);
                }
                Err(e) if e.kind() == ErrorKind::WouldBlock => break,
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(_) => {
                    self.alive = false;
                    break;
                }
            }
        }
        let max = frames_allowed.min(budget.frames_left());
        let before = out.len();
        let frames = self.reader.drain(signing, out, max);
        stats.frames_received += (out.len() - before) as u64;
        hit || (max > 0 && frames == max)
    }
}

pub(crate) struct TcpLink {
    listener: TcpListener,
    clients: Vec<Client>,
    /// Which client reads first this tick (turns rotate).
    first: usize,
    buf: Vec<u8>,
    stats: LinkStats,
}

impl TcpLink {
    pub(crate) fn listen(bind: SocketAddr) -> std::io::Result<TcpLink> {
        let listener = TcpListener::bind(bind)?;
        listener.set_nonblocking(true)?;
        Ok(TcpLink {
            listener,
            clients: Vec::new(),
            first: 0,
            buf: vec![0; 16384],
            stats: LinkStats::default(),
        })
    }

    pub(crate) fn describe(&self, a: &Address) -> String {
        match self.listener.local_addr() {
            Ok(local) => format!("tcpin:{local}"),
            Err(_) => a.to_string(),
        }
    }

    pub(crate) fn peers(&self) -> usize {
        self.clients.len()
    }

    pub(crate) fn stats(&self) -> &LinkStats {
        &self.stats
    }

    /// Accepts waiting connections (at most [`ACCEPTS_PER_TICK`]); those over the client
    /// limit are closed at once.
    fn accept(&mut self) {
        for _ in 0..ACCEPTS_PER_TICK {
            let Ok((stream, peer)) = self.listener.accept() else {
                return;
            };
            if self.clients.len() >= MAX_TCP_CLIENTS {
                self.stats.clients_refused += 1;
                let _ = stream.shutdown(std::net::Shutdown::Both);
                continue;
            }
            if stream.set_nonblocking(true).is_err() {
                continue;
            }
            let _ = stream.set_nodelay(true);
            self.stats.clients_accepted += 1;
            self.clients.push(Client {
                stream,
                peer,
                reader: FrameReader::new(),
                pending: Vec::new(),
                alive: true,
            });
            self.stats.max_peers = self.stats.max_peers.max(self.clients.len() as u64);
        }
    }

    /// Receives within budget; returns the first client that reached its budget.
    pub(crate) fn receive(
        &mut self,
        signing: Option<&SigningData>,
        out: &mut Vec<Incoming>,
    ) -> Option<SocketAddr> {
        self.accept();
        let n = self.clients.len();
        let mut first_hit = None;
        let mut link_frames = 0;
        for k in 0..n {
            let c = &mut self.clients[(self.first + k) % n];
            let before = out.len();
            let hit = c.receive(
                &mut self.buf,
                signing,
                out,
                LINK_FRAMES_PER_TICK - link_frames,
                &mut self.stats,
            );
            link_frames += out.len() - before;
            if hit {
                self.stats.budget_hits += 1;
                first_hit.get_or_insert(c.peer);
            }
            if link_frames >= LINK_FRAMES_PER_TICK {
                break;
            }
        }
        self.first = if n == 0 { 0 } else { (self.first + 1) % n };
        self.clients.retain(|c| c.alive);
        first_hit
    }

    pub(crate) fn send(&mut self, bytes: &[u8]) {
        for c in &mut self.clients {
            if c.pending.len() + bytes.len() > MAX_PENDING_OUTPUT {
                c.alive = false;
                self.stats.clients_dropped += 1;
                continue;
            }
            c.pending.extend_from_slice(bytes);
            c.flush();
        }
        self.clients.retain(|c| c.alive);
    }
}
