//! Receive budgets: how much one peer and one link may hand the vehicle per control tick,
//! the per-link counters that record what was received, deferred, dropped and refused, and
//! the flood episodes they add up to.
//!
//! The budgets are sized from what a real ground station sends at the 400 Hz control loop. A
//! busy GCS plus a companion computer on one link stays well below 500 frames/s: HEARTBEAT
//! at 1 Hz, RC_CHANNELS_OVERRIDE / MANUAL_CONTROL and SET_POSITION_TARGET_* at up to 50 Hz
//! each, VISION_POSITION_ESTIMATE or OBSTACLE_DISTANCE at 30–100 Hz, parameter and mission
//! traffic one request per reply. [`PEER_FRAMES_PER_TICK`] = 8 allows 3 200 frames/s per
//! peer, over six times that, so a real client never waits; [`PEER_BYTES_PER_TICK`] =
//! 2 048 bytes (819 kB/s) holds those 8 frames at the usual 20–60 bytes with room for 7
//! full-size (280-byte) frames. What a peer sends beyond its budget is not read this tick:
//! on TCP it waits in the kernel's socket buffer, so the sender is slowed by TCP's own flow
//! control; on UDP it is dropped, as a serial link drops what its buffer cannot hold. Either
//! way it is counted ([`LinkStats`]).

use serde::{Deserialize, Serialize};

/// Frames one peer (TCP client, UDP source address) may deliver per control tick.
pub const PEER_FRAMES_PER_TICK: usize = 8;

/// Bytes read from one peer per control tick.
pub const PEER_BYTES_PER_TICK: usize = 2048;

/// Frames one link delivers per control tick over all its peers (three peers at their full
/// budget); the peers take turns at being first, so a flooding client cannot take another
/// client's share. Bounds what the endpoint answers per tick whatever is connected.
pub const LINK_FRAMES_PER_TICK: usize = 24;

/// Datagrams a UDP link reads from its socket per control tick (12 800/s); what is beyond
/// waits in the socket's buffer, and what the kernel cannot hold it drops. Reading a
/// datagram over budget and dropping it costs a system call and no decoding.
pub const UDP_DATAGRAMS_PER_TICK: usize = 32;

/// TCP clients a `tcpin` link serves at once; a client connecting beyond this is closed at
/// once and counted. ArduPilot SITL serves one client per TCP port; 16 leaves room for a
/// GCS, MAVProxy, a companion and test tools several times over.
pub const MAX_TCP_CLIENTS: usize = 16;

/// Connections a `tcpin` link accepts (or refuses) per control tick, so a connection storm
/// costs a bounded time per tick too.
pub const ACCEPTS_PER_TICK: usize = 4;

/// UDP peers a `udpin` link remembers (answers, and keeps a frame parser for); the one heard
/// from least recently is forgotten beyond this.
pub const MAX_UDP_PEERS: usize = 8;

/// Bytes of output queued for one TCP client that does not read; beyond this the client is
/// closed (and counted), so a stalled client costs bounded memory.
pub const MAX_PENDING_OUTPUT: usize = 1 << 20;

/// Control ticks without a budget hit that end a flood episode (1 s at 400 Hz): the next hit
/// starts a new episode, with a new `link_flooded` event.
pub const FLOOD_QUIET_TICKS: u64 = 400;

/// What one link received and refused over the session (`links` in a served `result.json`).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct LinkStats {
    /// The link as opened (`tcpin:127.0.0.1:5760`).
    pub address: String,
    /// Bytes read from the socket.
    pub bytes_received: u64,
    /// Frames decoded and handed to the vehicle.
    pub frames_received: u64,
    /// Times (peer × control tick) a peer reached its receive budget: on TCP the rest was
    /// deferred to a later tick (it waits in the kernel), on UDP it was dropped.
    pub budget_hits: u64,
    /// UDP: datagrams dropped unread because their peer or the link was over budget.
    pub datagrams_dropped: u64,
    /// Frames decoded but dropped over the frame budget (UDP; TCP defers instead).
    pub frames_dropped: u64,
    /// Bytes dropped over budget (UDP datagrams dropped, or their tails).
    pub bytes_dropped: u64,
    /// TCP clients accepted.
    pub clients_accepted: u64,
    /// TCP clients refused (closed at once) over [`MAX_TCP_CLIENTS`].
    pub clients_refused: u64,
    /// TCP clients closed because they stopped reading ([`MAX_PENDING_OUTPUT`]).
    pub clients_dropped: u64,
    /// UDP peers forgotten because the peer table was full ([`MAX_UDP_PEERS`]).
    pub peers_evicted: u64,
    /// Most peers connected (TCP) or remembered (UDP) at once.
    pub max_peers: u64,
    /// Flood episodes: runs of budget hits separated by at least [`FLOOD_QUIET_TICKS`]
    /// quiet ticks; each one is a `link_flooded` event.
    pub flood_episodes: u64,
}

/// What one peer has taken of its budget in the current tick.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct PeerBudget {
    /// Frames delivered this tick.
    pub frames: usize,
    /// Bytes read this tick.
    pub bytes: usize,
}

impl PeerBudget {
    /// Bytes still allowed this tick.
    pub fn bytes_left(&self) -> usize {
        PEER_BYTES_PER_TICK.saturating_sub(self.bytes)
    }

    /// Frames still allowed this tick.
    pub fn frames_left(&self) -> usize {
        PEER_FRAMES_PER_TICK.saturating_sub(self.frames)
    }
}

/// A link that reached a budget for the first time after a quiet second.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FloodOnset {
    /// The link (`tcpin:127.0.0.1:5760`).
    pub link: String,
    /// The peer that hit its budget first.
    pub peer: std::net::SocketAddr,
    /// What happens to the excess on this kind of link.
    pub excess: &'static str,
}

impl std::fmt::Display for FloodOnset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "link_flooded: {} peer {} reached its receive budget ({PEER_FRAMES_PER_TICK} frames, \
             {PEER_BYTES_PER_TICK} bytes per 400 Hz tick); {}",
            self.link, self.peer, self.excess
        )
    }
}

/// Turns per-tick budget hits into flood episodes.
#[derive(Debug, Default)]
pub(crate) struct FloodTracker {
    tick: u64,
    last_hit: Option<u64>,
}

impl FloodTracker {
    /// Ends a tick; `hit` is the first peer that reached a budget in it. Returns true when
    /// this starts a new episode.
    pub fn end_tick(&mut self, hit: bool) -> bool {
        self.tick += 1;
        if !hit {
            return false;
        }
        let onset = self
            .last_hit
            .is_none_or(|t| self.tick - t > FLOOD_QUIET_TICKS);
        self.last_hit = Some(self.tick);
        onset
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flood_is_one_episode_until_a_quiet_second() {
        let mut f = FloodTracker::default();
        assert!(!f.end_tick(false));
        assert!(f.end_tick(true), "first hit starts an episode");
        for _ in 0..1000 {
            assert!(!f.end_tick(true), "a sustained flood is one episode");
        }
        for _ in 0..FLOOD_QUIET_TICKS - 1 {
            f.end_tick(false);
        }
        assert!(!f.end_tick(true), "less than a quiet second: same episode");
        for _ in 0..FLOOD_QUIET_TICKS {
            f.end_tick(false);
        }
        assert!(f.end_tick(true), "after a quiet second: a new episode");
    }
}
