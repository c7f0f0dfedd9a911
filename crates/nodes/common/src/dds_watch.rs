//! Notices that RustDDS has stopped serving a participant, and ends the
//! process with a clear error instead of living on deaf and mute.
//!
//! RustDDS 0.15.1 ends a participant's event-loop thread and its discovery
//! thread on the first error of their `poll` (`dp_event_loop.rs`,
//! `discovery.rs`). Linux makes `epoll_wait` fail with `EINTR` when the
//! process was stopped and continued (SIGSTOP/SIGCONT, Ctrl-Z and `fg`, a
//! debugger, a container pause: signal(7), "Interruption of system calls
//! ... by stop signals"), whatever the signal handlers. The process then
//! runs on with no DDS at all; nothing outside can tell. We cannot patch
//! RustDDS here, so each [`DdsWatch`] remembers the threads its participant
//! started and checks every [`PERIOD`] that they still run: when one has
//! ended while the participant is in use, the process exits with
//! [`EXIT_DDS_LOST`], which the launcher reports and `--respawn` restarts.
//! (docs/dev/ros2-client-notes.md, "A paused process loses its DDS".)

use std::collections::BTreeSet;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// The exit status of a process whose DDS threads ended under it (as
/// sysexits' EX_SOFTWARE: an internal error, not bad input).
pub const EXIT_DDS_LOST: i32 = 70;

/// How often the threads are checked: a lost participant is noticed well
/// within a second.
pub const PERIOD: Duration = Duration::from_millis(100);

/// The prefix of the names RustDDS gives its threads ("RustDDS discovery
/// thread", "RustDDS Participant N event loop"; Linux keeps 15 bytes).
const THREAD_PREFIX: &str = "RustDDS";

/// The kernel's thread ids of this process's RustDDS threads, or `None`
/// where `/proc` cannot tell (not Linux).
pub fn rustdds_threads() -> Option<BTreeSet<u32>> {
    threads_named(Path::new("/proc/self/task"), THREAD_PREFIX)
}

fn threads_named(tasks: &Path, prefix: &str) -> Option<BTreeSet<u32>> {
    let dir = std::fs::read_dir(tasks).ok()?;
    Some(
        dir.filter_map(|e| {
            let e = e.ok()?;
            let tid: u32 = e.file_name().to_str()?.parse().ok()?;
            let comm = std::fs::read_to_string(e.path().join("comm")).ok()?;
            comm.starts_with(prefix).then_some(tid)
        })
        .collect(),
    )
}

/// Those of `watched` that still run under a name starting with `prefix`:
/// one read of each one's `comm`, where listing every thread of the
/// process and reading all their names cost some 30 system calls every
/// [`PERIOD`] (docs/measurements.md, "Where the latency goes").
fn still_named(tasks: &Path, watched: &BTreeSet<u32>, prefix: &str) -> BTreeSet<u32> {
    watched
        .iter()
        .copied()
        .filter(|tid| {
            std::fs::read_to_string(tasks.join(tid.to_string()).join("comm"))
                .is_ok_and(|comm| comm.starts_with(prefix))
        })
        .collect()
}

/// The threads of `watched` that no longer run as RustDDS threads (a
/// thread id the kernel gave to another thread since counts as ended).
fn ended(watched: &BTreeSet<u32>, running: &BTreeSet<u32>) -> Vec<u32> {
    watched.difference(running).copied().collect()
}

/// Watches the threads one participant started; dropping it (the
/// participant's orderly end) stops the watch.
pub struct DdsWatch {
    active: Arc<AtomicBool>,
}

impl DdsWatch {
    /// Watches the RustDDS threads that exist now but not in `before` (taken
    /// with [`rustdds_threads`] just before the participant was made) for the
    /// participant of `who`. When one ends, `on_lost` is called once with a
    /// message naming `who` and the thread count; the nodes pass
    /// [`exit_on_lost`].
    pub fn start(
        who: &str,
        before: Option<BTreeSet<u32>>,
        on_lost: impl FnOnce(String) + Send + 'static,
    ) -> Self {
        Self::start_named(THREAD_PREFIX, who, before, on_lost)
    }

    fn start_named(
        prefix: &'static str,
        who: &str,
        before: Option<BTreeSet<u32>>,
        on_lost: impl FnOnce(String) + Send + 'static,
    ) -> Self {
        let active = Arc::new(AtomicBool::new(true));
        let tasks = Path::new("/proc/self/task");
        let (Some(before), Some(now)) = (before, threads_named(tasks, prefix)) else {
            log::debug!("{who}: RustDDS threads cannot be watched here (no /proc/self/task)");
            return Self { active };
        };
        let watched: BTreeSet<u32> = now.difference(&before).copied().collect();
        if watched.is_empty() {
            log::debug!("{who}: the participant started no thread of its own to watch");
            return Self { active };
        }
        let (flag, who) = (active.clone(), who.to_string());
        let spawned = std::thread::Builder::new()
            .name("wl dds watch".into())
            .spawn(move || loop {
                std::thread::sleep(PERIOD);
                if !flag.load(Ordering::Acquire) {
                    return;
                }
                let running = still_named(tasks, &watched, prefix);
                let gone = ended(&watched, &running);
                // Checked again after the scan: an orderly drop of the
                // participant ends its threads too.
                if !gone.is_empty() && flag.load(Ordering::Acquire) {
                    on_lost(format!(
                        "{who}: DDS stopped: {} of the participant's {} RustDDS threads ended \
                         (RustDDS ends them on a poll error, e.g. EINTR after the process was \
                         paused with SIGSTOP/SIGCONT); nothing is sent or received any more, \
                         so this process exits (status {EXIT_DDS_LOST}) to be restarted",
                        gone.len(),
                        watched.len()
                    ));
                    return;
                }
            });
        if let Err(e) = spawned {
            log::warn!("cannot start the DDS thread watch: {e}");
        }
        Self { active }
    }
}

