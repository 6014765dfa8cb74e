//! The league's live feeds as datagrams: ssl-vision, the trackers and the game controller each
//! send one protobuf message per UDP datagram to a multicast group (224.5.23.2:10006,
//! 224.5.23.2:10010, 224.5.23.1:10003 by default). [`Receiver`] joins a group on a chosen
//! interface and hands out each datagram with its arrival time on the monotonic clock (the
//! kernel's stamp, `SO_TIMESTAMPNS`, where the system gives it) and the socket's running drop
//! count (`SO_RXQ_OVFL`: datagrams the kernel dropped because the buffer was full). [`Sender`]
//! sends to a group, for `seeker play` and the tests. Nothing here knows protobuf.
//!
//! ```
//! use seeker_feed::{Endpoint, interface_index};
//! let vision = Endpoint::new("224.5.23.2:10006".parse()?, Some("lo".into())); // ssl-vision's group
//! assert_eq!((vision.group.port(), vision.interface.as_deref()), (10006, Some("lo")));
//! assert!(interface_index("lo")? > 0);
//! assert!(interface_index("no-such-link").is_err());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::io;
use std::net::{Ipv4Addr, SocketAddrV4};
use std::os::fd::AsRawFd;
use std::time::Duration;

use socket2::{Domain, Protocol, SockAddr, Socket, Type};

/// ssl-vision's default group (some teams use port 10020).
pub const VISION: SocketAddrV4 = SocketAddrV4::new(Ipv4Addr::new(224, 5, 23, 2), 10006);
/// The trackers' default group (TIGERs' AutoReferee, ER-Force's autoref, ...).
pub const TRACKER: SocketAddrV4 = SocketAddrV4::new(Ipv4Addr::new(224, 5, 23, 2), 10010);
/// The game controller's referee messages.
pub const REFEREE: SocketAddrV4 = SocketAddrV4::new(Ipv4Addr::new(224, 5, 23, 1), 10003);

/// The longest datagram taken: no league message comes near (ssl-vision's geometry with eight
/// cameras' calibration is about 3 kB). A longer one arrives cut and is counted as oversized.
pub const MAX_DATAGRAM: usize = 32 * 1024;

#[derive(Debug, thiserror::Error)]
pub enum FeedError {
    #[error("{0} is not a multicast group address (expected 224.0.0.0 to 239.255.255.255)")]
    NotMulticast(SocketAddrV4),
    #[error("no network interface named {name:?} (ip link lists them)")]
    NoInterface { name: String },
    #[error("cannot {what} for {group}: {source}")]
    Socket {
        what: &'static str,
        group: SocketAddrV4,
        source: io::Error,
    },
}

/// Where a feed is: its group and port, and the interface to join it on (`None`: the one the
/// routing table picks for multicast).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Endpoint {
    pub group: SocketAddrV4,
    pub interface: Option<String>,
}

impl Endpoint {
    pub fn new(group: SocketAddrV4, interface: Option<String>) -> Self {
        Self { group, interface }
    }
}

/// An interface's index by name.
pub fn interface_index(name: &str) -> Result<u32, FeedError> {
    let missing = || FeedError::NoInterface {
        name: name.to_string(),
    };
    let c_name = std::ffi::CString::new(name).map_err(|_| missing())?;
    // SAFETY: `c_name` is a valid NUL-terminated string for the call's duration.
    let index = unsafe { libc::if_nametoindex(c_name.as_ptr()) };
    if index == 0 {
        Err(missing())
    } else {
        Ok(index)
    }
}

/// One datagram as it arrived.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Arrival {
    /// Bytes in the buffer (at most its length).
    pub len: usize,
    /// The datagram was longer than the buffer and was cut.
    pub truncated: bool,
    /// When it arrived, monotonic ns: the kernel's stamp, or the time `recv` returned.
    pub arrived_ns: u64,
    /// Whether `arrived_ns` is the kernel's stamp.
    pub kernel_stamp: bool,
    /// Who sent it.
    pub from: Option<SocketAddrV4>,
}

/// A joined multicast group.
pub struct Receiver {
    socket: Socket,
    endpoint: Endpoint,
    /// The kernel's running count of datagrams dropped on this socket (`SO_RXQ_OVFL`).
    dropped: u32,
    kernel_stamps: bool,
}

/// The receive buffer asked for: a second of 8 cameras at 75 Hz of 2 kB packets is 1.2 MB.
pub const RECEIVE_BUFFER: usize = 4 << 20;

