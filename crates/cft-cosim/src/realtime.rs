//! Real-time pacing (`cft-cosim run --realtime [--speed X]`): the communication steps of a
//! run kept to the wall clock, and the lateness of each against its deadline.
//!
//! Communication point n is due at `start + n·h/speed` on `CLOCK_MONOTONIC` (absolute
//! deadlines: a late step does not move the later ones). Before each point the loop sleeps
//! with `clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)` until `spin` before the deadline,
//! then spins on the clock until the deadline, then starts the exchange. The lateness of the
//! step is the time from its deadline to that start (never negative). It goes into a
//! histogram of [`BIN_NS`] bins (constant memory, nothing allocated while the loop runs),
//! from which [`Stats`] gives the median, p99, p99.9, the maximum (exact) and the number of
//! steps later than one step period.
//!
//! [`Pacer::prepare`] asks, once per process, for the memory to be locked (`mlockall`, so
//! that no page fault stalls a step) and, per run thread, for `SCHED_FIFO`; where the
//! process may not, it says so once and runs anyway. What a bench needs beyond that (an
//! isolated core, a PREEMPT_RT kernel) is in docs/realtime.md.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;
use std::sync::{Mutex, Once};

/// Width of a lateness histogram bin \[ns\].
pub const BIN_NS: u64 = 250;
/// Bins of the histogram: lateness up to `BINS · BIN_NS` = 50 ms is binned, larger goes to
/// the overflow count (the maximum is kept exactly).
pub const BINS: usize = 200_000;
/// The spin before each deadline, by default \[µs\] (docs/realtime.md: what it buys).
pub const DEFAULT_SPIN_US: u64 = 50;
/// The `SCHED_FIFO` priority asked for (of 1..99; below the kernel's own threaded
/// interrupt handlers at 50 is not needed for a master that does no I/O while stepping).
pub const FIFO_PRIORITY: i32 = 80;