impl Drop for DdsWatch {
    fn drop(&mut self) {
        self.active.store(false, Ordering::Release);
    }
}

/// What the nodes do when their DDS is gone: say why on stderr (`/rosout`
/// cannot carry it any more) and exit with [`EXIT_DDS_LOST`].
pub fn exit_on_lost(message: String) {
    crate::logging::detach_rosout();
    log::error!("{message}");
    std::process::exit(EXIT_DDS_LOST);
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc;

    fn set(ids: &[u32]) -> BTreeSet<u32> {
        ids.iter().copied().collect()
    }

    #[test]
    fn a_thread_that_is_no_longer_running_counts_as_ended() {
        assert_eq!(ended(&set(&[5, 7]), &set(&[1, 5, 7, 9])), Vec::<u32>::new());
        assert_eq!(ended(&set(&[5, 7]), &set(&[1, 5])), vec![7]);
        assert_eq!(ended(&set(&[5, 7]), &set(&[])), vec![5, 7]);
    }

    #[test]
    fn the_watched_threads_are_read_one_by_one() {
        let tasks = Path::new("/proc/self/task");
        let (stop_tx, t) = stand_in("wlt-still 1");
        let mine = named("wlt-still").expect("Linux /proc");
        assert_eq!(mine.len(), 1);
        // A thread id no thread has (beyond Linux's pid_max).
        let watched: BTreeSet<u32> = mine.iter().copied().chain([u32::MAX]).collect();
        assert_eq!(still_named(tasks, &watched, "wlt-still"), mine);
        assert!(still_named(tasks, &watched, "wlt-other").is_empty());
        drop(stop_tx);
        t.join().expect("join");
        assert!(still_named(tasks, &watched, "wlt-still").is_empty());
    }

    fn named(prefix: &str) -> Option<BTreeSet<u32>> {
        threads_named(Path::new("/proc/self/task"), prefix)
    }

    /// A thread named like a participant's, ended by dropping the sender.
    fn stand_in(name: &str) -> (mpsc::Sender<()>, std::thread::JoinHandle<()>) {
        let (stop_tx, stop_rx) = mpsc::channel::<()>();
        let t = std::thread::Builder::new()
            .name(name.into())
            .spawn(move || {
                let _ = stop_rx.recv();
            })
            .expect("spawn");
        std::thread::sleep(Duration::from_millis(20));
        (stop_tx, t)
    }

    // Each test names its threads apart: the tests run side by side in one
    // process.
    #[test]
    fn this_process_s_threads_are_found_by_name() {
        assert!(rustdds_threads().is_some(), "Linux /proc");
        let before = named("wlt-found").expect("Linux /proc");
        let (stop_tx, t) = stand_in("wlt-found 1");
        let during = named("wlt-found").expect("Linux /proc");
        assert_eq!(
            during.difference(&before).count(),
            1,
            "{during:?} vs {before:?}"
        );
        drop(stop_tx);
        t.join().expect("join");
        assert_eq!(named("wlt-found").expect("Linux /proc"), before);
    }

    /// A stand-in for a participant's thread that ends as RustDDS's does on
    /// EINTR: the watch reports it within a few periods, naming the node.
    #[test]
    fn an_ended_participant_thread_is_reported_once_and_promptly() {
        let before = named("wlt-lost");
        let (stop_tx, t) = stand_in("wlt-lost loop");
        let (tx, rx) = mpsc::channel();
        let _watch = DdsWatch::start_named("wlt-lost", "/test_node", before, move |m| {
            let _ = tx.send(m);
        });
        assert!(
            rx.recv_timeout(PERIOD * 3).is_err(),
            "reported while running"
        );
        let ended_at = std::time::Instant::now();
        drop(stop_tx);
        t.join().expect("join");
        let m = rx.recv_timeout(Duration::from_secs(1)).expect("reported");
        assert!(ended_at.elapsed() < Duration::from_secs(1));
        assert!(
            m.contains("/test_node: DDS stopped: 1 of the participant's 1"),
            "{m}"
        );
        assert!(rx.recv_timeout(PERIOD * 3).is_err(), "reported twice");
    }

    #[test]
    fn an_orderly_end_is_not_reported() {
        let before = named("wlt-orderly");
        let (stop_tx, t) = stand_in("wlt-orderly loop");
        let (tx, rx) = mpsc::channel();
        let watch = DdsWatch::start_named("wlt-orderly", "/test_node", before, move |m| {
            let _ = tx.send(m);
        });
        drop(watch);
        drop(stop_tx);
        t.join().expect("join");
        assert!(
            rx.recv_timeout(PERIOD * 4).is_err(),
            "an orderly end was reported"
        );
    }
}
