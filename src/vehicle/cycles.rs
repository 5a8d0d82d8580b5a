//! How the control cycles came: the figures that say whether the loop held
//! its 50 Hz on a loaded computer. Each cycle is one board sample answered;
//! the board's own clock on the samples says how many it made that never
//! reached a cycle (missed), the daemon's clock how long the loop waited
//! between two cycles (the gaps).
//!
//! In: each cycle's daemon time and the sample's board time. Out:
//! [`CycleStats`], in the status file as `control`.

use serde::Serialize;

/// The gap thresholds counted, ms: a cycle later than 25 ms after the last
/// is past the board's 20 ms period by more than a quarter.
pub const GAP_THRESHOLDS_MS: [u64; 6] = [25, 30, 40, 60, 100, 500];

/// The control cycles since start.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct CycleStats {
    /// Cycles run (board samples answered).
    pub cycles: u64,
    /// Samples the board's clock says it made between two cycles and no
    /// cycle answered (lost on the link, or never sent).
    pub missed: u64,
    /// The longest wait between two cycles, ms, in the daemon's time.
    pub max_gap_ms: f64,
    /// How many gaps were longer than each of [`GAP_THRESHOLDS_MS`].
    pub gaps_over_ms: [u64; 6],
    /// The longest wait between two cycles since the status file was last
    /// written (a second), ms: what a watcher of one stretch of time reads.
    pub window_max_gap_ms: f64,
    /// The board's sample period, ms: the shortest step of its clock seen.
    pub board_period_ms: f64,
    #[serde(skip)]
    last: Option<(u64, u64)>,
    #[serde(skip)]
    period_us: Option<u64>,
}

impl CycleStats {
    /// A cycle at daemon time `now_us` for the sample the board made at
    /// `board_us`.
    pub fn record(&mut self, now_us: u64, board_us: u64) {
        self.cycles += 1;
        if let Some((last_now, last_board)) = self.last {
            let gap_us = now_us.saturating_sub(last_now);
            let gap_ms = gap_us as f64 / 1000.0;
            self.max_gap_ms = self.max_gap_ms.max(gap_ms);
            self.window_max_gap_ms = self.window_max_gap_ms.max(gap_ms);
            for (n, t) in self.gaps_over_ms.iter_mut().zip(GAP_THRESHOLDS_MS) {
                if gap_us > t * 1000 {
                    *n += 1;
                }
            }
            // A board that restarted counts from zero: no step to judge.
            if board_us > last_board {
                let step = board_us - last_board;
                let period = *self.period_us.get_or_insert(step);
                let period = period.min(step);
                self.period_us = Some(period);
                self.board_period_ms = period as f64 / 1000.0;
                let made = (step + period / 2) / period;
                self.missed += made.saturating_sub(1);
            }
        }
        self.last = Some((now_us, board_us));
    }

    /// Starts the next window of [`CycleStats::window_max_gap_ms`].
    pub fn next_window(&mut self) {
        self.window_max_gap_ms = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_and_missed_samples_are_counted() {
        let mut c = CycleStats::default();
        let mut now = 1_000_000;
        let mut board = 5_000;
        for _ in 0..100 {
            c.record(now, board);
            now += 20_000;
            board += 20_000;
        }
        assert_eq!((c.cycles, c.missed), (100, 0));
        assert_eq!(c.max_gap_ms, 20.0);
        assert_eq!(c.gaps_over_ms, [0; 6]);
        assert_eq!(c.board_period_ms, 20.0);
        // The loop waits 45 ms, but the board's samples all come (late).
        now += 25_000;
        c.record(now, board);
        c.record(now + 1_000, board + 20_000);
        assert_eq!(c.missed, 0);
        assert_eq!(c.max_gap_ms, 45.0);
        assert_eq!(c.window_max_gap_ms, 45.0);
        c.next_window();
        assert_eq!(c.window_max_gap_ms, 0.0);
        assert_eq!(c.gaps_over_ms, [1, 1, 1, 0, 0, 0]);
        // Two samples never answered: the board's clock jumps three steps.
        c.record(now + 21_000, board + 80_000);
        assert_eq!(c.missed, 2);
        // A board reset (its clock starts again) is not a miss.
        c.record(now + 41_000, 100);
        assert_eq!(c.missed, 2);
    }
}