/// Now on `CLOCK_MONOTONIC` [ns].
fn now_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC exists on every Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Sleeps until `deadline` [ns, CLOCK_MONOTONIC], resuming after signals.
fn sleep_until(deadline: u64) {
    let ts = libc::timespec {
        tv_sec: (deadline / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: `ts` is a valid timespec; with TIMER_ABSTIME the remainder argument is
        // unused and may be null.
        let r = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        if r != libc::EINTR {
            return;
        }
    }
}

/// Paces one run (see the module documentation).
pub struct Pacer {
    period_ns: u64,
    spin_ns: u64,
    start_ns: u64,
    bins: Vec<u32>,
    overflow: u64,
    max_ns: u64,
    late: u64,
    steps: u64,
    sum_ns: u64,
    speed: f64,
}

/// The lateness of a paced run's steps.
#[derive(Clone, Debug, PartialEq)]
pub struct Stats {
    pub steps: u64,
    /// The step period on the wall clock, h / speed \[µs\].
    pub period_us: f64,
    pub speed: f64,
    pub spin_us: f64,
    pub mean_us: f64,
    /// Upper edges of the bins holding the median, the 99th and the 99.9th percentile \[µs\].
    pub p50_us: f64,
    pub p99_us: f64,
    pub p999_us: f64,
    pub max_us: f64,
    /// Steps that began later than one period after their deadline.
    pub late_steps: u64,
}

impl Pacer {
    /// A pacer for communication steps of `step` simulated seconds at `speed` times real
    /// time, spinning `spin_us` before each deadline.
    pub fn new(step: f64, speed: f64, spin_us: u64) -> Pacer {
        Pacer {
            period_ns: (step / speed * 1e9).round().max(1.0) as u64,
            spin_ns: spin_us * 1000,
            start_ns: 0,
            bins: vec![0; BINS],
            overflow: 0,
            max_ns: 0,
            late: 0,
            steps: 0,
            sum_ns: 0,
            speed,
        }
    }

    /// Locks the process's memory (once per process) and asks for `SCHED_FIFO` for the
    /// calling thread; returns what was refused, each said once per process on standard
    /// error by the caller.
    pub fn prepare() -> Vec<String> {
        static LOCK: Once = Once::new();
        static LOCKED: Mutex<Option<String>> = Mutex::new(None);
        LOCK.call_once(|| {
            let refused = lock_memory().err();
            *LOCKED.lock().unwrap_or_else(|p| p.into_inner()) = refused;
        });
        let mut refused = vec![];
        if let Some(why) = LOCKED.lock().unwrap_or_else(|p| p.into_inner()).clone() {
            refused.push(why);
        }
        if let Err(why) = fifo() {
            refused.push(why);
        }
        refused
    }

    /// Waits for communication point `n`'s deadline (point 0 sets the start) and records
    /// how late it is.
    #[inline]
    pub fn wait(&mut self, n: u64) {
        if n == 0 || self.start_ns == 0 {
            self.start_ns = now_ns() - n * self.period_ns;
        }
        let deadline = self.start_ns + n * self.period_ns;
        let wake = deadline.saturating_sub(self.spin_ns);
        let mut now = now_ns();
        if now < wake {
            sleep_until(wake);
            now = now_ns();
        }
        while now < deadline {
            std::hint::spin_loop();
            now = now_ns();
        }
        self.record(now - deadline);
    }

    fn record(&mut self, late_ns: u64) {
        let bin = (late_ns / BIN_NS) as usize;
        match self.bins.get_mut(bin) {
            Some(b) => *b = b.saturating_add(1),
            None => self.overflow += 1,
        }
        self.max_ns = self.max_ns.max(late_ns);
        self.sum_ns = self.sum_ns.saturating_add(late_ns);
        self.late += u64::from(late_ns > self.period_ns);
        self.steps += 1;
    }

    /// The upper edge of the bin below which a fraction `q` of the steps lie [ns] (the
    /// maximum if that is in the overflow).
    fn quantile_ns(&self, q: f64) -> u64 {
        let wanted = ((q * self.steps as f64).ceil() as u64).max(1);
        let mut seen = 0u64;
        for (i, &c) in self.bins.iter().enumerate() {
            seen += u64::from(c);
            if seen >= wanted {
                return ((i as u64 + 1) * BIN_NS).min(self.max_ns.max(BIN_NS));
            }
        }
        self.max_ns
    }

    pub fn stats(&self) -> Stats {
        let us = |ns: u64| ns as f64 / 1000.0;
        Stats {
            steps: self.steps,
            period_us: us(self.period_ns),
            speed: self.speed,
            spin_us: us(self.spin_ns),
            mean_us: if self.steps == 0 { 0.0 } else { us(self.sum_ns) / self.steps as f64 },
            p50_us: us(self.quantile_ns(0.5)),
            p99_us: us(self.quantile_ns(0.99)),
            p999_us: us(self.quantile_ns(0.999)),
            max_us: us(self.max_ns),
            late_steps: self.late,
        }
    }

    /// The non-empty bins as (lower edge \[µs\], count), and the overflow count.
    pub fn histogram(&self) -> (Vec<(f64, u64)>, u64) {
        let bins = self
            .bins
            .iter()
            .enumerate()
            .filter(|(_, c)| **c > 0)
            .map(|(i, c)| ((i as u64 * BIN_NS) as f64 / 1000.0, u64::from(*c)))
            .collect();
        (bins, self.overflow)
    }

    /// Writes `realtime.md` (the statistics and `refused`), `realtime.csv` (the histogram)
    /// and `realtime.png` (its plot) into `dir`.
    pub fn write(&self, dir: &Path, run: &str, refused: &[String]) -> Result<(), String> {
        let s = self.stats();
        let md = dir.join("realtime.md");
        std::fs::write(&md, s.markdown(run, refused))
            .map_err(|e| format!("cannot write {}: {e}", md.display()))?;
        let (bins, overflow) = self.histogram();
        let mut csv = String::from("lateness_from_us,lateness_to_us,steps\n");
        let width = BIN_NS as f64 / 1000.0;
        for (from, count) in &bins {
            let _ = writeln!(csv, "{from},{},{count}", from + width);
        }
        if overflow > 0 {
            let _ = writeln!(csv, "{},inf,{overflow}", BINS as f64 * width);
        }
        let path = dir.join("realtime.csv");
        std::fs::write(&path, csv).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        crate::plot::histogram(&bins, &s, run, &dir.join("realtime.png"))
            .map_err(|e| format!("cannot draw {}: {e}", dir.join("realtime.png").display()))
    }
}

impl Stats {
    /// One line for the terminal.
    pub fn line(&self) -> String {
        format!(
            "lateness p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs; {} of {} steps later than one period ({:.0} µs)",
            self.p50_us,
            self.p99_us,
            self.p999_us,
            self.max_us,
            self.late_steps,
            self.steps,
            self.period_us
        )
    }

    /// `realtime.md`.
    pub fn markdown(&self, run: &str, refused: &[String]) -> String {
        let mut s = format!(
            "# Real-time pacing of {run}\n\n\
             Each communication step began at its deadline start + n·h/speed on CLOCK_MONOTONIC \
             or later; the lateness is how much later (src/realtime.rs).\n\n\
             | steps | period [µs] | speed | spin [µs] | mean [µs] | p50 [µs] | p99 [µs] | p99.9 [µs] | max [µs] | later than one period |\n\
             |---|---|---|---|---|---|---|---|---|---|\n\
             | {} | {:.1} | {} | {:.0} | {:.2} | {:.2} | {:.2} | {:.2} | {:.1} | {} |\n",
            self.steps,
            self.period_us,
            self.speed,
            self.spin_us,
            self.mean_us,
            self.p50_us,
            self.p99_us,
            self.p999_us,
            self.max_us,
            self.late_steps
        );
        let _ = write!(
            s,
            "\nPercentiles are the upper edges of {} ns bins; the maximum is exact.\n",
            BIN_NS
        );
        if refused.is_empty() {
            s.push_str("\nMemory locked (mlockall) and SCHED_FIFO granted.\n");
        } else {
            s.push_str("\nRan without:\n");
            for r in refused {
                let _ = writeln!(s, "- {r}");
            }
        }
        s
    }
}

/// `mlockall(MCL_CURRENT | MCL_FUTURE)` where the process may lock all it will allocate (a
/// limited RLIMIT_MEMLOCK with MCL_FUTURE would make later allocations fail).
fn lock_memory() -> Result<(), String> {
    let mut limit = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
    // SAFETY: `limit` is a valid, writable rlimit.
    unsafe { libc::getrlimit(libc::RLIMIT_MEMLOCK, &mut limit) };
    // SAFETY: geteuid has no preconditions.
    let root = unsafe { libc::geteuid() } == 0;
    if !root && limit.rlim_cur != libc::RLIM_INFINITY {
        return Err(format!(
            "memory not locked: RLIMIT_MEMLOCK is {} KiB and the process is not privileged \
             (`ulimit -l unlimited`, or memlock in /etc/security/limits.conf)",
            limit.rlim_cur / 1024
        ));
    }
    // SAFETY: mlockall takes flags only.
    let r = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
    if r == 0 {
        Ok(())
    } else {
        Err(format!("memory not locked: mlockall: {}", std::io::Error::last_os_error()))
    }
}

/// `SCHED_FIFO` at [`FIFO_PRIORITY`] for the calling thread.
fn fifo() -> Result<(), String> {
    let param = libc::sched_param { sched_priority: FIFO_PRIORITY };
    // SAFETY: `param` is a valid sched_param; pid 0 is the calling thread on Linux.
    let r = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
    if r == 0 {
        Ok(())
    } else {
        Err(format!(
            "not SCHED_FIFO: sched_setscheduler: {} (needs CAP_SYS_NICE or an RLIMIT_RTPRIO of at \
             least {FIFO_PRIORITY})",
            std::io::Error::last_os_error()
        ))
    }
}

/// Says each refusal once per process on standard error.
pub fn say_once(refused: &[String]) {
    static SAID: Mutex<Vec<String>> = Mutex::new(vec![]);
    let mut said = SAID.lock().unwrap_or_else(|p| p.into_inner());
    for r in refused {
        if !said.contains(r) {
            let _ = writeln!(std::io::stderr(), "cft-cosim: --realtime: {r}; running anyway");
            said.push(r.clone());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_come_from_the_bins_and_the_maximum_is_exact() {
        let mut p = Pacer::new(5e-4, 1.0, 0);
        for i in 0..1000u64 {
            p.record(i * 1000); // 0, 1, …, 999 µs
        }
        p.record(70_000_000); // 70 ms: past the histogram
        let s = p.stats();
        assert_eq!(s.steps, 1001);
        assert!((s.p50_us - 500.25).abs() < 0.3, "{s:?}");
        assert!((s.p99_us - 990.25).abs() < 0.3, "{s:?}");
        assert_eq!(s.max_us, 70_000.0);
        assert_eq!(s.late_steps, 499 + 1, "later than 500 µs: 501..999 µs and 70 ms");
        assert_eq!(p.histogram().1, 1);
    }

    #[test]
    fn steps_are_paced_to_absolute_deadlines() {
        let mut p = Pacer::new(1e-3, 1.0, 20);
        let t0 = std::time::Instant::now();
        for n in 0..=100 {
            p.wait(n);
            if n == 50 {
                std::thread::sleep(std::time::Duration::from_millis(5)); // an overrun
            }
        }
        let wall = t0.elapsed().as_secs_f64();
        assert!((0.1..0.15).contains(&wall), "100 steps of 1 ms took {wall} s");
        let s = p.stats();
        assert_eq!(s.steps, 101);
        assert!(s.max_us >= 4000.0, "the overrun is the worst step: {s:?}");
        assert!(s.late_steps >= 3, "the overrun made the next steps late: {s:?}");
    }
}
