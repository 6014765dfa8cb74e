//! Sending: a frame into shared memory, then the doorbell.

use std::time::{Duration, Instant};

use iceoryx2::port::publisher::Publisher;
use iceoryx2::prelude::*;

use seeker_frames::Frame;

use crate::{BusError, Delivery, LOSSLESS_PATIENCE, PubSub, SAFETY_NET, ipc_error};

type Spare<F> =
    iceoryx2::sample_mut_uninit::SampleMutUninit<ipc::Service, std::mem::MaybeUninit<F>, ()>;

/// Sends frames of one type.
pub struct FramePublisher<F: Frame> {
    /// Dropped before the publisher it was loaned from.
    pub(super) spare: std::cell::Cell<Option<Spare<F>>>,
    pub(super) delivery: Delivery,
    pub(super) service: PubSub<F>,
    pub(super) publisher: Publisher<ipc::Service, F, ()>,
    pub(super) notifier: iceoryx2::port::notifier::Notifier<ipc::Service>,
}

impl<F: Frame> FramePublisher<F> {
    /// Copies `frame` into shared memory, sends it and rings the doorbell. Returns how many
    /// subscribers received it.
    ///
    /// Lossless delivery waits while a subscriber's buffer is full — but iceoryx2 drops the
    /// frame instead if that subscriber has not yet connected its end (it does on its next
    /// look at the buffer), to spare the publisher a deadlock. A frame that reached no
    /// subscriber at all is therefore sent again until one takes it.
    pub fn send(&self, frame: &F) -> Result<usize, BusError> {
        let mut waited = Duration::ZERO;
        loop {
            let sample = match self.spare.take() {
                Some(sample) => sample,
                None => self.publisher.loan_uninit().map_err(ipc_error("loan"))?,
            };
            let receivers = sample
                .write_payload(*frame)
                .send()
                .map_err(ipc_error("send"))?;
            self.notifier.notify().map_err(ipc_error("notify"))?;
            let subscribers = self.subscribers();
            if receivers >= subscribers || receivers > 0 || self.delivery == Delivery::Realtime {
                if receivers < subscribers {
                    tracing::debug!(
                        "{} frame {} reached {receivers} of {subscribers} subscribers",
                        F::TOPIC,
                        frame.header().seq
                    );
                }
                return Ok(receivers);
            }
            if waited > LOSSLESS_PATIENCE {
                tracing::warn!(
                    "{} frame {} reached none of {subscribers} subscribers for {waited:?}",
                    F::TOPIC,
                    frame.header().seq
                );
                return Ok(receivers);
            }
            std::thread::sleep(Duration::from_millis(1));
            waited += Duration::from_millis(1);
        }
    }

    /// Gets the next frame's slot ready while the process waits for that frame: loans it and
    /// writes it once, so that the send after the frame finds its shared memory in this core's
    /// cache. At 60 Hz a cold loan and write cost 7–17 µs, every hop.
    pub fn prepare(&self) {
        let mut spare = self.spare.take();
        if spare.is_none() {
            spare = self.publisher.loan_uninit().ok();
        }
        if let Some(sample) = &mut spare {
            let slot: *mut std::mem::MaybeUninit<F> = sample.payload_mut();
            // SAFETY: the slot is this process's loaned, writable shared memory of exactly one F;
            // zero bytes are a valid F (Pod), and the send overwrites them.
            unsafe { std::ptr::write_bytes(slot, 0, 1) };
        }
        self.spare.set(spare);
    }

    /// Lossless runs: after the readers are there, give them a look at their buffers (which
    /// connects their end) before the first frame, so that none is dropped at the start.
    pub fn settle(&self) {
        if self.delivery == Delivery::Lossless {
            std::thread::sleep(2 * SAFETY_NET);
        }
    }

    pub fn subscribers(&self) -> usize {
        self.service.dynamic_config().number_of_subscribers()
    }

    /// After the end of stream: waits until every subscriber has gone (each leaves once it has
    /// taken the end-of-stream frame), because frames still in their buffers vanish with the
    /// publisher. False if some are still there after `timeout`.
    pub fn linger(&self, timeout: Duration) -> bool {
        let start = Instant::now();
        while self.subscribers() > 0 {
            if start.elapsed() > timeout {
                return false;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        true
    }

    /// Waits (sleeping, not spinning) until at least `n` subscribers are connected, so that a
    /// source loses nothing at start-up. False on timeout.
    pub fn wait_for_subscribers(&self, n: usize, timeout: Duration) -> bool {
        let start = Instant::now();
        while self.subscribers() < n {
            if start.elapsed() > timeout {
                return false;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        true
    }
}
