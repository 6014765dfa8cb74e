//! The Small Size League's protocol, the only crate that knows it, in one direction (each
//! module uses only those before it): its protobuf messages and the camera frames they decode
//! to ([`messages`], compiled from the league's own `.proto` files in `proto/`); the
//! `SSL_LOG_FILE` format, record by record ([`ssl_log`]); the camera frames in capture order, in
//! bounded memory, from a log or a feed, and a whole log read through them ([`ssl_stream`]);
//! and the live feeds' per-datagram decoding ([`live`]; the sockets are `seeker-feed`'s).
//!
//! Five seconds of RoboCup 2022 (the log the repository carries) as the tracker's frames:
//!
//! ```
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/ssl/robocup2022-kiks-vs-erforce-5s.log");
//! let log = seeker_league::ssl_stream::read_path(path.as_ref())?;
//! let (frames, _conversion) = log.vision_frames();
//! assert!(frames.len() > 100, "two cameras at 60 Hz");
//! assert!(frames.windows(2).all(|w| w[0].t_frame <= w[1].t_frame), "in capture order");
//! # Ok::<(), seeker_league::SslLogError>(())
//! ```

pub mod live;
pub mod messages;
pub mod ssl_log;
pub mod ssl_stream;

pub use ssl_log::SslLogError;
pub use ssl_stream::SslLog;

/// The real RoboCup log the repository carries (`tests/data/ssl/`), for the unit tests.
#[cfg(test)]
pub(crate) mod real_log {
    pub const PATH: &str = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/ssl/robocup2022-kiks-vs-erforce-5s.log"
    );

    /// Its records of message type `kind` (every record for `None`), in order.
    pub fn records(kind: Option<i32>) -> Vec<crate::ssl_log::Record> {
        let bytes = std::fs::read(PATH).expect("the real log is part of the repository");
        crate::ssl_log::Records::new(&bytes[..])
            .unwrap()
            .map(Result::unwrap)
            .filter(|r| kind.is_none_or(|k| r.message_type == k))
            .collect()
    }
}
