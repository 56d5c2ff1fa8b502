//! The team's datalink over UDP: each flight computer broadcasts its sealed message (core's
//! [`firetrack_core::link`] format: authenticated under the mission key, sequenced, checked by
//! the receiving tracker) to every peer address, unicast or one multicast group, and takes
//! whatever arrives on its own socket. A datagram of the wrong length is counted and dropped
//! here; everything else (forgery, replay, staleness) is the tracker's to judge.

use std::io;
use std::net::{IpAddr, SocketAddr, UdpSocket};

use firetrack_core::link::WIRE_LEN;
use serde::Serialize;

/// Most datagrams taken in one tick: a team of 8 at one message a tick, with room for a burst
/// that a link delayed; the rest wait for the next tick.
pub const MAX_DATAGRAMS_PER_TICK: usize = 64;

/// What the datalink socket did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct TeamCounts {
    /// Messages broadcast (each to every peer).
    pub sent: u64,
    /// Sends the operating system refused (a peer unreachable, say).
    pub send_errors: u64,
    /// Datagrams received of the message's length, handed to the tracker.
    pub received: u64,
    /// Datagrams of any other length, dropped.
    pub wrong_length: u64,
}

/// One flight computer's datalink socket.
pub struct Team {
    socket: UdpSocket,
    peers: Vec<SocketAddr>,
    counts: TeamCounts,
}

impl Team {
    /// Binds `bind` and sends to `peers`; a multicast peer joins its group on the bound
    /// interface (IPv4) and loops back off, so a UAV does not hear itself.
    ///
    /// # Errors
    /// The socket's, naming nothing: the caller says which address.
    pub fn bind(bind: SocketAddr, peers: Vec<SocketAddr>) -> io::Result<Self> {
        let socket = UdpSocket::bind(bind)?;
        socket.set_nonblocking(true)?;
        for p in &peers {
            if let (IpAddr::V4(group), IpAddr::V4(local)) = (p.ip(), bind.ip())
                && group.is_multicast()
            {
                socket.join_multicast_v4(&group, &local)?;
                socket.set_multicast_loop_v4(false)?;
            }
        }
        Ok(Self { socket, peers, counts: TeamCounts::default() })
    }

    /// The bound address.
    ///
    /// # Errors
    /// The socket's.
    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// Broadcasts one message to every peer.
    pub fn send(&mut self, message: &[u8; WIRE_LEN]) {
        self.counts.sent += 1;
        for p in &self.peers {
            if self.socket.send_to(message, p).is_err() {
                self.counts.send_errors += 1;
            }
        }
    }

    /// Everything waiting on the socket, up to [`MAX_DATAGRAMS_PER_TICK`], into `inbox`
    /// (cleared first).
    pub fn drain(&mut self, inbox: &mut Vec<[u8; WIRE_LEN]>) {
        inbox.clear();
        let mut buf = [0u8; WIRE_LEN + 1];
        while inbox.len() < MAX_DATAGRAMS_PER_TICK {
            match self.socket.recv_from(&mut buf) {
                Ok((n, _)) if n == WIRE_LEN => {
                    let mut m = [0u8; WIRE_LEN];
                    m.copy_from_slice(&buf[..WIRE_LEN]);
                    inbox.push(m);
                    self.counts.received += 1;
                }
                Ok(_) => self.counts.wrong_length += 1,
                // Nothing more (or an ICMP error from an earlier send): done for this tick.
                Err(_) => break,
            }
        }
    }

    /// What it did.
    pub fn counts(&self) -> TeamCounts {
        self.counts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_reach_the_peers_and_odd_datagrams_are_dropped() {
        let local: SocketAddr = "127.0.0.1:0".parse().unwrap();
        let mut b = Team::bind(local, Vec::new()).unwrap();
        let mut a = Team::bind(local, vec![b.local_addr().unwrap()]).unwrap();
        let mut m = [0u8; WIRE_LEN];
        m[0] = 7;
        a.send(&m);
        let stranger = UdpSocket::bind(local).unwrap();
        stranger.send_to(&[1, 2, 3], b.local_addr().unwrap()).unwrap();
        let mut inbox = Vec::new();
        // Loopback delivers during the send: both are queued already.
        b.drain(&mut inbox);
        assert_eq!(inbox, vec![m]);
        assert_eq!(b.counts(), TeamCounts { received: 1, wrong_length: 1, ..TeamCounts::default() });
        assert_eq!(a.counts().sent, 1);
        b.drain(&mut inbox);
        assert!(inbox.is_empty());
    }
}
