//! Another host's clock, seen from this one: NTP's four timestamps per exchange, and the
//! exchange with the shortest round trip of the recent ones kept (its offset is off by at most
//! half the difference between its two one-way delays, and the shortest round trip bounds that
//! best).

use std::collections::VecDeque;

use seeker_frames::{Frame, NUM_STAGES};

/// One ping's exchange: `sent` and `back` on this host's clock, `received` and `replied` on
/// the other's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Exchange {
    pub sent: u64,
    pub received: u64,
    pub replied: u64,
    pub back: u64,
}

impl Exchange {
    /// Time on the wire both ways, without the other host's own time in between.
    pub fn round_trip_ns(&self) -> u64 {
        (self.back.saturating_sub(self.sent))
            .saturating_sub(self.replied.saturating_sub(self.received))
    }

    /// The other host's clock minus this one's.
    pub fn offset_ns(&self) -> i64 {
        let there = |t: u64| t as i128;
        (((there(self.received) - there(self.sent)) + (there(self.replied) - there(self.back))) / 2)
            as i64
    }
}

/// The other host's clock, from the recent exchanges.
#[derive(Debug, Clone)]
pub struct ClockEstimate {
    recent: VecDeque<Exchange>,
    keep: usize,
}

impl ClockEstimate {
    /// Keeps the last `keep` exchanges.
    pub fn new(keep: usize) -> Self {
        Self {
            recent: VecDeque::with_capacity(keep),
            keep: keep.max(1),
        }
    }

    pub fn add(&mut self, exchange: Exchange) {
        if exchange.back < exchange.sent || exchange.replied < exchange.received {
            return; // a clock stepped back: no information
        }
        if self.recent.len() == self.keep {
            self.recent.pop_front();
        }
        self.recent.push_back(exchange);
    }

    fn best(&self) -> Option<&Exchange> {
        self.recent.iter().min_by_key(|e| e.round_trip_ns())
    }

    /// The other host's clock minus this one's, from the shortest recent round trip.
    pub fn offset_ns(&self) -> Option<i64> {
        self.best().map(Exchange::offset_ns)
    }

    /// The shortest recent round trip.
    pub fn round_trip_ns(&self) -> Option<u64> {
        self.best().map(Exchange::round_trip_ns)
    }

    /// A time on the other host's clock, on this one's.
    pub fn to_local(&self, there_ns: u64) -> Option<u64> {
        Some(shift(there_ns, self.offset_ns()?))
    }
}

/// A time on a clock `offset_ns` ahead of this one, on this one.
pub fn shift(there_ns: u64, offset_ns: i64) -> u64 {
    (there_ns as i128 - offset_ns as i128).max(0) as u64
}

/// Moves every stamp a frame got on a clock `offset_ns` ahead of this one onto this one: its
/// capture time and each stage's. A stamp not made (0) stays unmade.
pub fn to_local<F: Frame>(frame: &mut F, offset_ns: i64) {
    let move_ns = |t: &mut u64| {
        if *t > 0 {
            *t = shift(*t, offset_ns);
        }
    };
    move_ns(&mut frame.header_mut().t_capture_ns);
    let stamps = frame.stamps_mut();
    for k in 0..NUM_STAGES {
        move_ns(&mut stamps.received_ns[k]);
        move_ns(&mut stamps.published_ns[k]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_from_a_clock_ahead_comes_back_by_the_offset_and_unmade_stamps_stay_unmade() {
        use bytemuck::Zeroable;
        let mut frame = seeker_frames::TrackFrame::zeroed();
        frame.header.t_capture_ns = 5_000;
        frame.stamps.published_ns[0] = 5_100;
        frame.stamps.received_ns[1] = 5_200;
        frame.stamps.published_ns[1] = 5_300;
        to_local(&mut frame, 1_000);
        assert_eq!(frame.header.t_capture_ns, 4_000);
        assert_eq!(frame.stamps.published_ns[..2], [4_100, 4_300]);
        assert_eq!(frame.stamps.received_ns[..2], [0, 4_200]);
        assert_eq!(frame.stamps.published_ns[2..], [0, 0]);
        // A clock behind: later here, never before 0.
        to_local(&mut frame, -500);
        assert_eq!(frame.header.t_capture_ns, 4_500);
        frame.header.t_capture_ns = 10;
        to_local(&mut frame, 1_000);
        assert_eq!(frame.header.t_capture_ns, 0);
    }

    /// The other clock runs `offset` ahead; the way out takes `out`, the way back `back`, the
    /// other host takes `busy` to reply.
    fn exchange(at: u64, offset: i64, out: u64, back: u64, busy: u64) -> Exchange {
        let there = |t: u64| (t as i64 + offset) as u64;
        Exchange {
            sent: at,
            received: there(at + out),
            replied: there(at + out + busy),
            back: at + out + busy + back,
        }
    }

    #[test]
    fn symmetric_delays_give_the_offset_exactly() {
        for offset in [-5_000_000_000i64, 0, 123_456_789] {
            let e = exchange(1_000_000_000_000, offset, 40_000, 40_000, 7_000);
            assert_eq!(e.offset_ns(), offset);
            assert_eq!(e.round_trip_ns(), 80_000);
        }
    }

    #[test]
    fn the_error_is_half_the_asymmetry_and_the_shortest_round_trip_wins() {
        let mut clock = ClockEstimate::new(8);
        let offset = 2_000_000_000;
        // A slow, lopsided exchange, then a quick one.
        clock.add(exchange(10_000_000_000, offset, 900_000, 100_000, 5_000));
        clock.add(exchange(11_000_000_000, offset, 60_000, 40_000, 5_000));
        assert_eq!(clock.round_trip_ns(), Some(100_000));
        assert_eq!(
            clock.offset_ns(),
            Some(offset + 10_000),
            "(60 − 40) / 2 µs off"
        );
        assert_eq!(
            clock.to_local(50_000_000_000 + offset as u64),
            Some(50_000_000_000 - 10_000)
        );
    }

    #[test]
    fn old_exchanges_age_out_and_a_clock_stepping_back_is_ignored() {
        let mut clock = ClockEstimate::new(2);
        assert_eq!(clock.offset_ns(), None);
        clock.add(exchange(1_000, 7, 10, 10, 0));
        clock.add(exchange(2_000, 9, 50, 50, 0));
        clock.add(exchange(3_000, 11, 50, 50, 0));
        assert_eq!(clock.offset_ns(), Some(9), "the 20 ns round trip aged out");
        clock.add(Exchange {
            sent: 5_000,
            received: 1,
            replied: 0,
            back: 6_000,
        });
        assert_eq!(clock.offset_ns(), Some(9));
    }
}
