//! A visitor's look at a run's network ([`peek`]): what it subscribes to and puts, and what came
//! back.

use std::sync::Arc;
use std::time::Duration;

use zenoh::Wait;

use crate::{Mode, NetArgs, NetError, session_config, zenoh_err};

/// What a visitor asks of a run's network: [`peek`].
#[derive(Debug, Clone)]
pub struct PeekPlan {
    /// Key expressions to subscribe to, each from its own session (one session's samples
    /// would reach all of its matching subscribers, whichever declaration let them in).
    pub subscribe: Vec<String>,
    /// Key expressions to put on, `puts` times each, a few milliseconds apart.
    pub put: Vec<String>,
    pub puts: u64,
    /// Stop once the first subscription has this many samples (or at `deadline`).
    pub until: Option<u64>,
    pub deadline: Duration,
    /// How long joining may take before it counts as refused.
    pub join_within: Duration,
}

/// What a visitor saw: samples per subscription, in the plan's order, and puts made.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PeekReport {
    pub received: Vec<(String, u64)>,
    pub put: u64,
    /// Whether the first subscription reached `until` before the deadline.
    pub reached: bool,
}

/// Joins the network at `args`'s endpoints as a client would (no access list of its own),
/// subscribes, puts, and counts what arrives: a check of a run's doors from outside it. A
/// peer that is refused fails to join: the error says so.
pub fn peek(args: &NetArgs, plan: &PeekPlan) -> Result<PeekReport, NetError> {
    let mode = Mode::Client {
        join_within: plan.join_within,
    };
    let open = || {
        zenoh::open(session_config(args, mode)?)
            .wait()
            .map_err(zenoh_err("joining"))
    };
    let mut sessions = Vec::new();
    let mut counts = Vec::new();
    let mut subscribers = Vec::new();
    for key in &plan.subscribe {
        let session = open()?;
        let count = Arc::new(std::sync::atomic::AtomicU64::new(0));
        let counted = count.clone();
        subscribers.push(
            session
                .declare_subscriber(key.clone())
                .callback(move |_| {
                    counted.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                })
                .wait()
                .map_err(zenoh_err("subscriber"))?,
        );
        sessions.push(session);
        counts.push(count);
    }
    // Puts from a session of their own (a subscriber's session would take them too); and a
    // plan of neither still joins, to see whether it is let in.
    let putter = if plan.put.is_empty() && !sessions.is_empty() {
        None
    } else {
        Some(open()?)
    };
    let mut put = 0;
    if let Some(putter) = putter.as_ref().filter(|_| !plan.put.is_empty()) {
        for _ in 0..plan.puts {
            for key in &plan.put {
                putter
                    .put(key.clone(), b"seeker peek".to_vec())
                    .wait()
                    .map_err(zenoh_err("put"))?;
                put += 1;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    let until = std::time::Instant::now() + plan.deadline;
    let first = || {
        counts
            .first()
            .map_or(0, |c| c.load(std::sync::atomic::Ordering::Relaxed))
    };
    let mut reached = false;
    while std::time::Instant::now() < until {
        if plan.until.is_some_and(|n| first() >= n) {
            reached = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    drop(subscribers);
    drop(sessions);
    Ok(PeekReport {
        received: plan
            .subscribe
            .iter()
            .zip(&counts)
            .map(|(k, c)| (k.clone(), c.load(std::sync::atomic::Ordering::Relaxed)))
            .collect(),
        put,
        reached,
    })
}
