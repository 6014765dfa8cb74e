//! `seeker peek`: visit a run's network as another host would, and say whether it was let in
//! and what it could see: a check of the doors from outside (`[net]`'s TLS and access list).

use std::time::Duration;

use anyhow::{Context, Result, bail};
use serde::Serialize;

use seeker_net::{NetArgs, PeekPlan, peek};

#[derive(clap::Args)]
pub struct Args {
    /// Where to visit (--net-connect tls/ADDR:PORT) and with which certificate, if any.
    #[command(flatten)]
    net: NetArgs,
    /// A key expression to subscribe to, each from its own session, e.g. 'seeker/RUN/track/*'
    /// or '**' (repeatable).
    #[arg(long)]
    subscribe: Vec<String>,
    /// A key expression to put a short payload on (repeatable).
    #[arg(long)]
    put: Vec<String>,
    /// Puts on each --put key.
    #[arg(long, default_value_t = 20)]
    puts: u64,
    /// Stop once the first --subscribe has this many samples.
    #[arg(long)]
    until: Option<u64>,
    /// Watch at most this many seconds after joining.
    #[arg(long, default_value_t = 5.0)]
    seconds: f64,
    /// Joining longer than this many seconds counts as refused.
    #[arg(long, default_value_t = 10.0)]
    join_within_s: f64,
}

#[derive(Serialize)]
struct Seen {
    key: String,
    samples: u64,
}

#[derive(Serialize)]
struct Report {
    received: Vec<Seen>,
    put: u64,
    /// Whether the first subscription reached --until before the time ran out.
    reached: Option<bool>,
}

pub fn run(args: Args) -> Result<()> {
    for (flag, s) in [
        ("--seconds", args.seconds),
        ("--join-within-s", args.join_within_s),
    ] {
        if !(s.is_finite() && s > 0.0 && s <= 3600.0) {
            bail!("{flag}: expected seconds in (0, 3600], found {s}");
        }
    }
    if args.net.net_connect.is_empty() {
        bail!("--net-connect: expected the endpoint to visit, e.g. tls/10.0.0.2:7447");
    }
    let plan = PeekPlan {
        subscribe: args.subscribe,
        put: args.put,
        puts: args.puts,
        until: args.until,
        deadline: Duration::from_secs_f64(args.seconds),
        join_within: Duration::from_secs_f64(args.join_within_s),
    };
    let seen = peek(&args.net, &plan).with_context(|| {
        format!(
            "not let in at {} (refused, or nobody there)",
            args.net.net_connect.join(", ")
        )
    })?;
    let report = Report {
        received: seen
            .received
            .into_iter()
            .map(|(key, samples)| Seen { key, samples })
            .collect(),
        put: seen.put,
        reached: plan.until.map(|_| seen.reached),
    };
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}
