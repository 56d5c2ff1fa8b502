//! Where `fly` reaches its autopilot and its camera, as the user names them:
//!
//! - `udpin:HOST:PORT`: listen there; send to whoever sent last (PX4 SITL's and MAVProxy's
//!   `--out` style: the autopilot sends first);
//! - `udpout:HOST:PORT`: send there, from an ephemeral port, and listen on it;
//! - `serial:PATH:BAUD`: a serial port (a Pixhawk's TELEM port through a USB or UART adapter),
//!   8N1, no flow control. Autopilot only.
//!
//! The same names as the `mavlink` crate's and MAVProxy's, so a user's connection strings carry
//! over.

use std::fmt;
use std::io::{self, Read, Write};
use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::time::Duration;

/// A parsed endpoint name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Endpoint {
    /// Listen on the address; reply to the last sender.
    UdpIn(SocketAddr),
    /// Send to the address.
    UdpOut(SocketAddr),
    /// A serial port and its baud rate.
    Serial(String, u32),
}

/// Why an endpoint name was refused.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseError(String);

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ParseError {}

fn address(text: &str, whole: &str) -> Result<SocketAddr, ParseError> {
    text.to_socket_addrs()
        .ok()
        .and_then(|mut a| a.next())
        .ok_or_else(|| ParseError(format!("`{whole}`: `{text}` is not a HOST:PORT address")))
}

impl std::str::FromStr for Endpoint {
    type Err = ParseError;

    fn from_str(s: &str) -> Result<Self, ParseError> {
        let (kind, rest) = s.split_once(':').ok_or_else(|| {
            ParseError(format!("`{s}`: expected udpin:HOST:PORT, udpout:HOST:PORT, or serial:PATH:BAUD"))
        })?;
        match kind {
            "udpin" => Ok(Self::UdpIn(address(rest, s)?)),
            "udpout" => Ok(Self::UdpOut(address(rest, s)?)),
            "serial" => {
                let (path, baud) = rest
                    .rsplit_once(':')
                    .ok_or_else(|| ParseError(format!("`{s}`: expected serial:PATH:BAUD")))?;
                let baud = baud
                    .parse()
                    .ok()
                    .filter(|&b| b > 0)
                    .ok_or_else(|| ParseError(format!("`{s}`: `{baud}` is not a baud rate")))?;
                Ok(Self::Serial(path.to_owned(), baud))
            }
            _ => Err(ParseError(format!("`{s}`: unknown kind `{kind}` (udpin, udpout or serial)"))),
        }
    }
}

impl fmt::Display for Endpoint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::UdpIn(a) => write!(f, "udpin:{a}"),
            Self::UdpOut(a) => write!(f, "udpout:{a}"),
            Self::Serial(p, b) => write!(f, "serial:{p}:{b}"),
        }
    }
}

/// An open byte link: datagrams (UDP) or a stream (serial) read in chunks.
pub enum Link {
    /// A UDP socket and where replies go.
    Udp {
        /// The socket.
        socket: UdpSocket,
        /// The peer: fixed for `udpout`, the last sender for `udpin`.
        peer: Option<SocketAddr>,
        /// `udpin`: the peer follows the last sender.
        follow: bool,
    },
    /// A serial port.
    Serial(Box<dyn serialport::SerialPort>),
}

/// How long one read waits at most: the loop's heartbeat for the failsafe's clock.
pub const POLL: Duration = Duration::from_millis(20);

impl Link {
    /// Opens `endpoint`; a read waits up to [`POLL`] for data, or not at all when `wait` is
    /// false.
    ///
    /// # Errors
    /// The operating system's, for the caller to name the endpoint.
    pub fn open(endpoint: &Endpoint, wait: bool) -> io::Result<Self> {
        let timeout = if wait { POLL } else { Duration::ZERO };
        match endpoint {
            Endpoint::UdpIn(a) => {
                let socket = UdpSocket::bind(a)?;
                if wait {
                    socket.set_read_timeout(Some(POLL))?
                } else {
                    socket.set_nonblocking(true)?
                }
                Ok(Self::Udp { socket, peer: None, follow: true })
            }
            Endpoint::UdpOut(a) => {
                let any: SocketAddr = if a.is_ipv4() {
                    ([0, 0, 0, 0], 0).into()
                } else {
                    (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
                };
                let local = if a.ip().is_loopback() { SocketAddr::new(a.ip(), 0) } else { any };
                let socket = UdpSocket::bind(local)?;
                if wait {
                    socket.set_read_timeout(Some(POLL))?
                } else {
                    socket.set_nonblocking(true)?
                }
                Ok(Self::Udp { socket, peer: Some(*a), follow: false })
            }
            Endpoint::Serial(path, baud) => {
                let port = serialport::new(path, *baud)
                    .timeout(timeout)
                    .open()
                    .map_err(|e| io::Error::other(e.to_string()))?;
                Ok(Self::Serial(port))
            }
        }
    }

    /// The local address of a UDP link.
    pub fn local_addr(&self) -> Option<SocketAddr> {
        match self {
            Self::Udp { socket, .. } => socket.local_addr().ok(),
            _ => None,
        }
    }

    /// Reads what is there into `buf`, waiting at most [`POLL`] (or not at all, as opened):
    /// `Ok(0)` when nothing came.
    ///
    /// # Errors
    /// The operating system's, except timeouts (which are `Ok(0)`).
    pub fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let r = match self {
            Self::Udp { socket, peer, follow } => socket.recv_from(buf).map(|(n, from)| {
                if *follow {
                    *peer = Some(from);
                }
                n
            }),
            Self::Serial(port) => port.read(buf),
        };
        match r {
            // A signal (SIGINT, the stop) interrupts the wait like a timeout.
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
                ) =>
            {
                Ok(0)
            }
            // A `udpout` peer not listening yet bounces an ICMP error back on the next read.
            Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => Ok(0),
            other => other,
        }
    }

    /// Sends `bytes` (one datagram on UDP). Nothing is sent on a `udpin` link before the peer
    /// has spoken.
    ///
    /// # Errors
    /// The operating system's.
    pub fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        match self {
            Self::Udp { socket, peer: Some(p), .. } => match socket.send_to(bytes, *p) {
                Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => Ok(()),
                other => other.map(|_| ()),
            },
            Self::Udp { peer: None, .. } => Ok(()),
            Self::Serial(port) => port.write_all(bytes),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_and_print_back() {
        for s in ["udpin:0.0.0.0:14540", "udpout:127.0.0.1:14550", "serial:/dev/ttyAMA0:921600"] {
            let e: Endpoint = s.parse().unwrap();
            assert_eq!(e.to_string(), s);
        }
    }

    #[test]
    fn bad_names_say_what_is_wrong() {
        let e = |s: &str| s.parse::<Endpoint>().unwrap_err().to_string();
        assert!(e("14540").contains("expected udpin:HOST:PORT"));
        assert!(e("udpin:localhost").contains("is not a HOST:PORT address"));
        assert!(e("serial:/dev/ttyS0:fast").contains("`fast` is not a baud rate"));
        assert!(e("tcp:1.2.3.4:5").contains("unknown kind `tcp`"));
        assert!(e("fifo:/tmp/x").contains("unknown kind `fifo`"));
    }
}
