//! Helpers shared by the subprocess tests that kill `servogp` at random moments.

#![allow(dead_code, reason = "each test binary uses a different subset")]

use std::time::{SystemTime, UNIX_EPOCH};

/// A small xorshift generator for kill delays (the seed is printed, so a failure can be replayed).
pub struct Delays(u64);

impl Delays {
    /// Seeded from `KILL_SEED` if set, else from the clock; prints the seed.
    pub fn from_env() -> Delays {
        let seed = std::env::var("KILL_SEED")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| {
                SystemTime::now()
                    .duration_since(UNIX_EPOCH)
                    .unwrap()
                    .as_nanos() as u64
                    | 1
            });
        eprintln!("kill delays seeded with KILL_SEED={seed}");
        Delays(seed)
    }

    /// A delay in `lo..hi` milliseconds.
    pub fn next_ms(&mut self, lo: u64, hi: u64) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        lo + self.0 % (hi - lo)
    }
}
