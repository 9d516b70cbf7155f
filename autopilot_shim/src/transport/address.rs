//! `KIND:HOST:PORT` addresses, as MAVProxy and ArduPilot SITL write them.

use std::fmt;
use std::net::{IpAddr, Ipv4Addr, SocketAddr, ToSocketAddrs};

use super::TransportError;

/// What kind of link an address opens.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Send to HOST:PORT (a ground station listening there); replies come back to our port.
    UdpOut,
    /// Listen on HOST:PORT; reply to whoever sent.
    UdpIn,
    /// Listen for TCP clients on HOST:PORT (as SITL on 5760).
    TcpIn,
}

/// A parsed address.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Address {
    /// The link kind.
    pub kind: Kind,
    /// Where to send (udpout) or bind (udpin, tcpin).
    pub socket: SocketAddr,
}

impl fmt::Display for Address {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let k = match self.kind {
            Kind::UdpOut => "udpout",
            Kind::UdpIn => "udpin",
            Kind::TcpIn => "tcpin",
        };
        write!(f, "{k}:{}", self.socket)
    }
}

impl std::str::FromStr for Address {
    type Err = TransportError;

    /// `udpout:HOST:PORT`, `udpin:HOST:PORT`, `tcpin:HOST:PORT`; `udp:` means `udpin:`
    /// (MAVProxy's spelling). Without a host (`tcpin:5760`) the host is 127.0.0.1.
    fn from_str(s: &str) -> Result<Address, TransportError> {
        let bad = |reason: &str| TransportError::BadAddress {
            address: s.to_string(),
            reason: reason.to_string(),
        };
        let (kind, rest) = s.split_once(':').ok_or_else(|| bad("missing KIND:"))?;
        let kind = match kind.to_ascii_lowercase().as_str() {
            "udpout" => Kind::UdpOut,
            "udpin" | "udp" => Kind::UdpIn,
            "tcpin" => Kind::TcpIn,
            _ => return Err(bad("unknown kind")),
        };
        let (host, port) = match rest.rsplit_once(':') {
            Some((h, p)) => (h.trim_start_matches('[').trim_end_matches(']'), p),
            None => ("", rest),
        };
        let port: u16 = port.parse().map_err(|_| bad("bad port"))?;
        let socket = if host.is_empty() {
            SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), port)
        } else if let Ok(ip) = host.parse::<IpAddr>() {
            SocketAddr::new(ip, port)
        } else {
            (host, port)
                .to_socket_addrs()
                .map_err(|e| bad(&format!("cannot resolve host: {e}")))?
                .find(SocketAddr::is_ipv4)
                .ok_or_else(|| bad("host has no IPv4 address"))?
        };
        if kind == Kind::UdpOut && port == 0 {
            return Err(bad("udpout needs a port"));
        }
        Ok(Address { kind, socket })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_three_kinds_and_defaults_to_loopback() {
        let a: Address = "tcpin:5760".parse().unwrap();
        assert_eq!(a.kind, Kind::TcpIn);
        assert_eq!(a.socket, "127.0.0.1:5760".parse().unwrap());
        let b: Address = "udpout:127.0.0.1:14550".parse().unwrap();
        assert_eq!(b.kind, Kind::UdpOut);
        let c: Address = "udpin:0.0.0.0:14551".parse().unwrap();
        assert_eq!(c.socket.ip(), IpAddr::V4(Ipv4Addr::UNSPECIFIED));
        assert_eq!(c.to_string(), "udpin:0.0.0.0:14551");
        let d: Address = "udp:localhost:14552".parse().unwrap();
        assert_eq!(d.kind, Kind::UdpIn);
        assert!(d.socket.ip().is_loopback());
    }

    #[test]
    fn rejects_malformed_addresses() {
        for s in [
            "",
            "5760",
            "serial:/dev/ttyS0",
            "tcpin:host:notaport",
            "udpout:127.0.0.1:0",
            "tcpin:1.2.3.4:70000",
        ] {
            assert!(s.parse::<Address>().is_err(), "{s:?} should be refused");
        }
    }
}
