//! `tcpin`: a TCP listener accepting any number of clients (as ArduPilot SITL on 5760).

use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};

use ::mavlink::SigningData;

use super::decoder::{FrameReader, Incoming};
use super::Address;

/// Bytes queued for a slow client before it is dropped.
const MAX_PENDING: usize = 1 << 20;

struct Client {
    stream: TcpStream,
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
}

pub(crate) struct TcpLink {
    listener: TcpListener,
    clients: Vec<Client>,
    buf: Vec<u8>,
}

impl TcpLink {
    pub(crate) fn listen(bind: SocketAddr) -> std::io::Result<TcpLink> {
        let listener = TcpListener::bind(bind)?;
        listener.set_nonblocking(true)?;
        Ok(TcpLink {
            listener,
            clients: Vec::new(),
            buf: vec![0; 16384],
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

    fn accept(&mut self) {
        while let Ok((stream, _)) = self.listener.accept() {
            if stream.set_nonblocking(true).is_err() {
                continue;
            }
            let _ = stream.set_nodelay(true);
            self.clients.push(Client {
                stream,
                reader: FrameReader::new(),
                pending: Vec::new(),
                alive: true,
            });
        }
    }

    pub(crate) fn receive(&mut self, signing: Option<&SigningData>, out: &mut Vec<Incoming>) {
        self.accept();
        for c in &mut self.clients {
            loop {
                match c.stream.read(&mut self.buf) {
                    Ok(0) => {
                        c.alive = false;
                        break;
                    }
                    Ok(n) => c.reader.push(&self.buf[..n]),
                    Err(e) if e.kind() == ErrorKind::WouldBlock => break,
                    Err(e) if e.kind() == ErrorKind::Interrupted => {}
                    Err(_) => {
                        c.alive = false;
                        break;
                    }
                }
            }
            c.reader.drain(signing, out);
        }
        self.clients.retain(|c| c.alive);
    }

    pub(crate) fn send(&mut self, bytes: &[u8]) {
        for c in &mut self.clients {
            if c.pending.len() + bytes.len() > MAX_PENDING {
                c.alive = false;
                continue;
            }
            c.pending.extend_from_slice(bytes);
            c.flush();
        }
        self.clients.retain(|c| c.alive);
    }
}
