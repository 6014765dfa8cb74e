//! Builds a long SSL log from a short one, for the memory bench: the log's records repeated
//! until the output reaches a size, each repetition shifted in time (receive time, t_capture,
//! t_sent) and in frame numbers, so that it reads as one long match and no repetition is
//! mistaken for a repeat of the last. Patches the protobuf in place (fixed64 times, 3-byte
//! varint frame numbers), so every record keeps its size.
//!
//! `cargo run --release -p seeker-league --example repeat_log -- IN OUT MEGABYTES`

use std::io::{BufWriter, Write};

fn varint(b: &[u8], at: &mut usize) -> Option<u64> {
    let mut v = 0u64;
    for shift in (0..64).step_by(7) {
        let byte = *b.get(*at)?;
        *at += 1;
        v |= u64::from(byte & 0x7f) << shift;
        if byte & 0x80 == 0 {
            return Some(v);
        }
    }
    None
}

/// Calls `f(field, offset of its value, value length)` for each field of a message.
fn fields(b: &[u8], mut f: impl FnMut(u64, usize, usize)) -> Option<()> {
    let mut at = 0;
    while at < b.len() {
        let key = varint(b, &mut at)?;
        let start = at;
        let len = match key & 7 {
            0 => {
                varint(b, &mut at)?;
                at - start
            }
            1 => 8,
            2 => {
                let n = varint(b, &mut at)? as usize;
                f(key >> 3, at, n);
                at += n;
                continue;
            }
            5 => 4,
            _ => return None,
        };
        f(key >> 3, start, len);
        at = start + len;
    }
    Some(())
}

/// Shifts one vision wrapper's detection frame by `dt` seconds and `dn` frame numbers.
fn shift_wrapper(body: &mut [u8], dt: f64, dn: u64) {
    let mut detection = None;
    fields(body, |field, at, len| {
        if field == 1 {
            detection = Some((at, len));
        }
    });
    let Some((d0, dlen)) = detection else { return };
    let mut patches = Vec::new();
    fields(&body[d0..d0 + dlen], |field, at, len| {
        patches.push((field, d0 + at, len))
    });
    for (field, at, len) in patches {
        match (field, len) {
            (2 | 3, 8) => {
                let t = f64::from_le_bytes(body[at..at + 8].try_into().unwrap()) + dt;
                body[at..at + 8].copy_from_slice(&t.to_le_bytes());
            }
            (1, 3) => {
                let mut i = at;
                let n = varint(body, &mut i).unwrap() + dn;
                assert!(
                    n < 1 << 21,
                    "frame number {n} no longer fits 3 varint bytes"
                );
                body[at] = (n & 0x7f) as u8 | 0x80;
                body[at + 1] = ((n >> 7) & 0x7f) as u8 | 0x80;
                body[at + 2] = (n >> 14) as u8;
            }
            _ => {}
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let [_, input, output, megabytes] = &args[..] else {
        eprintln!("usage: repeat_log IN OUT MEGABYTES");
        std::process::exit(2);
    };
    let bytes = std::fs::read(input).expect("read the input log");
    let target: u64 = megabytes.parse::<u64>().expect("MEGABYTES") << 20;
    let header = &bytes[..16];
    let mut records = Vec::new();
    let mut at = 16;
    while at + 16 <= bytes.len() {
        let size = i32::from_be_bytes(bytes[at + 12..at + 16].try_into().unwrap()) as usize;
        records.push(at..at + 16 + size);
        at += 16 + size;
    }
    let receive = |r: &std::ops::Range<usize>| {
        i64::from_be_bytes(bytes[r.start..r.start + 8].try_into().unwrap())
    };
    let span_ns = receive(records.last().unwrap()) - receive(&records[0]) + 13_600_000;
    let mut out = BufWriter::new(std::fs::File::create(output).expect("create the output"));
    out.write_all(header).unwrap();
    let (mut written, mut rep) = (16u64, 0u64);
    while written < target {
        for r in &records {
            let mut rec = bytes[r.clone()].to_vec();
            let dt_ns = rep as i64 * span_ns;
            let t = i64::from_be_bytes(rec[..8].try_into().unwrap()) + dt_ns;
            rec[..8].copy_from_slice(&t.to_be_bytes());
            let kind = i32::from_be_bytes(rec[8..12].try_into().unwrap());
            if kind == 2 || kind == 4 {
                // 366 frames per camera in the shipped log: frame numbers move on by as many.
                shift_wrapper(&mut rec[16..], dt_ns as f64 * 1e-9, rep * 400);
            }
            out.write_all(&rec).unwrap();
            written += rec.len() as u64;
        }
        rep += 1;
    }
    out.flush().unwrap();
    eprintln!("{output}: {rep} repetitions, {written} bytes");
}