impl Receiver {
    /// Joins `endpoint`'s group; `recv` waits at most `timeout` for a datagram. Several
    /// receivers on one host may join the same group (`SO_REUSEADDR`), as team software does.
    pub fn join(endpoint: &Endpoint, timeout: Duration) -> Result<Self, FeedError> {
        let group = endpoint.group;
        if !group.ip().is_multicast() {
            return Err(FeedError::NotMulticast(group));
        }
        let err = |what| socket_error(group, what);
        let socket = udp_socket(group)?;
        socket
            .set_reuse_address(true)
            .map_err(err("set SO_REUSEADDR"))?;
        // A larger buffer rides out a stall of the reader; the system may cap it.
        let _ = socket.set_recv_buffer_size(RECEIVE_BUFFER);
        // Bound to the group's address, the socket takes that group's datagrams only, not
        // another group's on the same port.
        socket
            .bind(&SockAddr::from(group))
            .map_err(err("bind to the group's port"))?;
        let interface = match &endpoint.interface {
            Some(name) => socket2::InterfaceIndexOrAddress::Index(interface_index(name)?),
            None => socket2::InterfaceIndexOrAddress::Address(Ipv4Addr::UNSPECIFIED),
        };
        socket
            .join_multicast_v4_n(group.ip(), &interface)
            .map_err(err("join the multicast group"))?;
        socket
            .set_read_timeout(Some(timeout.max(Duration::from_millis(1))))
            .map_err(err("set the receive timeout"))?;
        let kernel_stamps = set_flag(&socket, libc::SO_TIMESTAMPNS).is_ok();
        let _ = set_flag(&socket, libc::SO_RXQ_OVFL);
        Ok(Self {
            socket,
            endpoint: endpoint.clone(),
            dropped: 0,
            kernel_stamps,
        })
    }

    pub fn endpoint(&self) -> &Endpoint {
        &self.endpoint
    }

    /// Datagrams the kernel dropped on this socket so far (its buffer was full).
    pub fn dropped(&self) -> u32 {
        self.dropped
    }

    /// Whether arrivals carry the kernel's stamp.
    pub fn kernel_stamps(&self) -> bool {
        self.kernel_stamps
    }

    /// The next datagram into `buf`, or `None` when none came within the timeout (or a
    /// signal interrupted the wait).
    pub fn recv(&mut self, buf: &mut [u8]) -> io::Result<Option<Arrival>> {
        let mut iov = libc::iovec {
            iov_base: buf.as_mut_ptr().cast(),
            iov_len: buf.len(),
        };
        // Room for a timespec and a u32, each with its header.
        let mut control = [0u64; 16];
        // SAFETY: an all-zero sockaddr_in is a valid value to be overwritten.
        let mut from: libc::sockaddr_in = unsafe { std::mem::zeroed() };
        // SAFETY: as above, for msghdr; every pointer is set below.
        let mut msg: libc::msghdr = unsafe { std::mem::zeroed() };
        msg.msg_name = (&raw mut from).cast();
        msg.msg_namelen = std::mem::size_of::<libc::sockaddr_in>() as libc::socklen_t;
        msg.msg_iov = &raw mut iov;
        msg.msg_iovlen = 1;
        msg.msg_control = control.as_mut_ptr().cast();
        msg.msg_controllen = std::mem::size_of_val(&control);
        // SAFETY: `msg` points at live buffers of the lengths it states.
        let n = unsafe { libc::recvmsg(self.socket.as_raw_fd(), &mut msg, 0) };
        let returned_ns = seeker_frames::monotonic_ns();
        if n < 0 {
            let e = io::Error::last_os_error();
            return match e.kind() {
                io::ErrorKind::WouldBlock
                | io::ErrorKind::TimedOut
                | io::ErrorKind::Interrupted => Ok(None),
                _ => Err(e),
            };
        }
        let mut kernel_ns = None;
        // SAFETY: the CMSG macros walk the control buffer the kernel filled, within
        // `msg_controllen`.
        unsafe {
            let mut cmsg = libc::CMSG_FIRSTHDR(&msg);
            while !cmsg.is_null() {
                let header = &*cmsg;
                let data = libc::CMSG_DATA(cmsg);
                if header.cmsg_level == libc::SOL_SOCKET {
                    if header.cmsg_type == libc::SCM_TIMESTAMPNS {
                        let ts = std::ptr::read_unaligned(data.cast::<libc::timespec>());
                        kernel_ns = Some(ts.tv_sec as i128 * 1_000_000_000 + ts.tv_nsec as i128);
                    } else if header.cmsg_type == libc::SO_RXQ_OVFL {
                        self.dropped = std::ptr::read_unaligned(data.cast::<u32>());
                    }
                }
                cmsg = libc::CMSG_NXTHDR(&msg, cmsg);
            }
        }
        // The kernel stamps on the real-time clock: carried over to the monotonic one by how
        // long ago it was, which a clock step in between cannot move much.
        let arrived_ns = match kernel_ns {
            Some(stamp) => {
                let ago = (realtime_ns() - stamp).clamp(0, i128::from(u32::MAX));
                returned_ns.saturating_sub(ago as u64)
            }
            None => returned_ns,
        };
        let from =
            (msg.msg_namelen as usize >= std::mem::size_of::<libc::sockaddr_in>()).then(|| {
                SocketAddrV4::new(
                    Ipv4Addr::from(u32::from_be(from.sin_addr.s_addr)),
                    u16::from_be(from.sin_port),
                )
            });
        Ok(Some(Arrival {
            len: (n as usize).min(buf.len()),
            truncated: msg.msg_flags & libc::MSG_TRUNC != 0,
            arrived_ns,
            kernel_stamp: kernel_ns.is_some(),
            from,
        }))
    }
}

/// Waits up to `timeout` for any of `receivers` to have a datagram: which do. A signal's
/// interruption is a wait with none ready.
pub fn wait_readable(receivers: &[&Receiver], timeout: Duration) -> io::Result<Vec<bool>> {
    let mut fds: Vec<libc::pollfd> = receivers
        .iter()
        .map(|r| libc::pollfd {
            fd: r.socket.as_raw_fd(),
            events: libc::POLLIN,
            revents: 0,
        })
        .collect();
    let ms = timeout.as_millis().min(i32::MAX as u128) as libc::c_int;
    // SAFETY: `fds` is a live array of `fds.len()` pollfds.
    let n = unsafe { libc::poll(fds.as_mut_ptr(), fds.len() as libc::nfds_t, ms) };
    if n < 0 {
        let e = io::Error::last_os_error();
        if e.kind() == io::ErrorKind::Interrupted {
            return Ok(vec![false; fds.len()]);
        }
        return Err(e);
    }
    Ok(fds.iter().map(|p| p.revents & libc::POLLIN != 0).collect())
}

/// A socket call's failure: `what` it could not do, for `group`.
fn socket_error(group: SocketAddrV4, what: &'static str) -> impl FnOnce(io::Error) -> FeedError {
    move |source| FeedError::Socket {
        what,
        group,
        source,
    }
}

fn udp_socket(group: SocketAddrV4) -> Result<Socket, FeedError> {
    Socket::new(Domain::IPV4, Type::DGRAM, Some(Protocol::UDP))
        .map_err(socket_error(group, "open a UDP socket"))
}

fn realtime_ns() -> i128 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec.
    unsafe { libc::clock_gettime(libc::CLOCK_REALTIME, &mut ts) };
    ts.tv_sec as i128 * 1_000_000_000 + ts.tv_nsec as i128
}

fn set_flag(socket: &Socket, option: libc::c_int) -> io::Result<()> {
    let on: libc::c_int = 1;
    // SAFETY: a valid socket and a c_int option value of the stated size.
    let rc = unsafe {
        libc::setsockopt(
            socket.as_raw_fd(),
            libc::SOL_SOCKET,
            option,
            (&raw const on).cast(),
            std::mem::size_of::<libc::c_int>() as libc::socklen_t,
        )
    };
    if rc == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

/// `IP_MULTICAST_IF` by interface index (socket2 takes only an address for sending).
fn set_multicast_interface(socket: &Socket, index: u32) -> io::Result<()> {
    let request = libc::ip_mreqn {
        imr_multiaddr: libc::in_addr { s_addr: 0 },
        imr_address: libc::in_addr { s_addr: 0 },
        imr_ifindex: index as libc::c_int,
    };
    // SAFETY: a valid socket and an ip_mreqn of the stated size.
    let rc = unsafe {
        libc::setsockopt(
            socket.as_raw_fd(),
            libc::IPPROTO_IP,
            libc::IP_MULTICAST_IF,
            (&raw const request).cast(),
            std::mem::size_of::<libc::ip_mreqn>() as libc::socklen_t,
        )
    };
    if rc == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

/// Sends datagrams to multicast groups out of one interface.
pub struct Sender {
    socket: Socket,
}

impl Sender {
    /// A sender out of `interface` (`None`: the routing table's choice), with multicast
    /// loopback on, so receivers on this host hear it too.
    pub fn new(interface: Option<&str>) -> Result<Self, FeedError> {
        // Its errors name the vision group: a sender is not bound to one.
        let group = VISION;
        let err = |what| socket_error(group, what);
        let socket = udp_socket(group)?;
        socket
            .set_multicast_loop_v4(true)
            .map_err(err("set IP_MULTICAST_LOOP"))?;
        // The league's groups stay on the field's network.
        socket
            .set_multicast_ttl_v4(1)
            .map_err(err("set IP_MULTICAST_TTL"))?;
        if let Some(name) = interface {
            let index = interface_index(name)?;
            set_multicast_interface(&socket, index).map_err(err("choose the interface"))?;
        }
        Ok(Self { socket })
    }

    /// Sends one datagram to `group`.
    pub fn send(&self, group: SocketAddrV4, bytes: &[u8]) -> Result<(), FeedError> {
        if !group.ip().is_multicast() {
            return Err(FeedError::NotMulticast(group));
        }
        self.socket
            .send_to(bytes, &SockAddr::from(group))
            .map_err(|source| FeedError::Socket {
                what: "send a datagram",
                group,
                source,
            })?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_unicast_address_is_not_a_group() {
        let not = SocketAddrV4::new(Ipv4Addr::new(10, 0, 0, 1), 10006);
        let e = Receiver::join(&Endpoint::new(not, None), Duration::from_millis(10))
            .err()
            .expect("refused");
        assert!(e.to_string().contains("10.0.0.1:10006"), "{e}");
        assert!(Sender::new(None).unwrap().send(not, b"x").is_err());
    }

    #[test]
    fn an_unknown_interface_is_named() {
        let e = interface_index("no-such-if0").unwrap_err().to_string();
        assert!(e.contains("no-such-if0"), "{e}");
    }
}
